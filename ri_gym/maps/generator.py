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


def _draw_obstacle(rng: np.random.Generator, size: FloatArray, factor: float = 1.0) -> Obstacle:
    """One random obstacle, its extent scaled with the map (1 to ~2.4 m on 10 m maps).

    ``factor`` scales the extent further (the same draws: ``1.0`` is the default map).
    """
    scale = float(size.min()) / 10.0 * factor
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


def _witness_map(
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
    walls: int = 0,
    obstacle_scale: float = 1.0,
) -> tuple[Map, tuple[Belief, ...]]:
    """The map and witness of :func:`random_obstacles_with_path`, every argument fixed."""
    sz = np.asarray(size, dtype=np.float64)
    if sz.shape != (2,) or not np.all(np.isfinite(sz)) or np.any(sz <= 0):
        raise MapError(f"size must be two positive numbers, got {size!r}")
    for count, label in ((n_obstacles, "n_obstacles"), (walls, "walls")):
        if int(count) != count or count < 0:
            raise MapError(f"{label} must be an integer >= 0, got {count!r}")
    if not np.isfinite(robot_radius) or robot_radius < 0:
        raise MapError(f"robot_radius must be a finite number >= 0, got {robot_radius!r}")
    for value, label in ((W, "W"), (start_var, "start_var"), (goal_var, "goal_var"),
                         (goal_size, "goal_size"), (obstacle_scale, "obstacle_scale")):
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
    bounds = np.array([[0.0, sz[0]], [0.0, sz[1]]])
    obstacles: list[Obstacle] = []
    if walls:
        crossings, obstacles = _walls(rng, int(walls), sz, start, goal, reach, W, start_var, chi2,
                                      robot_radius)
        waypoints = [Belief(c, P0) for c in crossings]
    else:
        waypoints = [Belief(way, P0)]
    plan = (Belief(start, P0), *waypoints, Belief(goal, 0.5 * P_max))
    xs = np.array([b.mean for b in plan])
    Ps = np.array([b.cov for b in plan])

    def witness_safe(obstacles: list[Obstacle]) -> bool:
        checker = CollisionChecker(
            bounds, obstacles, robot_radius=robot_radius, confidence=confidence
        )
        return bool(
            np.all(checker.edges_safe(xs[:-1], Ps[:-1], xs[1:], Ps[1:], Wm))
            and checker.beliefs_safe(xs[0], Ps[0])
        )

    if not witness_safe(obstacles):
        raise MapError(f"map size {sz.tolist()} is too small for a safe witness path")
    for i in range(int(n_obstacles)):
        for _ in range(MAX_DRAWS):
            candidate = _draw_obstacle(rng, sz, obstacle_scale)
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


#: Arguments of :func:`random_obstacles` whose ranges are drawn log-uniformly (scales).
LOG_UNIFORM = frozenset(("W", "start_var", "goal_var"))
#: Arguments whose ranges are drawn as integers (both ends included).
INTEGER = frozenset(("n_obstacles", "walls"))
#: The thinnest wall :func:`random_obstacles` builds, over the map's longest side: 1.5
#: cells of the envs' default cost-to-go grid (48 cells; ``geodesic_resolution``), whose
#: diagonal steps can cut through a thinner wall (the route would lead into it).
MIN_WALL = 1.5 / 48
#: Draws of a task's arguments before giving up (a draw fails when its map cannot be built).
TASK_TRIES = 50


def _is_range(value: Any) -> bool:
    return isinstance(value, (list, tuple)) and len(value) == 2 and all(
        isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
        for v in value
    )


def _draw_arguments(rng: np.random.Generator, ranges: Mapping[str, Any]) -> dict[str, Any]:
    """One draw of every ranged argument (in sorted order of the names)."""
    out: dict[str, Any] = {}
    for name in sorted(ranges):
        if name == "size":
            out[name] = tuple(_uniform(rng, v) if _is_range(v) else float(v)
                              for v in ranges[name])
            continue
        lo, hi = (float(v) for v in ranges[name])
        if lo == hi:
            out[name] = int(lo) if name in INTEGER else lo
        elif name in INTEGER:
            out[name] = int(rng.integers(int(lo), int(hi) + 1))
        elif name in LOG_UNIFORM:
            out[name] = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
        else:
            out[name] = float(rng.uniform(lo, hi))
    return out


