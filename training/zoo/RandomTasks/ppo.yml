env_id: ri_gym/RandomTasks-v0
algo: ppo
env_kwargs:
  n_headings: 16
  goal_confidence: 0.9
  obs_rays: 16
  obs_ray_steps: true
shield: true
masks: true
trained:
  seed: 1
  run_timesteps: 2000000
  demonstrations: null
  shaping:
    potential: geodesic
    gamma: 1.0
    scale: 2.0
    zero_at_termination: false
  timesteps: 1906688
  pure_clone: false
  wall_seconds: 2302.5
  model: best_model.zip
  selection:
    episodes: 200
    seed: 100000
    candidates:
    - name: model
      timesteps: 2000896
      success_rate: 0.96
      arrival_rate: 0.96
      success_cost: 16.4997
      spc: 0.8505
      chosen: false
    - name: best_model
      timesteps: 1906688
      success_rate: 0.97
      arrival_rate: 0.97
      success_cost: 16.5352
      spc: 0.862
      chosen: true
    - name: start_model
      timesteps: 0
      success_rate: 0.12
      arrival_rate: 0.115
      success_cost: 54.5609
      spc: 0.032
      chosen: false
commands:
  ri_gym: ri-gym train --env ri_gym/RandomTasks-v0 --algo ppo --seed 1 --hyperparams
    ppo_scratch --out runs/zoo/RandomTasks-ppo --eval-freq 100000 --eval-episodes
    100 --checkpoint-freq 50000 --select spc --masks
  rl_zoo3: python -m rl_zoo3.train --algo ppo --env ri_gym/RandomTasks-v0 --gym-packages
    ri_gym --conf-file training/hyperparams/ppo_scratch.yml --seed 1 --vec-env dummy
    --num-threads 1 -n 2000000
  export: python -m ri_gym.training.zoo export runs/zoo/RandomTasks-ppo
train_config:
  env_id: ri_gym/RandomTasks-v0
  algo: ppo
  timesteps: null
  seed: 1
  n_envs: null
  env_kwargs: null
  shaping: null
  shaping_scale: 1.0
  bc_episodes: null
  hyperparams: ppo_scratch
  overrides: null
  eval_freq: 100000
  eval_episodes: 100
  eval_seed: 100000
  checkpoint_freq: 50000
  select: spc
  masks: true
  tensorboard: true
evaluation:
  seeds:
  - 1000
  - 1199
  episodes: 200
  noise: true
  policy:
    success_rate: 1.0
    arrival_rate: 1.0
    collision_rate: 0.0
    timeout_rate: 0.0
    success_cost: 13.7313
    success_bits: 4.4443
    mean_cost: 13.7313
  expert:
    success_rate: 0.99
    arrival_rate: 0.98
    collision_rate: 0.01
    timeout_rate: 0.0
    success_cost: 12.2305
    success_bits: 2.5834
    mean_cost: 12.1674
    nodes: 2000
    action_type: waypoint
  cost_ratio_to_expert: 1.1227
thresholds:
  episodes: 20
  seed: 1000
  min_success_rate: 0.9
  max_success_cost_mean: 15.97
thresholds_measured:
  success_rate: 1.0
  arrival_rate: 1.0
  collision_rate: 0.0
  timeout_rate: 0.0
  success_cost: 15.1593
  success_bits: 5.6768
  mean_cost: 15.1593
hyperparams:
  ri_gym/RandomTasks-v0:
    n_envs: 4
    n_timesteps: 2000000
    policy: MlpPolicy
    policy_kwargs: dict(net_arch=[256, 256])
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
    - ri_gym.evaluation.shield.ShieldedEnv
    - ri_gym.training.shaping.TrainingPenalty:
        collision: 20.0
        timeout: 20.0
        unsafe: 5.0
        sensing: 2.0
    - ri_gym.training.shaping.PotentialShaping:
        potential: geodesic
        gamma: 1.0
        scale: 2.0
        zero_at_termination: false
    monitor_kwargs: dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost',
      'collision', 'success'))
    env_kwargs:
      n_headings: 16
      goal_confidence: 0.9
      obs_rays: 16
      obs_ray_steps: true
      random_map:
        preset: tasks
        pool: 4096
        pool_start: 100000
        n_obstacles:
        - 0
        - 20
        size:
        - - 5
          - 22
        - - 5
          - 16
        walls:
        - 0
        - 3
        obstacle_scale:
        - 0.3
        - 1.5
versions:
  python: 3.11.7
  ri-gym: 0.1.0
  gymnasium: 1.4.0
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  rl-zoo3: 2.9.2
  torch: 2.13.0+cpu
  numpy: 2.4.6
  pymunk: 7.4.0
exported: '2026-12-25'
