env_id: ri_gym/RandomObstacles-v0
algo: ppo
env_kwargs:
  n_headings: 16
trained:
  timesteps: 60416
  seed: 0
  shaping: null
  bc_episodes: null
  wall_seconds: 270.3
  model: best_model.zip
  maps: fresh random maps, one per reset (seeds drawn from 2^31), before the map pool
    existed; the retrain command trains on pool maps from 100000
commands:
  ri_gym: ri-gym train --env ri_gym/RandomObstacles-v0 --algo ppo --seed 0 --out runs/zoo/RandomObstacles-ppo
    --eval-freq 5000 --eval-episodes 50
  rl_zoo3: python -m rl_zoo3.train --algo ppo --env ri_gym/RandomObstacles-v0 --gym-packages
    ri_gym training --conf-file training/hyperparams/ppo.yml --seed 0 --vec-env dummy
    --num-threads 1 -n 60000
  export: python -m training.zoo export runs/zoo/RandomObstacles-ppo
evaluation:
  seeds:
  - 1000
  - 1199
  episodes: 200
  noise: true
  policy:
    success_rate: 0.83
    collision_rate: 0.165
    timeout_rate: 0.005
    success_cost: 8.3293
    success_bits: 2.2315
    mean_cost: 7.4199
  expert:
    success_rate: 0.995
    collision_rate: 0.005
    timeout_rate: 0.0
    success_cost: 7.8011
    success_bits: 1.1329
    mean_cost: 7.779
    nodes: 1500
    action_type: waypoint
  cost_ratio_to_expert: 1.0677
thresholds:
  episodes: 20
  seed: 1000
  min_success_rate: 0.8
  max_success_cost_mean: 9.02
thresholds_measured:
  success_rate: 0.9
  collision_rate: 0.1
  timeout_rate: 0.0
  success_cost: 8.5399
  success_bits: 2.3138
  mean_cost: 7.898
hyperparams:
  ri_gym/RandomObstacles-v0:
    n_envs: 4
    n_timesteps: 60000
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
    - training.shaping.PotentialShaping:
        potential: geodesic
        gamma: 0.99
        scale: 1.0
    callback:
    - training.demonstrations.BehaviourCloning:
        episodes: 100
        epochs: 100
        nodes: 1500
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
