# DQN from scratch on the ri_gym envs (no demonstrations), rl-zoo3 format (keyed by env id).
# The training problem is ppo_scratch.yml's (docs/training.md, "Learning from scratch"):
# crash and timeout cost the learner 20, and the undiscounted geodesic potential pays
# progress and nothing for standing still. Exploration is epsilon-greedy from 1.0.
# Train with "ri-gym train --env ID --algo dqn --hyperparams dqn_scratch".
default: &dqn_scratch
  n_envs: 4
  n_timesteps: 300000
  policy: MlpPolicy
  policy_kwargs: "dict(net_arch=[128, 128])"
  learning_rate: 5.0e-4
  buffer_size: 200000
  learning_starts: 5000
  batch_size: 128
  gamma: 0.99
  train_freq: 4
  gradient_steps: 2
  target_update_interval: 2000
  exploration_fraction: 0.3
  exploration_initial_eps: 1.0
  exploration_final_eps: 0.02
  env_wrapper:
    - ri_gym.training.shaping.TrainingPenalty: {collision: 20.0, timeout: 20.0}
    - ri_gym.training.shaping.PotentialShaping:
        {potential: geodesic, gamma: 1.0, scale: 2.0, zero_at_termination: false}
  monitor_kwargs: "dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost', 'collision', 'success'))"

ri_gym/Corridor1D-v0:
  <<: *dqn_scratch
  n_timesteps: 200000

ri_gym/DiagonalWall-v0:
  <<: *dqn_scratch
  n_timesteps: 500000
  env_kwargs: {n_headings: 16, goal_confidence: 0.9}

ri_gym/MultiObstacle-v0:
  <<: *dqn_scratch
  env_kwargs: {n_headings: 16, goal_confidence: 0.9}
