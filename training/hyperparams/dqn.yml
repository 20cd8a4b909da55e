# DQN on the ri_gym envs (discrete actions), rl-zoo3 format (see ppo.yml): the clone, then
# TD learning on the training problem of ppo_scratch.yml (penalties of 20, the undiscounted
# geodesic potential: docs/training.md, "Learning from scratch"). The demonstrations
# pre-train the Q-network (return regression + DQfD large margin) and seed the replay
# buffer; exploration then starts low. From scratch (dqn_scratch.yml) DQN does not learn
# these envs in 300k steps (docs/training.md, "DQN").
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
    - ri_gym.training.shaping.TrainingPenalty: {collision: 20.0, timeout: 20.0}
    - ri_gym.training.shaping.PotentialShaping:
        {potential: geodesic, gamma: 1.0, scale: 2.0, zero_at_termination: false}
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning:
        {episodes: 60, epochs: 100, value_coef: 0.05, dagger_rounds: 4, dagger_episodes: 30}
  monitor_kwargs: "dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost', 'collision', 'success'))"

ri_gym/Corridor1D-v0:
  <<: *dqn_default

# The 2-D ids train for the goal that means arrival (goal_confidence 0.9), as PPO does.
ri_gym/DiagonalWall-v0:
  <<: *dqn_default
  env_kwargs: {n_headings: 16, goal_confidence: 0.9}
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning:
        {episodes: 60, epochs: 100, nodes: 6000, value_coef: 0.05, dagger_rounds: 4,
         dagger_episodes: 30}

ri_gym/MultiObstacle-v0:
  <<: *dqn_default
  env_kwargs: {n_headings: 16, goal_confidence: 0.9}
