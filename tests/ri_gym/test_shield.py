"""The chi^2 shield: safe moves pass, unsafe ones sense first at the cheapest level."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401  (registers the envs)
from ri_gym.evaluation import AgentView, RandomPolicy, agent_info
from ri_gym.evaluation.shield import ChiSquareShield, ShieldedEnv

ENV = "ri_gym/DiagonalWall-v0"
KWARGS = {"n_headings": 16, "goal_confidence": 0.9}
#: From reset seed 920000 these steps bring the robot to the mouth of DiagonalWall's lower
#: channel, (3.10, 2.20) at P = 1.5e-3 I: every heading from 0 to 90 degrees grazes a wall.
MOUTH = (0, 5, 0, 10)


class Constant:
    """Always the same action; optionally exposes fixed action probabilities."""

    name = "constant"

    def __init__(self, action: int, probabilities: np.ndarray | None = None) -> None:
        self.action = action
        if probabilities is not None:
            self.action_probabilities = lambda obs, masks=None: probabilities

    def reset(self, view: AgentView) -> None:
        pass

    def __call__(self, obs, info) -> int:
        return self.action


def at_the_mouth(actions=MOUTH):
    env = gym.make(ENV, **KWARGS)
    obs, info = env.reset(seed=920000)
    for a in actions:
        obs, _, terminated, truncated, info = env.step(a)
        assert not (terminated or truncated)
    return env, obs, agent_info(info)


def safe_headings(env, cov=None) -> np.ndarray:
    """Which headings' moves are chi^2-safe from the env's belief (its covariance: ``cov``)."""
    u = env.unwrapped
    b = u.belief
    P = b.cov if cov is None else cov
    moves = np.asarray(u.moves())
    L = np.linalg.norm(moves, axis=-1)
    return np.asarray(u.map.checker.edges_safe(b.mean, P, b.mean + moves,
                                               P + L[:, None, None] * u.W, u.W)) | (L == 0)



def test_the_views_move_check_is_one_sweep_check_per_heading() -> None:
    env, _, info = at_the_mouth()
    view = AgentView(env)
    mean, cov = info["belief_mean"], info["belief_cov"]
    u = env.unwrapped
    one_by_one = []
    for move in u.moves():  # the oracle: the map's edge check, one heading at a time
        length = float(np.linalg.norm(move))
        one_by_one.append(length == 0 or bool(u.map.checker.edges_safe(
            mean, cov, mean + move, cov + length * u.W, u.W)))
    safe = view.moves_safe(mean, cov)
    assert safe.tolist() == one_by_one
    assert not all(one_by_one) and any(one_by_one)  # the mouth: some moves graze a wall
    picked = [3, 0, 16]
    assert view.moves_safe(mean, cov, picked).tolist() == [one_by_one[k] for k in picked]
    # one heading at a time: the shield's own check, on floats (CollisionChecker.edge_safe)
    shield = shielded(Constant(0), env)
    mean64, cov64 = np.asarray(mean, dtype=np.float64), np.asarray(cov, dtype=np.float64)
    assert [shield._move_safe(mean64, cov64, k) for k in range(len(one_by_one))] == one_by_one

def sensed(level):
    """``(bits, posterior)`` of a stay-and-sense at ``level`` at the mouth, taken by the env.

    The sense also moves the belief's mean (the measurement); the shield decides before it,
    from the mean it has, so the oracle keeps that mean and takes the env's covariance."""
    probe, _, _ = at_the_mouth()
    u = probe.unwrapped
    _, _, _, _, after = probe.step(u.discrete_action(u.n_headings - 1, level))
    return after["bits"], np.asarray(after["belief_cov"])


def shielded(policy, env) -> ChiSquareShield:
    shield = ChiSquareShield(policy)
    shield.reset(AgentView(env))
    return shield


def test_a_safe_move_and_a_stay_pass_unchanged() -> None:
    env, obs, info = at_the_mouth(MOUTH[:3])
    u = env.unwrapped
    assert safe_headings(env)[2]
    for action in (u.discrete_action(2, 0), u.discrete_action(2, 3),
                   u.discrete_action(u.n_headings - 1, 3)):
        shield = shielded(Constant(action), env)
        assert shield(obs, info) == action and shield.interventions == 0


@pytest.mark.parametrize("heading", [0, 1])
def test_an_unsafe_move_senses_in_place_first_at_the_cheapest_level_that_makes_it_safe(
        heading) -> None:
    """The oracle replays the episode and takes each stay-and-sense in the env itself: the
    bits the env charges and the posterior it reaches, then the checker on the move."""
    env, obs, info = at_the_mouth()
    u = env.unwrapped
    assert not safe_headings(env)[heading]
    stay = u.n_headings - 1
    fixes = {}
    for level in range(1, u.n_levels):
        bits, cov = sensed(level)
        if bits > 0 and safe_headings(env, cov)[heading]:
            fixes[level] = bits
    assert fixes, "some level must make the move safe for this test to mean anything"
    cheapest = min(fixes, key=fixes.__getitem__)
    shield = shielded(Constant(u.discrete_action(heading, 0)), env)
    assert shield(obs, info) == u.discrete_action(stay, cheapest)
    assert shield.interventions == 1
    if heading == 0:  # two levels fix it: the looser, cheaper one is taken
        assert len(fixes) >= 2 and cheapest != u.n_levels - 2


