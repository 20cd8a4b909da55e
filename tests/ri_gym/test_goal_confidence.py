"""A goal that means arrival: the belief's chi^2 ellipse inside the goal box."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.baselines.heuristics import NeverSense
from ri_gym.baselines.rrt import plan_path
from ri_gym.evaluation import evaluate
from ri_gym.geometry import chi2_threshold
from ri_gym.maps import GoalRegion, MapError, load_map

ROOT = Path(__file__).resolve().parents[2]
P = 0.01 * np.eye(2)
R = math.sqrt(chi2_threshold(0.9, 2))  # 2.146 in 2-D: the ellipse reaches 0.2146 m


def test_the_confident_goal_rejects_an_ellipse_across_the_edge_and_accepts_one_inside() -> None:
    paper = GoalRegion([0.0, 0.0], [1.0, 1.0], P)
    sure = GoalRegion([0.0, 0.0], [1.0, 1.0], P, confidence=0.9)
    reach = R * 0.1
    inside = [1.0 - reach - 1e-6, 0.5]
    across = [1.0 - reach + 1e-3, 0.5]
    assert sure.contains(inside, P) and not sure.contains(across, P)
    assert paper.contains(across, P) and paper.contains([1.0, 1.0], P)  # the corner counts
    assert not sure.contains([1.0, 1.0], P)
    # a tighter belief may sit nearer the edge; a looser one than P_max never counts
    assert sure.contains(across, P / 4) and not sure.contains([0.5, 0.5], 2 * P)
    lo, hi = sure.target_box
    np.testing.assert_allclose(lo, [reach, reach]) and np.testing.assert_allclose(hi, 1 - lo)
    # batched like the scalar test, on a dense sample of means
    means = np.random.default_rng(0).uniform(-0.1, 1.1, size=(500, 2))
    covs = np.broadcast_to(P, (500, 2, 2))
    expected = np.all((means - reach >= 0) & (means + reach <= 1), axis=-1)
    np.testing.assert_array_equal(sure.contains_many(means, covs), expected)


def test_a_small_box_asks_for_a_tighter_target_and_else_is_unreachable() -> None:
    small = GoalRegion([0.0, 0.0], [0.3, 0.3], P, confidence=0.9)
    # the ellipse of P_max (reach 0.2146 m) does not fit; the target reaches half the half-width
    reach = R * np.sqrt(np.diag(small.target_cov))
    np.testing.assert_allclose(reach, 0.075)
    assert small.contains([0.15, 0.15], small.target_cov)
    with pytest.raises(ValueError, match="unreachable goal"):
        gym.make("ri_gym/MultiObstacle-v0", goal_confidence=0.999999, sense_levels=(0.5,))
    with pytest.raises(MapError, match="confidence"):
        GoalRegion([0.0, 0.0], [1.0, 1.0], P, confidence=1.0)
    with pytest.raises(ValueError, match="goal_confidence"):
        gym.make("ri_gym/MultiObstacle-v0", goal_confidence=1.5)


def test_a_map_file_may_set_the_goal_confidence(tmp_path) -> None:
    data = json.loads((ROOT / "ri_gym" / "scenarios" / "multi_obstacle.json").read_text())
    data["goal"]["confidence"] = 0.9
    path = tmp_path / "sure.json"
    path.write_text(json.dumps(data))
    m = load_map(path)
    assert m.goal.confidence == 0.9 and m.to_dict()["goal"]["confidence"] == 0.9
    assert m.fingerprint() != load_map("multi_obstacle").fingerprint()
    data["goal"]["confidnce"] = 0.9
    path.write_text(json.dumps(data))
    with pytest.raises(MapError, match="confidnce"):
        load_map(path)


@pytest.mark.parametrize("env_id", ["ri_gym/MultiObstacle-v0", "ri_gym/DiagonalWall-v0"])
@pytest.mark.slow
def test_the_planner_ends_with_the_ellipse_inside_the_box(env_id: str) -> None:
    env = gym.make(env_id, goal_confidence=0.9)
    env.reset(seed=0)
    m = env.unwrapped.map
    assert m.goal.confidence == 0.9
    plan = plan_path(m, alpha=0.1, nodes=1500, seed=0)
    end = plan.waypoints[-1]
    x, cov = np.asarray(end.mean), np.asarray(end.cov)
    reach = R * np.sqrt(np.diag(cov))
    assert np.all(x - reach >= m.goal.min - 1e-9) and np.all(x + reach <= m.goal.max + 1e-9)
    # the paper's goal lets the same planner stop on the box's edge, which costs less
    paper = plan_path(load_map(m.to_dict() | {"goal": {k: v for k, v in m.goal.to_dict().items()
                                                       if k != "confidence"}}),
                      alpha=0.1, nodes=1500, seed=0)
    assert paper.cost < plan.cost


@pytest.mark.parametrize("env_id", ["ri_gym/Corridor1D-v0", "ri_gym/DiagonalWall-v0",
                                    "ri_gym/MultiObstacle-v0", "ri_gym/RandomObstacles-v0"])
def test_a_scripted_heuristic_reaches_the_confident_goal_on_every_built_in_map(env_id) -> None:
    summary = evaluate(env_id, NeverSense(), episodes=5, seed=0,
                       env_kwargs={"goal_confidence": 0.9, "noise": False})
    assert summary.success_rate == 1.0
    assert summary.true_in_goal_rate == 1.0  # without noise the belief is the truth


@pytest.mark.parametrize("confidence", [None, 0.9])
def test_the_goal_margin_entries_say_when_the_box_is_met(confidence) -> None:
    from ri_gym.envs.task import goal_margin

    goal = GoalRegion([0.0, 0.0], [1.0, 1.0], P, confidence=confidence)
    rng = np.random.default_rng(1)
    means = rng.uniform(-0.2, 1.2, size=(2000, 2))
    variances = 10.0 ** rng.uniform(-5, -2, size=(2000, 2))
    threshold = 0.25 if confidence else 0.0
    agree = met_count = 0
    for m, v in zip(means, variances, strict=True):
        cov = np.diag(v)  # within P_max, so the box alone decides
        met = goal.contains(m, cov)
        met_count += met
        entries = goal_margin(goal, m, cov)
        assert np.all(np.abs(entries) <= 1.0)
        # the box is met iff every axis is; the float32 cast blurs the very edge
        edge = np.min(np.abs(entries - threshold)) < 1e-6
        agree += edge or met == bool(np.all(entries >= threshold))
    assert agree == 2000 and 300 < met_count < 1700
    # in the env: the same entries, before the task's, and inside the observation space
    env = gym.make("ri_gym/RandomTasks-v0", obs_goal_margin=True, goal_confidence=0.9)
    obs, info = env.reset(seed=4)
    names = env.unwrapped.observation_names()
    k = names.index("goal_margin_x")
    assert names[k + 1] == "goal_margin_y" and names[k + 2] == "task_alpha"
    assert env.observation_space.shape == (len(names),) and env.observation_space.contains(obs)
    np.testing.assert_array_equal(
        obs[k:k + 2], goal_margin(env.unwrapped.map.goal, info["belief_mean"], info["belief_cov"]))
    assert gym.make("ri_gym/RandomTasks-v0").observation_space.shape == (len(names) - 2,)
