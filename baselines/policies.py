"""The policy interface every sensing policy follows, and adapters for learned models.

A policy maps ``(obs, info)`` to an action of the env's action space. Before each
episode's first action, :func:`baselines.rollout.rollout` calls ``policy.reset(env)``
with the env *after* its reset (so that a policy sees the episode's map, which changes
at every reset in ``RandomObstacles-v0``). Scripted policies read the belief from
``info["belief_mean"]`` / ``info["belief_cov"]`` and the known map from ``env``;
learned ones read ``obs``.

Policies in this package: :class:`RandomPolicy`, :class:`SB3Policy` (any model with
``predict``), the heuristics of :mod:`baselines.heuristics` and the RI-RRT* expert of
:mod:`baselines.expert`.

>>> import gymnasium as gym
>>> import ri_gym
>>> env = gym.make("ri_gym/DiagonalWall-v0")
>>> policy = RandomPolicy(seed=0)
>>> obs, info = env.reset(seed=0)
>>> policy.reset(env)
>>> env.action_space.contains(policy(obs, info))
True
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

__all__ = ["Policy", "RandomPolicy", "SB3Policy", "unwrap_ri_env"]


@runtime_checkable
class Policy(Protocol):
    """What :func:`baselines.rollout.rollout` drives: resettable, ``(obs, info) -> action``."""

    def reset(self, env: gym.Env) -> None:
        """Prepare for a new episode of ``env`` (already reset)."""
        ...

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """The action for this observation and info."""
        ...


def unwrap_ri_env(env: gym.Env) -> Any:
    """The :class:`ri_gym.envs.RIEnv` under any wrappers.

    Raises:
        ValueError: If ``env`` is not an ri_gym env.
    """
    from ri_gym.envs.ri_env import RIEnv

    base = env.unwrapped
    if not isinstance(base, RIEnv):
        raise ValueError(f"expected an ri_gym env, got {type(base).__name__}")
    return base


class RandomPolicy:
    """Uniformly random actions from the env's action space, seeded.

    Args:
        seed: Seed of the policy's own generator.
    """

    def __init__(self, seed: int = 0) -> None:
        self._seed = seed
        self._space: gym.Space | None = None
        self._episode = 0

    def reset(self, env: gym.Env) -> None:
        """Seed the action space for this episode (deterministic per episode index)."""
        self._space = env.action_space
        self._space.seed(self._seed + self._episode)
        self._episode += 1

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """A uniformly random action."""
        if self._space is None:
            raise RuntimeError("call reset(env) before the first action")
        return self._space.sample()


class SB3Policy:
    """Adapter for Stable-Baselines3 models (anything with ``predict(obs, deterministic)``).

    Args:
        model: The trained model.
        deterministic: Use the deterministic action.
    """

    def __init__(self, model: Any, deterministic: bool = True) -> None:
        if not callable(getattr(model, "predict", None)):
            raise ValueError(f"{type(model).__name__} has no predict(obs) method")
        self.model = model
        self.deterministic = deterministic
        self._discrete = False

    def reset(self, env: gym.Env) -> None:
        """Remember whether actions must be plain integers."""
        self._discrete = isinstance(env.action_space, gym.spaces.Discrete)

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """The model's action."""
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        if self._discrete:
            return int(np.asarray(action).reshape(-1)[0])
        return action
