"""The ri_gym Gymnasium environments and the one place their ids are registered.

:func:`register_envs` (called by ``import ri_gym``) registers every id; it is
idempotent and is the only import-time side effect of the package.

| id | map | dim | max_episode_steps | alpha |
|----|-----|-----|-------------------|-------|
| ``ri_gym/Corridor1D-v0`` | ``corridor_1d`` | 1 | 100 | 1.0 |
| ``ri_gym/DiagonalWall-v0`` | ``diagonal_wall`` | 2 | 200 | 0.1 |
| ``ri_gym/MultiObstacle-v0`` | ``multi_obstacle`` | 2 | 200 | 0.1 |
| ``ri_gym/RandomObstacles-v0`` | a pool of 512 ``random_obstacles(seed)`` | 2 | 200 | 0.1 |
| ``ri_gym/RandomTasks-v0`` | a pool of 512 random tasks (``TASK_RANGES``) | 2 | 300 | 0-1 |
| ``ri_gym/Map-v0`` | ``map=`` a path or a dict | 1 or 2 | 400 | 0.1 |

Every id is wrapped by ``gymnasium.make`` in ``TimeLimit(max_episode_steps)`` and then
:class:`SyncedTimeLimit`, which tells the env the time limit that ends its episodes (the
smallest of the registered one, ``make``'s ``max_episode_steps=`` and ``horizon=``), so
the timeout penalty falls on that step and is sized for it.

``RandomTasks-v0`` is the generalist's task distribution: every map draws its size, noise
``W``, robot radius, obstacles, walls with narrow gaps and goal from the ranges of
:data:`ri_gym.envs.task.TASK_RANGES`, every reset draws ``alpha`` from ``[0, 1]``
(:func:`ri_gym.envs.task.draw_alpha`), and the observation ends with the task's entries
(``obs_task=True``, :mod:`ri_gym.envs.task`). Each map stays feasible by construction
(:func:`ri_gym.maps.random_obstacles`'s witness plan). Its ``random_map`` is
``{"preset": "tasks"}``; add keys to it to change the pool, e.g.
``random_map={"preset": "tasks", "pool": 4096, "pool_start": 100000}``.

>>> import gymnasium as gym
>>> register_envs()  # again: a no-op
>>> sorted(i for i in gym.registry if i.startswith("ri_gym/")) == sorted(ENV_IDS)
True
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "ENV_IDS",
    "ENV_SPECS",
    "EnvConfig",
    "EnvConfigError",
    "RIEnv",
    "SyncedTimeLimit",
    "register_envs",
    "resolve_env_id",
]

_ENTRY_POINT = "ri_gym.envs.ri_env:RIEnv"
_TIME_LIMIT_ENTRY_POINT = "ri_gym.envs.time_limit:SyncedTimeLimit"

#: id -> (max_episode_steps, default keyword arguments).
ENV_SPECS: dict[str, tuple[int, dict[str, Any]]] = {
    "ri_gym/Corridor1D-v0": (100, {"map": "corridor_1d", "alpha": 1.0}),
    "ri_gym/DiagonalWall-v0": (200, {"map": "diagonal_wall", "alpha": 0.1}),
    "ri_gym/MultiObstacle-v0": (200, {"map": "multi_obstacle", "alpha": 0.1}),
    "ri_gym/RandomObstacles-v0": (200, {"random_map": {}, "alpha": 0.1}),
    "ri_gym/RandomTasks-v0": (
        300,
        {"random_map": {"preset": "tasks"}, "alpha": 0.1, "obs_task": True},
    ),
    "ri_gym/Map-v0": (400, {"alpha": 0.1}),
}

#: Every registered id.
ENV_IDS: tuple[str, ...] = tuple(ENV_SPECS)


def resolve_env_id(text: str) -> str:
    """The registered ri_gym id that ``text`` names, in any case.

    ``ri_gym/MultiObstacle-v0``, ``MultiObstacle-v0``, ``MultiObstacle`` and
    ``multiobstacle`` all name the same id.

    >>> resolve_env_id("multiobstacle"), resolve_env_id("ri_gym/Map-v0")
    ('ri_gym/MultiObstacle-v0', 'ri_gym/Map-v0')

    Raises:
        ValueError: If it names no ri_gym id (with the closest one, "did you mean").
    """
    import difflib

    folded = {}
    for env_id in ENV_IDS:
        name = env_id.split("/", 1)[1]
        for form in (env_id, name, name.removesuffix("-v0")):
            folded[form.casefold()] = env_id
    key = str(text).strip().casefold()
    if key in folded:
        return folded[key]
    close = difflib.get_close_matches(key, list(folded), n=1, cutoff=0.6)
    hint = (f"did you mean {folded[close[0]]!r}?" if close
            else "ri_gym ids: " + ", ".join(ENV_IDS))
    raise ValueError(f"unknown env {text!r} ({hint})")


def register_envs() -> None:
    """Register every ri_gym id with Gymnasium (idempotent).

    Each id gets ``max_episode_steps`` and :class:`SyncedTimeLimit` as its additional
    wrapper (applied outside ``TimeLimit``), so the env's penalties follow whatever time
    limit ``gymnasium.make`` is given.
    """
    import gymnasium
    from gymnasium.envs.registration import WrapperSpec

    synced = WrapperSpec(
        name="SyncedTimeLimit",
        entry_point=_TIME_LIMIT_ENTRY_POINT,
        kwargs={"max_episode_steps": None},
    )
    for env_id, (steps, kwargs) in ENV_SPECS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=_ENTRY_POINT,
            max_episode_steps=steps,
            kwargs=dict(kwargs),
            additional_wrappers=(synced,),
        )


def __getattr__(name: str) -> Any:
    """Import the env lazily, so that ``import ri_gym`` stays light."""
    if name == "RIEnv":
        from ri_gym.envs.ri_env import RIEnv

        return RIEnv
    if name == "SyncedTimeLimit":
        from ri_gym.envs.time_limit import SyncedTimeLimit

        return SyncedTimeLimit
    if name in ("EnvConfig", "EnvConfigError"):
        from ri_gym.envs import config

        return getattr(config, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
