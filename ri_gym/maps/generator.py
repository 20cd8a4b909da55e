"""Seeded random maps that are feasible by construction.

:func:`random_obstacles` draws a start near one side wall, a goal box near the
opposite one, and a *witness plan* of two move-and-sense edges through a random
waypoint in the middle third of the map::

    (x0, P0)  ->  (waypoint, P0)  ->  (goal centre, P_goal)

(sense back to ``P0`` at the waypoint; sense down to ``P_goal = P_max / 2`` in the
goal). Obstacles -- a seeded mix of boxes, circles and star-shaped polygons -- are
drawn one by one and redrawn while they make either witness edge unsafe under
:meth:`ri_gym.geometry.CollisionChecker.edges_safe`, the same chi^2 sweep check the
planner uses. **Guarantee:** the returned map validates, and its witness plan (see
:func:`random_obstacles_with_path`) is chi^2-safe edge by edge and ends in the goal
region, so a feasible plan always exists. Because the waypoint is random, obstacles
may sit on the straight line from start to goal.

>>> m = random_obstacles(3)
>>> m.dim, len(m.obstacles)
(2, 6)
>>> random_obstacles(3).fingerprint() == m.fingerprint()
True
"""

from __future__ import annotations

import numpy as np

from ri_gym.geometry import CollisionChecker, chi2_threshold
from ri_gym.maps.core import GoalRegion, Map, MapError
from ri_gym.shapes import Box, Circle, Obstacle, Polygon
from ri_gym.types import Belief, FloatArray

__all__ = ["random_obstacles", "random_obstacles_with_path"]

#: Redraws allowed per obstacle before giving up (only tiny or crowded maps hit it).
MAX_DRAWS = 500


