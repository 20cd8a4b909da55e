"""The held-out map suite: registered, loadable by name, valid, varied, feasible, not trivial."""

from __future__ import annotations

import dataclasses
import json

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.maps import MapError, load_map, scenario_names, suite_names, suite_paths, suites

HELDOUT = suite_names("heldout")


def test_the_suite_is_registered_apart_from_the_scenarios() -> None:
    assert suites() == ["heldout"]
    assert len(HELDOUT) >= 8 and all(n.startswith("heldout/") for n in HELDOUT)
    assert HELDOUT == sorted(HELDOUT)
    stems = {n.split("/", 1)[1] for n in HELDOUT}
    assert [p.stem for p in suite_paths("heldout")] == sorted(stems)
    assert not stems & set(scenario_names()) and all("/" not in n for n in scenario_names())
    readme = suite_paths("heldout")[0].parent / "README.md"
    assert "No map of this folder is used in training" in readme.read_text()


@pytest.mark.parametrize("name", HELDOUT)
def test_every_suite_map_loads_validates_and_is_2d(name: str) -> None:
    m = load_map(name)
    path = next(p for p in suite_paths("heldout") if f"heldout/{p.stem}" == name)
    assert m.name == path.stem and m.dim == 2
    assert load_map(path) == m
    assert json.loads(path.read_text()) == m.to_dict()  # files are canonical (save_map)
    assert m.goal.confidence is None  # the paper's goal: the suite plans the confident one
    # not trivially easy: the straight line from the start to the goal is blocked
    t = np.linspace(0.0, 1.0, 400)[:, None]
    line = m.start.mean + t * (m.goal.center - m.start.mean)
    assert not np.all(m.checker.beliefs_safe(line, np.broadcast_to(1e-8 * np.eye(2),
                                                                   (len(line), 2, 2))))


def test_the_suite_spans_what_the_generator_never_draws() -> None:
    maps = [load_map(n) for n in HELDOUT]
    w = [float(np.linalg.eigvalsh(m.W)[-1]) for m in maps]
    radii = [m.robot_radius for m in maps]
    sizes = {tuple(np.ptp(m.bounds, axis=1).round(3)) for m in maps}
    assert min(w) <= 1e-4 and max(w) >= 1e-2
    assert max(radii) >= 0.15 and sum(r > 0 for r in radii) >= len(maps) - 1
    assert (20.0, 8.0) in sizes and (5.0, 5.0) in sizes and len(sizes) >= 5
    assert len({tuple((m.goal.max - m.goal.min).round(3)) for m in maps}) >= 3
    assert len({float(m.goal.P_max[0, 0]) for m in maps}) >= 3
    assert len({float(m.start.cov[0, 0]) for m in maps}) >= 3


def test_unknown_suite_or_map_names_the_known_ones(tmp_path, monkeypatch) -> None:
    with pytest.raises(MapError, match=r"unknown map suite 'nope' \(known suites: heldout\)"):
        suite_names("nope")
    with pytest.raises(MapError, match=r"unknown map 'heldout/nope' in suite 'heldout' "
                                       r"\(its maps: heldout/cluttered, "):
        load_map("heldout/nope")
    # a user's own file in a folder of that name still loads (names first, then files)
    own = tmp_path / "heldout" / "mine.json"
    own.parent.mkdir()
    own.write_text(json.dumps(load_map("heldout/zigzag").to_dict()))
    monkeypatch.chdir(tmp_path)
    assert load_map("heldout/mine.json").name == "zigzag"


@pytest.mark.parametrize("name", HELDOUT)
def test_the_route_heuristic_arrives_without_noise_well_within_the_limit(name: str) -> None:
    """The env's geodesic route is real (no grid edge through a wall) and fits the clock."""
    from ri_gym.baselines.heuristics import NeverSense
    from ri_gym.evaluation import rollout

    env = gym.make("ri_gym/Map-v0", map=name, noise=False)
    try:
        result = rollout(env, NeverSense(), 0)
        limit = env.spec.max_episode_steps
    finally:
        env.close()
    assert result.success and result.arrival and not result.collision
    assert result.steps <= limit // 4


@pytest.mark.slow
@pytest.mark.parametrize("name", HELDOUT)
def test_rrt_plans_every_suite_map_at_the_confident_goal(name: str) -> None:
    """A confident-goal plan also meets the paper's goal: both variants are feasible."""
    from ri_gym.baselines.rrt import plan_path

    m = load_map(name)
    confident = dataclasses.replace(m, goal=m.goal.with_confidence(0.9))
    plan = plan_path(confident, alpha=0.1, nodes=2000, seed=0)
    end = plan.waypoints[-1]
    assert bool(confident.goal.contains(end.mean, end.cov))
    assert bool(m.goal.contains(end.mean, end.cov))
    env = gym.make("ri_gym/Map-v0", map=name)
    try:
        steps = plan.distance / env.unwrapped.step_length
        assert steps <= env.spec.max_episode_steps / 4
    finally:
        env.close()


def test_maps_list_names_a_suites_maps(capsys) -> None:
    from ri_gym.cli import main as cli

    assert cli.main(["maps", "list", "--suite", "heldout"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == HELDOUT
    assert "20 x 8 m" in next(line for line in lines if line.startswith("heldout/hall"))
