"""What a step charges (bits, distance on a crash), time limits and truth hiding (issue 7)."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401  (registers the ids)
from ri_gym.envs import ENV_IDS, ENV_SPECS, RIEnv, SyncedTimeLimit
from ri_gym.envs.belief import executed_fraction
from ri_gym.envs.physics import Physics
from ri_gym.information import info_cost
from ri_gym.maps import random_obstacles
from ri_gym.shapes import Box

ACTION_TYPES = ("discrete", "continuous", "waypoint")


def _make(env_id: str, **kwargs) -> gym.Env:
    if env_id == "ri_gym/Map-v0":
        kwargs.setdefault("map", random_obstacles(11).to_dict())
    return gym.make(env_id, **kwargs)


def _random_action(env: RIEnv, info: dict, rng: np.random.Generator):
    """A random action of any type; waypoints get random targets and covariances."""
    at = env.config.action_type
    if at == "discrete":
        return int(rng.integers(env.action_space.n))  # type: ignore[attr-defined]
    if at == "continuous":
        return rng.uniform(-1.0, 1.0, size=env.dim + 1).astype(np.float32)
    d = env.dim
    target = info["belief_mean"] + rng.normal(size=d) * 1.5 * env.step_length
    lo, hi = env.action_space.low[:d], env.action_space.high[:d]  # type: ignore[attr-defined]
    target = np.clip(target, lo, hi)
    if rng.random() < 0.3:
        return env.waypoint_action(target, None)
    A = rng.normal(size=(d, d))
    scale = 10 ** rng.uniform(-2.0, 1.0) * float(np.linalg.eigvalsh(env.P_max)[-1])
    return env.waypoint_action(target, scale * (A @ A.T + 0.1 * np.eye(d)))


# --------------------------------------------------------------------------- bits
@pytest.mark.parametrize("action_type", [
    a if a == "discrete" else pytest.param(a, marks=pytest.mark.slow) for a in ACTION_TYPES
])
def test_bits_are_the_info_cost_from_the_prior_at_the_moment_of_sensing(
    action_type: str, maxdet_bits
) -> None:
    """``bits == info_cost(P_before + d W, P_after)`` on every step, every id, noise on.

    3 action types x (4 ids x 800 + 2 x 400) = 12,000 random steps in all; about 20
    sensing steps per action type are checked against the max-det oracle too.
    """
    # the random ids build a map per reset
    steps = {"ri_gym/RandomObstacles-v0": 400, "ri_gym/RandomTasks-v0": 400}
    total = sensed = crashed = 0
    oracle_samples: list[tuple[np.ndarray, np.ndarray, float]] = []
    for k, env_id in enumerate(ENV_IDS):
        env = _make(env_id, action_type=action_type)
        u = env.unwrapped
        rng = np.random.default_rng(100 + k)
        _, info = env.reset(seed=k)
        for _ in range(steps.get(env_id, 800)):
            P_before = info["belief_cov"]
            _, _, term, trunc, info = env.step(_random_action(u, info, rng))
            prior = P_before + info["distance"] * u.W
            P_after = info["belief_cov"]
            expected = float(info_cost(prior, P_after))
            assert abs(info["bits"] - expected) <= 1e-12 * max(1.0, expected)
            assert info["bits"] > 0 or np.array_equal(P_after, prior)
            total += 1
            sensed += info["sensed"]
            crashed += info["collision"]
            if info["sensed"] and info["bits"] > 0.05 and rng.random() < 0.06:
                oracle_samples.append((prior, P_after, info["bits"]))
            if term or trunc:
                _, info = env.reset()
    assert total == sum(steps.get(e, 800) for e in ENV_IDS) and sensed > 400 and crashed > 0
    assert len(oracle_samples) >= 15
    for prior, post, bits in oracle_samples[:20]:
        # one scalar for both (the bits do not change): the env's covariances are ~1e-4 m^2,
        # too small for the solver's absolute tolerances
        scale = float(np.trace(prior)) / len(prior)
        assert bits == pytest.approx(maxdet_bits(prior / scale, post / scale), abs=1e-4)


@pytest.mark.parametrize("env_id", ["ri_gym/Corridor1D-v0", "ri_gym/MultiObstacle-v0"])
def test_a_relative_level_targets_r_times_the_prior_after_the_move(env_id: str) -> None:
    env = gym.make(env_id, noise=False, relative_sense_levels=(0.5,))
    u = env.unwrapped
    _, info = env.reset(seed=0)
    rel = u.n_levels - 1  # the last level is the relative one
    for _ in range(6):  # grow the covariance well above the floor first
        _, _, _, _, info = env.step(u.discrete_action(0, 0))
    P = info["belief_cov"]
    _, _, _, _, info = env.step(u.discrete_action(0, rel))
    P_hat = P + info["distance"] * u.W
    assert info["distance"] > 0 and info["sensed"]
    np.testing.assert_allclose(info["belief_cov"], 0.5 * P_hat, rtol=1e-12)
    assert info["bits"] == pytest.approx(0.5 * u.dim, rel=1e-12)  # d/2 log2(1/r)
    np.testing.assert_allclose(u.level_target(rel, P_hat), 0.5 * P_hat, rtol=0)


# ---------------------------------------------------------------------- collisions
def test_executed_fraction_matches_the_analytic_crossing_of_a_wall() -> None:
    """The wall's face is x = 3: the first sub-step to cross it gives (j + a) / K."""
    ph = Physics(np.array([[0.0, 10.0], [0.0, 10.0]]), [Box([3.0, 2.0], [4.0, 8.0])], 0.0)
    rng = np.random.default_rng(0)
    k, hits = 4, 0
    for _ in range(500):
        start = np.array([rng.uniform(2.0, 2.99), rng.uniform(4.0, 6.0)])
        u = np.array([rng.uniform(0.0, 1.5), rng.uniform(-0.5, 0.5)])
        noise = rng.normal(size=(k, 2)) * 0.05
        ph.set_position(start)
        inc = u / k + noise
        if not ph.move_steps([(dx, dy) for dx, dy in inc.tolist()]):
            continue
        hits += 1
        pts = start + np.vstack([np.zeros(2), np.cumsum(inc, axis=0)])
        j = int(np.argmax(pts[1:, 0] >= 3.0))  # first sub-step ending beyond the face
        expected = (j + (3.0 - pts[j, 0]) / inc[j, 0]) / k
        assert ph.position[0] == pytest.approx(3.0, abs=1e-12)
        assert executed_fraction(start, inc, ph.position) == pytest.approx(expected, abs=1e-9)
    assert hits > 100