def test_a_move_no_sense_can_save_takes_the_safe_heading_nearest_the_policys() -> None:
    env, obs, info = at_the_mouth()
    u = env.unwrapped
    heading, level = 3, 2
    for lv in range(1, u.n_levels):  # no sense level makes heading 3 safe
        assert not safe_headings(env, sensed(lv)[1])[heading]
    action = shielded(Constant(u.discrete_action(heading, level)), env)(obs, info)
    h, lv = divmod(action, u.n_levels)
    moves = np.asarray(u.moves())
    safe = safe_headings(env)
    angle = np.degrees(np.arccos(np.clip(
        moves @ moves[heading] / np.linalg.norm(moves, axis=-1).clip(1e-12)
        / np.linalg.norm(moves[heading]), -1, 1)))
    moving_safe = [k for k in range(u.n_headings - 1) if safe[k]]
    assert h in moving_safe and lv == level
    assert angle[h] == min(angle[k] for k in moving_safe)


def test_with_probabilities_the_likeliest_safe_action_replaces_an_unsavable_move() -> None:
    env, obs, info = at_the_mouth()
    u = env.unwrapped
    n = u.action_space.n
    p = np.full(n, 1e-3)
    p[u.discrete_action(3, 0)] = 0.9  # unsavable
    p[u.discrete_action(2, 0)] = 0.05  # unsafe now
    p[u.discrete_action(9, 1)] = 0.02  # safe: the answer
    shield = shielded(Constant(u.discrete_action(3, 0), p / p.sum()), env)
    assert safe_headings(env)[9] and not safe_headings(env)[2]
    assert shield(obs, info) == u.discrete_action(9, 1)


def test_behind_the_shield_a_random_policy_never_makes_an_unsafe_move() -> None:
    """Shielded, every executed move is chi^2-safe from the belief it starts from, but where
    the shield can do nothing (no move safe, no sense that measures); the same random policy
    unshielded makes unsafe moves (so the check can fail)."""
    counts = {}
    for shield_on in (False, True):
        unsafe = moves = crashes = 0
        helpless = 0
        for seed in range(3):
            env = gym.make(ENV, **KWARGS)
            obs, info = env.reset(seed=seed)
            u = env.unwrapped
            policy = RandomPolicy(seed=seed)
            policy = ChiSquareShield(policy) if shield_on else policy
            policy.reset(AgentView(env, seed=seed))
            done = False
            while not done:
                action = int(policy(obs, agent_info(info)))
                h = divmod(action, u.n_levels)[0]
                if np.linalg.norm(u.moves()[h]) > 0:
                    moves += 1
                    safe = safe_headings(env)
                    if not safe[h]:
                        unsafe += 1
                        stays = u.action_masks().reshape(u.n_headings, u.n_levels)[-1]
                        helpless += int(not safe[:-1].any() and not stays.any())
                obs, _, terminated, truncated, info = env.step(action)
                done = terminated or truncated
                crashes += int(info["collision"])
        counts[shield_on] = (unsafe, moves, crashes, helpless)
    assert counts[False][0] >= 5 and counts[False][2] == 3  # every episode ends in a crash
    unsafe, moves, crashes, helpless = counts[True]
    assert unsafe == helpless <= 2 and moves > 100 and crashes <= 1  # chi^2: 90 %, not 100 %


@pytest.mark.parametrize("kind", ["discrete", "continuous"])
def test_the_shielded_env_executes_what_the_shield_chooses_for_the_learners_action(kind) -> None:
    """ShieldedEnv (the training wrapper) against the policy shield in a plain env: the same
    random learner actions, seeds and executed actions give the same episode step by step,
    and the shield steps in on some of them; with discrete and with continuous actions."""
    rng = np.random.default_rng(0)
    kwargs = KWARGS if kind == "discrete" else {"action_type": kind, "goal_confidence": 0.9}
    shielded_steps = steps = 0
    for seed in range(3):
        wrapped = ShieldedEnv(gym.make(ENV, **kwargs))
        plain = gym.make(ENV, **kwargs)
        given = Constant(0)
        shield = ChiSquareShield(given)
        obs_w, _ = wrapped.reset(seed=seed)
        obs_p, info_p = plain.reset(seed=seed)
        shield.reset(AgentView(plain))
        assert wrapped.shield.continuous == (kind == "continuous")
        done = False
        while not done:
            given.action = (int(rng.integers(plain.action_space.n)) if kind == "discrete"
                            else rng.uniform(-1, 1, 3).astype(np.float32))
            executed = shield(obs_p, agent_info(info_p))
            obs_w, r_w, term_w, trunc_w, info_w = wrapped.step(given.action)
            obs_p, r_p, term_p, trunc_p, info_p = plain.step(executed)
            assert np.array_equal(info_w["shield_action"], executed)
            assert info_w["shielded"] == (not np.array_equal(executed, given.action))
            assert np.array_equal(obs_w, obs_p) and r_w == r_p
            assert (term_w, trunc_w) == (term_p, trunc_p)
            shielded_steps += int(info_w["shielded"])
            steps += 1
            done = term_p or trunc_p
    assert steps > 100 and shielded_steps >= 5


def test_the_shield_needs_discrete_or_continuous_actions() -> None:
    env = gym.make(ENV, action_type="waypoint")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="discrete or continuous actions"):
        ChiSquareShield(RandomPolicy(seed=0)).reset(AgentView(env))
    with pytest.raises(ValueError, match="not a policy"):
        ChiSquareShield(object())  # type: ignore[arg-type]
