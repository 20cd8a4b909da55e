"""The chi^2 shield on continuous actions (a move vector and a sense amount).

The oracle of safety is the map's sweep check (``CollisionChecker.edges_safe``, tested
against dense sampling on its own); the oracle of a sense is the env itself, replayed to
the same state and stepped with the sense.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401  (registers the envs)
from ri_gym.evaluation import AgentView, agent_info
from ri_gym.evaluation import shield as shield_module
from ri_gym.evaluation.shield import CONTINUOUS_SENSES, SHORTEN, ChiSquareShield

ENV = "ri_gym/DiagonalWall-v0"
KWARGS = {"action_type": "continuous", "goal_confidence": 0.9}
#: The discrete shield tests' walk to the mouth of DiagonalWall's lower channel, as
#: continuous moves without a sense (headings 0, 1, 0, 2 of 16): the robot ends at
#: (3.10, 2.20) with P = 1.5e-3 I, where every direction from 0 to 90 degrees grazes a wall.
ANGLES = (0.0, 22.5, 0.0, 45.0)


class Constant:
    """Always the same continuous action."""

    name = "constant"

    def __init__(self, action) -> None:
        self.action = np.asarray(action, dtype=np.float32)

    def reset(self, view: AgentView) -> None:
        pass

    def __call__(self, obs, info):
        return self.action


def move(degrees: float, fraction: float = 1.0, sense: float = -1.0) -> np.ndarray:
    a = np.radians(degrees)
    return np.array([fraction * np.cos(a), fraction * np.sin(a), sense], dtype=np.float32)


def at_the_mouth(then=()):
    env = gym.make(ENV, **KWARGS)
    obs, info = env.reset(seed=920000)
    for action in [move(a) for a in ANGLES] + list(then):
        obs, _, terminated, truncated, info = env.step(action)
        assert not (terminated or truncated)
    return env, obs, agent_info(info)


def safe(env, u, cov=None) -> bool:
    """Whether the move ``u`` [m] without a sense is chi^2-safe from the env's belief."""
    e = env.unwrapped
    P = e.belief.cov if cov is None else cov
    L = float(np.linalg.norm(u))
    x = e.belief.mean
    return L == 0 or bool(e.map.checker.edges_safe(x, P, x + u, P + L * e.W, e.W))


def displacement(env, action) -> np.ndarray:
    e = env.unwrapped
    v = np.clip(np.asarray(action[:2], dtype=np.float64), -1, 1)
    return e.step_length * v / max(1.0, float(np.linalg.norm(v)))


def shielded(policy, env) -> ChiSquareShield:
    shield = ChiSquareShield(policy)
    shield.reset(AgentView(env))
    return shield


def test_the_env_decodes_a_continuous_action_as_the_shield_reads_it() -> None:
    env, _, _ = at_the_mouth()
    e = env.unwrapped
    u, target = e.command(move(30.0, 0.5, 0.25))
    assert np.allclose(u, displacement(env, move(30.0, 0.5)))
    f = e.config.continuous_loosest ** 0.75 * min(e.config.sense_levels) ** 0.25
    assert np.allclose(target, f * e.P_max)
    assert e.command(move(30.0, 2.0))[1] is None
    assert np.isclose(np.linalg.norm(e.command(move(30.0, 2.0))[0]), e.step_length)


def test_a_safe_move_and_a_sense_in_place_pass_unchanged() -> None:
    env, obs, info = at_the_mouth()
    assert safe(env, displacement(env, move(225.0)))
    for action in (move(225.0), move(225.0, 0.5, 0.7), np.array([0, 0, 0.6], np.float32)):
        shield = shielded(Constant(action), env)
        assert np.array_equal(shield(obs, info), action) and shield.interventions == 0