@pytest.mark.parametrize("env_id", ["ri_gym/Corridor1D-v0", "ri_gym/MultiObstacle-v0"])
def test_a_crash_charges_and_propagates_the_executed_part_of_the_move(env_id: str) -> None:
    env = gym.make(env_id)
    u = env.unwrapped
    rng = np.random.default_rng(1)
    _, info = env.reset(seed=0)
    fractions = []
    while len(fractions) < 40:
        h, lvl = int(rng.integers(u.n_headings)), int(rng.integers(u.n_levels))
        before = info
        _, r, term, trunc, info = env.step(u.discrete_action(h, lvl))
        if info["collision"]:
            move = u.moves()[h]
            tau = info["distance"] / float(np.linalg.norm(move))
            assert 0.0 <= tau <= 1.0 and info["bits"] == 0.0 and not info["sensed"]
            np.testing.assert_allclose(
                info["belief_mean"], before["belief_mean"] + tau * move, rtol=0, atol=1e-12
            )
            np.testing.assert_array_equal(
                info["belief_cov"], before["belief_cov"] + info["distance"] * u.W
            )
            assert r == pytest.approx(-info["distance"] - u.collision_penalty, rel=1e-12)
            fractions.append(tau)
        if term or trunc:
            _, info = env.reset()
    assert min(fractions) < 0.9  # the charge really is the executed part, not |u|


