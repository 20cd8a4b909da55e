env_id: ri_gym/MultiObstacle-v0
algo: dqn
env_kwargs:
  n_headings: 16
trained:
  timesteps: 40000
  seed: 0
  shaping: null
  bc_episodes: null
  wall_seconds: 301.4
  model: best_model.zip
commands:
  ri_gym: ri-gym train --env ri_gym/MultiObstacle-v0 --algo dqn --seed 0 --out runs/zoo/MultiObstacle-dqn
    --eval-freq 5000 --eval-episodes 50
  rl_zoo3: python -m rl_zoo3.train --algo dqn --env ri_gym/MultiObstacle-v0 --gym-packages
    ri_gym --conf-file training/hyperparams/dqn.yml --seed 0 --vec-env dummy
    --num-threads 1 -n 40000
  export: python -m ri_gym.training.zoo export runs/zoo/MultiObstacle-dqn
evaluation:
  seeds:
  - 1000
  - 1199
  episodes: 200
  noise: true
  policy:
    success_rate: 1.0
    collision_rate: 0.0
    timeout_rate: 0.0
    success_cost: 8.1317
    success_bits: 0.0
    mean_cost: 8.1317
  expert:
    success_rate: 0.875
    collision_rate: 0.125
    timeout_rate: 0.0
    success_cost: 7.6985
    success_bits: 0.8375
    mean_cost: 7.2168
    nodes: 2000
    action_type: waypoint
  cost_ratio_to_expert: 1.0563
hyperparams:
  ri_gym/MultiObstacle-v0:
    n_envs: 1
    n_timesteps: 40000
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
thresholds:
  episodes: 20
  seed: 1000
  min_success_rate: 0.9
  max_success_cost_mean: 8.59
thresholds_measured:
  success_rate: 1.0
  collision_rate: 0.0
  timeout_rate: 0.0
  success_cost: 8.1317
  success_bits: 0.0
  mean_cost: 8.1317
