"""What a policy needs to know about its task: the observation's task entries.

With ``obs_task=True`` the env's observation ends with the entries of
:func:`task_features`, so one network can act on any map, noise level, robot and ``alpha``.
Every entry is dimensionless: lengths over the map's diagonal or the step length,
covariances over the goal's bound ``P_max``, so the entries do not change when a map is
scaled up with its noise and goal. They are constant through an episode.

| entry | value | low | high |
|---|---|---|---|
| ``task_alpha`` | ``(log10(alpha + 0.01) + 2) / 2`` (0 at ``alpha = 0``, 1 near 1) | 0 | 1.5 |
| ``task_noise`` | ``log10(diag tr W / tr P_max) / 4``: P_max's added crossing the map | -1 | 1 |
| ``task_radius`` | robot radius over the step length, / 4 | 0 | 1 |
| ``task_width``, ``task_height`` | the map's extent over its diagonal | 0 | 1 |
| ``task_goal_spread`` | ``log10(sqrt(lambda_max(P_max)) / diag) / -4``: the goal's bound | 0 | 1 |
| ``task_size`` | ``log10(diag / step_length) / 3``: the map's size in steps | 0 | 1 |

Values outside the bounds are clipped, as every observation entry is.

>>> from ri_gym.maps import load_map
>>> m = load_map("multi_obstacle")
>>> f = task_features(m, alpha=0.1, step_length=0.25)
>>> {k: round(float(v), 3) for k, v in zip(TASK_NAMES, f)}  # doctest: +NORMALIZE_WHITESPACE
{'task_alpha': 0.521, 'task_noise': 0.038, 'task_radius': 0.0, 'task_width': 0.707,
 'task_height': 0.707, 'task_goal_spread': 0.538, 'task_size': 0.584}
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "GOAL_MARGIN_MAX",
    "RANDOM_MAP_PRESETS",
    "TASK_ALPHA",
    "TASK_HIGH",
    "TASK_LOW",
    "TASK_NAMES",
    "TASK_RANGES",
    "alpha_feature",
    "draw_alpha",
    "goal_margin",
    "goal_margin_names",
    "task_features",
    "with_goal_margin_entries",
    "with_heading_cost_entries",
    "with_task_entries",
]

#: The ranges ``RandomTasks-v0`` draws every map's arguments from (its ``random_map``; see
#: :func:`ri_gym.maps.random_obstacles`): noise across two decades, robots of 0-15 cm,
#: maps of 6-16 m a side, 0-8 obstacles of half to 1.5 times the usual extent, up to two
#: walls with narrow gaps (a bending route), goal boxes of 0.6-1.5 m and their bounds.
TASK_RANGES: dict[str, Any] = {
    "n_obstacles": (0, 8),
    "size": ((6.0, 16.0), (6.0, 16.0)),
    "walls": (0, 2),
    "W": (1e-4, 1e-2),
    "start_var": (1e-4, 1e-3),
    "robot_radius": (0.0, 0.15),
    "goal_size": (0.6, 1.5),
    "goal_var": (2e-3, 1e-2),
    "obstacle_scale": (0.5, 1.5),
}
#: ``RandomTasks-v0``'s range of ``alpha``, drawn at every reset (see :func:`draw_alpha`).
TASK_ALPHA = (0.0, 1.0)

#: ``random_map`` presets: ``{"preset": name, ...}`` stands for these keyword arguments.
RANDOM_MAP_PRESETS: dict[str, dict[str, Any]] = {
    "tasks": {**TASK_RANGES, "alpha": TASK_ALPHA},
}

#: Names of the task entries, in order.
TASK_NAMES = (
    "task_alpha",
    "task_noise",
    "task_radius",
    "task_width",
    "task_height",
    "task_goal_spread",
    "task_size",
)
#: Their bounds (float32).
TASK_LOW = np.array([0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0], dtype=np.float32)
TASK_HIGH = np.array([1.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0], dtype=np.float32)


def alpha_feature(alpha: float) -> float:
    """The ``task_alpha`` entry: ``(log10(alpha + 0.01) + 2) / 2``, clipped to ``[0, 1.5]``.

    >>> [round(alpha_feature(a), 3) for a in (0.0, 0.1, 0.3, 1.0)]
    [0.0, 0.521, 0.746, 1.002]
    """
    return min(1.5, max(0.0, (math.log10(float(alpha) + 0.01) + 2.0) / 2.0))


def task_features(map_: Any, alpha: float, step_length: float) -> np.ndarray:
    """The task entries of the observation (see the module docstring), float32.

    Args:
        map_: The episode's map (a :class:`ri_gym.maps.Map`, with the env's ``W``).
        alpha: The episode's weight of a bit [m/bit].
        step_length: The env's step length [m].
    """
    b = np.asarray(map_.bounds, dtype=np.float64)
    ext = b[:, 1] - b[:, 0]
    diag = float(np.linalg.norm(ext))
    P_max = np.asarray(map_.goal.P_max, dtype=np.float64)
    W = np.asarray(map_.W, dtype=np.float64)
    width = float(ext[0]) / diag
    height = float(ext[1]) / diag if len(ext) > 1 else 0.0
    values = [
        alpha_feature(alpha),
        math.log10(diag * float(np.trace(W)) / float(np.trace(P_max))) / 4.0,
        float(map_.robot_radius) / step_length / 4.0,
        width,
        height,
        -math.log10(math.sqrt(float(np.linalg.eigvalsh(P_max)[-1])) / diag) / 4.0,
        math.log10(diag / step_length) / 3.0,
    ]
    return np.clip(np.array(values, dtype=np.float32), TASK_LOW, TASK_HIGH)


def _appended(space: Any, low: np.ndarray, high: np.ndarray) -> Any:
    """An observation ``Box`` with the bounds ``low``, ``high`` appended (float32)."""
    from gymnasium import spaces

    return spaces.Box(np.concatenate((space.low, low)), np.concatenate((space.high, high)),
                      dtype=np.float32)


def with_task_entries(space: Any) -> Any:
    """An observation ``Box`` with the task entries' bounds appended (float32)."""
    return _appended(space, TASK_LOW, TASK_HIGH)