# --------------------------------------------------------------------- time limits
def _stay_until_truncated(env: gym.Env, limit: int) -> list[float]:
    env.reset(seed=0)
    stay = env.unwrapped.discrete_action(env.unwrapped.n_headings - 1, 0)
    penalties = []
    for step in range(1, limit + 1):
        _, r, term, trunc, info = env.step(stay)
        penalties.append(info["penalty"])
        assert not term
        assert trunc == (step == limit) and info["timeout"] == (step == limit)
        assert r == -info["penalty"]
    return penalties


@pytest.mark.parametrize(
    "how",
    ["make_max_episode_steps", "make_horizon", "both", "horizon_without_time_limit", "wrapper"],
)
def test_a_shorter_time_limit_gets_its_penalty_on_its_last_step(how: str) -> None:
    n, env_id = 25, "ri_gym/MultiObstacle-v0"
    if how == "make_max_episode_steps":
        env = gym.make(env_id, max_episode_steps=n)
    elif how == "make_horizon":
        env = gym.make(env_id, horizon=n)
    elif how == "both":
        env = gym.make(env_id, max_episode_steps=n, horizon=4 * n)  # the smaller one ends it
    elif how == "horizon_without_time_limit":
        env = gym.make(env_id, max_episode_steps=-1, horizon=n)
    else:  # rl-zoo3 style: a time limit wrapped around the made env
        env = SyncedTimeLimit(gym.make(env_id), max_episode_steps=n)
    u = env.unwrapped
    assert u.horizon == n and env.spec.max_episode_steps == n
    assert _stay_until_truncated(env, n) == [0.0] * (n - 1) + [u.timeout_penalty]
    # sized for n steps: a crash or a timeout is worse than any safe arrival within n steps
    full = gym.make(env_id).unwrapped
    assert u.max_step_cost <= full.max_step_cost
    assert u.collision_penalty == pytest.approx(2 * n * u.max_step_cost)
    assert u.timeout_penalty > n * u.max_step_cost
    assert u.collision_penalty < full.collision_penalty


def test_no_step_within_the_time_limit_costs_more_than_its_bound() -> None:
    n = 25
    rng = np.random.default_rng(2)
    for env_id in ("ri_gym/Corridor1D-v0", "ri_gym/MultiObstacle-v0"):
        for action_type in ("discrete", "continuous"):
            env = gym.make(env_id, max_episode_steps=n, action_type=action_type)
            u = env.unwrapped
            for episode in range(20):
                _, info = env.reset(seed=episode)
                total, done = 0.0, False
                while not done:
                    _, _, term, trunc, info = env.step(_random_action(u, info, rng))
                    assert info["cost"] <= u.max_step_cost + 1e-12
                    total += info["cost"]
                    done = term or trunc
                assert total < n * u.max_step_cost < u.timeout_penalty


def test_time_limits_never_lengthen_the_episode_and_can_be_switched_off() -> None:
    env = gym.make("ri_gym/DiagonalWall-v0", horizon=10_000)
    assert env.unwrapped.horizon == ENV_SPECS["ri_gym/DiagonalWall-v0"][0]
    free = gym.make("ri_gym/DiagonalWall-v0", max_episode_steps=-1)
    assert free.unwrapped.horizon is None
    free.reset(seed=0)
    stay = free.unwrapped.discrete_action(free.unwrapped.n_headings - 1, 0)
    for _ in range(300):  # beyond the registered 200: no penalty, no truncation
        _, r, _, trunc, info = free.step(stay)
        assert r == 0.0 and not trunc and not info["timeout"]


def test_a_bare_env_with_a_horizon_penalises_and_a_gymnasium_time_limit_needs_it() -> None:
    bare = RIEnv(map="diagonal_wall", horizon=7)
    assert bare.horizon == 7
    env = gym.wrappers.TimeLimit(bare, max_episode_steps=7)
    assert _stay_until_truncated(env, 7)[-1] == bare.timeout_penalty


