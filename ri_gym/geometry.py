"""Chi^2 safety of beliefs and of move-and-sense edges against a known map.

A belief ``(m, P)`` is *safe* when its chi^2 ellipse ``{y : (y-m)^T P^-1 (y-m) <= chi2}``
does not touch an obstacle (grown by the robot's radius) and stays inside the bounds
(shrunk by the robot's radius). A move-and-sense edge ``(x, P) -> (x', P')`` is safe
when every belief of its sweep -- centre ``x + s (x' - x)``, covariance ``P + s L W``,
``s in [0, 1]``, ``L = ||x' - x||`` -- and the posterior ``(x', P')`` are safe.

How tight the check is:

* **1-D** it is exact: the swept set is an interval whose ends have a closed form.
* **2-D walls** are exact: the extreme of ``c_i(s) +- sqrt(chi2 P_ii(s))`` over ``s``
  has a closed form (the function is concave/convex in ``s``).
* **2-D obstacles** are conservative. The sweep is cut into ``pieces`` equal parts;
  on part ``j`` the covariance is bounded (Loewner order) by its value at the part's
  end, and the fixed ellipse of that bound is swept exactly along the part (a capsule
  in whitened coordinates, checked exactly against every polygon edge). The check
  therefore never calls an unsafe edge safe; it over-estimates the covariance by at
  most ``(L / pieces) W``. Circles are replaced by circumscribed 32-gons and the
  robot-radius growth of polygons uses mitred rectangles (see :mod:`ri_gym.shapes`).

>>> import numpy as np
>>> from ri_gym.shapes import Box
>>> checker = CollisionChecker([[0, 10], [0, 10]], [Box([4, 4], [6, 6])])
>>> P = 0.01 * np.eye(2)
>>> bool(checker.beliefs_safe([2.0, 5.0], P))
True
>>> bool(checker.edges_safe([2.0, 5.0], P, [8.0, 5.0], P, 1e-3 * np.eye(2)))  # through the box
False
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import chi2 as _chi2

from ri_gym.shapes import Box, Obstacle, points_in_polygon, ray_crossings
from ri_gym.types import FloatArray

__all__ = ["CollisionChecker", "chi2_threshold"]


@lru_cache(maxsize=64)
def chi2_threshold(confidence: float, dim: int) -> float:
    """The chi^2 quantile bounding the ``confidence`` ellipse in ``dim`` dimensions.

    >>> round(chi2_threshold(0.9, 2), 3)
    4.605
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    if dim < 1:
        raise ValueError(f"dimension must be >= 1, got {dim!r}")
    return float(_chi2.ppf(confidence, dim))


def _sweep_extreme(c0: FloatArray, delta: FloatArray, a: FloatArray, b: FloatArray, r: float):
    """Max over ``s in [0, 1]`` of ``c0 + s delta + r sqrt(a + b s)`` (concave), batched."""
    f0 = c0 + r * np.sqrt(a)
    f1 = c0 + delta + r * np.sqrt(a + b)
    # stationary point: sqrt(a + b s) = -r b / (2 delta), only when delta < 0 < b
    mask = (delta < 0) & (b > 0)
    root = np.divide(r * b, -2.0 * delta, out=np.zeros_like(b), where=mask)
    s_star = np.divide(root * root - a, b, out=np.zeros_like(b), where=mask)
    np.clip(s_star, 0.0, 1.0, out=s_star)
    fs = c0 + s_star * delta + r * np.sqrt(a + b * s_star)
    return np.maximum(np.maximum(f0, f1), fs)


def _sweep_extreme_float(c0: float, delta: float, a: float, b: float, r: float) -> float:
    """:func:`_sweep_extreme` of one axis on Python floats (the same operations)."""
    f0 = c0 + r * math.sqrt(a)
    f1 = c0 + delta + r * math.sqrt(a + b)
    s_star = 0.0
    if delta < 0 and b > 0:
        root = r * b / (-2.0 * delta)
        s_star = min(max((root * root - a) / b, 0.0), 1.0)
    fs = c0 + s_star * delta + r * math.sqrt(a + b * s_star)
    return max(max(f0, f1), fs)


