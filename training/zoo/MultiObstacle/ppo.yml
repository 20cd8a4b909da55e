env_id: ri_gym/MultiObstacle-v0
algo: ppo
env_kwargs:
  n_headings: 16
  goal_confidence: 0.9
trained:
  seed: 0
  run_timesteps: 300000
  demonstrations: null
  shaping:
    potential: rrt
    gamma: 1.0
    scale: 2.0
    zero_at_termination: false
  timesteps: 301056
  pure_clone: false
  wall_seconds: 145.2
  model: model.zip
  selection:
    episodes: 200
    seed: 100000
    candidates:
    - name: model
      timesteps: 301056
      success_rate: 1.0
      arrival_rate: 1.0
      success_cost: 8.4853
      chosen: true
    - name: best_model
      timesteps: 102400
      success_rate: 1.0
      arrival_rate: 1.0
      success_cost: 8.4853
      chosen: false
    - name: start_model
      timesteps: 0
      success_rate: 0.0
      arrival_rate: 0.0
      success_cost: null
      chosen: false
commands:
  ri_gym: ri-gym train --env ri_gym/MultiObstacle-v0 --algo ppo --seed 0 --shaping
    rrt --hyperparams ppo_scratch --out runs/zoo/MultiObstacle-ppo --eval-freq 50000
    --eval-episodes 50
  rl_zoo3: python -m rl_zoo3.train --algo ppo --env ri_gym/MultiObstacle-v0 --gym-packages
    ri_gym --conf-file runs/zoo/MultiObstacle-ppo/hyperparams.yml --seed 0 --vec-env
    dummy --num-threads 1 -n 300000
  export: python -m ri_gym.training.zoo export runs/zoo/MultiObstacle-ppo
train_config:
  env_id: ri_gym/MultiObstacle-v0
  algo: ppo
  timesteps: null
  seed: 0
  n_envs: null
  env_kwargs: null
  shaping: rrt
  shaping_scale: 1.0
  bc_episodes: null
  hyperparams: ppo_scratch
  overrides: null
  eval_freq: 50000
  eval_episodes: 50
  eval_seed: 100000
  checkpoint_freq: 10000
  select: success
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
    success_cost: 8.4853
    success_bits: 0.0
    mean_cost: 8.4853
    spc: 0.9066
  expert:
    success_rate: 0.88
    arrival_rate: 0.875
    collision_rate: 0.12
    timeout_rate: 0.0
    success_cost: 7.9407
    success_bits: 0.8401
    mean_cost: 7.4538
    spc: 0.8477
    nodes: 2000
    action_type: waypoint
  cost_ratio_to_expert: 1.0686
thresholds:
  episodes: 20
  seed: 1000
  min_success_rate: 0.9
  max_success_cost_mean: 8.96
thresholds_measured:
  success_rate: 1.0
  arrival_rate: 1.0
  collision_rate: 0.0
  timeout_rate: 0.0
  success_cost: 8.4853
  success_bits: 0.0
  mean_cost: 8.4853
hyperparams:
  ri_gym/MultiObstacle-v0:
    n_envs: 4
    n_timesteps: 300000
    policy: MlpPolicy
    policy_kwargs: dict(net_arch=[128, 128])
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
    - ri_gym.training.shaping.TrainingPenalty:
        collision: 20.0
        timeout: 20.0
    - ri_gym.training.shaping.PotentialShaping:
        potential: rrt
        gamma: 1.0
        scale: 2.0
        zero_at_termination: false
    monitor_kwargs: dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost',
      'collision', 'success'))
    env_kwargs:
      n_headings: 16
      goal_confidence: 0.9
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
exported: '2026-12-24'