def test_synced_time_limit_rejects_bad_arguments() -> None:
    with pytest.raises(ValueError, match="max_episode_steps"):
        SyncedTimeLimit(gym.make("ri_gym/DiagonalWall-v0"), max_episode_steps=0)
    with pytest.raises(ValueError, match="needs an ri_gym env"):
        SyncedTimeLimit(gym.make("CartPole-v1"), max_episode_steps=5)
    with pytest.raises(ValueError, match="time limit"):
        RIEnv(map="diagonal_wall").set_horizon(-3)


def test_registered_ids_take_their_limit_from_the_time_limit() -> None:
    for env_id, (steps, _) in ENV_SPECS.items():
        spec = gym.spec(env_id)
        assert "horizon" not in spec.kwargs
        assert [w.name for w in spec.additional_wrappers] == ["SyncedTimeLimit"]
        env = _make(env_id)
        assert env.unwrapped.horizon == steps == env.spec.max_episode_steps
        remade = gym.make(env.spec)  # a spec round trip keeps the limit (and one wrapper)
        assert remade.unwrapped.horizon == steps
        assert str(remade).count("SyncedTimeLimit") == 1


# ---------------------------------------------------------------------- truth hiding
#: info keys an agent may know (the belief, the known map, costs and felt events).
KNOWABLE = {
    "distance", "bits", "cost", "penalty", "collision", "success", "timeout", "sensed",
    "clearance", "belief_mean", "belief_cov", "episode_distance", "episode_bits", "episode_cost",
}  # fmt: skip


def test_info_keys_are_knowable_or_named_true_and_all_documented() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0")
    _, info0 = env.reset(seed=0)
    _, _, _, _, info = env.step(0)
    assert info.keys() == info0.keys()
    truth = {k for k in info if k.startswith("true_")}
    assert truth == {"true_position", "true_in_goal"}
    assert set(info) - truth == KNOWABLE
    doc = RIEnv.__doc__ or ""
    section = doc.split("## Info\n", 1)[1].split("##", 1)[0]
    assert set(re.findall(r"``(\w+)``", section)) >= set(info)


def test_agent_knowable_info_does_not_depend_on_the_true_position() -> None:
    """Two robots with the same belief but different truths see the same info and obs."""
    a, b = gym.make("ri_gym/MultiObstacle-v0"), gym.make("ri_gym/MultiObstacle-v0")
    a.reset(seed=0)
    b.reset(seed=0)
    x = a.unwrapped.true_position
    b.unwrapped._physics.set_position(x + np.array([0.05, -0.05]))
    move = a.unwrapped.discrete_action(0, 0)  # +x, no sense: the truth enters nothing
    for _ in range(5):
        oa, ra, *_, ia = a.step(move)
        ob, rb, *_, ib = b.step(move)
        assert not (ia["collision"] or ib["collision"])
        assert np.array_equal(oa, ob) and ra == rb
        assert not np.array_equal(ia["true_position"], ib["true_position"])
        for key in KNOWABLE:
            assert np.array_equal(ia[key], ib[key]), key


def test_episode_totals_are_the_running_sums_of_the_step_costs() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0")
    rng = np.random.default_rng(3)
    for seed in range(3):
        _, info = env.reset(seed=seed)
        assert info["episode_distance"] == info["episode_bits"] == info["episode_cost"] == 0.0
        dist = bits = 0.0
        done = False
        while not done:
            _, _, term, trunc, info = env.step(int(rng.integers(env.action_space.n)))
            dist += info["distance"]
            bits += info["bits"]
            done = term or trunc
            assert np.isclose(info["episode_distance"], dist, rtol=1e-12, atol=1e-12)
            assert np.isclose(info["episode_bits"], bits, rtol=1e-12, atol=1e-12)
            assert np.isclose(info["episode_cost"], dist + 0.1 * bits, rtol=1e-12, atol=1e-12)