def _uniform(rng: np.random.Generator, bounds: Any) -> float:
    lo, hi = float(bounds[0]), float(bounds[1])
    return lo if lo == hi else float(rng.uniform(lo, hi))


def _ranges(kwargs: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split keyword arguments into fixed ones and ``[lo, hi]`` ranges (checked)."""
    fixed, ranges = {}, {}
    for name, value in kwargs.items():
        if name == "size" and any(_is_range(v) for v in value):
            if any(_is_range(v) and not float(v[0]) <= float(v[1]) for v in value):
                raise MapError(f"size: a range must be [lo, hi] with lo <= hi, got {value!r}")
            ranges[name] = value
        elif name != "size" and _is_range(value):
            lo, hi = (float(v) for v in value)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
                raise MapError(f"{name}: a range must be [lo, hi] with lo <= hi, got {value!r}")
            if name in LOG_UNIFORM and lo <= 0:
                raise MapError(f"{name}: a range of a scale must be > 0, got {value!r}")
            ranges[name] = value
        else:
            fixed[name] = value
    return fixed, ranges


def random_obstacles_with_path(
    seed: int, n_obstacles: Any = 6, size: Any = (10.0, 10.0), **kwargs: Any
) -> tuple[Map, tuple[Belief, ...]]:
    """A random feasible 2-D map and its witness plan (three beliefs, two edges; more with walls).

    Args:
        seed: Seed of the ``np.random.default_rng`` that draws everything.
        n_obstacles: Number of obstacles (``>= 0``).
        size: Map extent ``(width, height)`` [m]; the map is ``[0, w] x [0, h]``.
        **kwargs: ``W`` (isotropic noise ``W * I`` [m^2/m], 1e-3), ``start_var``
            (``P0 = start_var * I`` [m^2], 1e-3), ``goal_size`` (side of the square goal
            box [m], 1.0), ``goal_var`` (``P_max = goal_var * I`` [m^2], 4e-3),
            ``confidence`` (chi^2 level, 0.9), ``robot_radius`` ([m], 0), ``walls`` (walls
            across the map between start and goal, each with one narrow gap the witness
            passes straight through; consecutive gaps in opposite halves of the map, so
            with two the route bends; fewer when there is no room; 0) and
            ``obstacle_scale`` (factor on the obstacles' extent, 1.0).

    Any argument but ``seed`` and ``confidence`` may instead be a range ``[lo, hi]``
    (``size``: per axis), drawn for each seed from ``np.random.default_rng((seed, 1))``:
    log-uniformly for the scales ``W``, ``start_var`` and ``goal_var``, as an integer
    (both ends included) for ``n_obstacles`` and ``walls``, uniformly otherwise. When a
    draw gives a map that cannot be built (too small or too crowded), the arguments are
    drawn again, up to :data:`TASK_TRIES` times.

    Returns:
        ``(map, plan)``: ``plan`` is the witness ``(x0, P0), (waypoint, P0),
        (goal centre, P_max / 2)``, every edge of which is safe; with walls, the
        waypoint is replaced by two per wall, in front of and behind its gap (both
        ``P0``).

    Raises:
        MapError: On bad arguments or ranges, or if the map is too small or too crowded
            to place ``n_obstacles`` obstacles off the witness path (with ranges: in
            every draw).

    >>> kw = dict(n_obstacles=[2, 8], W=[1e-4, 1e-2], walls=[1, 2], robot_radius=[0.0, 0.15],
    ...           size=([6.0, 16.0], [6.0, 16.0]))
    >>> m, plan = random_obstacles_with_path(7, **kw)
    >>> m.fingerprint() == random_obstacles(7, **kw).fingerprint(), len(plan) >= 4
    (True, True)
    """
    fixed, ranges = _ranges({"n_obstacles": n_obstacles, "size": size, **kwargs})
    if not ranges:
        return _witness_map(seed, **fixed)
    rng = np.random.default_rng((int(seed), 1))
    error: MapError | None = None
    for _ in range(TASK_TRIES):
        try:
            return _witness_map(seed, **{**fixed, **_draw_arguments(rng, ranges)})
        except MapError as exc:
            error = exc
    raise MapError(f"seed {seed}: no map in {TASK_TRIES} draws of the ranges ({error})")


def random_obstacles(
    seed: int, n_obstacles: Any = 6, size: Any = (10.0, 10.0), **kwargs: Any
) -> Map:
    """A seeded random 2-D map with a guaranteed feasible start and goal.

    Same arguments as :func:`random_obstacles_with_path`, which also returns the
    witness plan that proves feasibility; see the module docstring for the guarantee.
    """
    return random_obstacles_with_path(seed, n_obstacles, size, **kwargs)[0]


def _walls(
    rng: np.random.Generator,
    walls: int,
    size: FloatArray,
    start: FloatArray,
    goal: FloatArray,
    reach: float,
    W: float,
    start_var: float,
    chi2: float,
    robot_radius: float,
) -> tuple[list[FloatArray], list[Obstacle]]:
    """Walls across the map between ``start`` and ``goal``, with the witness through them.

    Wall ``k`` stands at ``x = c_k`` (evenly spaced between start and goal, jittered),
    10-40 cm thick but never thinner than :data:`MIN_WALL` of the map's longest side,
    from the bottom wall to the top one but for a gap around ``y = g_k``; consecutive
    gaps lie in opposite halves of the map. The witness enters a gap at ``(c_k - t, g_k)``
    and leaves at ``(c_k + t, g_k)``, sensing back to ``P0`` at both, with ``t`` the
    wall's half thickness plus ``reach`` (the chi^2 radius after crossing the whole map,
    plus the radius): the ellipse arriving at the gap never touches the wall's face. The
    gap's half width is the ellipse's chi^2 radius through it plus the radius plus
    5-30 cm: a narrow passage.

    Returns:
        The crossing points in order and the walls' boxes.
    """
    lo_x, hi_x = sorted((float(start[0]), float(goal[0])))
    half_thick = max(float(rng.uniform(0.05, 0.2)), 0.5 * MIN_WALL * float(size.max()))
    t = half_thick + reach
    while walls and (hi_x - lo_x) / (walls + 1) < 2.0 * t + 0.2:
        walls -= 1  # no room between start and goal for this many
    crossings: list[FloatArray] = []
    boxes: list[Obstacle] = []
    h = float(size[1])
    upper = bool(rng.random() < 0.5)
    spacing = (hi_x - lo_x) / (walls + 1)
    for k in range(walls):
        c = lo_x + spacing * (k + 1) + float(rng.uniform(-0.1, 0.1)) * (spacing - 2.0 * t)
        through = float(np.sqrt(chi2 * (start_var + W * 2.0 * t)))
        gap = round(through + robot_radius + float(rng.uniform(0.05, 0.3)), 3)
        edge = gap + 0.05
        lo_y, hi_y = (0.5 * h, h - edge) if upper else (edge, 0.5 * h)
        g = round(float(rng.uniform(lo_y, max(lo_y, hi_y))), 3)
        c = round(c, 3)
        boxes.append(Box(np.array([c - half_thick, 0.0]), np.array([c + half_thick, g - gap])))
        boxes.append(Box(np.array([c - half_thick, g + gap]), np.array([c + half_thick, h])))
        crossings += [np.array([c - t, g]), np.array([c + t, g])]
        upper = not upper
    if start[0] > goal[0]:  # the witness runs from the start
        crossings.reverse()
    return crossings, boxes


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
        map_kwargs: Keyword arguments of :func:`random_obstacles` (for a ``size`` of
            the maps, which ``**kwargs`` cannot pass).
        **kwargs: More keyword arguments of :func:`random_obstacles`.

    Raises:
        ValueError: On a bad ``size`` or ``start``.
    """

    def __init__(
        self,
        size: int | None = DEFAULT_POOL_SIZE,
        start: int = 0,
        map_kwargs: Mapping[str, Any] | None = None,
        **kwargs: Any,
    ) -> None:
        if size is not None and (
            isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 2
        ):
            raise ValueError(f"pool must be an integer >= 2 or None, got {size!r}")
        if isinstance(start, bool) or not isinstance(start, (int, np.integer)) or start < 0:
            raise ValueError(f"pool_start must be an integer >= 0, got {start!r}")
        self.size = None if size is None else int(size)
        self.start = int(start)
        self.kwargs = {**(map_kwargs or {}), **kwargs}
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
        return cls(size, start, kwargs)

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
