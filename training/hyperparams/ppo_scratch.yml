# PPO from scratch on the ri_gym envs (no demonstrations), rl-zoo3 format (keyed by env id).
# The training problem is fixed so that standing still is not its optimum
# (docs/training.md, "Learning from scratch"):
# - TrainingPenalty: crash and timeout cost the learner 20, not the env's ~520 (the env
#   and every evaluation keep the real penalties);
# - PotentialShaping with gamma 1: F = Phi(s') - Phi(s), Phi kept at termination (zero there
#   would pay a crash far from the goal its cost-to-go), pays
#   progress along the geodesic cost-to-go and nothing for standing still;
# - PPO with a linearly decaying learning rate, batches of 256 and a little entropy.
# Train with "ri-gym train --env ID --algo ppo --hyperparams training/hyperparams/ppo_scratch.yml"
# or "python -m rl_zoo3.train --algo ppo --env ID --gym-packages ri_gym
#  --conf-file training/hyperparams/ppo_scratch.yml".
default: &scratch
  n_envs: 4
  n_timesteps: 300000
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
  env_wrapper:
    - ri_gym.training.shaping.TrainingPenalty: {collision: 20.0, timeout: 20.0}
    - ri_gym.training.shaping.PotentialShaping:
        {potential: geodesic, gamma: 1.0, scale: 2.0, zero_at_termination: false}
  monitor_kwargs: "dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost', 'collision', 'success'))"

# Corridor1D: a time cost of 0.1 a step (step_cost). Without it, "stay" at the goal costs
# only a step's discount more than sensing there, PPO keeps it the most likely single action
# (0.30 against 0.41 over the four sense levels) and the deterministic policy stands still
# until the timeout (0.915 of 200 evaluations, seeds 1 and 2, from 160k timesteps).
ri_gym/Corridor1D-v0:
  <<: *scratch
  n_timesteps: 300000
  env_wrapper:
    - ri_gym.training.shaping.TrainingPenalty: {collision: 20.0, timeout: 20.0, step_cost: 0.1}
    - ri_gym.training.shaping.PotentialShaping:
        {potential: geodesic, gamma: 1.0, scale: 2.0, zero_at_termination: false}

# The 2-D ids train for the goal that means arrival (goal_confidence 0.9): on the paper's
# goal RL learns, as the planner does, to stop with the belief on the goal box's edge.
# DiagonalWall: the learner pays 2x alpha a bit (sensing: 2.0). At the env's price PPO
# learns to sense a bit at every step (12 bits a success against the planner's 0.6, 1.14x
# its cost); at 2x it senses less and hugs the wall, its chi^2 ellipse over it, and
# crashes in 2-9 %. So it also pays 5 x (1 - clearance) a step while the ellipse reaches a
# wall (unsafe: 5.0, the paper's chance constraint as a price): 1.0-3.5 % crashes on the
# held-out seeds in 3 of 3 seeds. Select on SPC (ri-gym train ... --select spc).
ri_gym/DiagonalWall-v0:
  <<: *scratch
  n_timesteps: 500000
  env_kwargs: {n_headings: 16, goal_confidence: 0.9}
  env_wrapper:
    - ri_gym.training.shaping.TrainingPenalty:
        {collision: 20.0, timeout: 20.0, sensing: 2.0, unsafe: 5.0}
    - ri_gym.training.shaping.PotentialShaping:
        {potential: geodesic, gamma: 1.0, scale: 2.0, zero_at_termination: false}

ri_gym/MultiObstacle-v0:
  <<: *scratch
  env_kwargs: {n_headings: 16, goal_confidence: 0.9}

# RandomObstacles: the same time cost as Corridor1D (without it, 500k timesteps stood
# still at the goal in 22 % of 200 evaluations at 205k).
ri_gym/RandomObstacles-v0:
  <<: *scratch
  # train on pool maps 100000.. (the default pool, 0.., is held out for evaluation)
  env_kwargs: {n_headings: 16, goal_confidence: 0.9, random_map: {pool_start: 100000}}
  env_wrapper:
    - ri_gym.training.shaping.TrainingPenalty: {collision: 20.0, timeout: 20.0, step_cost: 0.1}
    - ri_gym.training.shaping.PotentialShaping:
        {potential: geodesic, gamma: 1.0, scale: 2.0, zero_at_termination: false}

# The generalist: one policy for RandomTasks-v0's distribution of maps, noise, robots and
# alpha (the observation carries the task, obs_task). Trains on a pool of 4,096 tasks from
# seed 100000 (the registered pool, 0.., is held out for evaluation), with wider ranges than
# the registered ones (maps of 5-22 x 5-16 m, up to 20 obstacles down to 0.3x the usual
# size, up to three walls). It sees the obstacles through 16 rays, one along each heading,
# also in step lengths (obs_ray_steps: without them a pillar one step away on a 20 m map at
# W = 1e-4 shows in no entry), and pays 5 x (1 - clearance) a step while its chi^2 ellipse
# reaches an obstacle (unsafe: 5.0). It learns behind the chi^2 shield (ShieldedEnv: an
# unsafe move senses first), which takes over the safety its bits bought, so a bit costs
# the learner twice alpha (sensing: 2.0). 2M timesteps (about 50 min on 2 cores, two runs
# at once), evaluated and selected over the action masks (ri-gym train --masks);
# docs/training.md, "The generalist".
ri_gym/RandomTasks-v0:
  <<: *scratch
  n_timesteps: 2000000
  policy_kwargs: "dict(net_arch=[256, 256])"
  env_kwargs:
    n_headings: 16
    goal_confidence: 0.9
    obs_rays: 16
    obs_ray_steps: true
    random_map:
      preset: tasks
      pool: 4096
      pool_start: 100000
      n_obstacles: [0, 20]
      size: [[5, 22], [5, 16]]
      walls: [0, 3]
      obstacle_scale: [0.3, 1.5]
  env_wrapper:
    - ri_gym.evaluation.shield.ShieldedEnv
    - ri_gym.training.shaping.TrainingPenalty:
        {collision: 20.0, timeout: 20.0, unsafe: 5.0, sensing: 2.0}
    - ri_gym.training.shaping.PotentialShaping:
        {potential: geodesic, gamma: 1.0, scale: 2.0, zero_at_termination: false}
