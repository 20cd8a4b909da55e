env_id: ri_gym/DiagonalWall-v0
algo: dqn
env_kwargs:
  n_headings: 16
trained:
  timesteps: 20000
  seed: 0
  shaping: null
  bc_episodes: null
  wall_seconds: 36.6
  model: best_model.zip
commands:
  ri_gym: ri-gym train --env ri_gym/DiagonalWall-v0 --algo dqn --seed 0 --out runs/zoo/DiagonalWall-dqn
    --eval-freq 5000 --eval-episodes 50
  rl_zoo3: python -m rl_zoo3.train --algo dqn --env ri_gym/DiagonalWall-v0 --gym-packages
    ri_gym --conf-file training/hyperparams/dqn.yml --seed 0 --vec-env dummy
    --num-threads 1 -n 20000
  export: python -m ri_gym.training.zoo export runs/zoo/DiagonalWall-dqn
evaluation:
  seeds:
  - 1000
  - 1199
  episodes: 200
  noise: true
  policy:
    success_rate: 0.91
    collision_rate: 0.09
    timeout_rate: 0.0
    success_cost: 9.0427
    success_bits: 2.0
    mean_cost: 8.422
  expert:
    success_rate: 0.97
    collision_rate: 0.03
    timeout_rate: 0.0
    success_cost: 8.676
    success_bits: 0.5679
    mean_cost: 8.5445
    nodes: 6000
    action_type: waypoint
  cost_ratio_to_expert: 1.0423
thresholds:
  episodes: 20
  seed: 1000
  min_success_rate: 0.8
  max_success_cost_mean: 9.54
thresholds_measured:
  success_rate: 0.9
  collision_rate: 0.1
  timeout_rate: 0.0
  success_cost: 9.0388
  success_bits: 2.0
  mean_cost: 8.3218
hyperparams:
  ri_gym/DiagonalWall-v0:
    n_envs: 1
    n_timesteps: 20000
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
    - ri_gym.training.shaping.PotentialShaping:
        potential: geodesic
        gamma: 0.99
        scale: 1.0
    callback:
    - ri_gym.training.demonstrations.BehaviourCloning:
        episodes: 60
        epochs: 100
        nodes: 6000
        value_coef: 0.05
    monitor_kwargs: dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost',
      'collision', 'success'))
    env_kwargs:
      n_headings: 16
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
exported: '2026-12-15'
