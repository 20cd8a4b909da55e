# PPO fine-tuning of the RI-RRT* clone, rl-zoo3 format (keyed by env id).
# The training problem is ppo_scratch.yml's (penalties of 20, the undiscounted geodesic
# potential: docs/training.md, "Learning from scratch"). The run first clones the expert
# (behaviour cloning, then DAgger), then fine-tunes it without losing it
# (docs/training.md, "Fine-tuning the clone"):
# - CloneRegulariser: the actor is frozen for the first 20,480 timesteps while the critic
#   learns the clone's own returns; then a KL pull toward the clone decays from 1 to 0
#   over 100,000 timesteps;
# - a smaller learning rate than from scratch.
# Train with "ri-gym train --env ID --algo ppo --hyperparams ppo_finetune".
default: &finetune
  n_envs: 4
  n_timesteps: 200000
  policy: MlpPolicy
  policy_kwargs: "dict(net_arch=[128, 128])"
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
    - ri_gym.training.shaping.TrainingPenalty: {collision: 20.0, timeout: 20.0}
    - ri_gym.training.shaping.PotentialShaping:
        {potential: geodesic, gamma: 1.0, scale: 2.0, zero_at_termination: false}
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning:
        {episodes: 60, epochs: 100, dagger_rounds: 4, dagger_episodes: 30}
    - ri_gym.training.finetune.CloneRegulariser:
        {critic_warmup: 20480, kl_coef: 1.0, kl_decay: 100000}
  monitor_kwargs: "dict(info_keywords=('episode_distance', 'episode_bits', 'episode_cost', 'collision', 'success'))"

# Corridor1D clones without DAgger and fine-tunes more freely (a KL pull from 0.3 over
# 50,000 timesteps, a learning rate from 3e-4, ent_coef 0.01, 300k timesteps). Its DAgger
# clone follows the plan so closely that fine-tuning leaves it where it is (SPC +0.003
# [-0.008, 0.017] against it over 3 seeds on 1,000 held-out seeds); from the clone of the
# 60 episodes alone, RL finds what DAgger adds and more, with no expert label after the
# first 60 episodes: +0.043 [0.023, 0.066] against that clone, and 0.383-0.415 against
# the DAgger clones' 0.371-0.373 (docs/training.md, "Fine-tuning").
ri_gym/Corridor1D-v0:
  <<: *finetune
  n_timesteps: 300000
  learning_rate: lin_3.0e-4
  ent_coef: 0.01
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning:
        {episodes: 60, epochs: 100, dagger_rounds: 0}
    - ri_gym.training.finetune.CloneRegulariser:
        {critic_warmup: 20480, kl_coef: 0.3, kl_decay: 50000}

# The 2-D ids train for the goal that means arrival (goal_confidence 0.9), as from scratch.
# DiagonalWall also sees 16 rays in step lengths (obs_ray_steps): its clones succeed in
# 0.975-1.000 of the held-out seeds with them, 0.965-0.980 without (docs/training.md).
# It moves along 24 headings: on 16, no heading from the step grid enters the lower
# channel's 24 cm mouth with the chi^2 ellipse clear, so the plan follower (and its clone)
# senses 4.66 bits there, where the plan senses nothing (SPC 0.88); on 24 it enters
# without a sense (0.99 bits an episode, SPC 0.92). Its relative sense levels are a grid,
# 0.5 to 0.9: at the goal the covariance is 1.55 P_max, and the registered 0.5 alone buys
# 1 bit where 0.63 is enough (0.6: 0.74 bits).
ri_gym/DiagonalWall-v0:
  <<: *finetune
  env_kwargs: {n_headings: 24, goal_confidence: 0.9, obs_rays: 16, obs_ray_steps: true,
               relative_sense_levels: [0.5, 0.6, 0.7, 0.8, 0.9]}
  callback:
    - ri_gym.training.demonstrations.BehaviourCloning:
        {episodes: 60, epochs: 100, dagger_rounds: 4, dagger_episodes: 30, nodes: 6000}
    - ri_gym.training.finetune.CloneRegulariser:
        {critic_warmup: 20480, kl_coef: 1.0, kl_decay: 100000}

# MultiObstacle sees 16 rays in step lengths too: fine-tuning then raises SPC above its
# clone's in every seed (+0.010 to +0.085 on 1,000 held-out seeds; without the rays
# -0.014 to +0.053 on 200).
ri_gym/MultiObstacle-v0:
  <<: *finetune
  env_kwargs: {n_headings: 16, goal_confidence: 0.9, obs_rays: 16, obs_ray_steps: true}
