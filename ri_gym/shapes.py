"""Obstacle primitives of the map schema, and their conservative inflation.

The planner treats the robot as a point and the obstacles as grown by the robot's
radius; the physics simulates a disc among the raw obstacles. ``inflated_polygons``
returns polygons whose union *contains* the grown obstacle, so a belief that is safe
against them is safe for the disc robot (conservative by at most ``radius * (sqrt(2)-1)``
at polygon corners and ``(R + radius) * (1/cos(pi/n) - 1)`` on circles).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ri_gym.types import FloatArray

#: Number of sides of the polygon circumscribing a circle obstacle.
CIRCLE_SIDES = 32


def _vec(a: ArrayLike) -> FloatArray:
    arr = np.array(a, dtype=np.float64)
    arr.setflags(write=False)
    return arr


def _segment_rectangles(vertices: FloatArray, radius: float) -> list[FloatArray]:
    """One rectangle per polygon edge: the edge grown by ``radius`` on every side."""
    rects = []
    nxt = np.roll(vertices, -1, axis=0)
    for a, b in zip(vertices, nxt, strict=True):
        t = b - a
        t = t / np.linalg.norm(t)
        n = np.array([-t[1], t[0]])
        a2, b2 = a - radius * t, b + radius * t
        rects.append(np.array([a2 - radius * n, b2 - radius * n, b2 + radius * n, a2 + radius * n]))
    return rects


def orientation(a: FloatArray, b: FloatArray, c: FloatArray) -> float:
    """Twice the signed area of the triangle ``a, b, c`` (> 0 counter-clockwise)."""
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def signed_area2(vertices: FloatArray) -> float:
    """Twice the signed area of a polygon (shoelace; > 0 for counter-clockwise vertices)."""
    x, y = vertices[:, 0], vertices[:, 1]
    return float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _on_segment(a: FloatArray, b: FloatArray, p: FloatArray) -> bool:
    return bool(
        min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])
    )


def segments_intersect(a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray) -> bool:
    """Whether closed segments ``[a, b]`` and ``[c, d]`` share a point (touching counts)."""
    o1, o2 = orientation(a, b, c), orientation(a, b, d)
    o3, o4 = orientation(c, d, a), orientation(c, d, b)
    if ((o1 > 0 and o2 < 0) or (o1 < 0 and o2 > 0)) and (
        (o3 > 0 and o4 < 0) or (o3 < 0 and o4 > 0)
    ):
        return True
    return (
        (o1 == 0 and _on_segment(a, b, c))
        or (o2 == 0 and _on_segment(a, b, d))
        or (o3 == 0 and _on_segment(c, d, a))
        or (o4 == 0 and _on_segment(c, d, b))
    )


def ray_crossings(
    px: FloatArray, py: FloatArray, x0: FloatArray, y0: FloatArray, x1: FloatArray, y1: FloatArray
) -> np.ndarray:
    """Whether the ray from ``(px, py)`` towards ``+x`` crosses each edge (even-odd rule).

    Elementwise over broadcastable arrays: point ``(px, py)``, edge ``(x0, y0)-(x1, y1)``.
    A point is inside a polygon when an odd number of its edges are crossed.
    """
    crosses = (y0 > py) != (y1 > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
    return crosses & (px < xint)


def points_in_polygon(points: FloatArray, vertices: FloatArray) -> np.ndarray:
    """Even-odd point-in-polygon test, batched over ``points`` of shape ``(..., 2)``."""
    px, py = points[..., 0, None], points[..., 1, None]
    x0, y0 = vertices[:, 0], vertices[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    return (np.count_nonzero(ray_crossings(px, py, x0, y0, x1, y1), axis=-1) % 2) == 1


@dataclass(frozen=True, eq=False)
class Box:
    """Axis-aligned box obstacle (any dimension), ``min <= x <= max``."""

    min: FloatArray
    max: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "min", _vec(self.min))
        object.__setattr__(self, "max", _vec(self.max))

    @property
    def dim(self) -> int:
        """Dimension of the box."""
        return int(self.min.shape[0])

    def inflated_polygons(self, radius: float) -> list[FloatArray]:
        """The box grown by ``radius`` (mitred corners), as a 2-D polygon."""
        lo, hi = self.min - radius, self.max + radius
        return [np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])]

    def contains(self, points: ArrayLike) -> np.ndarray:
        """Whether each point (``(..., d)``) lies in the closed box."""
        p = np.asarray(points, dtype=np.float64)
        return np.all((p >= self.min) & (p <= self.max), axis=-1)

    def to_dict(self) -> dict[str, Any]:
        """The schema form of this obstacle."""
        return {"type": "box", "min": self.min.tolist(), "max": self.max.tolist()}


@dataclass(frozen=True, eq=False)
class Circle:
    """Disc obstacle (2-D only)."""

    center: FloatArray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec(self.center))
        object.__setattr__(self, "radius", float(self.radius))

    @property
    def dim(self) -> int:
        """Dimension (always 2)."""
        return 2

    def inflated_polygons(self, radius: float) -> list[FloatArray]:
        """The regular polygon circumscribing the disc grown by ``radius``."""
        n = CIRCLE_SIDES
        circ = (self.radius + radius) / np.cos(np.pi / n)
        ang = 2 * np.pi * np.arange(n) / n
        return [self.center + circ * np.stack([np.cos(ang), np.sin(ang)], axis=-1)]

    def contains(self, points: ArrayLike) -> np.ndarray:
        """Whether each point lies in the closed disc."""
        p = np.asarray(points, dtype=np.float64)
        return np.linalg.norm(p - self.center, axis=-1) <= self.radius

    def to_dict(self) -> dict[str, Any]:
        """The schema form of this obstacle."""
        return {"type": "circle", "center": self.center.tolist(), "radius": self.radius}


@dataclass(frozen=True, eq=False)
class Polygon:
    """Simple polygon obstacle (2-D only), vertices in order (either orientation)."""

    vertices: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", _vec(self.vertices))

    @property
    def dim(self) -> int:
        """Dimension (always 2)."""
        return 2

    def inflated_polygons(self, radius: float) -> list[FloatArray]:
        """The polygon plus, if ``radius > 0``, one grown rectangle per edge."""
        polys = [np.array(self.vertices)]
        if radius > 0:
            polys.extend(_segment_rectangles(np.array(self.vertices), radius))
        return polys

    def contains(self, points: ArrayLike) -> np.ndarray:
        """Whether each point lies inside the polygon (even-odd rule)."""
        return points_in_polygon(np.asarray(points, dtype=np.float64), self.vertices)

    def to_dict(self) -> dict[str, Any]:
        """The schema form of this obstacle."""
        return {"type": "polygon", "vertices": self.vertices.tolist()}


Obstacle = Box | Circle | Polygon
