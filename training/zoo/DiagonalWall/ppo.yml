env_id: ri_gym/DiagonalWall-v0
algo: ppo
env_kwargs:
  n_headings: 24
  goal_confidence: 0.9
  obs_rays: 16
  obs_ray_steps: true
  relative_sense_levels:
  - 0.5
  - 0.6
  - 0.7
  - 0.8
  - 0.9
trained:
  seed: 0
  run_timesteps: 200000
  demonstrations:
    episodes: 60
    epochs: 100
    dagger_rounds: 4
    dagger_episodes: 30
    nodes: 6000
  shaping:
    potential: geodesic
    gamma: 1.0
    scale: 2.0
    zero_at_termination: false
  timesteps: 200704
  pure_clone: false
  wall_seconds: 109.8
  model: model.zip
  selection:
    episodes: 200
    seed: 100000
    candidates:
    - name: model
      timesteps: 200704
      success_rate: 0.99
      arrival_rate: 0.99
      success_cost: 9.2661
      chosen: true
    - name: best_model
      timesteps: 102400
      success_rate: 0.99
      arrival_rate: 0.99
      success_cost: 9.2661
      chosen: false
    - name: start_model
      timesteps: 0
      success_rate: 0.99
      arrival_rate: 0.99
      success_cost: 9.2682
      chosen: false
note: 'Fine-tuning leaves the clone''s behaviour as it is (the same 200 selection
  episodes to within one episode''s cost, and on 1,000 held-out seeds the same SPC):
  on 24 headings the clone already enters the channel without a sense and senses once,
  0.74 bits, at the goal; a freer fine-tuning (KL 0.3 over 50k timesteps, 300k) or
  PPO from scratch on 24 headings (6.8 bits a success, SPC 0.885) does worse.'
commands:
  ri_gym: ri-gym train --env ri_gym/DiagonalWall-v0 --algo ppo --seed 0 --hyperparams
    ppo_finetune --out runs/zoo/DiagonalWall-ppo --eval-freq 50000 --eval-episodes
    200
  rl_zoo3: python -m rl_zoo3.train --algo ppo --env ri_gym/DiagonalWall-v0 --gym-packages
    ri_gym --conf-file training/hyperparams/ppo_finetune.yml --seed 0 --vec-env dummy
    --num-threads 1 -n 200000
  export: python -m ri_gym.training.zoo export runs/zoo/DiagonalWall-ppo
train_config:
  env_id: ri_gym/DiagonalWall-v0
  algo: ppo
  timesteps: null
  seed: 0
  n_envs: null
  env_kwargs: null
  shaping: null
  shaping_scale: 1.0
  bc_episodes: null
  hyperparams: ppo_finetune
  overrides: null
  eval_freq: 50000
  eval_episodes: 200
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
    success_rate: 0.995
    arrival_rate: 0.995
    collision_rate: 0.005
    timeout_rate: 0.0
    success_cost: 9.2661
    success_bits: 0.737
    mean_cost: 9.2283
    spc: 0.9266
  expert:
    success_rate: 0.995
    arrival_rate: 0.975
    collision_rate: 0.005
    timeout_rate: 0.0
    success_cost: 9.1122
    success_bits: 0.6138
    mean_cost: 9.0761
    spc: 0.9234
    nodes: 6000
    action_type: waypoint
  cost_ratio_to_expert: 1.0169
thresholds:
  episodes: 20
  seed: 1000
  min_success_rate: 0.85
  max_success_cost_mean: 9.78
thresholds_measured:
  success_rate: 0.95
  arrival_rate: 0.95
  collision_rate: 0.05
  timeout_rate: 0.0
  success_cost: 9.2661
  success_bits: 0.737
  mean_cost: 8.8879
hyperparams:
  ri_gym/DiagonalWall-v0:
    n_envs: 4
    n_timesteps: 200000
    policy: MlpPolicy
    policy_kwargs: dict(net_arch=[128, 128])
    n_steps: 512
    batch_size: 256
    n_epochs: 10
    gamma: 0.99
    gae_lambda: 0.95
    learning_rate: lin_2.0e-4
    clip_range: 0.2
    ent_coef: 0.005
    vf_coef: 0.5
    max_grad_norm: 0.5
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
        dagger_rounds: 4
        dagger_episodes: 30
        nodes: 6000
    - ri_gym.training.finetune.CloneRegulariser:
        critic_warmup: 20480
        kl_coef: 1.0
        kl_decay: 100000
    monitor_kwargs: dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost',
      'collision', 'success'))
    env_kwargs:
      n_headings: 24
      goal_confidence: 0.9
      obs_rays: 16
      obs_ray_steps: true
      relative_sense_levels:
      - 0.5
      - 0.6
      - 0.7
      - 0.8
      - 0.9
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
