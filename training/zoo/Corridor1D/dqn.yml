env_id: ri_gym/Corridor1D-v0
algo: dqn
env_kwargs: {}
trained:
  seed: 0
  run_timesteps: 25000
  demonstrations:
    episodes: 60
    epochs: 100
    value_coef: 0.05
    dagger_rounds: 4
    dagger_episodes: 30
  shaping:
    potential: geodesic
    gamma: 1.0
    scale: 2.0
    zero_at_termination: false
  timesteps: 0
  pure_clone: true
  wall_seconds: 87.4
  model: best_model.zip
  selection:
    episodes: 200
    seed: 100000
    candidates:
    - name: model
      timesteps: 25000
      success_rate: 0.0
      arrival_rate: 0.0
      success_cost: null
      chosen: false
    - name: best_model
      timesteps: 0
      success_rate: 0.87
      arrival_rate: 0.485
      success_cost: 9.6175
      chosen: true
    - name: start_model
      timesteps: 0
      success_rate: 0.87
      arrival_rate: 0.485
      success_cost: 9.6175
      chosen: false
note: 'A pure clone: DQN''s TD updates on the clone lowered its success from 0.870
  to 0.000 within 25,000 steps (200 evaluation episodes, seeds from 100,000), and
  DQN from scratch (dqn_scratch.yml) reached 0 success in 300k steps on MultiObstacle;
  the selection keeps the clone (docs/training.md, ''DQN'').'
commands:
  ri_gym: ri-gym train --env ri_gym/Corridor1D-v0 --algo dqn --seed 0 --timesteps
    25000 --out runs/zoo/Corridor1D-dqn --eval-freq 25000 --eval-episodes 200
  rl_zoo3: python -m rl_zoo3.train --algo dqn --env ri_gym/Corridor1D-v0 --gym-packages
    ri_gym --conf-file runs/zoo/Corridor1D-dqn/hyperparams.yml --seed 0 --vec-env
    dummy --num-threads 1 -n 25000
  export: python -m ri_gym.training.zoo export runs/zoo/Corridor1D-dqn
train_config:
  env_id: ri_gym/Corridor1D-v0
  algo: dqn
  timesteps: 25000
  seed: 0
  n_envs: null
  env_kwargs: null
  shaping: null
  shaping_scale: 1.0
  bc_episodes: null
  hyperparams: null
  overrides: null
  eval_freq: 25000
  eval_episodes: 200
  eval_seed: 100000
  checkpoint_freq: 10000
  tensorboard: true
evaluation:
  seeds:
  - 1000
  - 1199
  episodes: 200
  noise: true
  policy:
    success_rate: 0.92
    arrival_rate: 0.515
    collision_rate: 0.08
    timeout_rate: 0.0
    success_cost: 9.9001
    success_bits: 3.2534
    mean_cost: 9.3507
    spc: 0.3669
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
  cost_ratio_to_expert: 1.0076
thresholds:
  episodes: 20
  seed: 1000
  min_success_rate: 0.85
  max_success_cost_mean: 11.15
thresholds_measured:
  success_rate: 0.95
  arrival_rate: 0.6
  collision_rate: 0.05
  timeout_rate: 0.0
  success_cost: 10.5689
  success_bits: 3.6742
  mean_cost: 10.1966
hyperparams:
  ri_gym/Corridor1D-v0:
    n_envs: 1
    n_timesteps: 25000
    policy: MlpPolicy
    policy_kwargs: dict(net_arch=[128, 128])
    learning_rate: 0.0001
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
    - ri_gym.training.shaping.TrainingPenalty:
        collision: 20.0
        timeout: 20.0
    - ri_gym.training.shaping.PotentialShaping:
        potential: geodesic
        gamma: 1.0
        scale: 2.0
        zero_at_termination: false
    callback:
    - ri_gym.training.demonstrations.BehaviourCloning:
        episodes: 60
        epochs: 100
        value_coef: 0.05
        dagger_rounds: 4
        dagger_episodes: 30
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
exported: '2026-12-16'
