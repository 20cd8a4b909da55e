# CI gates of the baselines: `python -m pytest -m rollout` evaluates each policy on
# fixed seeds (episode k: reset seed `seed + k`) and fails when a threshold is missed.
# A threshold is `min_<column>` or `max_<column>`, <column> any column of
# `ri-gym evaluate --out` metrics (success_rate, collision_rate, cost_mean,
# success_cost_mean, bits_mean, return_mean, ...). The values leave a margin over what
# the policies measure today (commented), so that only real regressions fail.
gates:
  - env: ri_gym/Corridor1D-v0          # collisions: the wall 1 m behind the start
    policy: rrt                        # 0.90 success, 10.60 cost over successes
    episodes: 20
    seed: 0
    thresholds: {min_success_rate: 0.8, max_collision_rate: 0.2, max_success_cost_mean: 12.0}
  - env: ri_gym/Corridor1D-v0
    policy: rrt-replan                 # 0.90 success, 9.00 cost over successes
    episodes: 20
    seed: 0
    thresholds: {min_success_rate: 0.8, max_collision_rate: 0.2, max_success_cost_mean: 10.5}
  - env: ri_gym/Corridor1D-v0
    policy: threshold:2                # 0.90 success, 14.24 cost over successes
    episodes: 20
    seed: 0
    thresholds: {min_success_rate: 0.8, max_collision_rate: 0.2, max_success_cost_mean: 16.0}
  - env: ri_gym/DiagonalWall-v0
    policy: never                      # 1.00 success, 9.36 cost
    episodes: 20
    seed: 0
    thresholds: {min_success_rate: 0.9, max_collision_rate: 0.1, max_cost_mean: 10.5}
  - env: ri_gym/DiagonalWall-v0
    policy: threshold:2                # 1.00 success, 10.01 cost
    episodes: 20
    seed: 0
    thresholds: {min_success_rate: 0.9, max_collision_rate: 0.1, max_cost_mean: 11.5}
  - env: ri_gym/MultiObstacle-v0
    policy: rrt                        # 1.00 success, 7.85 cost
    episodes: 20
    seed: 0
    thresholds: {min_success_rate: 0.95, max_collision_rate: 0.05, max_cost_mean: 8.5}
  - env: ri_gym/MultiObstacle-v0
    policy: threshold:2                # 1.00 success, 8.84 cost
    episodes: 20
    seed: 0
    thresholds: {min_success_rate: 0.95, max_collision_rate: 0.05, max_cost_mean: 9.8}
  - env: ri_gym/RandomObstacles-v0     # RI-RRT* plans every map: few episodes
    policy: rrt                        # 1.00 success, 8.03 cost over successes
    episodes: 5
    seed: 0
    thresholds: {min_success_rate: 0.8, max_success_cost_mean: 9.5}
  - env: ri_gym/RandomObstacles-v0
    policy: threshold:2                # 1.00 success, 8.50 cost (5 maps)
    episodes: 10
    seed: 0
    thresholds: {min_success_rate: 0.9, max_success_cost_mean: 10.0}
