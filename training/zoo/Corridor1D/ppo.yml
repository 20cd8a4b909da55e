env_id: ri_gym/Corridor1D-v0
algo: ppo
env_kwargs: {}
trained:
  seed: 0
  run_timesteps: 300000
  demonstrations: null
  shaping:
    potential: geodesic
    gamma: 1.0
    scale: 2.0
    zero_at_termination: false
  timesteps: 186368
  pure_clone: false
  wall_seconds: 88.7
  model: best_model.zip
  selection:
    episodes: 200
    seed: 100000
    candidates:
    - name: model
      timesteps: 301056
      success_rate: 0.91
      arrival_rate: 0.515
      success_cost: 8.9397
      chosen: false
    - name: best_model
      timesteps: 186368
      success_rate: 0.91
      arrival_rate: 0.515
      success_cost: 8.6978
      chosen: true
    - name: start_model
      timesteps: 0
      success_rate: 0.0
      arrival_rate: 0.0
      success_cost: null
      chosen: false
commands:
  ri_gym: ri-gym train --env ri_gym/Corridor1D-v0 --algo ppo --seed 0 --hyperparams
    ppo_scratch --out runs/zoo/Corridor1D-ppo --eval-freq 25000 --eval-episodes 200
    --checkpoint-freq 50000
  rl_zoo3: python -m rl_zoo3.train --algo ppo --env ri_gym/Corridor1D-v0 --gym-packages
    ri_gym --conf-file training/hyperparams/ppo_scratch.yml --seed 0 --vec-env dummy
    --num-threads 1 -n 300000
  export: python -m ri_gym.training.zoo export runs/zoo/Corridor1D-ppo
train_config:
  env_id: ri_gym/Corridor1D-v0
  algo: ppo
  timesteps: null
  seed: 0
  n_envs: null
  env_kwargs: null
  shaping: null
  shaping_scale: 1.0
  bc_episodes: null
  hyperparams: ppo_scratch
  overrides: null
  eval_freq: 25000
  eval_episodes: 200
  eval_seed: 100000
  checkpoint_freq: 50000
  select: success
  tensorboard: true
evaluation:
  seeds:
  - 1000
  - 1199
  episodes: 200
  noise: true
  policy:
    success_rate: 0.955
    arrival_rate: 0.565
    collision_rate: 0.045
    timeout_rate: 0.0
    success_cost: 8.4699
    success_bits: 2.9162
    mean_cost: 8.1511
    spc: 0.4493
  expert:
    success_rate: 0.925
    arrival_rate: 0.425
    collision_rate: 0.075
    timeout_rate: 0.0
    success_cost: 9.8249
    success_bits: 2.6744
    mean_cost: 9.2884
    spc: 0.3124
    nodes: 1000
    action_type: waypoint
  cost_ratio_to_expert: 0.8621
thresholds:
  episodes: 20
  seed: 1000
  min_success_rate: 0.85
  max_success_cost_mean: 8.33
thresholds_measured:
  success_rate: 0.95
  arrival_rate: 0.55
  collision_rate: 0.05
  timeout_rate: 0.0
  success_cost: 7.8816
  success_bits: 2.6053
  mean_cost: 7.6437
hyperparams:
  ri_gym/Corridor1D-v0:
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
        step_cost: 0.1
    - ri_gym.training.shaping.PotentialShaping:
        potential: geodesic
        gamma: 1.0
        scale: 2.0
        zero_at_termination: false
    monitor_kwargs: dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost',
      'collision', 'success'))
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
