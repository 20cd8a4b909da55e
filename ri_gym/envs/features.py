"""Observation features of the env, and the geodesic cost-to-go on the known map.

Everything here is computed from the belief and the *known* map (the map is given to the
agent; this is not sensing). The layout of the observation vector is documented in the
env docstring and listed by :meth:`ObservationBuilder.names`.
"""

from __future__ import annotations

import math
from array import array
from functools import lru_cache
from typing import Any

import numpy as np
from gymnasium import spaces
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ri_gym.envs.belief import belief_floats
from ri_gym.types import FloatArray

__all__ = [
    "CLEARANCE_MAX",
    "LOG_SCALE",
    "RAY_CHI_MAX",
    "RAY_STEPS_MAX",
    "GeodesicField",
    "ObservationBuilder",
    "heading_cost_names",
    "heading_costs",
]

#: Log-covariance features are ``log(eig) / LOG_SCALE``, clipped to ``[-1, 1]``.
LOG_SCALE = 8.0
#: Mahalanobis clearance (units of the chi^2 radius) is clipped to ``[0, CLEARANCE_MAX]``.
CLEARANCE_MAX = 4.0
#: Ray distances in units of the chi^2 radius along the ray are clipped to ``[0, RAY_CHI_MAX]``.
RAY_CHI_MAX = 4.0
#: Ray distances in step lengths (``obs_ray_steps``) are clipped to ``[0, RAY_STEPS_MAX]``.
RAY_STEPS_MAX = 2.0
#: Geodesic cost-to-go over the map diagonal is clipped to ``[0, COST_TO_GO_MAX]``.
COST_TO_GO_MAX = 4.0
_SQRT2 = math.sqrt(2.0)
_hypot, _log, _sqrt = math.hypot, math.log, math.sqrt


def _clip1(x: float) -> float:
    """``x`` clipped to ``[-1, 1]`` (NaN stays NaN, as in ``np.clip``)."""
    return 1.0 if x > 1.0 else (-1.0 if x < -1.0 else x)


def _ray_steps(lengths: list[float], inv_steps: float) -> list[float]:
    """The ``ray_step_k`` entries: ray lengths [m] times ``inv_steps``, clipped at 1."""
    return [x if x <= 1.0 else 1.0 for x in (v * inv_steps for v in lengths)]


def _layout_names(dim: int, n_rays: int, cost_to_go: bool, ray_steps: bool = False) -> list[str]:
    """Name of each entry of the observation vector, in order."""
    ax = ["x", "y"][:dim]
    out = [f"mean_{a}" for a in ax]
    out += ["log_cov_x"] if dim == 1 else ["log_cov_xx", "log_cov_yy", "log_cov_xy"]
    out += [f"goal_d{a}" for a in ax] + [f"goal_half_{a}" for a in ax]
    out += ["clearance"]
    out += [f"ray_chi_{k}" for k in range(n_rays)]
    out += [f"ray_m_{k}" for k in range(n_rays)]
    if ray_steps:
        out += [f"ray_step_{k}" for k in range(n_rays)]
    if cost_to_go:
        out += ["cost_to_go"] + [f"route_{a}" for a in ax]
    return out