def test_an_unsafe_move_senses_in_place_first_with_the_smallest_amount_that_makes_it_safe(
        ) -> None:
    env, obs, info = at_the_mouth()
    u = displacement(env, move(0.0))
    assert not safe(env, u)
    fixes = []
    for amount in CONTINUOUS_SENSES:  # the oracle: the env's own sense, replayed
        probe, _, _ = at_the_mouth()
        _, _, _, _, after = probe.step(np.array([0, 0, amount], np.float32))
        if after["bits"] > 0 and safe(env, u, np.asarray(after["belief_cov"])):
            fixes.append(amount)
    assert fixes and fixes[0] > CONTINUOUS_SENSES[0]  # a loose sense is not enough
    shield = shielded(Constant(move(0.0)), env)
    assert shield(obs, info).tolist() == [0.0, 0.0, fixes[0]]
    assert shield.interventions == 1


@pytest.mark.parametrize("near_turns", [True, False])
@pytest.mark.parametrize("degrees", [60.0, 67.5])
def test_a_move_no_sense_can_save_is_turned_a_little_or_shortened(
        degrees, near_turns, monkeypatch) -> None:
    """Rule 3 against the sweep check at every candidate: the nearest safe turn of the full
    move on the 5.625-degree grid up to 45 degrees, else the longest safe part of it (with
    no near turns allowed, ``NEAR_TURN`` < 0, the shorter moves come first)."""
    if not near_turns:
        monkeypatch.setattr(shield_module, "NEAR_TURN", -1.0)
    env, obs, info = at_the_mouth()
    wanted = move(degrees, sense=0.3)
    u = displacement(env, wanted)
    for amount in CONTINUOUS_SENSES:  # no sense makes the move safe
        probe, _, _ = at_the_mouth()
        _, _, _, _, after = probe.step(np.array([0, 0, amount], np.float32))
        assert not safe(env, u, np.asarray(after["belief_cov"]))
    shield = shielded(Constant(wanted), env)
    action = shield(obs, info)
    executed = displacement(env, action)
    assert safe(env, executed) and action[-1] == pytest.approx(0.3)
    assert shield.interventions == 1
    near = [d for k in range(1, 9) for d in (k * 5.625, -k * 5.625)
            if safe(env, displacement(env, move(degrees + d)))]
    shorter = [f for f in SHORTEN if safe(env, f * u)]
    assert near and shorter  # both rules have an answer here: the order decides
    if near_turns:
        assert np.allclose(executed, displacement(env, move(degrees + near[0])), atol=1e-6)
    else:
        assert np.allclose(executed, shorter[0] * u, atol=1e-6)


def test_behind_the_shield_a_random_continuous_policy_makes_no_unsafe_move() -> None:
    """Shielded, every executed move is chi^2-safe from its belief, but where the shield
    can do nothing; the same random actions unshielded make unsafe moves and crash."""
    counts = {}
    for shield_on in (False, True):
        unsafe = moves = crashes = 0
        for seed in range(3):
            rng = np.random.default_rng(seed)
            env = gym.make(ENV, **KWARGS)
            given = Constant(np.zeros(3))
            shield = shielded(given, env) if shield_on else None
            obs, info = env.reset(seed=seed)
            if shield is not None:
                shield.reset(AgentView(env))
            done = False
            while not done:
                # mostly toward the goal (up and right), so that it meets the walls
                given.action = np.append(rng.normal([0.6, 0.6], 0.6, 2), rng.uniform(-1, 0.3))
                action = given.action if shield is None else shield(obs, agent_info(info))
                u = displacement(env, action)
                if np.linalg.norm(u) > 0:
                    moves += 1
                    unsafe += int(not safe(env, u))
                obs, _, terminated, truncated, info = env.step(action.astype(np.float32))
                done = terminated or truncated
                crashes += int(info["collision"])
        counts[shield_on] = (unsafe, moves, crashes)
    assert counts[False][0] >= 5 and counts[False][2] >= 2
    unsafe, moves, crashes = counts[True]
    assert unsafe <= 2 and moves > 100 and crashes <= 1  # chi^2: 90 %, not 100 %

