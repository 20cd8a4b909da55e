"""Geometry of the diagonal-wall experiment: which side of the wall a path passes.

* :func:`corridor_side`: +1 / -1 for a path passing a point counter-clockwise / clockwise.
* :func:`wall_center`: a point inside the wall of a diagonal-wall map.
* :func:`corridor_probe`: the middle and width of the free gap beside the wall.
* :func:`corridor_blocker` / :func:`with_obstacle`: close one corridor.
* :func:`funnel_labels`: the paper's A (narrows toward the goal) and B (widens).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ri_gym.maps import Map, map_from_dict
from ri_gym.types import FloatArray

__all__ = ["corridor_blocker", "corridor_probe", "corridor_side", "funnel_labels",
           "wall_center", "with_obstacle"]


def corridor_side(points: ArrayLike, center: ArrayLike) -> int:
    """Which way a 2-D path goes around a point: +1 counter-clockwise, -1 clockwise.

    The path's swept angle as seen from ``center`` (the sum of the signed angles
    between consecutive ``p_i - center``) is positive when it passes the point
    counter-clockwise. Two paths from the same start to the same goal that pass an
    obstacle containing ``center`` on different sides sweep angles that differ by
    ``2 pi``, so the sign tells the corridors apart whatever the start and goal.

    Args:
        points: ``(n, 2)`` path vertices (straight segments between them), ``n >= 2``.
        center: A point inside the obstacle the path goes around.

    Returns:
        +1, -1, or 0 if the swept angle is (numerically) zero or a vertex is ``center``.
    """
    p = np.asarray(points, np.float64) - np.asarray(center, np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 2:
        raise ValueError(f"points must have shape (n >= 2, 2), got {p.shape}")
    if np.any(np.all(p == 0.0, axis=1)):
        return 0
    a, b = p[:-1], p[1:]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = np.sum(a * b, axis=1)
    swept = float(np.sum(np.arctan2(cross, dot)))
    if abs(swept) < 1e-9:
        return 0
    return 1 if swept > 0 else -1


def wall_center(map_: Map) -> FloatArray:
    """A point inside the wall of a diagonal-wall map.

    The wall is the obstacle whose centroid is nearest the midpoint of the start and
    the goal box's centre; the centroid of its vertices (box corners, circle centre)
    is returned.
    """
    if not map_.obstacles:
        raise ValueError(f"map {map_.name} has no obstacle to go around")
    mid = 0.5 * (np.asarray(map_.start.mean, np.float64) + map_.goal.center)
    centers = [_obstacle_center(o) for o in map_.obstacles]
    best = int(np.argmin([np.linalg.norm(c - mid) for c in centers]))
    return centers[best]


def _obstacle_center(obs: Any) -> FloatArray:
    if hasattr(obs, "vertices"):
        return np.asarray(obs.vertices, np.float64).mean(axis=0)
    if hasattr(obs, "center"):
        return np.asarray(obs.center, np.float64)
    return 0.5 * (np.asarray(obs.min, np.float64) + np.asarray(obs.max, np.float64))


def corridor_probe(
    map_: Map, center: ArrayLike, side: int, along: float = 0.5, reach: float = 5.0
) -> tuple[FloatArray, float]:
    """The middle and width of the free gap beside the wall, on one side.

    From the point at fraction ``along`` of the start-goal chord (shifted to pass through
    ``center``), walk perpendicular to the chord -- to its right for ``side = +1`` (the
    side a counter-clockwise path passes), to its left for ``-1`` -- out of the wall and
    across the first free gap.

    Returns:
        ``(middle, width)`` of that gap (width 0 if none within ``reach``).
    """
    x0 = np.asarray(map_.start.mean, np.float64)
    x1 = map_.goal.center
    u = (x1 - x0) / np.linalg.norm(x1 - x0)
    left = np.array([-u[1], u[0]])
    c = np.asarray(center, np.float64)
    base = c + (float(np.dot(x0 + along * (x1 - x0) - c, u))) * u
    ts = np.linspace(0.0, reach, 2001)
    pts = base[None, :] - side * ts[:, None] * left[None, :]
    free = map_.checker.points_free(pts)
    idx = np.flatnonzero(free)
    if idx.size == 0:
        return base, 0.0
    first = idx[0]
    last = first
    while last + 1 < free.size and free[last + 1]:
        last += 1
    mid = 0.5 * (pts[first] + pts[last])
    return mid, float(ts[last] - ts[first])


def corridor_blocker(frame: Map, center: ArrayLike, side: int) -> dict[str, Any]:
    """A disc obstacle (schema dict) closing the corridor on ``side`` of ``frame``'s wall."""
    mid, width = corridor_probe(frame, center, side)
    if width <= 0.0:
        raise ValueError(f"no corridor on side {side:+d} of the wall of map {frame.name}")
    return {"type": "circle", "center": mid.tolist(), "radius": 0.5 * width + 0.1}


def with_obstacle(map_: Map, obstacle: dict[str, Any], suffix: str) -> Map:
    """``map_`` with one more obstacle (validated like any map)."""
    d = map_.to_dict()
    d["name"] = f"{map_.name}_{suffix}"
    d["obstacles"] = list(d["obstacles"]) + [obstacle]
    return map_from_dict(d)


def funnel_labels(map_: Map, center: ArrayLike) -> dict[int, str]:
    """Name the corridors as the paper does, for travel from ``map_``'s start to its goal.

    ``"B"`` is the corridor that widens toward the goal (out of a funnel), ``"A"`` the one
    that narrows toward it; keys are the sides of :func:`corridor_side`.
    """
    labels = {}
    for side in (1, -1):
        near = corridor_probe(map_, center, side, along=0.3)[1]
        far = corridor_probe(map_, center, side, along=0.7)[1]
        labels[side] = "B" if far > near else "A"
    return labels