@lru_cache(maxsize=64)
def _layout_bounds(
    dim: int, n_rays: int, cost_to_go: bool, ray_steps: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` of the observation Box, float32, read-only (shared by builders)."""
    lows = [
        0.0 if name.startswith(("goal_half", "clearance", "ray_", "cost_to_go")) else -1.0
        for name in _layout_names(dim, n_rays, cost_to_go, ray_steps)
    ]
    low = np.array(lows, dtype=np.float32)
    high = np.ones(len(lows), dtype=np.float32)
    low.flags.writeable = high.flags.writeable = False
    return low, high


class GeodesicField:
    """Shortest-path distance to the goal box on a grid of the known map.

    Cells are free when the robot disc at their centre touches nothing (clearance
    ``c > 0``, from the physics' point queries). Each grid edge costs its length
    times ``1 + beta * max(0, 1 - c / c_ref)`` (``c`` the Euclidean clearance of its end
    cells), so routes keep away from walls where the map allows it. Goal cells (centres
    in the goal box) are the sources of a Dijkstra search.

    Args:
        bounds: Map bounds ``(d, 2)`` [m].
        clearance: Callable giving the clearance [m] of the robot at points ``(n, d)``.
        goal_min: Lower corner of the goal box ``(d,)``.
        goal_max: Upper corner of the goal box ``(d,)``.
        resolution: Cells along the longest side.
        clearance_ref: ``c_ref`` above [m].
        beta: Clearance weight.
        seeds: ``(points (m, d), offsets (m,))``: the search starts from the free cell
            nearest each point at its offset (``>= 0``) instead of from the goal box's
            cells at 0, so the value is ``min_j (offset_j + distance to point j)``: the
            cost-to-go of "reach the route through the points, then follow it" when
            the offsets are the route's remaining cost. :attr:`seed_index` then gives,
            per grid point, the index of the point its shortest route ends at.
    """

    def __init__(
        self,
        bounds: FloatArray,
        clearance: Any,
        goal_min: FloatArray,
        goal_max: FloatArray,
        resolution: int = 64,
        clearance_ref: float = 0.0,
        beta: float = 3.0,
        seeds: tuple[Any, Any] | None = None,
    ) -> None:
        b = np.asarray(bounds, dtype=np.float64)
        dim = b.shape[0]
        self.dim = dim
        ext = b[:, 1] - b[:, 0]
        ext = np.where(ext > 0, ext, 1e-9)
        n_long = int(resolution) * (4 if dim == 1 else 1)
        h = float(ext.max()) / n_long
        shape = tuple(max(2, int(math.ceil(e / h)) + 1) for e in ext)
        self.shape = shape
        self.lo = b[:, 0].copy()
        self.h = np.array([e / (n - 1) for e, n in zip(ext, shape, strict=True)])
        axes = [self.lo[i] + self.h[i] * np.arange(shape[i]) for i in range(dim)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
        self.centers = grid
        clear = np.asarray(clearance(grid), dtype=np.float64)
        free = clear > 0
        if clearance_ref > 0:
            weight = 1.0 + beta * np.maximum(0.0, 1.0 - clear / clearance_ref)
        else:
            weight = np.ones(len(grid))
        #: The largest weight of a metre: the value changes by at most this per metre.
        self.max_weight = 1.0 + beta if clearance_ref > 0 else 1.0
        index = np.arange(len(grid)).reshape(shape)
        offsets = (
            [(1,), (-1,)]
            if dim == 1
            else [(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if (di, dj) != (0, 0)]
        )
        rows, cols, vals = [], [], []
        for off in offsets:
            src = index
            dst = np.roll(index, shift=tuple(-o for o in off), axis=tuple(range(dim)))
            valid = np.ones(shape, dtype=bool)
            for ax, o in enumerate(off):
                sl = [slice(None)] * dim
                sl[ax] = slice(-1, None) if o > 0 else slice(0, 1)
                if o != 0:
                    valid[tuple(sl)] = False
            s, t = src[valid], dst[valid]
            ok = free[s] & free[t]
            s, t = s[ok], t[ok]
            length = float(np.sqrt(sum((o * self.h[ax]) ** 2 for ax, o in enumerate(off))))
            rows.append(s)
            cols.append(t)
            vals.append(length * 0.5 * (weight[s] + weight[t]))
        n = len(grid)
        graph = coo_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
        ).tocsr()
        self.seed_index: np.ndarray | None = None
        if seeds is not None:
            dist, pred = self._seeded_search(graph, grid, free, seeds)
        else:
            gmin, gmax = np.asarray(goal_min), np.asarray(goal_max)
            in_goal = np.all((grid >= gmin) & (grid <= gmax), axis=-1) & free
            sources = np.flatnonzero(in_goal)
            if sources.size == 0:  # goal box under a cell: the nearest free cell to its centre
                centre = 0.5 * (gmin + gmax)
                d2 = np.sum((grid - centre) ** 2, axis=-1) + np.where(free, 0.0, np.inf)
                sources = np.array([int(np.argmin(d2))])
            dist, pred, _ = dijkstra(graph, indices=sources, min_only=True,
                                     return_predecessors=True)
        self.free = free
        self.reachable = np.isfinite(dist)
        diag = float(np.linalg.norm(ext))
        self.unreachable_value = float(np.max(dist[self.reachable], initial=0.0)) + diag
        self.values = np.where(self.reachable, dist, self.unreachable_value)
        # route direction: towards the cell three hops down the shortest-path tree
        ahead = np.arange(n)
        for _ in range(3):
            nxt = pred[ahead]
            ahead = np.where((nxt >= 0) & (nxt < n), nxt, ahead)  # n: a seeded search's root
        vec = grid[ahead] - grid
        norm = np.linalg.norm(vec, axis=-1, keepdims=True)
        self.directions = np.where(norm > 0, vec / np.where(norm > 0, norm, 1.0), 0.0)
        # float tables for the scalar lookups, stored flat without one Python object per
        # entry (fields are cached per map, and millions of floats would burden the GC)
        self._values = array("d", self.values.tobytes())
        self.values = np.frombuffer(self._values, dtype=np.float64)  # the same memory
        self._free = free.tobytes()  # one byte per grid point, 0 or 1
        self._lo = self.lo.tolist()
        self._h = self.h.tolist()
        # per grid point: its value where free, NaN where not (the corners of value_direction)
        self._vfree = array("d", np.where(free, self.values, np.nan).tobytes())
        # route directions, flat: (dx, dy) of grid point k at [dim k, dim k + dim)
        self._dirs_flat = array("d", np.ascontiguousarray(self.directions).tobytes())
        # per cell (i, j < n - 1), flat at i * ny + j: 1 where its four corners are free
        if dim == 2:
            both = free.reshape(shape)
            quad = np.zeros(shape, dtype=bool)
            quad[:-1, :-1] = both[:-1, :-1] & both[:-1, 1:] & both[1:, :-1] & both[1:, 1:]
            self._quad_free = quad.tobytes()
            # value_direction_xy's constants, in one tuple
            self._xy = (*self._lo, *self._h, shape[0] - 1, shape[1] - 1, shape[1])
        self.directions = np.frombuffer(self._dirs_flat, dtype=np.float64).reshape(n, dim)

    def _seeded_search(self, graph: Any, grid: FloatArray, free: np.ndarray,
                       seeds: tuple[Any, Any]) -> tuple[np.ndarray, np.ndarray]:
        """Dijkstra from a root joined to each seed's cell by an edge of its offset.

        Returns the distances and predecessors of the grid points (a point whose route
        starts at the root has predecessor ``n``, the root); sets :attr:`seed_index`.
        """
        points = np.asarray(seeds[0], dtype=np.float64).reshape(-1, self.dim)
        offsets = np.asarray(seeds[1], dtype=np.float64).reshape(-1)
        if len(points) == 0 or len(points) != len(offsets):
            raise ValueError("seeds need one offset per point, and at least one point")
        if not np.all(np.isfinite(offsets) & (offsets >= 0)):
            raise ValueError("seed offsets must be finite and >= 0")
        n = len(grid)
        free_idx = np.flatnonzero(free)
        if free_idx.size == 0:
            raise ValueError("the grid has no free cell to seed")
        d2 = np.sum((points[:, None, :] - grid[free_idx][None, :, :]) ** 2, axis=-1)
        cells = free_idx[np.argmin(d2, axis=1)]
        # one root edge per cell: the seed with the smallest offset there
        order = np.lexsort((offsets, cells))
        first = np.ones(len(order), dtype=bool)
        first[1:] = cells[order][1:] != cells[order][:-1]
        keep = order[first]
        tiny = 1e-12  # an explicit edge (a zero weight would be no edge)
        root = coo_matrix((offsets[keep] + tiny, (np.full(len(keep), n), cells[keep])),
                          shape=(n + 1, n + 1))
        g = graph.tocoo()
        full = coo_matrix((np.concatenate([g.data, root.data]),
                           (np.concatenate([g.row, root.row]), np.concatenate([g.col, root.col]))),
                          shape=(n + 1, n + 1)).tocsr()
        dist, pred = dijkstra(full, indices=n, return_predecessors=True)
        dist, pred = dist[:n] - tiny, pred[:n]
        # each point's route ends at the seed cell just below the root (pointer jumping)
        top = np.arange(n)
        while True:
            up = pred[top]
            nxt = np.where((up >= 0) & (up < n), up, top)
            if np.array_equal(nxt, top):
                break
            top = nxt
        seed_of_cell = np.full(n, -1, dtype=np.intp)
        seed_of_cell[cells[keep]] = keep
        self.seed_index = np.where(np.isfinite(dist), seed_of_cell[top], -1)
        return np.maximum(dist, 0.0), pred

    def seed_at(self, x: FloatArray) -> int:
        """The seed whose route the grid point nearest ``x`` follows (seeded fields; -1: none)."""
        if self.seed_index is None:
            raise ValueError("not a seeded field")
        return int(self.seed_index[self._nearest(x)])

    def _nearest(self, x: FloatArray) -> int:
        idx = 0
        for ax in range(self.dim):
            f = (float(x[ax]) - self._lo[ax]) / self._h[ax]
            i = min(max(int(round(f)), 0), self.shape[ax] - 1)
            idx = idx * self.shape[ax] + i
        return idx

    def value(self, x: FloatArray) -> float:
        """Geodesic distance-to-goal at ``x`` [weighted m], interpolated over free corners."""
        free, values = self._free, self._values
        if self.dim == 1:
            f = (float(x[0]) - self._lo[0]) / self._h[0]
            i = min(max(int(math.floor(f)), 0), self.shape[0] - 2)
            t = min(max(f - i, 0.0), 1.0)
            corners = ((i, 1.0 - t), (i + 1, t))
            num = den = 0.0
            for c, w in corners:
                if free[c] and w > 0:
                    num += w * values[c]
                    den += w
            return num / den if den > 0 else self.unreachable_value
        fx = (float(x[0]) - self._lo[0]) / self._h[0]
        fy = (float(x[1]) - self._lo[1]) / self._h[1]
        nx, ny = self.shape
        i = min(max(int(math.floor(fx)), 0), nx - 2)
        j = min(max(int(math.floor(fy)), 0), ny - 2)
        tx = min(max(fx - i, 0.0), 1.0)
        ty = min(max(fy - j, 0.0), 1.0)
        num = den = 0.0
        for di, wx in ((0, 1.0 - tx), (1, tx)):
            for dj, wy in ((0, 1.0 - ty), (1, ty)):
                w = wx * wy
                c = (i + di) * ny + (j + dj)
                if w > 0 and free[c]:
                    num += w * values[c]
                    den += w
        return num / den if den > 0 else self.unreachable_value

    def value_direction(self, x: FloatArray) -> tuple[float, tuple[float, ...]]:
        """``(value(x), direction(x))`` in one call (the observation's hot path)."""
        if self.dim == 1:
            return self.value_direction_x(float(x[0]))
        x0, x1 = x.tolist()
        return self.value_direction_xy(x0, x1)

    def value_direction_x(self, x0: float) -> tuple[float, tuple[float, ...]]:
        """:meth:`value_direction` of the 1-D point ``x0``, in floats."""
        n0 = self.shape[0]
        f = (x0 - self._lo[0]) / self._h[0]
        direction = (self._dirs_flat[min(max(int(round(f)), 0), n0 - 1)],)
        i = min(max(int(math.floor(f)), 0), n0 - 2)
        t = min(max(f - i, 0.0), 1.0)
        free, values = self._free, self._values
        num = den = 0.0
        for c, w in ((i, 1.0 - t), (i + 1, t)):
            if free[c] and w > 0:
                num += w * values[c]
                den += w
        return (num / den if den > 0 else self.unreachable_value), direction

    def value_direction_xy(self, x0: float, x1: float) -> tuple[float, tuple[float, ...]]:
        """:meth:`value_direction` of the 2-D point ``(x0, x1)``, in floats.

        The same float operations as :meth:`value` and :meth:`direction`, in the same
        order; inside the grid with four free corners (the common case) the clamps, which
        are then no-ops, and the per-corner checks are skipped.
        """
        lo0, lo1, h0, h1, ix, iy, ny = self._xy
        fx = (x0 - lo0) / h0
        fy = (x1 - lo1) / h1
        vf = self._vfree
        if 0.0 <= fx < ix and 0.0 <= fy < iy:
            i, j = int(fx), int(fy)  # floor: both are >= 0
            k = i * ny + j
            if self._quad_free[k]:  # all four corners free
                v00, v01, v10, v11 = vf[k], vf[k + 1], vf[k + ny], vf[k + ny + 1]
                # fx - i is exact and in [0, 1); a zero weight adds an exact 0 to num and den
                tx, ty = fx - i, fy - j
                wx, wy = 1.0 - tx, 1.0 - ty
                w00, w01, w10, w11 = wx * wy, wx * ty, tx * wy, tx * ty
                num = w00 * v00 + w01 * v01 + w10 * v10 + w11 * v11
                den = w00 + w01 + w10 + w11
                # round(fx), round(fy) (ties to even) from the exact fractions tx, ty
                ri = i if tx < 0.5 else (i + 1 if tx > 0.5 or i & 1 else i)
                rj = j if ty < 0.5 else (j + 1 if ty > 0.5 or j & 1 else j)
                k = 2 * (ri * ny + rj)
                dirs = self._dirs_flat
                return num / den, (dirs[k], dirs[k + 1])
        nx = ix + 1
        # direction: the nearest cell (as _nearest)
        ri = min(max(int(round(fx)), 0), nx - 1)
        rj = min(max(int(round(fy)), 0), ny - 1)
        k = 2 * (ri * ny + rj)
        direction = (self._dirs_flat[k], self._dirs_flat[k + 1])
        # value: bilinear over the free corners (as value, same order of operations)
        i = min(max(int(math.floor(fx)), 0), nx - 2)
        j = min(max(int(math.floor(fy)), 0), ny - 2)
        tx = min(max(fx - i, 0.0), 1.0)
        ty = min(max(fy - j, 0.0), 1.0)
        k = i * ny + j
        v00, v01, v10, v11 = vf[k], vf[k + 1], vf[k + ny], vf[k + ny + 1]
        num = den = 0.0
        wx = 1.0 - tx
        w = wx * (1.0 - ty)
        if w > 0 and v00 == v00:  # v == v: not NaN, a free corner
            num += w * v00
            den += w
        w = wx * ty
        if w > 0 and v01 == v01:
            num += w * v01
            den += w
        w = tx * (1.0 - ty)
        if w > 0 and v10 == v10:
            num += w * v10
            den += w
        w = tx * ty
        if w > 0 and v11 == v11:
            num += w * v11
            den += w
        return (num / den if den > 0 else self.unreachable_value), direction

    def direction(self, x: FloatArray) -> tuple[float, ...]:
        """Unit direction of the shortest route at the cell nearest ``x`` (0 at the goal)."""
        k, d = self._nearest(x), self.dim
        return tuple(self._dirs_flat[d * k : d * k + d])


def heading_cost_names(n: int) -> list[str]:
    """Names of the heading cost entries (``obs_heading_costs``), in order."""
    return [f"heading_cost_{k}" for k in range(n)]


def heading_costs(field: GeodesicField, physics: Any, mean: FloatArray,
                  moves: FloatArray) -> np.ndarray:
    """The observation's heading cost entries (``obs_heading_costs=True``): one per move.

    For the move ``u_k`` of heading ``k``: ``(V(x + u_k) - V(x)) / (w |u_k|)``, ``V`` the
    geodesic field, ``x`` the belief's mean and ``w`` the field's largest weight of a metre
    (:attr:`GeodesicField.max_weight`, 4: a metre by a wall counts up to four), clipped to
    ``[-1, 1]``; ``1`` where the robot's disc swept along the move touches a known
    obstacle (the physics' ray cast, as for the observation's rays). In open space a move
    straight down the route reads ``-1 / w``, one across it ``0``. The route direction
    entries give the route at the grid cell nearest the mean; these give, at each
    heading's end, what the route heuristics choose their heading by
    (:class:`ri_gym.baselines.heuristics.RouteHeuristic`), so the route heading is the
    smallest entry.

    Args:
        field: The map's geodesic field.
        physics: The env's :class:`~ri_gym.envs.physics.Physics` (its swept-disc casts).
        mean: The belief's mean ``(d,)``.
        moves: The headings' moves ``(n, d)``, all of one length (no "stay").

    >>> import gymnasium as gym, ri_gym
    >>> env = gym.make("ri_gym/MultiObstacle-v0", n_headings=8, obs_heading_costs=True)
    >>> obs, _ = env.reset(seed=0)  # the goal is due east, behind the obstacles
    >>> names = env.unwrapped.observation_names()
    >>> [round(float(v), 2) for n, v in zip(names, obs) if n.startswith("heading_cost")]
    [-0.25, -0.1, 0.1, 0.25, 0.25, 0.1, -0.1, -0.25]
    """
    x = np.asarray(mean, dtype=np.float64)
    u = np.asarray(moves, dtype=np.float64)
    length = float(np.sqrt(u[0] @ u[0]))
    x0, x1 = float(x[0]), float(x[1]) if x.size == 2 else 0.0
    offsets = [(float(m[0]), float(m[1]) if x.size == 2 else 0.0) for m in u]
    free = physics.cast_rays(x0, x1, offsets, length)
    here = field.value(x)
    scale = field.max_weight * length
    out = np.ones(len(u), dtype=np.float32)
    for k, travel in enumerate(free):
        if travel >= length:
            out[k] = min(1.0, max(-1.0, (field.value(x + u[k]) - here) / scale))
    return out


class ObservationBuilder:
    """Builds the normalised observation vector from the belief and the known map.

    The builder holds what the map and the settings fix (a pooled map's envs share it);
    each call gets the env's :class:`~ri_gym.envs.physics.Physics`, whose ray casts
    measure the distances to the known obstacles.

    Args:
        map_: The map (a :class:`ri_gym.maps.Map`).
        n_rays: Number of ray directions (evenly spaced; in 1-D at most 2: +x and -x).
        cost_to_go: Whether to add the geodesic cost-to-go and route direction.
        field: The geodesic field (required when ``cost_to_go``).
        exact_clearance: Use the checker's Mahalanobis clearance instead of the rays'.
        ray_steps: The step length [m], to add each ray's distance in steps
            (``ray_step_k``: the free travel of the robot's disc along the ray over the step
            length, / :data:`RAY_STEPS_MAX`, clipped to ``[0, 1]``); ``None``: not added.
            Unlike the rays over the diagonal and in chi^2 radii, it does not depend on the
            map's size or the noise: it says whether the next move along the ray is free.
    """

    def __init__(
        self,
        map_: Any,
        n_rays: int,
        cost_to_go: bool,
        field: GeodesicField | None = None,
        exact_clearance: bool = False,
        ray_steps: float | None = None,
    ) -> None:
        self.map = map_
        self.dim = d = int(map_.dim)
        self.n_rays = n_rays
        self.cost_to_go = cost_to_go
        self.field = field
        self.exact_clearance = exact_clearance
        b = np.asarray(map_.bounds, dtype=np.float64)
        self.lo, self.ext = b[:, 0], b[:, 1] - b[:, 0]
        self.diag = float(np.linalg.norm(self.ext))
        goal = map_.goal
        self.goal_center = 0.5 * (np.asarray(goal.min) + np.asarray(goal.max))
        self.goal_half = 0.5 * (np.asarray(goal.max) - np.asarray(goal.min)) / self.ext
        Pmax = np.asarray(goal.P_max, dtype=np.float64)
        self.white = np.linalg.inv(np.linalg.cholesky(Pmax))
        wh = self.white
        self._white = (float(wh[0, 0]), float(wh[-1, 0]), float(wh[-1, -1]))
        self._white1_sq = float(wh[0, 0]) ** 2
        self._lo_l, self._ext_l = self.lo.tolist(), self.ext.tolist()
        self._goal_c = self.goal_center.tolist()
        self._goal_half = [float(v) for v in self.goal_half]
        self.chi2 = float(map_.chi2)
        self.checker = map_.checker
        if d == 1:
            dirs = np.array([[1.0], [-1.0]])[: max(n_rays, 0)]
        else:
            ang = 2.0 * np.pi * np.arange(n_rays) / max(n_rays, 1)
            dirs = np.stack([np.cos(ang), np.sin(ang)], axis=-1)
            if n_rays % 2 == 0:  # exactly opposite pairs: one chi^2 radius serves both
                dirs[n_rays // 2 :] = -dirs[: n_rays // 2]
        self.directions = dirs.reshape(-1, d)
        self.n_rays = len(self.directions)
        self._ray_dirs = [(float(e[0]), float(e[1]) if d == 2 else 0.0) for e in self.directions]
        self._ray_offsets = [(ex * self.diag, ey * self.diag) for ex, ey in self._ray_dirs]
        if ray_steps is not None and not (math.isfinite(ray_steps) and ray_steps > 0.0):
            raise ValueError(f"ray_steps must be a positive step length, got {ray_steps!r}")
        self.ray_steps = ray_steps
        #: ``1 / (step_length * RAY_STEPS_MAX)``, or ``None`` without the entries
        self._inv_steps = None if ray_steps is None else 1.0 / (ray_steps * RAY_STEPS_MAX)
        self._low32, self._high32 = _layout_bounds(d, self.n_rays, cost_to_go,
                                                   ray_steps is not None)
        self._space: spaces.Box | None = None
        # the constants of observe's float expressions, in one tuple; the products of the
        # whitening entries are taken as the same left-to-right prefixes as in
        # _whitened_2d, so every operation stays the same
        if d == 2:
            # the distinct ray axes (e ~ -e share a chi^2 radius) and each ray's axis
            half = self.n_rays // 2 if self.n_rays % 2 == 0 else self.n_rays
            ray_axis = [k % half for k in range(self.n_rays)] if self.n_rays else []
            w11, w21, w22 = self._white
            white_terms = (w11 * w11, w11, w21, w22, w21 * w21, 2.0 * w21 * w22, w22 * w22)
            self._consts: tuple[Any, ...] = (
                *self._lo_l, *self._ext_l, *self._goal_c, *white_terms,
                self.diag, 1.0 / self.diag, self.chi2, self._ray_dirs[:half], self._ray_offsets,
                ray_axis,
            )
        else:
            self._consts = (
                self._lo_l[0], self._ext_l[0], self._goal_c[0], self._white1_sq,
                self.diag, 1.0 / self.diag, self.chi2, self._ray_offsets,
            )

    @property
    def space(self) -> spaces.Box:
        """The observation space (built on first use: resets with a new map skip it)."""
        if self._space is None:
            low, high = self.bounds()
            self._space = spaces.Box(low=low, high=high, dtype=np.float32)
        return self._space

    def names(self) -> list[str]:
        """Name of each entry of the observation vector, in order."""
        return _layout_names(self.dim, self.n_rays, self.cost_to_go, self.ray_steps is not None)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(low, high)`` of the observation Box."""
        low, high = _layout_bounds(self.dim, self.n_rays, self.cost_to_go,
                                   self.ray_steps is not None)
        return low.copy(), high.copy()

    def min_relative_eig(self, prior: tuple[float, ...]) -> float:
        """Smallest generalized eigenvalue of a covariance relative to ``P_max``.

        ``prior`` is the covariance's upper triangle, ``(p11, p12, p22)`` (1-D: ``(p11,)``).
        """
        if len(prior) == 1:
            return prior[0] * self._white1_sq
        a, b, c = self._whitened_2d(*prior)
        return 0.5 * (a + c) - math.hypot(0.5 * (a - c), b)

    def _whitened_2d(self, p11: float, p12: float, p22: float) -> tuple[float, float, float]:
        """``(s11, s12, s22)`` of ``S = Wh P Wh^T``, ``Wh = L^-1 = [[w11, 0], [w21, w22]]``.

        (:meth:`observe` has the same expressions inlined, with the products of the ``w``
        taken once: the same floats, as each is a left-to-right prefix.)
        """
        w11, w21, w22 = self._white
        a = w11 * w11 * p11
        b = w11 * (w21 * p11 + w22 * p12)
        c = w21 * w21 * p11 + 2.0 * w21 * w22 * p12 + w22 * w22 * p22
        return a, b, c

    def __call__(self, physics: Any, mean: FloatArray, cov: FloatArray) -> tuple[np.ndarray, float]:
        """:meth:`observe` of a belief given as arrays."""
        return self.observe(physics, belief_floats(mean, cov))

    def observe(self, physics: Any, belief: tuple[float, ...]) -> tuple[np.ndarray, float]:
        """The observation vector (float32) and the clearance of the belief (chi^2 radii).

        Args:
            physics: The env's :class:`~ri_gym.envs.physics.Physics` (its ray casts).
            belief: The belief in floats, as the step carries it
                (:data:`ri_gym.envs.belief.BeliefFloats`).

        Every entry is clipped to its Box bounds here, in float64, before the float32 cast:
        the bounds are exact in float32 and the cast is monotone, so this is the clip after
        the cast. The entries that can leave ``[-1, 1]`` get both ends, the non-negative
        ones the upper end; the ray lengths over the diagonal (``alpha * diag / diag``)
        and the route direction (a unit vector) are within 2 ulp of ``[-1, 1]``, which the
        cast rounds onto the bound.
        """
        if self.dim == 1:
            return self._observe_1d(physics, belief)
        m0, m1, a, b, p21, c = belief
        (
            lo0, lo1, e0, e1, g0, g1, ww11, w11, w21, w22, ww21, w2122, ww22,
            diag, inv_diag, chi2, ray_axes, ray_offsets, ray_axis,
        ) = self._consts
        # logm(L^-1 P L^-T): S = Wh P Wh^T, Wh = [[w11, 0], [w21, w22]], in its eigenbasis
        sa = ww11 * a
        sb = w11 * (w21 * a + w22 * b)
        sc = ww21 * a + w2122 * b + ww22 * c
        half = 0.5 * (sa - sc)
        mid, rad = 0.5 * (sa + sc), _hypot(half, sb)
        small = mid - rad
        g1_, g2_ = _log(mid + rad), _log(1e-300 if 1e-300 > small else small)  # max(., 1e-300)
        if rad > 1e-15 * mid:
            cos2, sin2 = half / rad, sb / rad  # cos(2t), sin(2t) of the major axis
        else:
            cos2, sin2 = 1.0, 0.0
        gm, gd = 0.5 * (g1_ + g2_), 0.5 * (g1_ - g2_)
        clearance = math.inf
        chis: list[float] = []
        metres: list[float] = []
        steps: list[float] = []
        if ray_offsets:
            lengths = physics.cast_rays(m0, m1, ray_offsets, diag)
            # each ray's length over the chi^2 radius along it, e^T P^-1 e = (adj(P) e.e) / det
            # (e and -e give the same floats); loops here rather than comprehensions, which
            # cost a frame each
            det = a * c - b * b
            b2 = 2.0 * b
            sqrt = _sqrt
            radii = []
            for ex, ey in ray_axes:
                radii.append(sqrt(chi2 / ((c * ex * ex - b2 * ex * ey + a * ey * ey) / det)))
            add_chi, add_metres = chis.append, metres.append
            for v, axis in zip(lengths, ray_axis):  # noqa: B905 (equal lengths; strict costs)
                r = v / radii[axis]
                if r < clearance:
                    clearance = r
                add_chi(r / RAY_CHI_MAX if r <= RAY_CHI_MAX else 1.0)
                add_metres(v * inv_diag)
            if self._inv_steps is not None:
                steps = _ray_steps(lengths, self._inv_steps)
        if self.exact_clearance:
            mean, cov = np.array((m0, m1)), np.array(((a, b), (p21, c)))
            clearance = float(self.checker.mahalanobis_clearance(mean, cov))
        x0 = 2.0 * (m0 - lo0) / e0 - 1.0
        x1 = 2.0 * (m1 - lo1) / e1 - 1.0
        x2 = (gm + gd * cos2) / LOG_SCALE
        x3 = (gm - gd * cos2) / LOG_SCALE
        x4 = gd * sin2 * _SQRT2 / LOG_SCALE
        x5 = (g0 - m0) / e0
        x6 = (g1 - m1) / e1
        x7 = clearance / CLEARANCE_MAX
        out = [
            x0 if -1.0 <= x0 <= 1.0 else _clip1(x0),
            x1 if -1.0 <= x1 <= 1.0 else _clip1(x1),
            x2 if -1.0 <= x2 <= 1.0 else _clip1(x2),
            x3 if -1.0 <= x3 <= 1.0 else _clip1(x3),
            x4 if -1.0 <= x4 <= 1.0 else _clip1(x4),
            x5 if -1.0 <= x5 <= 1.0 else _clip1(x5),
            x6 if -1.0 <= x6 <= 1.0 else _clip1(x6),
            *self._goal_half,
            x7 if x7 <= 1.0 else 1.0,
            *chis,
            *metres,
            *steps,
        ]
        if self.cost_to_go:
            value, direction = self.field.value_direction_xy(m0, m1)  # type: ignore[union-attr]
            x = value / diag / COST_TO_GO_MAX
            out.append(x if x <= 1.0 else 1.0)
            out += direction
        return np.array(out, dtype=np.float32), clearance

    def _observe_1d(self, physics: Any, belief: tuple[float, ...]) -> tuple[np.ndarray, float]:
        """:meth:`observe` of a 1-D belief ``(m0, p11)``."""
        m0, p = belief
        lo0, e0, g0, white_sq, diag, inv_diag, chi2, ray_offsets = self._consts
        clearance = math.inf
        chis: list[float] = []
        metres: list[float] = []
        steps: list[float] = []
        if ray_offsets:
            radius = math.sqrt(chi2 * p)  # the chi^2 radius
            lengths = physics.cast_rays(m0, 0.0, ray_offsets, diag)
            for v in lengths:
                r = v / radius
                if r < clearance:
                    clearance = r
                chis.append(r / RAY_CHI_MAX if r <= RAY_CHI_MAX else 1.0)
                metres.append(v * inv_diag)
            if self._inv_steps is not None:
                steps = _ray_steps(lengths, self._inv_steps)
        if self.exact_clearance:
            mean, cov = np.array((m0,)), np.array(((p,),))
            clearance = float(self.checker.mahalanobis_clearance(mean, cov))
        x0 = 2.0 * (m0 - lo0) / e0 - 1.0
        x1 = math.log(p * white_sq) / LOG_SCALE
        x2 = (g0 - m0) / e0
        x3 = clearance / CLEARANCE_MAX
        out = [_clip1(x0), _clip1(x1), _clip1(x2), *self._goal_half, x3 if x3 <= 1.0 else 1.0,
               *chis, *metres, *steps]
        if self.cost_to_go:
            value, direction = self.field.value_direction_x(m0)  # type: ignore[union-attr]
            x = value / diag / COST_TO_GO_MAX
            out.append(x if x <= 1.0 else 1.0)
            out += direction
        return np.array(out, dtype=np.float32), clearance
