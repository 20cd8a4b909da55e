env_id: ri_gym/Corridor1D-v0
algo: ppo
env_kwargs: {}
trained:
  timesteps: 100352
  seed: 0
  shaping: null
  bc_episodes: null
  wall_seconds: 269.1
  model: best_model.zip
commands:
  ri_gym: ri-gym train --env ri_gym/Corridor1D-v0 --algo ppo --seed 0 --out runs/zoo/Corridor1D-ppo
    --eval-freq 5000 --eval-episodes 50
  rl_zoo3: python -m rl_zoo3.train --algo ppo --env ri_gym/Corridor1D-v0 --gym-packages
    ri_gym --conf-file training/hyperparams/ppo.yml --seed 0 --vec-env dummy
    --num-threads 1 -n 100000
  export: python -m ri_gym.training.zoo export runs/zoo/Corridor1D-ppo
evaluation:
  seeds:
  - 1000
  - 1199
  episodes: 200
  noise: true
  policy:
    success_rate: 0.925
    collision_rate: 0.075
    timeout_rate: 0.0
    success_cost: 10.0048
    success_bits: 3.3143
    mean_cost: 9.4547
  expert:
    success_rate: 0.925
    collision_rate: 0.075
    timeout_rate: 0.0
    success_cost: 9.8249
    success_bits: 2.6744
    mean_cost: 9.2884
    nodes: 1000
    action_type: waypoint
  cost_ratio_to_expert: 1.0183
hyperparams:
  ri_gym/Corridor1D-v0:
    n_envs: 4
    n_timesteps: 100000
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
        episodes: 60
        epochs: 100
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
exported: '2026-12-15'
thresholds:
  episodes: 20
  seed: 1000
  min_success_rate: 0.85
  max_success_cost_mean: 11.02
thresholds_measured:
  success_rate: 0.95
  collision_rate: 0.05
  timeout_rate: 0.0
  success_cost: 10.4517
  success_bits: 3.5306
  mean_cost: 10.0853
