env_id: ri_gym/RandomObstacles-v0
algo: ppo
env_kwargs:
  n_headings: 16
trained:
  timesteps: 10240
  seed: 0
  shaping: null
  bc_episodes: null
  wall_seconds: 299.2
  model: best_model.zip
commands:
  ri_gym: ri-gym train --env ri_gym/RandomObstacles-v0 --algo ppo --seed 0 --out runs/zoo/RandomObstacles-ppo
    --eval-freq 5000 --eval-episodes 50
  rl_zoo3: python -m rl_zoo3.train --algo ppo --env ri_gym/RandomObstacles-v0 --gym-packages
    ri_gym --conf-file training/hyperparams/ppo.yml --seed 0 --vec-env dummy
    --num-threads 1 -n 10000
  export: python -m ri_gym.training.zoo export runs/zoo/RandomObstacles-ppo
evaluation:
  seeds:
  - 1000
  - 1199
  episodes: 200
  noise: true
  policy:
    success_rate: 0.985
    collision_rate: 0.015
    timeout_rate: 0.0
    success_cost: 8.2882
    success_bits: 2.2467
    mean_cost: 8.2493
  expert:
    success_rate: 0.995
    collision_rate: 0.005
    timeout_rate: 0.0
    success_cost: 7.7995
    success_bits: 1.1327
    mean_cost: 7.7774
    nodes: 1500
    action_type: waypoint
  cost_ratio_to_expert: 1.0627
thresholds:
  episodes: 20
  seed: 1000
  min_success_rate: 0.9
  max_success_cost_mean: 9.12
thresholds_measured:
  success_rate: 1.0
  collision_rate: 0.0
  timeout_rate: 0.0
  success_cost: 8.6399
  success_bits: 2.2529
  mean_cost: 8.6399
hyperparams:
  ri_gym/RandomObstacles-v0:
    n_envs: 4
    n_timesteps: 10000
    policy: MlpPolicy
    policy_kwargs: dict(net_arch=[128, 128])
    n_steps: 256
    batch_size: 256
    n_epochs: 5
    gamma: 0.99
    gae_lambda: 0.95
    learning_rate: 0.0001
    clip_range: 0.1
    ent_coef: 0.0
    vf_coef: 0.5
    max_grad_norm: 0.5
    env_wrapper:
    - ri_gym.training.shaping.PotentialShaping:
        potential: geodesic
        gamma: 0.99
        scale: 1.0
    callback:
    - ri_gym.training.demonstrations.BehaviourCloning:
        episodes: 200
        epochs: 60
        expert: clearance
        dagger_rounds: 8
        dagger_episodes: 150
    monitor_kwargs: dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost',
      'collision', 'success'))
    env_kwargs:
      n_headings: 16
      random_map:
        pool_start: 100000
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
