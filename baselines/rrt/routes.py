"""Route seeds: distinct geometric routes of the known map, with the cheapest sensing.

RI-RRT*'s tree finds narrow passages late, because a node in a passage must carry a
covariance small enough for it, and the tree's neighbour metric is position dominated.
The sensing program (:mod:`~ri_gym.baselines.rrt.sensing`) does not have that problem: given a
geometric path, it finds the cheapest safe sensing along it exactly. This module gives it
the paths: :func:`geometric_routes` finds up to ``k`` routes from the start to the goal box
that pass different bottlenecks, on a grid of the known map (8-connected, each move
weighted by its length times ``1 + CLEARANCE_WEIGHT * max(0, 1 - c / c_ref)`` so that a
route runs down the middle of a passage, where it needs the least sensing); after each
route the cells around its tightest point (its bottleneck, away from start and goal) are
blocked, so the next route passes elsewhere. :func:`seed_plans` gives each route its
optimal sensing (:func:`~ri_gym.baselines.rrt.smoothing.sense_polyline`) and returns the plans
that are safe.

The planner offers these plans to its route candidates next to the tree's own solutions
(``PlannerConfig.route_seeds``), and returns the cheapest after smoothing; the tree search
itself is unchanged. ``route_seeds=0`` (and the paper preset) turns this off.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import TYPE_CHECKING

import numpy as np
from scipy.ndimage import distance_transform_edt
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ri_gym.baselines.rrt.plan import Plan, path_totals
from ri_gym.shapes import points_in_polygon
from ri_gym.types import FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from ri_gym.maps import Map

__all__ = ["CELLS", "geometric_routes", "seed_plans"]

#: Grid cells along the map's longest side.
CELLS = 320
#: Weight of the clearance penalty of a grid move (see the module docstring).
CLEARANCE_WEIGHT = 2.0
#: ``c_ref`` of the clearance penalty [m].
CLEARANCE_REF = 0.5
#: Bottlenecks closer than this to the start or the goal box are not blocked [m].
END_MARGIN = 0.5
#: Douglas-Peucker tolerance of the route polylines [m] (a fraction of a cell is lost).
SIMPLIFY_TOL = 0.01

_CACHE: dict[tuple[str, int, int], list[FloatArray]] = {}
_GRIDS: dict[tuple[str, int], tuple[FloatArray, FloatArray, float]] = {}
#: Grids kept at most (a re-planning expert changes the start, not the obstacles).
_GRIDS_MAX = 16


def _geometry_key(map_: Map) -> str:
    """A key of the map's free space alone (bounds, obstacles, robot radius)."""
    d = map_.to_dict()
    text = json.dumps({k: d[k] for k in ("bounds", "obstacles", "robot_radius")},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _grid(map_: Map, cells: int) -> tuple[FloatArray, FloatArray, float]:
    """Cell centres ``(ny, nx, 2)``, their Euclidean clearance and the cell size.

    Cached per free space, so re-planning from another start reuses it.
    """
    key = (_geometry_key(map_), int(cells))
    if key not in _GRIDS:
        if len(_GRIDS) >= _GRIDS_MAX:
            _GRIDS.pop(next(iter(_GRIDS)))
        centres, clearance, h = _build_grid(map_, cells)
        centres.flags.writeable = clearance.flags.writeable = False
        _GRIDS[key] = (centres, clearance, h)
    return _GRIDS[key]


def _build_grid(map_: Map, cells: int) -> tuple[FloatArray, FloatArray, float]:
    b = np.asarray(map_.bounds, np.float64)
    h = float((b[:, 1] - b[:, 0]).max()) / cells
    xs = np.arange(b[0, 0] + 0.5 * h, b[0, 1], h)
    ys = np.arange(b[1, 0] + 0.5 * h, b[1, 1], h)
    centres = np.stack(np.meshgrid(xs, ys), axis=-1)
    checker = map_.checker
    flat = centres.reshape(-1, 2)
    free = np.all((flat >= checker.bounds[:, 0]) & (flat <= checker.bounds[:, 1]), axis=-1)
    for poly in checker.polygons:  # the obstacles grown by the robot's radius
        free &= ~points_in_polygon(flat, poly)
    free = free.reshape(centres.shape[:2])
    # clearance to the nearest blocked cell centre (outside the map counts as blocked),
    # less half a cell: within a cell of the Euclidean clearance, which is all the route
    # weights and the bottleneck search need (the plans are checked exactly)
    padded = np.pad(free, 1, constant_values=False)
    clearance = (distance_transform_edt(padded)[1:-1, 1:-1] - 0.5) * h
    return centres, np.where(free, np.maximum(clearance, 0.0), 0.0), h


def _graph(free: np.ndarray, weight: FloatArray, h: float) -> coo_matrix:
    """The 8-connected grid graph of the free cells; edges cost length x mean weight."""
    ny, nx = free.shape
    idx = np.arange(ny * nx).reshape(ny, nx)
    f, w_flat = free.ravel(), weight.ravel()
    rows, cols, vals = [], [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        x0, x1 = max(0, -dx), nx - max(0, dx)
        a = idx[0: ny - dy, x0:x1].ravel()
        b = idx[dy:ny, x0 + dx: x1 + dx].ravel()
        ok = f[a] & f[b]
        if dx and dy:  # a diagonal move needs both cells it cuts past
            ok &= f[idx[0: ny - dy, x0 + dx: x1 + dx].ravel()] & f[idx[dy:ny, x0:x1].ravel()]
        a, b = a[ok], b[ok]
        w = h * math.hypot(dx, dy) * 0.5 * (w_flat[a] + w_flat[b])
        rows += [a, b]
        cols += [b, a]
        vals += [w, w]
    n = ny * nx
    return coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n, n)).tocsr()