def _point_segment_dist2(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Squared distance from 2-D points ``p`` to segments ``[a, b]``, broadcast ``(..., 2)``."""
    abx, aby = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    apx, apy = p[..., 0] - a[..., 0], p[..., 1] - a[..., 1]
    denom = abx * abx + aby * aby
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(denom > 0, (apx * abx + apy * aby) / denom, 0.0)
    t = np.clip(t, 0.0, 1.0)
    dx, dy = apx - t * abx, apy - t * aby
    return dx * dx + dy * dy


def _cross(u: FloatArray, v: FloatArray) -> FloatArray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _segment_segment_dist2(p0: FloatArray, p1: FloatArray, q0: FloatArray, q1: FloatArray):
    """Squared distance between 2-D segments ``[p0, p1]`` and ``[q0, q1]``, batched."""
    d = np.minimum(
        np.minimum(_point_segment_dist2(p0, q0, q1), _point_segment_dist2(p1, q0, q1)),
        np.minimum(_point_segment_dist2(q0, p0, p1), _point_segment_dist2(q1, p0, p1)),
    )
    r, s = p1 - p0, q1 - q0
    o1 = _cross(r, q0 - p0)
    o2 = _cross(r, q1 - p0)
    o3 = _cross(s, p0 - q0)
    o4 = _cross(s, p1 - q0)
    crossing = (o1 * o2 < 0) & (o3 * o4 < 0)
    return np.where(crossing, 0.0, d)


def _whitening(Q: FloatArray) -> FloatArray:
    """Inverse Cholesky factor ``C^-1`` of 2x2 SPD ``Q = C C^T``, batched ``(..., 2, 2)``."""
    c11 = np.sqrt(Q[..., 0, 0])
    c21 = Q[..., 0, 1] / c11
    c22 = np.sqrt(np.maximum(Q[..., 1, 1] - c21 * c21, 1e-300))
    inv = np.zeros(Q.shape)
    inv[..., 0, 0] = 1.0 / c11
    inv[..., 1, 0] = -c21 / (c11 * c22)
    inv[..., 1, 1] = 1.0 / c22
    return inv


def _lower_times(w: tuple[FloatArray, ...], p: FloatArray) -> FloatArray:
    """Rows ``p`` ``(n, 2)`` times the lower-triangular ``[[w00, 0], [w10, w11]]`` of each."""
    w00, w10, w11 = w
    return np.stack([w00 * p[:, 0], w10 * p[:, 0] + w11 * p[:, 1]], axis=-1)


class CollisionChecker:
    """Chi^2 collision checking of beliefs and move-and-sense edges on one map.

    Args:
        bounds: ``(d, 2)`` array of ``[min, max]`` per axis; the bounds are walls.
        obstacles: Obstacle primitives (:class:`~ri_gym.shapes.Box` in 1-D; boxes,
            circles and polygons in 2-D), not yet grown by the robot's radius.
        robot_radius: Physical radius of the robot [m]; obstacles grow and the bounds
            shrink by it.
        confidence: Probability mass of the safety ellipse (0.9 -> chi2 = 4.605 in 2-D).
        pieces: Number of parts the 2-D sweep is cut into (tighter but slower when
            larger).

    All query methods are batched over leading axes: means ``(..., d)``, covariances
    ``(..., d, d)``; they assume valid (SPD, finite) input and do not re-validate it.
    """

    def __init__(
        self,
        bounds: ArrayLike,
        obstacles: Sequence[Obstacle] = (),
        *,
        robot_radius: float = 0.0,
        confidence: float = 0.9,
        pieces: int = 8,
    ) -> None:
        b = np.asarray(bounds, dtype=np.float64)
        if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] not in (1, 2):
            raise ValueError(f"bounds must have shape (1, 2) or (2, 2), got {b.shape}")
        if robot_radius < 0:
            raise ValueError(f"robot_radius must be >= 0, got {robot_radius!r}")
        if pieces < 1:
            raise ValueError(f"pieces must be >= 1, got {pieces!r}")
        self.dim = int(b.shape[0])
        self.chi2 = chi2_threshold(confidence, self.dim)
        self.radius = float(np.sqrt(self.chi2))
        self.robot_radius = float(robot_radius)
        self.pieces = int(pieces)
        self.bounds = np.stack([b[:, 0] + robot_radius, b[:, 1] - robot_radius], axis=1)
        self._bounds_floats = tuple((float(lo), float(hi)) for lo, hi in self.bounds)
        if self.dim == 1:
            boxes = [o for o in obstacles if isinstance(o, Box) and o.dim == 1]
            if len(boxes) != len(obstacles):
                raise ValueError("1-D maps accept only 1-D box obstacles")
            self.intervals = np.array(
                [[o.min[0] - robot_radius, o.max[0] + robot_radius] for o in boxes]
            ).reshape(-1, 2)
            self.polygons: list[FloatArray] = []
        else:
            self.intervals = np.zeros((0, 2))
            self.polygons = [p for o in obstacles for p in o.inflated_polygons(robot_radius)]
        self._build_edge_tables()

    def _build_edge_tables(self) -> None:
        polys = self.polygons
        counts = np.array([len(p) for p in polys], dtype=np.int64)
        self._edge_start = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        self._edge_count = counts
        if polys:
            self._ea = np.concatenate(polys)
            self._eb = np.concatenate([np.roll(p, -1, axis=0) for p in polys])
            self._aabb_lo = np.array([p.min(axis=0) for p in polys])
            self._aabb_hi = np.array([p.max(axis=0) for p in polys])
        else:
            self._ea = self._eb = np.zeros((0, 2))
            self._aabb_lo = self._aabb_hi = np.zeros((0, 2))

    # ------------------------------------------------------------------ points
    def points_free(self, x: ArrayLike) -> np.ndarray:
        """Whether each point lies inside the (shrunk) bounds and outside every obstacle."""
        p = np.asarray(x, dtype=np.float64)
        ok = np.all((p >= self.bounds[:, 0]) & (p <= self.bounds[:, 1]), axis=-1)
        if self.dim == 1:
            lo, hi = self.intervals[:, 0], self.intervals[:, 1]
            inside = (p[..., :1] >= lo) & (p[..., :1] <= hi)
            return ok & ~np.any(inside, axis=-1)
        for poly in self.polygons:
            ok &= ~points_in_polygon(p, poly)
        if self._ea.shape[0]:
            on_edge = _point_segment_dist2(p[..., None, :], self._ea, self._eb).min(axis=-1) == 0
            ok &= ~on_edge
        return ok

    def euclidean_clearance(self, x: ArrayLike) -> FloatArray:
        """Distance [m] from each point to the nearest obstacle or wall (0 if not free)."""
        p = np.asarray(x, dtype=np.float64)
        walls = np.minimum(p - self.bounds[:, 0], self.bounds[:, 1] - p).min(axis=-1)
        if self.dim == 1:
            lo, hi = self.intervals[:, 0], self.intervals[:, 1]
            gap = np.maximum(lo - p[..., :1], p[..., :1] - hi)
            obs = gap.min(axis=-1) if gap.shape[-1] else np.full(p.shape[:-1], np.inf)
        elif self._ea.shape[0]:
            obs = np.sqrt(_point_segment_dist2(p[..., None, :], self._ea, self._eb).min(axis=-1))
        else:
            obs = np.full(p.shape[:-1], np.inf)
        clearance = np.minimum(walls, obs)
        return np.where(self.points_free(p), np.maximum(clearance, 0.0), 0.0)

    # ----------------------------------------------------------------- beliefs
    def mahalanobis_clearance(self, mean: ArrayLike, cov: ArrayLike) -> FloatArray:
        """Mahalanobis distance to the nearest obstacle or wall, over ``sqrt(chi2)``.

        A belief is safe iff this is ``>= 1``; it is 0 when the mean is not free.
        """
        m = np.asarray(mean, dtype=np.float64)
        P = np.asarray(cov, dtype=np.float64)
        std = np.sqrt(np.diagonal(P, axis1=-2, axis2=-1))
        walls = np.minimum(m - self.bounds[:, 0], self.bounds[:, 1] - m) / std
        best = walls.min(axis=-1)
        if self.dim == 1 and self.intervals.shape[0]:
            lo, hi = self.intervals[:, 0], self.intervals[:, 1]
            gap = np.maximum(lo - m[..., :1], m[..., :1] - hi) / std
            best = np.minimum(best, gap.min(axis=-1))
        elif self.dim == 2 and self._ea.shape[0]:
            white = _whitening(P)[..., None, :, :]
            zc = np.einsum("...ij,...j->...i", white, m[..., None, :])
            za = np.einsum("...ij,...j->...i", white, self._ea)
            zb = np.einsum("...ij,...j->...i", white, self._eb)
            d = np.sqrt(_point_segment_dist2(zc, za, zb).min(axis=-1))
            best = np.minimum(best, d)
        best = np.where(self.points_free(m), np.maximum(best, 0.0), 0.0)
        return best / self.radius

    def beliefs_safe(self, mean: ArrayLike, cov: ArrayLike) -> np.ndarray:
        """Whether each belief's chi^2 ellipse is clear of every obstacle and wall."""
        m = np.asarray(mean, dtype=np.float64)
        P = np.asarray(cov, dtype=np.float64)
        if self.dim == 1:
            return self._interval_safe(m[..., 0], m[..., 0], P[..., 0, 0], P[..., 0, 0])
        batch = np.broadcast_shapes(m.shape[:-1], P.shape[:-2])
        m = np.broadcast_to(m, batch + (2,)).reshape(-1, 2)
        P = np.broadcast_to(P, batch + (2, 2)).reshape(-1, 2, 2)
        ext = self.radius * np.sqrt(np.diagonal(P, axis1=-2, axis2=-1))
        ok = np.all((m - ext >= self.bounds[:, 0]) & (m + ext <= self.bounds[:, 1]), axis=-1)
        idx = np.flatnonzero(ok)
        if self.polygons and idx.size:
            ok[idx] = self._capsules_clear(m[idx], m[idx], P[idx])
        return ok.reshape(batch)

    # ------------------------------------------------------------------- edges
    def edges_safe(
        self, x: ArrayLike, P: ArrayLike, x_next: ArrayLike, P_next: ArrayLike, W: ArrayLike
    ) -> np.ndarray:
        """Whether each move-and-sense edge ``(x, P) -> (x_next, P_next)`` is chi^2-safe.

        The whole sweep (centre moving from ``x`` to ``x_next``, covariance growing
        from ``P`` to ``P + L W``) and the posterior ``(x_next, P_next)`` are checked.
        """
        xa = np.asarray(x, dtype=np.float64)
        xb = np.asarray(x_next, dtype=np.float64)
        Pa = np.asarray(P, dtype=np.float64)
        Pb = np.asarray(P_next, dtype=np.float64)
        Wm = np.asarray(W, dtype=np.float64)
        batch = np.broadcast_shapes(xa.shape[:-1], xb.shape[:-1], Pa.shape[:-2], Pb.shape[:-2])
        d = self.dim
        if xa.shape[:-1] != batch:
            xa = np.broadcast_to(xa, batch + (d,))
        if xb.shape[:-1] != batch:
            xb = np.broadcast_to(xb, batch + (d,))
        if Pa.shape[:-2] != batch:
            Pa = np.broadcast_to(Pa, batch + (d, d))
        if Pb.shape[:-2] != batch:
            Pb = np.broadcast_to(Pb, batch + (d, d))
        diff = xb - xa
        length = np.sqrt(np.sum(diff * diff, axis=-1))
        if self.dim == 1:
            sweep = self._interval_sweep_safe(xa[..., 0], xb[..., 0], Pa[..., 0, 0],
                                              length * Wm[0, 0])
            post = self._interval_safe(xb[..., 0], xb[..., 0], Pb[..., 0, 0], Pb[..., 0, 0])
            return sweep & post
        ok = self._walls_sweep_safe(xa, xb, Pa, length[..., None] * np.diagonal(Wm))
        post_ext = self.radius * np.sqrt(np.diagonal(Pb, axis1=-2, axis2=-1))
        ok &= np.all((xb - post_ext >= self.bounds[:, 0]) & (xb + post_ext <= self.bounds[:, 1]),
                     axis=-1)
        if not self.polygons:
            return ok
        ok = ok.reshape(-1).copy()
        xa, xb = xa.reshape(-1, 2), xb.reshape(-1, 2)
        Pa, Pb = Pa.reshape(-1, 2, 2), Pb.reshape(-1, 2, 2)
        length = length.reshape(-1)
        # the posterior, then the whole sweep bounded by its final covariance (coarse);
        # only the edges that fail the coarse test are cut into `pieces` parts
        idx = np.flatnonzero(ok)
        m = idx.size
        clear = self._capsules_clear(
            np.concatenate([xb[idx], xa[idx]]),
            np.concatenate([xb[idx], xb[idx]]),
            np.concatenate([Pb[idx], Pa[idx] + length[idx, None, None] * Wm]),
        )
        ok[idx] = clear[:m]
        fine = idx[clear[:m] & ~clear[m:]]
        if fine.size:
            ok[fine] = self._pieces_clear(xa[fine], xb[fine], Pa[fine], length[fine], Wm)
        return ok.reshape(batch)

    def _pieces_clear(self, xa: FloatArray, xb: FloatArray, Pa: FloatArray,
                      length: FloatArray, Wm: FloatArray) -> np.ndarray:
        """The sweep of each edge ``(m,)`` cut into ``pieces`` capsules: all of them clear."""
        if self.pieces == 1:  # the coarse capsule was the only piece, and it failed
            return np.zeros(xa.shape[0], dtype=bool)
        k = self.pieces
        s = np.arange(k + 1) / k
        d = (xb - xa)[:, None, :]
        starts = (xa[:, None, :] + s[:-1, None] * d).reshape(-1, 2)
        ends = (xa[:, None, :] + s[1:, None] * d).reshape(-1, 2)
        grow = s[1:, None, None, None] * length[:, None, None] * Wm  # (k, m, 2, 2)
        Q = (Pa[:, None] + np.swapaxes(grow, 0, 1)).reshape(-1, 2, 2)
        return np.asarray(self._capsules_clear(starts, ends, Q).reshape(-1, k).all(axis=1))

    def edge_safe(self, x: FloatArray, P: FloatArray, x_next: FloatArray,
                  P_next: FloatArray, W: FloatArray) -> bool:
        """:meth:`edges_safe` of one 2-D edge (float64 ``(2,)`` and ``(2, 2)`` arrays).

        The same floating-point operations in the same order, so the same answer, with
        the walls, the posterior's bounds and the broad phase done on Python floats: a
        shield checks one move a step, where a batched call is mostly numpy's per-call
        overhead. Only a capsule whose box meets an obstacle's box reaches the exact
        narrow phase.
        """
        if self.dim != 2:
            return bool(self.edges_safe(x, P, x_next, P_next, W))
        ax, ay = float(x[0]), float(x[1])
        bx, by = float(x_next[0]), float(x_next[1])
        dx, dy = bx - ax, by - ay
        length = math.sqrt(dx * dx + dy * dy)
        p00, p01, p11 = float(P[0, 0]), float(P[0, 1]), float(P[1, 1])
        w00, w01, w11 = float(W[0, 0]), float(W[0, 1]), float(W[1, 1])
        g0, g1 = length * w00, length * w11
        r = self.radius
        (lo0, hi0), (lo1, hi1) = self._bounds_floats
        # the walls: the sweep's box first, its exact extremes only when the box leaves
        reach0 = r * math.sqrt(p00 + max(g0, 0.0))
        reach1 = r * math.sqrt(p11 + max(g1, 0.0))
        if not (min(ax, bx) - reach0 >= lo0 and max(ax, bx) + reach0 <= hi0
                and min(ay, by) - reach1 >= lo1 and max(ay, by) + reach1 <= hi1):
            if not (_sweep_extreme_float(ax, dx, p00, g0, r) <= hi0
                    and -_sweep_extreme_float(-ax, -dx, p00, g0, r) >= lo0
                    and _sweep_extreme_float(ay, dy, p11, g1, r) <= hi1
                    and -_sweep_extreme_float(-ay, -dy, p11, g1, r) >= lo1):
                return False
        q00, q11 = float(P_next[0, 0]), float(P_next[1, 1])
        e0, e1 = r * math.sqrt(q00), r * math.sqrt(q11)
        if not (bx - e0 >= lo0 and bx + e0 <= hi0 and by - e1 >= lo1 and by + e1 <= hi1):
            return False
        if not self.polygons:
            return True
        # the posterior, then the whole sweep bounded by its final covariance (coarse)
        c00, c11 = p00 + length * w00, p11 + length * w11
        s0, s1 = r * math.sqrt(c00), r * math.sqrt(c11)
        post_near = self._box_meets_obstacle(bx - e0, bx + e0, by - e1, by + e1)
        sweep_near = self._box_meets_obstacle(min(ax, bx) - s0, max(ax, bx) + s0,
                                              min(ay, by) - s1, max(ay, by) + s1)
        if not (post_near or sweep_near):
            return True
        xb = np.array([[bx, by]])
        if post_near and not self._capsules_clear(xb, xb, np.asarray(P_next)[None])[0]:
            return False
        if not sweep_near:
            return True
        xa = np.array([[ax, ay]])
        Pa = np.asarray(P)[None]
        C = np.array([[[c00, p01 + length * w01], [float(P[1, 0]) + length * float(W[1, 0]),
                                                    c11]]])
        if self._capsules_clear(xa, xb, C)[0]:
            return True
        return bool(self._pieces_clear(xa, xb, Pa, np.array([length]),
                                       np.asarray(W, dtype=np.float64))[0])

    def _box_meets_obstacle(self, lo0: float, hi0: float, lo1: float, hi1: float) -> bool:
        """Whether the box ``[lo0, hi0] x [lo1, hi1]`` meets some obstacle's box."""
        return bool(np.any((lo0 <= self._aabb_hi[:, 0]) & (hi0 >= self._aabb_lo[:, 0])
                           & (lo1 <= self._aabb_hi[:, 1]) & (hi1 >= self._aabb_lo[:, 1])))

    # ------------------------------------------------------------ 1-D helpers
    def _interval_safe(self, lo_c, hi_c, var_lo, var_hi) -> np.ndarray:
        lo = lo_c - self.radius * np.sqrt(var_lo)
        hi = hi_c + self.radius * np.sqrt(var_hi)
        return self._span_safe(lo, hi)

    def _span_safe(self, lo: FloatArray, hi: FloatArray) -> np.ndarray:
        ok = (lo >= self.bounds[0, 0]) & (hi <= self.bounds[0, 1])
        if self.intervals.shape[0]:
            a, b = self.intervals[:, 0], self.intervals[:, 1]
            hit = (lo[..., None] <= b) & (hi[..., None] >= a)
            ok &= ~np.any(hit, axis=-1)
        return ok

    def _interval_sweep_safe(self, xa, xb, var, grow) -> np.ndarray:
        delta = xb - xa
        hi = _sweep_extreme(xa, delta, var, grow, self.radius)
        lo = -_sweep_extreme(-xa, -delta, var, grow, self.radius)
        return self._span_safe(lo, hi)

    # ------------------------------------------------------------ 2-D helpers
    def _walls_sweep_safe(self, xa, xb, Pa, grow_diag) -> np.ndarray:
        """Exact wall check of the 2-D sweep, per axis (max and min in one call).

        Edges whose coarse box (both ends, the final standard deviations) lies inside the
        bounds pass without the exact sweep: the sweep never leaves that box, since
        ``c0 + s delta <= max(c0, c0 + delta)`` and ``a + b s <= a + b`` for ``b >= 0``.
        """
        var = np.diagonal(Pa, axis1=-2, axis2=-1)
        reach = self.radius * np.sqrt(var + np.maximum(grow_diag, 0.0))
        inside = np.all((np.minimum(xa, xb) - reach >= self.bounds[:, 0])
                        & (np.maximum(xa, xb) + reach <= self.bounds[:, 1]), axis=-1)
        if np.all(inside):
            return inside
        exact = self._walls_sweep_exact(xa, xb, Pa, grow_diag)
        return inside | exact

    def _walls_sweep_exact(self, xa, xb, Pa, grow_diag) -> np.ndarray:
        """The exact per-axis sweep check behind :meth:`_walls_sweep_safe`."""
        var = np.diagonal(Pa, axis1=-2, axis2=-1)
        delta = xb - xa
        ext = _sweep_extreme(
            np.concatenate([xa, -xa], axis=-1),
            np.concatenate([delta, -delta], axis=-1),
            np.concatenate([var, var], axis=-1),
            np.concatenate([grow_diag, grow_diag], axis=-1),
            self.radius,
        )
        hi, lo = ext[..., :2], -ext[..., 2:]
        return np.all((lo >= self.bounds[:, 0]) & (hi <= self.bounds[:, 1]), axis=-1)

    def _capsules_clear(self, a: FloatArray, b: FloatArray, Q: FloatArray) -> np.ndarray:
        """Whether the fixed ellipse ``Q`` swept along ``[a, b]`` misses every obstacle.

        Flat inputs ``(n, 2)``, ``(n, 2)``, ``(n, 2, 2)``; walls are not checked here.
        """
        n = a.shape[0]
        ok = np.ones(n, dtype=bool)
        if n == 0 or not self.polygons:
            return ok
        ext = self.radius * np.sqrt(np.diagonal(Q, axis1=-2, axis2=-1))
        lo = np.minimum(a, b) - ext
        hi = np.maximum(a, b) + ext
        # broad phase: axis-aligned boxes of the capsule against each polygon's
        overlap = (
            (lo[:, None, 0] <= self._aabb_hi[:, 0]) & (hi[:, None, 0] >= self._aabb_lo[:, 0])
            & (lo[:, None, 1] <= self._aabb_hi[:, 1]) & (hi[:, None, 1] >= self._aabb_lo[:, 1])
        )
        qi, pi = np.nonzero(overlap)
        if qi.size == 0:
            return ok
        # narrow phase over every edge of every candidate polygon, in whitened coordinates
        counts = self._edge_count[pi]
        pair_of_edge = np.repeat(np.arange(qi.size), counts)
        offsets = np.arange(pair_of_edge.size) - np.repeat(np.cumsum(counts) - counts, counts)
        edge = self._edge_start[pi][pair_of_edge] + offsets
        # whitening and the capsule's ends once per (query, polygon) pair, then per edge
        # (the same element-wise operations, so the same floats as per edge)
        inv = _whitening(Q[qi])
        w_pair = inv[:, 0, 0], inv[:, 1, 0], inv[:, 1, 1]
        ap, bp = a[qi], b[qi]
        wa, wb = _lower_times(w_pair, ap), _lower_times(w_pair, bp)
        w_edge = tuple(w[pair_of_edge] for w in w_pair)
        ea, eb, pa = self._ea[edge], self._eb[edge], ap[pair_of_edge]
        too_close = _segment_segment_dist2(
            wa[pair_of_edge], wb[pair_of_edge], _lower_times(w_edge, ea), _lower_times(w_edge, eb)
        ) < self.chi2
        # a capsule whose centre segment starts inside a polygon touches it everywhere
        crossed = ray_crossings(pa[:, 0], pa[:, 1], ea[:, 0], ea[:, 1], eb[:, 0], eb[:, 1])
        hits = np.bincount(pair_of_edge, weights=crossed, minlength=qi.size)
        inside = (hits.astype(np.int64) % 2) == 1
        bad_pair = inside | (np.bincount(pair_of_edge, weights=too_close, minlength=qi.size) > 0)
        ok[qi[bad_pair]] = False
        return ok