def _draw_obstacle(rng: np.random.Generator, size: FloatArray) -> Obstacle:
    """One random obstacle, its extent scaled with the map (1 to ~2.4 m on 10 m maps)."""
    scale = float(size.min()) / 10.0
    center = np.round(rng.uniform([0.0, 0.0], size), 3)
    kind = rng.integers(3)
    if kind == 0:
        half = np.round(rng.uniform(0.25, 1.2, size=2) * scale, 3)
        return Box(center - half, center + half)
    if kind == 1:
        return Circle(center, round(float(rng.uniform(0.3, 1.0) * scale), 3))
    n = int(rng.integers(3, 8))
    gaps = rng.uniform(0.7, 1.3, size=n)  # every angular gap < pi: a simple star polygon
    angles = rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.cumsum(gaps) / gaps.sum()
    radii = rng.uniform(0.5, 1.0, size=n) * rng.uniform(0.5, 1.2) * scale
    offsets = radii[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return Polygon(np.round(center + offsets, 3))


def random_obstacles_with_path(
    seed: int,
    n_obstacles: int = 6,
    size: tuple[float, float] = (10.0, 10.0),
    *,
    W: float = 1e-3,
    start_var: float = 1e-3,
    goal_size: float = 1.0,
    goal_var: float = 4e-3,
    confidence: float = 0.9,
    robot_radius: float = 0.0,
) -> tuple[Map, tuple[Belief, ...]]:
    """A random feasible 2-D map and its witness plan (three beliefs, two edges).

    Args:
        seed: Seed of the ``np.random.default_rng`` that draws everything.
        n_obstacles: Number of obstacles (``>= 0``).
        size: Map extent ``(width, height)`` [m]; the map is ``[0, w] x [0, h]``.
        W: Isotropic process-noise intensity, ``W = W * I`` [m^2/m].
        start_var: Start covariance ``P0 = start_var * I`` [m^2].
        goal_size: Side of the square goal box [m].
        goal_var: Goal bound ``P_max = goal_var * I`` [m^2].
        confidence: Chi^2 level of the safety ellipse.
        robot_radius: Robot radius [m] (obstacles grow by it).

    Returns:
        ``(map, plan)``: ``plan`` is the witness ``(x0, P0), (waypoint, P0),
        (goal centre, P_max / 2)``, every edge of which is safe.

    Raises:
        MapError: On bad arguments, or if the map is too small or too crowded to
            place ``n_obstacles`` obstacles off the witness path.
    """
    sz = np.asarray(size, dtype=np.float64)
    if sz.shape != (2,) or not np.all(np.isfinite(sz)) or np.any(sz <= 0):
        raise MapError(f"size must be two positive numbers, got {size!r}")
    if int(n_obstacles) != n_obstacles or n_obstacles < 0:
        raise MapError(f"n_obstacles must be an integer >= 0, got {n_obstacles!r}")
    for value, label in ((W, "W"), (start_var, "start_var"), (goal_var, "goal_var"),
                         (goal_size, "goal_size")):
        if not np.isfinite(value) or value <= 0:
            raise MapError(f"{label} must be a finite number > 0, got {value!r}")
    rng = np.random.default_rng(seed)
    chi2 = chi2_threshold(confidence, 2)
    Wm, P0 = W * np.eye(2), start_var * np.eye(2)
    P_max = goal_var * np.eye(2)
    # wall margin: the chi^2 radius after crossing the whole map without sensing
    reach = float(np.sqrt(chi2 * (start_var + W * np.hypot(*sz)))) + robot_radius + 0.05
    margin = max(reach, 0.5 * goal_size + 0.05)
    lo_x, hi_x = margin, 0.2 * sz[0]
    if hi_x <= lo_x or sz[1] <= 2 * margin:
        raise MapError(f"map size {sz.tolist()} is too small for the start/goal margins")
    start = np.array([rng.uniform(lo_x, hi_x), rng.uniform(margin, sz[1] - margin)])
    goal = np.array([sz[0] - rng.uniform(lo_x, hi_x), rng.uniform(margin, sz[1] - margin)])
    if rng.random() < 0.5:  # goal on the left half the time
        start[0], goal[0] = sz[0] - start[0], sz[0] - goal[0]
    way = np.array([rng.uniform(0.35, 0.65) * sz[0], rng.uniform(margin, sz[1] - margin)])
    start, goal, way = np.round(start, 3), np.round(goal, 3), np.round(way, 3)
    plan = (Belief(start, P0), Belief(way, P0), Belief(goal, 0.5 * P_max))
    xs = np.array([b.mean for b in plan])
    Ps = np.array([b.cov for b in plan])
    bounds = np.array([[0.0, sz[0]], [0.0, sz[1]]])

    def witness_safe(obstacles: list[Obstacle]) -> bool:
        checker = CollisionChecker(
            bounds, obstacles, robot_radius=robot_radius, confidence=confidence
        )
        return bool(
            np.all(checker.edges_safe(xs[:-1], Ps[:-1], xs[1:], Ps[1:], Wm))
            and checker.beliefs_safe(xs[0], Ps[0])
        )

    if not witness_safe([]):
        raise MapError(f"map size {sz.tolist()} is too small for a safe witness path")
    obstacles: list[Obstacle] = []
    for i in range(int(n_obstacles)):
        for _ in range(MAX_DRAWS):
            candidate = _draw_obstacle(rng, sz)
            if witness_safe([candidate]):
                obstacles.append(candidate)
                break
        else:
            raise MapError(
                f"could not place obstacle {i} off the witness path in {MAX_DRAWS} draws "
                "(map too small or too crowded)"
            )
    half = 0.5 * goal_size
    m = Map(
        name=f"random_obstacles_{seed}",
        bounds=bounds,
        obstacles=tuple(obstacles),
        start=Belief(start, P0),
        goal=GoalRegion(goal - half, goal + half, P_max),
        W=Wm,
        confidence=confidence,
        robot_radius=robot_radius,
    )
    if not witness_safe(obstacles):  # pragma: no cover - edges_safe is per obstacle
        raise MapError(f"seed {seed}: witness path blocked by the union of obstacles")
    return m, plan


def random_obstacles(
    seed: int,
    n_obstacles: int = 6,
    size: tuple[float, float] = (10.0, 10.0),
    *,
    W: float = 1e-3,
    start_var: float = 1e-3,
    goal_size: float = 1.0,
    goal_var: float = 4e-3,
    confidence: float = 0.9,
    robot_radius: float = 0.0,
) -> Map:
    """A seeded random 2-D map with a guaranteed feasible start and goal.

    Same arguments as :func:`random_obstacles_with_path`, which also returns the
    witness plan that proves feasibility; see the module docstring for the guarantee.
    """
    m, _ = random_obstacles_with_path(
        seed,
        n_obstacles,
        size,
        W=W,
        start_var=start_var,
        goal_size=goal_size,
        goal_var=goal_var,
        confidence=confidence,
        robot_radius=robot_radius,
    )
    return m