#: The goal margin entries are the margin in reaches, clipped to ``[-GOAL_MARGIN_MAX,
#: GOAL_MARGIN_MAX]``, over ``GOAL_MARGIN_MAX``.
GOAL_MARGIN_MAX = 4.0


def goal_margin_names(dim: int) -> list[str]:
    """Names of the goal margin entries (``obs_goal_margin``), in order."""
    return [f"goal_margin_{a}" for a in "xy"[:dim]]


def with_goal_margin_entries(space: Any, dim: int) -> Any:
    """An observation ``Box`` with the ``dim`` goal margin entries' bounds appended."""
    return _appended(space, np.full(dim, -1.0, np.float32), np.ones(dim, np.float32))


def with_heading_cost_entries(space: Any, n: int) -> Any:
    """An observation ``Box`` with ``n`` heading cost entries' bounds, ``[-1, 1]``, appended."""
    return _appended(space, np.full(n, -1.0, np.float32), np.ones(n, np.float32))


def goal_margin(goal: Any, mean: Any, cov: Any) -> np.ndarray:
    """The observation's goal margin entries (``obs_goal_margin=True``): one per axis.

    On axis ``i``, how far the mean is inside the goal box, ``h_i - |x_i - c_i|`` (``c``
    the box's centre, ``h`` its half-size), over the reach the goal asks of the belief
    there, ``r sqrt(P_ii)`` with ``r`` the radius of the goal's ellipse
    (:attr:`ri_gym.maps.GoalRegion.ellipse_radius`; 1 for the paper's goal, which asks
    for the mean alone), then clipped to ``[-4, 4]`` and divided by 4. The box is met on
    axis ``i`` when the entry is ``>= 1/4`` (the confident goal) or ``>= 0`` (the
    paper's). The goal asks ``P <= P_max`` as well, which the covariance entries show.

    The entries the rest of the observation gives (the goal offset and half-size over
    the map's extent) cannot tell a belief 4 cm short of the box's inner edge from one
    on it on a 12 m map; these can.

    >>> from ri_gym.maps import GoalRegion
    >>> g = GoalRegion([0.0, 0.0], [1.0, 1.0], [[0.01, 0.0], [0.0, 0.01]], confidence=0.9)
    >>> round(g.ellipse_radius, 3)  # 2-D chi^2 at 90 %: sigma 0.01 on y is met, 0.03 not
    2.146
    >>> [round(float(v), 3) for v in goal_margin(g, [0.5, 0.95], np.diag([1e-4, 1e-4]))]
    [1.0, 0.582]
    >>> [round(float(v), 3) for v in goal_margin(g, [0.5, 0.95], np.diag([9e-4, 9e-4]))]
    [1.0, 0.194]
    """
    m = np.asarray(mean, dtype=np.float64).reshape(-1)
    P = np.asarray(cov, dtype=np.float64).reshape(m.size, m.size)
    lo, hi = np.asarray(goal.min, np.float64), np.asarray(goal.max, np.float64)
    r = float(goal.ellipse_radius) or 1.0
    inside = 0.5 * (hi - lo) - np.abs(m - 0.5 * (lo + hi))
    reach = r * np.sqrt(np.maximum(np.diagonal(P), 1e-300))
    out = np.clip(inside / reach, -GOAL_MARGIN_MAX, GOAL_MARGIN_MAX) / GOAL_MARGIN_MAX
    return out.astype(np.float32)


def draw_alpha(rng: np.random.Generator, lo: float, hi: float) -> float:
    """An episode's ``alpha`` from the range ``[lo, hi]`` (one or two draws from ``rng``).

    Log-uniform on ``[max(lo, 0.01), hi]``, so that each decade of ``alpha`` is trained
    as often; when ``lo = 0``, ``alpha = 0`` itself with probability 0.1. A range of one
    value gives that value.

    >>> rng = np.random.default_rng(0)
    >>> a = [draw_alpha(rng, 0.0, 1.0) for _ in range(1000)]
    >>> min(a), max(a) <= 1.0, 0.08 < sum(v == 0.0 for v in a) / 1000 < 0.12
    (0.0, True, True)
    """
    if hi <= lo:
        return float(lo)
    if lo == 0.0 and rng.random() < 0.1:
        return 0.0
    low = max(lo, min(0.01, hi))
    return float(math.exp(rng.uniform(math.log(low), math.log(hi))))
