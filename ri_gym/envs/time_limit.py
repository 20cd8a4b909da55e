"""A time limit the ri_gym env knows about, so that a timeout is penalised where it happens.

``gymnasium.make`` puts its ``TimeLimit`` *outside* the env: the env never learns the
``max_episode_steps`` it was made with, and would penalise (and size its penalties for)
a different limit. :class:`SyncedTimeLimit` closes that gap. ``gymnasium.make`` adds it
to every ri_gym id, outside the ``TimeLimit`` (it is the id's additional wrapper); it
finds the limits inside it, tells the env the smallest
(:meth:`ri_gym.envs.RIEnv.set_horizon`), and truncates at it.

Wrap your own env in it instead of ``gymnasium.wrappers.TimeLimit`` (same arguments):
a ``TimeLimit`` outside the env's wrappers is one the env cannot see.

>>> import gymnasium as gym
>>> import ri_gym
>>> env = gym.make("ri_gym/MultiObstacle-v0", max_episode_steps=25)
>>> env.unwrapped.horizon, env.spec.max_episode_steps
(25, 25)
>>> env = SyncedTimeLimit(gym.make("ri_gym/MultiObstacle-v0"), max_episode_steps=10)
>>> env.unwrapped.horizon
10
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from gymnasium.wrappers import TimeLimit

__all__ = ["SyncedTimeLimit", "inner_time_limits"]


def inner_time_limits(env: gym.Env) -> list[int]:
    """The ``max_episode_steps`` of every ``TimeLimit`` in ``env``'s wrapper chain."""
    limits: list[int] = []
    while isinstance(env, gym.Wrapper):
        if isinstance(env, TimeLimit):
            limits.append(int(env._max_episode_steps))  # no public accessor in Gymnasium 1.x
        env = env.env
    return limits


class SyncedTimeLimit(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Truncate an ri_gym env at its time limit ``N`` and tell the env ``N``.

    ``N`` is the smallest of ``max_episode_steps``, the limits of the ``TimeLimit``
    wrappers inside and the env's own ``horizon``; the env then applies the timeout
    penalty on step ``N`` and sizes its penalties for ``N`` (see the env's "Rewards").
    ``truncated`` becomes ``True`` on step ``N`` (as ``TimeLimit`` does) and ``spec``
    reports ``max_episode_steps = N``. With no limit anywhere it only passes the steps
    through.

    Args:
        env: An ri_gym env, bare or wrapped.
        max_episode_steps: A limit of its own [steps], or ``None`` for only the inner ones.

    Raises:
        ValueError: If ``max_episode_steps`` is not ``None`` or an integer ``>= 1``, or
            ``env`` is not an ri_gym env.
    """

    def __init__(self, env: gym.Env, max_episode_steps: int | None = None) -> None:
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, int)
            or max_episode_steps < 1
        ):
            raise ValueError(
                f"max_episode_steps must be an integer >= 1 or None, got {max_episode_steps!r}"
            )
        base = env.unwrapped
        if not hasattr(base, "set_horizon"):
            raise ValueError(f"SyncedTimeLimit needs an ri_gym env, got {type(base).__name__}")
        gym.utils.RecordConstructorArgs.__init__(self, max_episode_steps=max_episode_steps)
        gym.Wrapper.__init__(self, env)
        limits = inner_time_limits(env)
        if max_episode_steps is not None:
            limits.append(max_episode_steps)
        if base.horizon is not None:  # type: ignore[attr-defined]
            limits.append(base.horizon)  # type: ignore[attr-defined]
        self._limit: int | None = min(limits) if limits else None
        base.set_horizon(self._limit)  # type: ignore[attr-defined]
        self._elapsed = 0
        spec = self.spec  # the wrapper's own copy (cached): report N as its limit
        if spec is not None:
            spec.max_episode_steps = self._limit

    @property
    def max_episode_steps(self) -> int | None:
        """The time limit ``N`` [steps] this wrapper truncates at (``None``: none)."""
        return self._limit

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        """Step the env; ``truncated`` on step ``N``."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._elapsed += 1
        if self._limit is not None and self._elapsed >= self._limit:
            truncated = True
        return obs, reward, terminated, truncated, info

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the env and the step count."""
        self._elapsed = 0
        return self.env.reset(seed=seed, options=options)
