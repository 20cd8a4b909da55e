"""rrt-replan: re-plans after measurements, keeps its plan when re-planning fails."""

from __future__ import annotations

import gymnasium as gym
import pytest

import ri_gym  # noqa: F401
from ri_gym.baselines.expert import RIRRTExpert
from ri_gym.baselines.replan import ReplanningExpert
from ri_gym.baselines.rrt import NoPlanFound
from ri_gym.evaluation import rollout


def test_without_noise_it_follows_the_open_loop_plan_to_the_goal() -> None:
    env = gym.make("ri_gym/Corridor1D-v0", action_type="waypoint", noise=False)
    closed = rollout(env, ReplanningExpert(nodes=400, replan_nodes=200), seed=0)
    open_loop = rollout(env, RIRRTExpert(nodes=400), seed=0)
    assert closed.success and open_loop.success
    # the 1-D optimum senses once, at the goal: nothing left to re-plan
    assert closed.cost == pytest.approx(open_loop.cost, abs=1e-9)


def test_replans_after_measurements_and_is_independent_of_history() -> None:
    env = gym.make("ri_gym/Corridor1D-v0", action_type="waypoint")
    policy = ReplanningExpert(nodes=400, replan_nodes=150)
    first = rollout(env, policy, seed=1)
    assert policy.replans + policy.failed_replans >= 1 or first.senses <= 1
    rollout(env, policy, seed=5)
    again = rollout(env, policy, seed=1)
    assert again == first  # EpisodeResult equality ignores policy_seconds
    assert rollout(env, ReplanningExpert(nodes=400, replan_nodes=150), seed=1) == first


def test_a_failed_replan_keeps_the_old_plan(monkeypatch) -> None:
    import ri_gym.baselines.rrt as rrt

    env = gym.make("ri_gym/Corridor1D-v0", action_type="waypoint")
    open_loop = rollout(env, RIRRTExpert(nodes=400), seed=1)
    cache: dict = {}
    rollout(env, ReplanningExpert(nodes=400, replan_nodes=150, cache=cache), seed=1)

    def no_plan(*args, **kwargs):
        raise NoPlanFound("nothing")

    monkeypatch.setattr(rrt, "plan_path", no_plan)  # the first plan comes from the cache
    kept = ReplanningExpert(nodes=400, replan_nodes=150, cache=cache)
    result = rollout(env, kept, seed=1)
    assert kept.replans == 0 and kept.failed_replans >= 1
    assert result == open_loop  # it executed the open-loop plan exactly


def test_bad_budgets() -> None:
    with pytest.raises(ValueError, match="replan_nodes"):
        ReplanningExpert(replan_nodes=1)
    with pytest.raises(ValueError, match="replan_iterations"):
        ReplanningExpert(replan_iterations=0)
