"""Task randomisation and the observation's task entries (RandomTasks-v0, obs_task)."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.envs import EnvConfigError
from ri_gym.envs.task import TASK_NAMES, TASK_RANGES, alpha_feature, task_features
from ri_gym.geometry import CollisionChecker
from ri_gym.maps import MapError, load_map, random_obstacles, random_obstacles_with_path
from ri_gym.shapes import Box, Circle, Polygon


def _witness_safe(m, plan) -> bool:
    checker = CollisionChecker(m.bounds, m.obstacles, robot_radius=m.robot_radius,
                               confidence=m.confidence)
    xs = np.array([b.mean for b in plan])
    Ps = np.array([b.cov for b in plan])
    return bool(np.all(checker.edges_safe(xs[:-1], Ps[:-1], xs[1:], Ps[1:], m.W)))


# ------------------------------------------------------------------ the generator
def test_ranged_maps_cover_the_ranges_and_keep_a_safe_witness() -> None:
    """60 seeds of the task ranges: every draw inside its range, W across two decades,
    walls built, and every map's witness plan safe edge by edge (an independent check)."""
    Ws, radii, widths, n_walled = [], [], [], 0
    for seed in range(60):
        m, plan = random_obstacles_with_path(seed, **TASK_RANGES)
        w = float(m.W[0, 0])
        assert 1e-4 <= w <= 1e-2 and np.allclose(m.W, w * np.eye(2))
        assert 0.0 <= m.robot_radius <= 0.15
        ext = m.bounds[:, 1] - m.bounds[:, 0]
        assert np.all((ext >= 6.0) & (ext <= 16.0))
        side = m.goal.max - m.goal.min
        assert 0.6 <= side[0] <= 1.5 and side[0] == pytest.approx(side[1])
        assert _witness_safe(m, plan)
        assert plan[-1].mean == pytest.approx(0.5 * (m.goal.min + m.goal.max))
        Ws.append(w)
        radii.append(m.robot_radius)
        widths.append(ext[0])
        n_walled += len(plan) > 3
    assert min(Ws) < 3e-4 and max(Ws) > 3e-3  # the draws span the decades
    assert min(radii) < 0.03 and max(radii) > 0.12
    assert n_walled >= 20


def test_walls_block_the_straight_line_and_leave_a_narrow_gap() -> None:
    m, plan = random_obstacles_with_path(4, n_obstacles=0, walls=2, W=1e-3)
    walls = [o for o in m.obstacles if isinstance(o, Box)]
    assert len(walls) == 4 and len(plan) == 6  # two walls of two boxes; two crossings each
    checker = CollisionChecker(m.bounds, m.obstacles, robot_radius=m.robot_radius,
                               confidence=m.confidence)
    start, goal = plan[0], plan[-1]
    assert not checker.edges_safe(start.mean[None], start.cov[None], goal.mean[None],
                                  goal.cov[None], m.W)[0]
    assert _witness_safe(m, plan)
    # the gaps sit in opposite halves: the route bends
    gaps = [plan[1].mean[1], plan[3].mean[1]]
    h = m.bounds[1, 1]
    assert (gaps[0] - h / 2) * (gaps[1] - h / 2) < 0
    # each gap is at most 30 cm (plus the ellipse and the robot) wider than it must be
    for lower, upper in zip(walls[::2], walls[1::2], strict=True):
        width = upper.min[1] - lower.max[1]
        assert width < 2 * (0.3 + 0.2 + m.robot_radius)


def test_ranges_are_seeded_and_leave_the_fixed_maps_alone() -> None:
    a = random_obstacles(11, **TASK_RANGES)
    assert a.fingerprint() == random_obstacles(11, **TASK_RANGES).fingerprint()
    assert a.fingerprint() != random_obstacles(12, **TASK_RANGES).fingerprint()
    # a range of one value is that value: the same map as the fixed argument
    fixed = random_obstacles(5, W=2e-3, robot_radius=0.05)
    ranged = random_obstacles(5, W=[2e-3, 2e-3], robot_radius=[0.05, 0.05])
    assert fixed.fingerprint() == ranged.fingerprint()
    # walls=0 and obstacle_scale=1 are today's map, draw for draw
    assert random_obstacles(5, walls=0, obstacle_scale=1.0).fingerprint() == \
        random_obstacles(5).fingerprint()
    assert any(isinstance(o, (Circle, Polygon)) for o in random_obstacles(5).obstacles)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"W": [1e-2, 1e-4]}, "lo <= hi"),
        ({"W": [0.0, 1e-2]}, "scale must be > 0"),
        ({"walls": -1}, "walls must be an integer"),
        ({"robot_radius": -0.1}, "robot_radius"),
        ({"size": (1.0, 1.0)}, "too small"),
    ],
)
def test_bad_ranges_raise_one_map_error(kwargs, match) -> None:
    with pytest.raises(MapError, match=match):
        random_obstacles(0, **kwargs)


