# PPO on the ri_gym envs, rl-zoo3 format (keyed by env id; "default" for any other id).
# Behaviour cloning on the RI-RRT* plan follower, then PPO fine-tuning with small steps,
# on top of potential-based shaping. Retrain with "ri-gym train --env ID --algo ppo" or
# "python -m rl_zoo3.train --algo ppo --env ID --gym-packages ri_gym
#  --conf-file training/hyperparams/ppo.yml".
default: &ppo_default
  n_envs: 4
  n_timesteps: 100000
  policy: MlpPolicy
  policy_kwargs: "dict(net_arch=[128, 128])"
  n_steps: 256
  batch_size: 256
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 1.0e-4
  clip_range: 0.1
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  env_wrapper:
    - ri_gym.training.shaping.PotentialShaping: {potential: geodesic, gamma: 0.99, scale: 1.0}
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning: {episodes: 60, epochs: 100}
  monitor_kwargs: "dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost', 'collision', 'success'))"

ri_gym/Corridor1D-v0:
  <<: *ppo_default

ri_gym/DiagonalWall-v0:
  <<: *ppo_default
  n_timesteps: 10000
  env_kwargs: {n_headings: 16}
  # cloning the plan follower, then 8 DAgger rounds (the follower re-enters its plan from
  # the states the learner visits), then a short PPO fine-tuning
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning:
        {episodes: 100, epochs: 60, nodes: 6000, dagger_rounds: 8, dagger_episodes: 100}

ri_gym/MultiObstacle-v0:
  <<: *ppo_default
  n_timesteps: 40000
  env_kwargs: {n_headings: 16}

ri_gym/RandomObstacles-v0:
  <<: *ppo_default
  n_timesteps: 10000
  # train on pool maps 100000.. (the default pool, 0.., is held out for evaluation)
  env_kwargs: {n_headings: 16, random_map: {pool_start: 100000}}
  # the generalist clones the clearance-triggered route heuristic (it labels any state
  # of any map without planning) with 8 DAgger rounds, then a short PPO fine-tuning
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning:
        {episodes: 200, epochs: 60, expert: clearance, dagger_rounds: 8, dagger_episodes: 150}
