"""The heading cost entries of the observation (``obs_heading_costs``)."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.baselines.heuristics import NeverSense
from ri_gym.evaluation import AgentView, agent_info

ROOT = Path(__file__).resolve().parents[2]


def _entries(env: gym.Env, obs: np.ndarray) -> np.ndarray:
    names = env.unwrapped.observation_names()
    idx = [k for k, n in enumerate(names) if n.startswith("heading_cost_")]
    return np.asarray(obs)[idx]


def test_in_open_space_each_entry_is_minus_the_cosine_to_the_route(tmp_path) -> None:
    data = json.loads((ROOT / "ri_gym" / "scenarios" / "multi_obstacle.json").read_text())
    data["obstacles"] = []
    path = tmp_path / "open.json"
    path.write_text(json.dumps(data))
    env = gym.make("ri_gym/Map-v0", map=str(path), n_headings=16, obs_heading_costs=True)
    obs, _ = env.reset(seed=0)
    costs = _entries(env, obs)
    assert costs.shape == (16,) and env.observation_space.contains(obs)
    # the goal is due east of the start across an empty room: the geodesic distance falls
    # by cos(angle) per metre along a heading (up to the grid's interpolation), / 4
    mean = np.asarray(data["start"]["x"], dtype=np.float64)
    goal = 0.5 * (np.asarray(data["goal"]["min"]) + np.asarray(data["goal"]["max"]))
    to_goal = (goal - mean) / np.linalg.norm(goal - mean)
    angles = 2 * np.pi * np.arange(16) / 16
    cosines = np.cos(angles) * to_goal[0] + np.sin(angles) * to_goal[1]
    assert env.unwrapped.geodesic_field().max_weight == 4.0
    assert np.allclose(costs, -cosines / 4.0, atol=0.02)
    assert int(np.argmin(costs)) == 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_route_heuristics_heading_is_the_smallest_entry_and_blocked_moves_read_one(
        seed: int) -> None:
    env = gym.make("ri_gym/RandomTasks-v0", n_headings=16, obs_heading_costs=True)
    plain = gym.make("ri_gym/RandomTasks-v0", n_headings=16)
    obs, info = env.reset(seed=seed)
    plain.reset(seed=seed)
    u = env.unwrapped
    route = NeverSense()
    route.reset(AgentView(env))
    moves = np.array([m for m in u.moves() if np.any(m)])
    checked = 0
    for _ in range(40):
        costs = _entries(env, obs)
        # the entries are appended: the rest of the observation is the env's without them
        base = [k for k, n in enumerate(u.observation_names())
                if not n.startswith("heading_cost_")]
        assert np.array_equal(np.asarray(obs)[base], plain.unwrapped.observe(
            info["belief_mean"], info["belief_cov"]))
        mean = np.asarray(info["belief_mean"], dtype=np.float64)
        blocked = ~(u.map.checker.points_free(mean + moves)
                    & u.map.checker.points_free(mean + 0.5 * moves))
        assert np.all(costs[blocked] == 1.0)
        action = route(obs, agent_info(info))
        heading = route.heading_ids[route._heading(mean)]
        best = costs.min()
        # the heuristic picks the smallest cost-to-go at the move's end (ties broken by the
        # distance to the goal's centre, 1e-3 per metre)
        assert costs[heading] <= best + 2e-3
        checked += 1
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert checked >= 5
