# SAC on the continuous variant of the ri_gym envs (action_type: continuous), rl-zoo3
# format (see ppo.yml).
default:
  n_envs: 1
  n_timesteps: 100000
  policy: MlpPolicy
  policy_kwargs: "dict(net_arch=[128, 128])"
  learning_rate: 1.0e-4
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  env_kwargs: {action_type: continuous}
  env_wrapper:
    - ri_gym.training.shaping.PotentialShaping: {potential: geodesic, gamma: 0.99, scale: 1.0}
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning: {episodes: 60, epochs: 100}
  monitor_kwargs: "dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost', 'collision', 'success'))"
