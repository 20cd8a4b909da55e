"""RIEnv.action_masks: an action is masked exactly when stepping it would change nothing."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401


def _changes(env: gym.Env, action: int) -> bool:
    """Whether ``action`` moves the belief or costs anything, stepped on a copy of ``env``."""
    twin = copy.deepcopy(env.unwrapped)
    before = twin.belief
    _, reward, _, _, info = twin.step(action)
    after = twin.belief
    return not (np.array_equal(before.mean, after.mean) and np.array_equal(before.cov, after.cov)
                and reward == 0.0 and info["bits"] == 0.0)


def _random_walk(env: gym.Env, seed: int, steps: int) -> list[np.ndarray]:
    """The masks along a seeded random walk that senses at random levels."""
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    out = []
    for _ in range(steps):
        mask = env.unwrapped.action_masks()
        out.append(mask)
        _, _, term, trunc, _ = env.step(int(rng.choice(np.flatnonzero(mask))))
        if term or trunc:
            env.reset(seed=int(rng.integers(1 << 30)))
    return out


@pytest.mark.parametrize("env_id", ["ri_gym/MultiObstacle-v0", "ri_gym/Corridor1D-v0"])
@pytest.mark.parametrize("allow_noop", [True, False])
def test_a_stay_is_masked_exactly_when_it_changes_nothing(env_id, allow_noop) -> None:
    env = gym.make(env_id, allow_noop=allow_noop)
    u = env.unwrapped
    stay = u.n_headings - 1
    stays = [a for a in range(env.action_space.n) if any(
        a == u.discrete_action(stay, lvl) for lvl in range(u.n_levels)
        if allow_noop or lvl > 0)]
    rng = np.random.default_rng(3)
    env.reset(seed=3)
    masked_somewhere = allowed_somewhere = 0
    for _ in range(40):
        mask = u.action_masks()
        assert mask.shape == (env.action_space.n,) and mask.dtype == bool
        for a in range(env.action_space.n):
            if a in stays:
                assert mask[a] == _changes(env, a), (a, mask)
                masked_somewhere += not mask[a]
                allowed_somewhere += bool(mask[a])
            else:
                assert mask[a]  # every move is allowed
        _, _, term, trunc, _ = env.step(int(rng.choice(np.flatnonzero(mask))))
        if term or trunc:
            env.reset(seed=int(rng.integers(1 << 30)))
    assert masked_somewhere and allowed_somewhere  # both cases were met


def test_the_noop_is_always_masked_and_a_met_level_is_masked_until_the_belief_drifts() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0")
    u = env.unwrapped
    env.reset(seed=0)
    stay = u.n_headings - 1
    tight = u.n_levels - 1 - len(u.config.relative_sense_levels)  # the tightest absolute level
    assert not u.action_masks()[u.discrete_action(stay, 0)]
    env.step(u.discrete_action(stay, tight))  # sense to the tightest level in place
    mask = u.action_masks()
    assert not mask[u.discrete_action(stay, tight)]  # met: sensing there again measures nothing
    env.step(u.discrete_action(0, 0))  # a move: P grows by |u| W
    assert u.action_masks()[u.discrete_action(stay, tight)]
    assert all(m.sum() >= u.n_headings - 1 for m in _random_walk(env, 1, 60))


def test_masks_need_discrete_actions_and_every_action_is_allowed_without_a_stay() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0", action_type="continuous")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="discrete"):
        env.unwrapped.action_masks()
    env = gym.make("ri_gym/MultiObstacle-v0", allow_stay=False)
    env.reset(seed=0)
    assert env.unwrapped.action_masks().all()


def test_masks_reach_through_the_wrappers_that_sb3_contrib_reads() -> None:
    from sb3_contrib.common.maskable.utils import get_action_masks
    from stable_baselines3.common.vec_env import DummyVecEnv

    from ri_gym.training.shaping import PotentialShaping, TrainingPenalty

    def make() -> gym.Env:
        env = gym.make("ri_gym/MultiObstacle-v0")
        return PotentialShaping(TrainingPenalty(env), potential="geodesic", gamma=1.0)

    venv = DummyVecEnv([make, make])
    venv.seed(0)
    venv.reset()
    masks = get_action_masks(venv)
    assert masks.shape == (2, venv.action_space.n)
    np.testing.assert_array_equal(masks[0], venv.envs[0].unwrapped.action_masks())
