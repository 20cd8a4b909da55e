# The generalist: PPO from scratch on RandomTasks-v0 (every reset a new map, noise, robot,
# goal and alpha; the observation carries the task, obs_task), rl-zoo3 format.
# As ppo_scratch.yml (training penalties of 20, progress shaping with gamma 1), plus a time
# cost of 0.1 per step in training: on RandomTasks the scratch recipe timed out in 9 % of
# held-out tasks by standing still ("stay" in 226 of 300 steps) in front of a wall, where
# a timeout far ahead, discounted, costs almost nothing (docs/training.md, "The generalist").
# Trains on a pool of 4,096 tasks from seed 100000; the registered pool (0..) is held out.
# Train with "ri-gym train --env ri_gym/RandomTasks-v0 --algo ppo --hyperparams ppo_generalist".
ri_gym/RandomTasks-v0:
  n_envs: 4
  n_timesteps: 1500000
  policy: MlpPolicy
  policy_kwargs: "dict(net_arch=[256, 256])"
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
  env_kwargs:
    n_headings: 16
    goal_confidence: 0.9
    random_map: {preset: tasks, pool: 4096, pool_start: 100000}
  env_wrapper:
    - ri_gym.training.shaping.TrainingPenalty: {collision: 20.0, timeout: 20.0, step_cost: 0.1}
    - ri_gym.training.shaping.PotentialShaping:
        {potential: geodesic, gamma: 1.0, scale: 2.0, zero_at_termination: false}
  monitor_kwargs: "dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost', 'collision', 'success'))"
