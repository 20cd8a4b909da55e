# DQN on the ri_gym envs (discrete actions), rl-zoo3 format (see ppo.yml). The
# demonstrations pre-train the Q-network (return regression + DQfD large margin) and
# seed the replay buffer; exploration then starts low.
default: &dqn_default
  n_envs: 1
  n_timesteps: 100000
  policy: MlpPolicy
  policy_kwargs: "dict(net_arch=[128, 128])"
  learning_rate: 1.0e-4
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 128
  gamma: 0.99
  train_freq: 4
  gradient_steps: 1
  target_update_interval: 1000
  exploration_fraction: 0.1
  exploration_initial_eps: 0.05
  exploration_final_eps: 0.01
  env_wrapper:
    - ri_gym.training.shaping.PotentialShaping: {potential: geodesic, gamma: 0.99, scale: 1.0}
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning: {episodes: 60, epochs: 100, value_coef: 0.05}
  monitor_kwargs: "dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost', 'collision', 'success'))"

ri_gym/Corridor1D-v0:
  <<: *dqn_default

ri_gym/DiagonalWall-v0:
  <<: *dqn_default
  n_timesteps: 20000
  env_kwargs: {n_headings: 16}
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning: {episodes: 60, epochs: 100, nodes: 6000, value_coef: 0.05}

ri_gym/MultiObstacle-v0:
  <<: *dqn_default
  n_timesteps: 40000
  env_kwargs: {n_headings: 16}
