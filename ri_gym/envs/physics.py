"""The true robot, simulated with pymunk: a disc among static obstacles and walls.

The robot is a kinematic circle body; obstacles and the map bounds are static shapes
(the bounds as thick walls outside the box). The robot's body is not added to the space:
no query ever looked at it (its shape matches no query filter), so the space holds the
map alone and Physics objects of the same map can share it. A move is split into
``substeps`` sub-steps along the Euler-Maruyama path ``x += u/K + n_j``,
``n_j ~ N(0, |u|/K W)``. Each sub-step is a swept-disc query of pymunk's space
(``cpSpaceSegmentQueryFirst`` with the robot's radius), so collisions are detected
continuously and thin walls cannot be tunnelled through; at a hit the robot stops at the
contact point. (When one point query finds no shape within the robot's radius plus the
path's length of the start, no sub-step can touch anything and the sub-step queries are
skipped: same result, one query.) A kinematic body among static shapes has no dynamics
to integrate, so the space is never stepped: the queries are the whole simulation, and
they are exact.

A map with ``robot_radius = 0`` gets a tiny body shape (pymunk needs a positive radius),
but every query uses the map's radius, so a collision is then the true *point* entering
an obstacle.

1-D maps use the same code: the line is embedded as ``y = 0`` in the plane (interval
obstacles become boxes across it) and the body's velocity has no ``y`` component, so the
body stays on the line.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pymunk

from ri_gym.envs.chipmunk import POINT_DISTANCE, SEGMENT_ALPHA, raw_space, use_cffi
from ri_gym.envs.chipmunk import ffi as _ffi
from ri_gym.envs.chipmunk import lib as _lib
from ri_gym.shapes import Box, Circle, Polygon, orientation, signed_area2
from ri_gym.types import FloatArray

__all__ = ["BrownianIncrements", "Physics", "triangulate"]

_BODY_MIN_RADIUS = 1e-3
_EMPTY = np.empty
#: Chipmunk's two queries of the hot loops (cffi), bound once.
_NEAREST: Any = _lib.cpSpacePointQueryNearest if _lib is not None else None
_FIRST: Any = _lib.cpSpaceSegmentQueryFirst if _lib is not None else None
_WALL_CATEGORY = 0b10
_ROBOT_CATEGORY = 0b01


def strictly_convex(vertices: FloatArray) -> bool:
    """Whether a simple polygon turns the same way, strictly, at every vertex.

    >>> strictly_convex(np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float))
    True
    >>> strictly_convex(np.array([[0, 0], [2, 0], [2, 2], [1, 1], [0, 2]], float))
    False
    """
    pts = [np.asarray(v, dtype=np.float64) for v in vertices]
    n = len(pts)
    if n < 3:
        return False
    turns = [orientation(pts[k - 1], pts[k], pts[(k + 1) % n]) for k in range(n)]
    return all(t > 1e-15 for t in turns) or all(t < -1e-15 for t in turns)


def triangulate(vertices: FloatArray) -> list[FloatArray]:
    """Ear-clipping triangulation of a simple polygon (either orientation).

    pymunk's ``Poly`` takes the convex hull of its vertices, so a non-convex obstacle is
    added as its triangles.

    >>> tris = triangulate(np.array([[0, 0], [2, 0], [2, 2], [1, 1], [0, 2]], float))
    >>> len(tris)
    3
    """
    pts = [np.asarray(v, dtype=np.float64) for v in vertices]
    if signed_area2(np.array(pts)) < 0:
        pts = pts[::-1]
    idx = list(range(len(pts)))
    tris: list[FloatArray] = []

    cross = orientation

    guard = 0
    while len(idx) > 3 and guard < 10 * len(pts) ** 2:
        guard += 1
        n = len(idx)
        for k in range(n):
            i0, i1, i2 = idx[k - 1], idx[k], idx[(k + 1) % n]
            a, b, c = pts[i0], pts[i1], pts[i2]
            if cross(a, b, c) <= 1e-15:
                continue  # reflex or degenerate corner
            inside = False
            for j in idx:
                if j in (i0, i1, i2):
                    continue
                p = pts[j]
                if cross(a, b, p) >= 0 and cross(b, c, p) >= 0 and cross(c, a, p) >= 0:
                    inside = True
                    break
            if not inside:
                tris.append(np.array([a, b, c]))
                idx.pop(k)
                break
        else:  # no ear found (numerically degenerate polygon): fall back to a fan
            break
    rest = [pts[i] for i in idx]
    for k in range(1, len(rest) - 1):
        tris.append(np.array([rest[0], rest[k], rest[k + 1]]))
    return tris


class BrownianIncrements:
    """The sub-step displacements of one move: ``u / substeps`` plus the Brownian noise.

    The noise of the ``substeps`` sub-steps is ``scale * (xi @ W_chol^T)``, ``xi`` the
    ``(substeps, d)`` standard normal draw and ``scale = sqrt(|u| / substeps)``. When the
    Cholesky factor of ``W`` is diagonal (every built-in map: ``W = w I``) every product with
    an off-diagonal entry is an exact zero, so the float expression ``scale * (xi_i * l_ii)``
    gives the matrix product's entries bit for bit (whatever order or fused operations
    BLAS uses); other factors take numpy's product.

    Args:
        W_chol_T: The transposed (upper triangular) Cholesky factor of ``W``, ``(d, d)``.
    """

    def __init__(self, W_chol_T: FloatArray) -> None:
        self.W_chol_T = np.asarray(W_chol_T, dtype=np.float64)
        t = self.W_chol_T
        diagonal = not np.any(t - np.diag(np.diag(t)))
        self._diag = [float(v) for v in np.diag(t)] if diagonal else None

    def steps(
        self, rows: list[list[float]], scale: float, ux: float, uy: float
    ) -> list[tuple[float, float]]:
        """The sub-steps ``(ux + n_i, uy + n_i')`` [m], ``n = scale * (xi @ W_chol^T)``.

        ``rows`` is ``xi.tolist()`` and ``(ux, uy)`` is ``u / substeps`` (1-D: ``uy = 0``,
        and every sub-step is ``(ux + n_i, 0)``): what :meth:`Physics.move_steps` takes.
        """
        diag = self._diag
        out = []  # loops, not comprehensions: cheaper for a few rows
        if diag is None:  # a full factor (2-D): numpy's product
            for n0, n1 in (scale * (np.array(rows) @ self.W_chol_T)).tolist():
                out.append((ux + n0, uy + n1))
            return out
        if len(diag) == 2:
            l0, l1 = diag
            for x0, x1 in rows:
                out.append((ux + scale * (x0 * l0), uy + scale * (x1 * l1)))
            return out
        (l0,) = diag
        for (x0,) in rows:
            out.append((ux + scale * (x0 * l0), uy))
        return out


class Physics:
    """A pymunk space holding the map's obstacles and a disc robot.

    Args:
        bounds: Map bounds ``(d, 2)`` [m], ``d`` in ``{1, 2}``.
        obstacles: The map's obstacles (:mod:`ri_gym.shapes`).
        robot_radius: The robot's radius [m] (``>= 0``).
        substeps: Pymunk steps per move.
        space: The :attr:`space` of another ``Physics`` with the same bounds and obstacles,
            to share instead of building one (it is never changed after it is built).
        backend: ``"auto"``, ``"cffi"`` or ``"public"`` (:mod:`ri_gym.envs.chipmunk`): the
            same queries through pymunk's cffi layer or its public API, same results.
    """

    def __init__(
        self,
        bounds: FloatArray,
        obstacles: Any,
        robot_radius: float,
        substeps: int = 4,
        *,
        space: pymunk.Space | None = None,
        backend: str = "auto",
    ) -> None:
        self._args = (
            np.array(bounds, dtype=np.float64),
            tuple(obstacles),
            float(robot_radius),
            int(substeps),
            backend,
        )
        self._build(space)

    # -- construction (also used when unpickling: pymunk objects are rebuilt) -------------
    @property
    def space(self) -> pymunk.Space:
        """The pymunk space of the map's static shapes (shareable, see ``space=``)."""
        return self._space

    def _build(self, space: pymunk.Space | None = None) -> None:
        bounds, obstacles, radius, substeps, backend = self._args
        cffi = use_cffi(backend)
        self.backend = "cffi" if cffi else "public"
        self.dim = int(bounds.shape[0])
        self.radius = radius
        self.substeps = substeps
        self.dt = 1.0 / substeps
        if space is None:
            space = self._build_space(bounds, obstacles)
        body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        circle = pymunk.Circle(body, max(radius, _BODY_MIN_RADIUS))
        circle.filter = pymunk.ShapeFilter(categories=_ROBOT_CATEGORY, mask=0)
        self._body = body
        self._query = pymunk.ShapeFilter(mask=_WALL_CATEGORY)
        self._info = _ffi.new("cpSegmentQueryInfo *") if cffi else None
        self._pinfo = _ffi.new("cpPointQueryInfo *") if cffi else None
        # the filter as a ready cffi struct: converting the NamedTuple costs ~0.2 us a call
        self._cquery_owner = None
        self._cquery: Any = self._query
        # two reusable vectors for the ray casts (filling a struct beats converting tuples)
        self._vec_owner: Any = None
        self._va: Any = None
        self._vb: Any = None
        self._vec_d: Any = None
        self._info_d: Any = None
        self._pinfo_d: Any = None
        if cffi:
            self._cquery_owner = _ffi.new("cpShapeFilter *", tuple(self._query))
            self._cquery = self._cquery_owner[0]
            self._vec_owner = _ffi.new("cpVect[2]")
            self._va, self._vb = self._vec_owner[0], self._vec_owner[1]
            # the same memory as doubles: writing through a memoryview is cheaper than a
            # cffi attribute (a.x, a.y, b.x, b.y at 0-3; the infos' alpha and distance)
            self._vec_d = memoryview(_ffi.buffer(self._vec_owner)).cast("d")
            self._info_d = memoryview(_ffi.buffer(self._info)).cast("d")
            self._pinfo_d = memoryview(_ffi.buffer(self._pinfo)).cast("d")
        self._bind_space(space)
        #: The true position in floats [m] (``y = 0`` in 1-D); :attr:`position` as an array.
        self.x, self.y = 0.0, 0.0

    def rebind(self, map_: Any, space: pymunk.Space) -> None:
        """Move this robot to another map whose pymunk ``space`` is built (a pooled map's).

        The same as a new ``Physics(map_.bounds, map_.obstacles, map_.robot_radius,
        substeps, space=space)``, keeping this one's query structs (a reset onto a pooled
        map does this). The robot's position is kept; the caller sets it.
        """
        _, _, radius, substeps, backend = self._args
        args = (
            np.array(map_.bounds, dtype=np.float64),
            tuple(map_.obstacles),
            float(map_.robot_radius),
            substeps,
            backend,
        )
        if args[0].shape != self._args[0].shape or args[2] != radius:
            x, y = self.x, self.y
            self._args = args
            self._build(space)
            self.x, self.y = x, y
            return
        self._args = args
        self._bind_space(space)

    def _bind_space(self, space: pymunk.Space) -> None:
        """Make ``space`` the one every query goes to (and the handles that point to it)."""
        self._space = space
        cffi = self._info is not None
        self._raw = raw_space(space) if cffi else None  # the cpSpace *, for the hot loops
        # the cffi backend's arguments of the hot loops, read in one go: (cpSpace *, radius,
        # filter, segment info, point info, cpVect a, cpVect b), then the memory of the two
        # vectors and of the two infos as memoryviews of doubles (a.x, a.y, b.x, b.y at 0-3;
        # SEGMENT_ALPHA, POINT_DISTANCE); None on the public backend
        self._handles: tuple[Any, ...] | None = None
        if cffi:
            self._handles = (
                self._raw, self.radius, self._cquery, self._info, self._pinfo, self._va, self._vb,
                self._vec_d, self._info_d, self._pinfo_d,
            )

    def _build_space(self, bounds: FloatArray, obstacles: tuple[Any, ...]) -> pymunk.Space:
        space = pymunk.Space()
        lo = np.array([bounds[0, 0], bounds[1, 0] if self.dim == 2 else -1.0])
        hi = np.array([bounds[0, 1], bounds[1, 1] if self.dim == 2 else 1.0])
        static = space.static_body
        wall_filter = pymunk.ShapeFilter(categories=_WALL_CATEGORY)
        shapes: list[pymunk.Shape] = []
        for obstacle in obstacles:
            shapes.extend(self._obstacle_shapes(static, obstacle))
        # walls: thick boxes just outside the bounds (1-D: only the two ends)
        span = float(np.max(hi - lo))
        t = 10.0 * span
        walls = [
            ((lo[0] - t, lo[1] - t), (lo[0], hi[1] + t)),
            ((hi[0], lo[1] - t), (hi[0] + t, hi[1] + t)),
        ]
        if self.dim == 2:
            walls += [((lo[0], lo[1] - t), (hi[0], lo[1])), ((lo[0], hi[1]), (hi[0], hi[1] + t))]
        for (x0, y0), (x1, y1) in walls:
            shapes.append(pymunk.Poly(static, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
        for s in shapes:
            s.filter = wall_filter
        space.add(*shapes)
        return space

    def _first_hit(self, x0: float, y0: float, x1: float, y1: float) -> float | None:
        """Fraction of the way from ``(x0, y0)`` to ``(x1, y1)`` where the disc first touches."""
        if self._info is not None:
            shape = _lib.cpSpaceSegmentQueryFirst(
                self._raw, (x0, y0), (x1, y1), self.radius, self._cquery, self._info
            )
            return None if shape == _ffi.NULL else float(self._info.alpha)
        hit = self._space.segment_query_first((x0, y0), (x1, y1), self.radius, self._query)
        return None if hit is None else float(hit.alpha)

    def _obstacle_shapes(self, static: pymunk.Body, obstacle: Any) -> list[pymunk.Shape]:
        if isinstance(obstacle, Box):
            lo, hi = obstacle.min, obstacle.max
            if self.dim == 1:
                y0, y1 = -1.0, 1.0
            else:
                y0, y1 = float(lo[1]), float(hi[1])
            x0, x1 = float(lo[0]), float(hi[0])
            return [pymunk.Poly(static, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])]
        if isinstance(obstacle, Circle):
            c = obstacle.center
            return [pymunk.Circle(static, obstacle.radius, offset=(float(c[0]), float(c[1])))]
        if isinstance(obstacle, Polygon):
            vertices = np.asarray(obstacle.vertices, dtype=np.float64)
            # one Poly for a strictly convex polygon (pymunk's Poly is the convex hull of
            # its vertices); a non-convex one is added as its triangles
            pieces = [vertices] if strictly_convex(vertices) else triangulate(vertices)
            return [
                pymunk.Poly(static, [(float(v[0]), float(v[1])) for v in piece])
                for piece in pieces
            ]
        raise TypeError(f"unsupported obstacle {type(obstacle).__name__}")

    def __getstate__(self) -> dict[str, Any]:
        return {"args": self._args, "position": self.position}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self._args = state["args"]
        self._build()
        self.set_position(state["position"])

    # -- the robot -----------------------------------------------------------------------
    def _vec(self, x: FloatArray) -> tuple[float, float]:
        return (float(x[0]), float(x[1])) if self.dim == 2 else (float(x[0]), 0.0)

    @property
    def position(self) -> FloatArray:
        """The true position ``(d,)`` [m] (a new array)."""
        if self.dim == 2:
            x = _EMPTY(2)  # faster than np.array((x, y)); every step's info has one
            x[0] = self.x
            x[1] = self.y
            return x
        return np.array((self.x,))

    @property
    def body(self) -> pymunk.Body:
        """The robot's pymunk body, moved to the true position.

        No query reads the body (the robot's shape matches no query filter), so moves
        keep the position in floats and the body is only brought up to date here.
        """
        if tuple(self._body.position) != (self.x, self.y):
            self._body.position = (self.x, self.y)
        return self._body

    def set_position(self, x: FloatArray) -> None:
        """Teleport the robot (used at reset)."""
        self.x, self.y = self._vec(x)

    def is_free(self, x: FloatArray) -> bool:
        """Whether the robot disc centred at ``x`` touches no obstacle or wall."""
        return self.clearance(x, 1.0) > 0.0

    def clearance(self, x: FloatArray, max_distance: float) -> float:
        """Distance [m] the robot disc at ``x`` can grow before touching anything.

        ``0`` when it already touches; at most ``max_distance``.
        """
        reach = max_distance + self.radius
        if self._pinfo is not None:
            shape = _lib.cpSpacePointQueryNearest(
                self._raw, self._vec(x), reach, self._cquery, self._pinfo
            )
            if shape == _ffi.NULL:
                return max_distance
            dist = float(self._pinfo.distance)
        else:
            hit = self._space.point_query_nearest(self._vec(x), reach, self._query)
            if hit is None:
                return max_distance
            dist = float(hit.distance)
        return min(max(dist - self.radius, 0.0), max_distance)

    def clearances(self, points: FloatArray, max_distance: float) -> FloatArray:
        """:meth:`clearance` of many points ``(n, d)`` (one tight loop, for grids)."""
        pts = np.asarray(points, dtype=np.float64).reshape(len(points), -1)
        if self._pinfo is None or self.dim != 2:
            return np.array([self.clearance(p, max_distance) for p in pts])
        reach, radius = max_distance + self.radius, self.radius
        raw, query, info, null = self._raw, self._cquery, self._pinfo, _ffi.NULL
        nearest = _lib.cpSpacePointQueryNearest
        out = np.full(len(pts), max_distance)
        for k, (x, y) in enumerate(pts.tolist()):
            if nearest(raw, (x, y), reach, query, info) != null:
                out[k] = min(max(info.distance - radius, 0.0), max_distance)
        return out

    def move_steps(self, steps: list[tuple[float, float]]) -> bool:
        """Move the robot along its sub-step displacements, stopping at the first contact.

        Args:
            steps: The sub-steps ``u / substeps + n_i`` [m] as ``(dx, dy)`` (``dy = 0`` in
                1-D), as :meth:`BrownianIncrements.steps` builds them.

        Returns:
            Whether the robot touched an obstacle or a wall (it then stops at the contact).
        """
        x, y = self.x, self.y
        handles = self._handles
        if handles is None:  # pymunk's public API: the readable reference
            for dx, dy in steps:
                alpha = self._first_hit(x, y, x + dx, y + dy)
                if alpha is not None:
                    self.x, self.y = x + alpha * dx, y + alpha * dy
                    return True
                x, y = x + dx, y + dy
            self.x, self.y = x, y
            return False
        raw, radius, query, info, pinfo, a, b, vec, _, _ = handles
        null = _ffi.NULL
        vec[0] = x  # a.x, a.y (through the structs' memory: cheaper than tuples)
        vec[1] = y
        # Shortcut, exact: the path stays within its length of the start, so when no
        # shape lies within radius + length (plus a margin) no sub-step can touch one.
        length = 0.0
        for dx, dy in steps:
            length += (dx * dx + dy * dy) ** 0.5
        reach = radius + 1.000001 * length + 1e-9
        if _NEAREST(raw, a, reach, query, pinfo) == null:
            for dx, dy in steps:
                x, y = x + dx, y + dy
            self.x, self.y = x, y
            return False
        first = _FIRST  # _first_hit's Chipmunk call, inlined
        for dx, dy in steps:
            vec[0] = x
            vec[1] = y
            vec[2] = x + dx  # b.x, b.y
            vec[3] = y + dy
            if first(raw, a, b, radius, query, info) != null:
                alpha = float(info.alpha)
                self.x, self.y = x + alpha * dx, y + alpha * dy
                return True
            x, y = x + dx, y + dy
        self.x, self.y = x, y
        return False

    def ray_distances(
        self, origin: FloatArray, directions: list[tuple[float, float]], max_range: float
    ) -> list[float]:
        """Distance along each unit direction until the robot disc would touch something.

        Args:
            origin: Start of the rays ``(d,)``.
            directions: Unit vectors as ``(dx, dy)`` tuples (``dy = 0`` in 1-D).
            max_range: Length of the rays [m].

        Returns:
            Distances in ``[0, max_range]`` (0 if the disc at ``origin`` already touches).
        """
        ox, oy = self._vec(origin)
        offsets = [(dx * max_range, dy * max_range) for dx, dy in directions]
        return self.cast_rays(ox, oy, offsets, max_range)

    def cast_rays(
        self, x: float, y: float, offsets: list[tuple[float, float]], length: float
    ) -> list[float]:
        """:meth:`ray_distances` from ``(x, y)`` (``y = 0`` in 1-D), given in floats.

        Ray ``k`` runs from ``(x, y)`` to ``(x + dx_k, y + dy_k)``, ``offsets[k] = (dx_k, dy_k)``,
        each ``length`` long; a ray that touches nothing gives ``length``, every ray gives 0
        when the disc at ``(x, y)`` already touches. (The observation's hot path: one point
        query, then one swept-disc segment query per ray.)
        """
        handles = self._handles
        if handles is None:  # pymunk's public API: the readable reference
            hit = self._space.point_query_nearest((x, y), 1.0 + self.radius, self._query)
            if hit is not None and hit.distance - self.radius <= 0.0:
                return [0.0] * len(offsets)  # the disc at the origin already touches
            out = []
            for dx, dy in offsets:
                alpha = self._first_hit(x, y, x + dx, y + dy)
                out.append(length if alpha is None else alpha * length)
            return out
        # the segment's ends written into two reusable cpVect structs, the hit read from the
        # info struct, through memoryviews of their memory (cheaper than cffi attributes)
        raw, radius, query, info, pinfo, a, b, vec, info_d, pinfo_d = handles
        vec[0] = x  # a.x, a.y
        vec[1] = y
        if (
            _NEAREST(raw, a, 1.0 + radius, query, pinfo)
            and pinfo_d[POINT_DISTANCE] - radius <= 0.0
        ):
            return [0.0] * len(offsets)  # the disc at the origin already touches
        first, alpha = _FIRST, SEGMENT_ALPHA
        out = []
        add = out.append
        for dx, dy in offsets:
            vec[2] = x + dx  # b.x, b.y
            vec[3] = y + dy
            add(info_d[alpha] * length if first(raw, a, b, radius, query, info) else length)
        return out