def _simplify(points: FloatArray, tol: float) -> FloatArray:
    """Douglas-Peucker simplification of a polyline (its ends kept)."""
    keep = np.zeros(len(points), bool)
    keep[[0, -1]] = True
    stack = [(0, len(points) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = points[i], points[j]
        ab = b - a
        seg = points[i + 1: j] - a
        denom = float(ab @ ab)
        if denom > 0:
            t = np.clip(seg @ ab / denom, 0.0, 1.0)
            d = np.linalg.norm(seg - t[:, None] * ab, axis=-1)
        else:
            d = np.linalg.norm(seg, axis=-1)
        k = int(np.argmax(d))
        if d[k] > tol:
            keep[i + 1 + k] = True
            stack += [(i, i + 1 + k), (i + 1 + k, j)]
    return points[keep]


def _cut(centres: FloatArray, free: np.ndarray, at: FloatArray, normal: FloatArray,
         h: float) -> np.ndarray:
    """The free cells within ``1.5 h`` of the segment across the passage at ``at``."""
    lo = centres[0, 0] - 0.5 * h
    ny, nx = free.shape

    def wall(sign: float) -> FloatArray:
        x = at.copy()
        for _ in range(int(4 * max(ny, nx))):
            nxt = x + sign * 0.5 * h * normal
            i, j = np.floor((nxt[::-1] - lo[::-1]) / h).astype(int)
            if not (0 <= i < ny and 0 <= j < nx) or not free[i, j]:
                return x
            x = nxt
        return x

    a, b = wall(-1.0), wall(1.0)
    ab = b - a
    t = np.clip(((centres - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    d = np.linalg.norm(centres - (a + t[..., None] * ab), axis=-1)
    return (d <= 1.5 * h) & free


def geometric_routes(map_: Map, k: int = 3, cells: int = CELLS) -> list[FloatArray]:
    """Up to ``k`` routes ``(n_i, 2)`` from the start mean to the goal box, distinct bottlenecks.

    Cached per map fingerprint; 2-D maps only (a 1-D map has one route).
    """
    if map_.dim != 2:
        raise ValueError("geometric routes are for 2-D maps")
    key = (map_.fingerprint(), int(k), int(cells))
    if key in _CACHE:
        return [r.copy() for r in _CACHE[key]]
    centres, clearance, h = _grid(map_, cells)
    free = clearance > 0.0
    weight = 1.0 + CLEARANCE_WEIGHT * np.maximum(0.0, 1.0 - clearance / CLEARANCE_REF)
    start = np.asarray(map_.start.mean, np.float64)
    lo, hi = (np.asarray(b) for b in map_.goal.target_box)
    flat = centres.reshape(-1, 2)
    in_goal = np.all((flat >= lo) & (flat <= hi), axis=-1)
    near_end = (np.linalg.norm(flat - start, axis=-1) < END_MARGIN) | np.all(
        (flat >= lo - END_MARGIN) & (flat <= hi + END_MARGIN), axis=-1)
    s = int(np.argmin(np.where(free.ravel(), np.linalg.norm(flat - start, axis=-1), np.inf)))
    routes: list[FloatArray] = []
    blocked = np.zeros_like(free)
    for _ in range(int(k)):
        open_ = free & ~blocked
        graph = _graph(open_, weight, h)
        dist, pred = dijkstra(graph, indices=s, return_predecessors=True)
        goals = np.flatnonzero(in_goal & open_.ravel() & np.isfinite(dist))
        if goals.size == 0:
            break
        node = int(goals[np.argmin(dist[goals])])
        cells_on = [node]
        while cells_on[-1] != s:
            cells_on.append(int(pred[cells_on[-1]]))
        cells_on.reverse()
        pts = np.concatenate([start[None], flat[cells_on]])
        routes.append(_simplify(pts, SIMPLIFY_TOL))
        # close the bottleneck: cut across the route at its tightest cell away from its
        # ends, from wall to wall, so that the next route passes another one
        inner = [i for i, c in enumerate(cells_on) if not near_end[c]]
        if not inner:
            break
        i = min(inner, key=lambda j: clearance.ravel()[cells_on[j]])
        a, b = flat[cells_on[max(i - 3, 0)]], flat[cells_on[min(i + 3, len(cells_on) - 1)]]
        tangent = (b - a) / max(float(np.linalg.norm(b - a)), 1e-12)
        blocked |= _cut(centres, free, flat[cells_on[i]], np.array([-tangent[1], tangent[0]]), h)
    if len(_CACHE) >= _GRIDS_MAX * 8:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = [r.copy() for r in routes]
    return routes


def seed_plans(map_: Map, alpha: float, k: int = 3, seed: int | None = None) -> list[Plan]:
    """The routes of :func:`geometric_routes` with their optimal sensing, as safe plans.

    A route whose sensing program finds no safe schedule is left out.
    """
    from ri_gym.baselines.rrt.smoothing import sense_polyline

    W = np.asarray(map_.W, np.float64)
    P0 = np.asarray(map_.start.cov, np.float64)
    out = []
    for route in geometric_routes(map_, k):
        waypoints = sense_polyline(route, P0, map_)
        if waypoints is None:
            continue
        cost, dist, bits = path_totals(waypoints, W, alpha)
        out.append(Plan(
            map_name=map_.name, alpha=float(alpha), cost=cost, distance=dist, bits=bits,
            nodes=0, iterations=0, seed=seed, seconds=0.0,
            waypoints=waypoints, smoothed=True,
            map_fingerprint=map_.fingerprint(), W=W.copy(),
        ))
    return out
