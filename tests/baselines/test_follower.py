"""The RI-RRT* plan follower in the learner's action spaces."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.baselines.expert import RIRRTExpert, RIRRTFollower
from ri_gym.evaluation import AgentView, evaluate, rollout


@pytest.mark.parametrize("env_id", ["ri_gym/Corridor1D-v0", "ri_gym/MultiObstacle-v0"])
def test_the_continuous_follower_realises_the_waypoint_experts_path_without_noise(env_id):
    """Same path, same distance; the bits are the plan's where its posteriors are
    multiples of P_max (1-D), else at least the plan's (continuous senses are f P_max)."""
    cache: dict = {}
    wp = rollout(gym.make(env_id, action_type="waypoint", noise=False),
                 RIRRTExpert(nodes=800, cache=cache), seed=0)
    cont = rollout(gym.make(env_id, action_type="continuous", noise=False),
                   RIRRTFollower(nodes=800, cache=cache), seed=0)
    assert wp.success and cont.success
    assert cont.distance == pytest.approx(wp.distance, rel=1e-6)
    if env_id == "ri_gym/Corridor1D-v0":
        assert cont.cost == pytest.approx(wp.cost, rel=1e-6)
    else:
        assert cont.bits >= wp.bits - 1e-9


@pytest.mark.parametrize("n_headings", [8, 16])
@pytest.mark.slow
def test_the_discrete_follower_reaches_the_goal_safely(n_headings) -> None:
    # the tree's own plan (the wide route): discrete headings cannot thread the 20 cm gap
    # of the route-seeded plan (see the README)
    summary = evaluate("ri_gym/MultiObstacle-v0", RIRRTFollower(nodes=800, route_seeds=0),
                       episodes=5, seed=0, env_kwargs={"n_headings": n_headings})
    assert summary.success_rate == 1.0 and summary.collision_rate == 0.0
    # discrete headings zig-zag, but never by more than the heading quantisation allows
    planned = RIRRTFollower(nodes=800, route_seeds=0).plan_for(
        gym.make("ri_gym/MultiObstacle-v0").unwrapped.map, 0.1
    )
    slack = 1.0 / np.cos(np.pi / n_headings)
    assert summary.mean_distance <= slack * planned.distance + 1.0


def test_the_follower_refuses_waypoint_actions() -> None:
    with pytest.raises(ValueError, match="waypoint"):
        RIRRTFollower().reset(AgentView(gym.make("ri_gym/Corridor1D-v0", action_type="waypoint")))


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["ri_gym/Corridor1D-v0", "ri_gym/MultiObstacle-v0"])
def test_syncing_on_its_own_path_changes_no_action(env_id) -> None:
    """DAgger re-enters the plan at every step; on the follower's own path that is a no-op."""
    cache: dict = {}
    runs = []
    for synced in (False, True):
        env = gym.make(env_id, noise=False)
        follower = RIRRTFollower(nodes=800, cache=cache)
        obs, info = env.reset(seed=0)
        follower.reset(AgentView(env))
        actions, done = [], False
        while not done and len(actions) < 300:
            if synced:
                follower.sync(info["belief_mean"])
            a = follower(obs, info)
            actions.append(int(a))
            obs, _, term, trunc, info = env.step(a)
            done = term or trunc
        runs.append((actions, info["success"]))
    assert runs[0][1] and runs[0] == runs[1]


@pytest.mark.slow
def test_sync_picks_the_nearest_segment_and_never_goes_back() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0", noise=False)
    follower = RIRRTFollower(nodes=800)
    env.reset(seed=0)
    follower.reset(AgentView(env))
    wps = [np.asarray(w.mean) for w in follower.plan.waypoints]
    assert len(wps) >= 3
    mid = 0.5 * (wps[1] + wps[2])
    follower.sync(mid)
    assert follower._next == 2
    follower.sync(wps[1])  # on waypoint 1 but already past it: no way back
    assert follower._next == 2
    fresh = RIRRTFollower(nodes=800, cache={})
    fresh.reset(AgentView(env))
    fresh.plan = follower.plan
    fresh.sync(wps[1])  # exactly on a waypoint: the segment ending there wins (it senses)
    assert fresh._next == 1


@pytest.mark.slow
def test_off_the_plan_at_the_tightest_belief_the_follower_moves_instead_of_sensing() -> None:
    """Beside MultiObstacle's 20 cm gap, 13 cm off the plan, with the belief already at the
    tightest sense level, no heading is safe however it senses. A sense in place changes
    nothing there; the follower once labelled it (DAgger), and the
    clone sensed in place until it timed out (measured: 52 % timeouts). It must move back
    toward the plan."""
    from ri_gym.envs.belief import realisable_posterior

    env = gym.make("ri_gym/MultiObstacle-v0", n_headings=16, goal_confidence=0.9)
    base = env.unwrapped
    follower = RIRRTFollower(nodes=2000)
    obs, info = env.reset(seed=100000)
    follower.reset(AgentView(env))
    mean, cov = np.array([4.431, 5.935]), np.eye(2) * 1e-4
    tight = base.n_levels - 1
    assert np.allclose(realisable_posterior(cov, base.level_target(tight, cov)), cov)
    follower.sync(mean)
    heading, level = divmod(int(follower._discrete_action(mean, cov)), base.n_levels)
    length = float(np.linalg.norm(base.moves()[heading]))
    assert length > 0 and level == 0
