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

:class:`MapPool` is the seeded pool of such maps that ``RandomObstacles-v0`` draws from:
each map is built the first time it is drawn and then kept (with whatever the env derives
from it, such as its cost-to-go field) for every later draw in the process.

>>> pool = MapPool(size=16)
>>> pool.map(pool.seed(3)).fingerprint() == m.fingerprint()  # seed = start + index
True
"""

from __future__ import annotations

import atexit
from collections import OrderedDict
from collections.abc import Mapping
from typing import Any

import numpy as np

from ri_gym.geometry import CollisionChecker, chi2_threshold
from ri_gym.maps.core import GoalRegion, Map, MapError
from ri_gym.shapes import Box, Circle, Obstacle, Polygon
from ri_gym.types import Belief, FloatArray

__all__ = ["DEFAULT_POOL_SIZE", "MapPool", "random_obstacles", "random_obstacles_with_path"]

#: Redraws allowed per obstacle before giving up (only tiny or crowded maps hit it).
MAX_DRAWS = 500
#: Maps in ``RandomObstacles-v0``'s pool unless ``random_map={"pool": ...}`` says otherwise.
DEFAULT_POOL_SIZE = 512
#: Most pool entries (maps with their derived data) kept per process, least recent dropped.
POOL_CACHE_SIZE = 4096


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


class _PoolEntry:
    """One built map of a pool and the data envs derive from it (filled in lazily)."""

    __slots__ = ("derived", "map")

    def __init__(self, map_: Map) -> None:
        self.map = map_
        self.derived: dict[Any, Any] = {}


#: The process-wide cache of pool entries, keyed by (generator arguments, seed).
_POOL_CACHE: OrderedDict[tuple[str, int], _PoolEntry] = OrderedDict()
_AT_EXIT: list[bool] = []  # non-empty once the cache is emptied at exit


class MapPool:
    """A seeded pool of :func:`random_obstacles` maps, built lazily and cached per process.

    Map ``i`` of the pool is ``random_obstacles(start + i, **kwargs)``: the same map for
    the same seed in every process and every run. A map is generated the first time it
    is drawn; the entry (the map, and what envs derive from it through :meth:`derived`,
    e.g. the cost-to-go field) is then shared by every pool with the same arguments in
    the process, so that later draws only look it up. ``size=None`` is an unbounded
    pool: every draw is a fresh seed in ``[0, 2^31 - 1)`` and nothing is cached.

    Args:
        size: Number of maps (``>= 2``), or ``None`` for a fresh map per draw.
        start: Seed of map 0 (``>= 0``): pools with disjoint seed ranges share no map
            (e.g. train on ``start=0``, evaluate on ``start=10**6``).
        **kwargs: Keyword arguments of :func:`random_obstacles`.

    Raises:
        ValueError: On a bad ``size`` or ``start``.
    """

    def __init__(self, size: int | None = DEFAULT_POOL_SIZE, start: int = 0, **kwargs: Any) -> None:
        if size is not None and (
            isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 2
        ):
            raise ValueError(f"pool must be an integer >= 2 or None, got {size!r}")
        if isinstance(start, bool) or not isinstance(start, (int, np.integer)) or start < 0:
            raise ValueError(f"pool_start must be an integer >= 0, got {start!r}")
        self.size = None if size is None else int(size)
        self.start = int(start)
        self.kwargs = dict(kwargs)
        self._key = repr(sorted(self.kwargs.items()))

    @classmethod
    def from_random_map(cls, random_map: Mapping[str, Any]) -> MapPool:
        """The pool of an env's ``random_map`` dict.

        ``pool`` and ``pool_start`` are the pool's ``size`` and ``start``; the other keys
        are :func:`random_obstacles`'s.
        """
        kwargs = dict(random_map)
        size = kwargs.pop("pool", DEFAULT_POOL_SIZE)
        start = kwargs.pop("pool_start", 0)
        return cls(size, start, **kwargs)

    def seed(self, index: int) -> int:
        """The :func:`random_obstacles` seed of map ``index`` of the pool."""
        return self.start + int(index)

    def draw(self, rng: np.random.Generator, avoid: int | None = None) -> int:
        """The seed of a map drawn uniformly from the pool with ``rng``.

        Args:
            rng: The generator (one draw from it).
            avoid: A seed not to draw again (the current map, so that every reset shows
                a new one); ``None`` draws from the whole pool.
        """
        if self.size is None:
            return int(rng.integers(2**31 - 1))
        if avoid is None or not 0 <= avoid - self.start < self.size:
            return self.seed(int(rng.integers(self.size)))
        index = int(rng.integers(self.size - 1))
        return self.seed(index + (index >= avoid - self.start))

    def map(self, seed: int) -> Map:
        """The map of ``seed`` (built on first use, then cached)."""
        if self.size is None:
            return random_obstacles(seed, **self.kwargs)
        return self._entry(seed).map

    def derived(self, seed: int) -> dict[Any, Any] | None:
        """A dict cached with the map of ``seed``, for data derived from the map.

        ``None`` for an unbounded pool, which caches nothing. Only immutable data belongs
        there: every env drawing that map shares it.
        """
        if self.size is None:
            return None
        return self._entry(seed).derived

    @staticmethod
    def cache_size() -> int:
        """Number of maps built and kept in this process (all pools together)."""
        return len(_POOL_CACHE)

    @staticmethod
    def clear_cache() -> None:
        """Forget every built map (later draws build them again; for benchmarks and tests)."""
        _POOL_CACHE.clear()

    def _entry(self, seed: int) -> _PoolEntry:
        key = (self._key, int(seed))
        entry = _POOL_CACHE.get(key)
        if entry is None:
            if not _AT_EXIT:  # free the pymunk spaces before shutdown tears pymunk down
                atexit.register(_POOL_CACHE.clear)
                _AT_EXIT.append(True)
            entry = _PoolEntry(random_obstacles(int(seed), **self.kwargs))
            _POOL_CACHE[key] = entry
            while len(_POOL_CACHE) > POOL_CACHE_SIZE:
                _POOL_CACHE.popitem(last=False)
        else:
            _POOL_CACHE.move_to_end(key)
        return entry