# ------------------------------------------------------------------- the features
def _scaled(m, k: float):
    """The map ``m`` with every length times ``k`` (covariances k^2, W k: m^2/m)."""
    def shape(o):
        if isinstance(o, Box):
            return Box(k * o.min, k * o.max)
        if isinstance(o, Circle):
            return Circle(k * o.center, k * o.radius)
        return Polygon(k * o.vertices)

    goal = dataclasses.replace(m.goal, min=k * m.goal.min, max=k * m.goal.max,
                               P_max=k * k * m.goal.P_max)
    start = type(m.start)(k * m.start.mean, k * k * m.start.cov)
    return dataclasses.replace(m, bounds=k * m.bounds, obstacles=tuple(shape(o) for o in
                               m.obstacles), goal=goal, start=start, W=k * m.W,
                               robot_radius=k * m.robot_radius)


def test_task_features_do_not_depend_on_the_map_size() -> None:
    m = random_obstacles(3, robot_radius=0.1, W=3e-3)
    f = task_features(m, 0.3, 0.25)
    g = task_features(_scaled(m, 3.0), 0.3, 0.75)
    assert np.allclose(f, g, atol=1e-6)
    # but they do tell noise, radius, alpha and the extent apart
    assert task_features(m, 0.3, 0.25)[1] > task_features(
        dataclasses.replace(m, W=3e-4 * np.eye(2)), 0.3, 0.25)[1] + 0.2
    assert task_features(m, 1.0, 0.25)[0] > task_features(m, 0.1, 0.25)[0] > \
        task_features(m, 0.0, 0.25)[0] == 0.0
    assert alpha_feature(1.0) == pytest.approx(1.0, abs=0.01)


def test_env_observation_ends_with_the_task_entries() -> None:
    env = gym.make("ri_gym/RandomTasks-v0", n_headings=16, goal_confidence=0.9)
    u = env.unwrapped
    assert u.observation_names()[-len(TASK_NAMES):] == list(TASK_NAMES)
    assert env.observation_space.shape == (len(u.observation_names()),)
    alphas = []
    for seed in range(8):
        obs, _ = env.reset(seed=seed)
        expected = task_features(u.map, u.alpha, u.step_length)
        assert np.array_equal(obs[-len(TASK_NAMES):], expected)
        assert env.observation_space.contains(obs)
        obs, *_ = env.step(0)
        assert np.array_equal(obs[-len(TASK_NAMES):], expected)  # constant in the episode
        assert np.array_equal(u.observe(u.belief.mean, u.belief.cov), obs)
        alphas.append(u.alpha)
    assert len(set(alphas)) >= 6 and all(0.0 <= a <= 1.0 for a in alphas)
    # the same seed gives the same task, alpha included
    env.reset(seed=3)
    a3, fp3 = u.alpha, u.map.fingerprint()
    env.reset(seed=5)
    env.reset(seed=3)
    assert (u.alpha, u.map.fingerprint()) == (a3, fp3)


def test_penalties_follow_the_episodes_alpha() -> None:
    env = gym.make("ri_gym/RandomTasks-v0")
    u = env.unwrapped
    seen = {}
    for seed in range(20):
        env.reset(seed=seed)
        seen[u.alpha] = u.max_step_cost
        assert u.max_step_cost >= u.step_length
        assert u.collision_penalty == pytest.approx(2 * 300 * u.max_step_cost)
    assert len(set(seen.values())) > 10
    # a new time limit keeps the penalties sized for the episode's alpha
    env.reset(seed=3)
    sized = u.max_step_cost
    u.set_horizon(300)
    assert u.max_step_cost == sized and u.collision_penalty == pytest.approx(600 * sized)


def test_a_fixed_map_can_carry_the_task_entries_too() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0", obs_task=True, alpha=0.3)
    obs, _ = env.reset(seed=0)
    u = env.unwrapped
    assert obs.shape == (29 + len(TASK_NAMES),)
    assert np.array_equal(obs[-len(TASK_NAMES):],
                          task_features(load_map("multi_obstacle"), 0.3, u.step_length))
    plain, _ = gym.make("ri_gym/MultiObstacle-v0").reset(seed=0)
    assert np.array_equal(obs[:29], plain)


@pytest.mark.parametrize(
    ("random_map", "match"),
    [({"alpha": [1.0, 0.1]}, "lo <= hi"), ({"alpha": "high"}, "range"),
     ({"alpha": [-1.0, 1.0]}, "range")],
)
def test_a_bad_alpha_range_is_one_clear_error(random_map, match) -> None:
    with pytest.raises(EnvConfigError, match=match):
        gym.make("ri_gym/RandomObstacles-v0", random_map=random_map)


def test_the_tasks_preset_takes_overrides_and_names_unknown_presets() -> None:
    env = gym.make("ri_gym/RandomTasks-v0", random_map={"preset": "tasks", "pool_start": 7,
                                                        "alpha": [0.3, 0.3]})
    env.reset(seed=0)
    u = env.unwrapped
    assert u.alpha == 0.3 and u._pool.start == 7 and u._pool.kwargs["walls"] == (0, 2)
    with pytest.raises(EnvConfigError, match="unknown random_map preset 'task'"):
        gym.make("ri_gym/RandomTasks-v0", random_map={"preset": "task"})
