# A2C on the ri_gym envs, rl-zoo3 format (see ppo.yml).
default: &a2c_default
  n_envs: 4
  n_timesteps: 100000
  policy: MlpPolicy
  policy_kwargs: "dict(net_arch=[128, 128])"
  n_steps: 32
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 5.0e-5
  ent_coef: 0.0
  vf_coef: 0.5
  env_wrapper:
    - ri_gym.training.shaping.PotentialShaping: {potential: geodesic, gamma: 0.99, scale: 1.0}
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning: {episodes: 60, epochs: 100}
  monitor_kwargs: "dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost', 'collision', 'success'))"

ri_gym/DiagonalWall-v0:
  <<: *a2c_default
  env_kwargs: {n_headings: 16}

ri_gym/MultiObstacle-v0:
  <<: *a2c_default
  env_kwargs: {n_headings: 16}
