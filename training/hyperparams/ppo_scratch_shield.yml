# PPO from scratch behind the chi^2 shield: ppo_scratch's MultiObstacle and DiagonalWall
# entries with ri_gym.evaluation.shield.ShieldedEnv first in env_wrapper (every action the
# learner takes passes the shield, so an unsafe move senses first), at 200k and 250k
# timesteps. The shaping ablation behind the shield (docs/training.md, "The shaping
# ablation") runs them with --shaping geodesic and --shaping rrt; the rrt potential's
# route: field is an entry with route: field added to PotentialShaping's arguments.
ri_gym/MultiObstacle-v0:
  n_envs: 4
  n_timesteps: 200000
  policy: MlpPolicy
  policy_kwargs: "dict(net_arch=[128, 128])"
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3.0e-4
  clip_range: 0.2
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
  env_kwargs: {n_headings: 16, goal_confidence: 0.9}
  env_wrapper:
    - ri_gym.evaluation.shield.ShieldedEnv
    - ri_gym.training.shaping.TrainingPenalty: {collision: 20.0, timeout: 20.0}
    - ri_gym.training.shaping.PotentialShaping:
        {potential: geodesic, gamma: 1.0, scale: 2.0, zero_at_termination: false}
  monitor_kwargs: "dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost', 'collision', 'success'))"

ri_gym/DiagonalWall-v0:
  n_envs: 4
  n_timesteps: 250000
  policy: MlpPolicy
  policy_kwargs: "dict(net_arch=[128, 128])"
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3.0e-4
  clip_range: 0.2
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
  env_kwargs: {n_headings: 16, goal_confidence: 0.9}
  env_wrapper:
    - ri_gym.evaluation.shield.ShieldedEnv
    - ri_gym.training.shaping.TrainingPenalty:
        {collision: 20.0, timeout: 20.0, sensing: 2.0, unsafe: 5.0}
    - ri_gym.training.shaping.PotentialShaping:
        {potential: geodesic, gamma: 1.0, scale: 2.0, zero_at_termination: false}
  monitor_kwargs: "dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost', 'collision', 'success'))"
