"""Optimal sensing along a fixed path: a dynamic program over points x covariance levels.

Given a plan's geometric path (a polyline from the start to a point of the goal box),
only the sensing is left to choose: where to measure and to which posterior. The
distance is fixed, so the cheapest plan on that path is the one with the fewest bits
whose every move-and-sense edge is chi^2-safe. :func:`optimal_sensing` solves it exactly
on a discretisation:

* **points**: the polyline cut into pieces of at most ``spacing`` metres (its corners
  kept); a measurement may happen at any point;
* **levels**: at each point a set of absolute posteriors (:func:`sensing_levels`):
  in 2-D, the covariance with its variance *across* the path clamped to ``v`` and its
  variance along the path that of the never-sensed belief (``P0 + s W``, ``s`` the arc
  length), and isotropic ``v I``; in 1-D, ``v``; ``v`` on a log grid. The last point's
  only level is ``P_max`` (the cheapest posterior in the goal region).

State ``(k, j)``: the last measurement was at point ``k`` and left level ``j``. From it the
robot travels along the path without sensing, its covariance growing as ``Q + s W``, as
far as the sweep stays safe (``reach``, checked piece by piece with
:meth:`~ri_gym.geometry.CollisionChecker.edges_safe`; safety only gets worse with
distance, so one scan finds it); measuring at any point ``m`` up to the reach and leaving
level ``j'`` costs ``info_cost(Q + s_km W, Q'_j')`` bits (:func:`ri_gym.information.info_cost`).
The value of a state is the fewest bits that reach it; the answer is the value of the last
point. Every stretch the program uses is checked, so its plans are safe; the smoother
(:mod:`~ri_gym.baselines.rrt.smoothing`) keeps a result only when its total cost is lower.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ri_gym.information import info_cost
from ri_gym.types import Belief, FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from ri_gym.geometry import CollisionChecker

__all__ = ["SensingPlan", "densify", "optimal_sensing", "sensing_levels", "sensing_waypoints"]

#: Default spacing of the points where a measurement may happen [m].
SPACING = 0.2
#: Default covariance levels per decade of variance (adjacent levels differ by a factor
#: ``10 ** (1 / LEVELS_PER_DECADE)``, i.e. at most ``log2(1.155) / 2 = 0.1`` bits lost).
LEVELS_PER_DECADE = 16


class SensingPlan(NamedTuple):
    """The result of :func:`optimal_sensing`.

    Attributes:
        bits: Total bits of the sensing schedule (``inf`` if no safe schedule exists).
        events: ``(point index, posterior)`` of each measurement, in order; the last is
            the end point with its goal posterior.
    """

    bits: float
    events: tuple[tuple[int, FloatArray], ...]


def densify(corners: FloatArray, spacing: float) -> tuple[FloatArray, np.ndarray]:
    """Cut a polyline into pieces of at most ``spacing``; return points and corner indices."""
    pts = [corners[0]]
    idx = [0]
    for a, b in zip(corners[:-1], corners[1:], strict=True):
        n = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / spacing - 1e-9)))
        for k in range(1, n + 1):
            pts.append(a + (b - a) * (k / n))
        idx.append(len(pts) - 1)
    return np.asarray(pts), np.asarray(idx, dtype=np.int64)


def sensing_levels(
    xs: FloatArray, P0: FloatArray, W: FloatArray, grid: FloatArray
) -> list[FloatArray]:
    """The candidate posteriors at every point of ``xs`` but the first and the last.

    Args:
        xs: ``(n, d)`` the points.
        P0: The start covariance.
        W: Process noise per metre.
        grid: Variances ``v`` [m^2] of the levels.

    Returns:
        ``n - 2`` arrays ``(J_m, d, d)`` of SPD posteriors (see the module docstring).
    """
    d = xs.shape[1]
    seg = np.linalg.norm(np.diff(xs, axis=0), axis=-1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    out = []
    for m in range(1, xs.shape[0] - 1):
        if d == 1:
            out.append(grid[:, None, None].copy())
            continue
        ref = P0 + arc[m] * W  # the never-sensed belief
        t = xs[m + 1] - xs[m]
        t = t / max(float(np.linalg.norm(t)), 1e-300)
        nrm = np.array([-t[1], t[0]])
        along = float(t @ ref @ t)
        across = grid[grid < float(nrm @ ref @ nrm)]
        fam_a = along * np.outer(t, t) + across[:, None, None] * np.outer(nrm, nrm)
        fam_b = grid[:, None, None] * np.eye(2)
        out.append(np.concatenate([fam_a, fam_b]))
    return out


def variance_grid(lo: float, hi: float, per_decade: int = LEVELS_PER_DECADE) -> FloatArray:
    """Log-spaced variances from ``lo`` to ``hi`` [m^2], ``per_decade`` per factor 10."""
    n = max(2, int(math.ceil(per_decade * math.log10(max(hi / lo, 1.0 + 1e-12)))) + 1)
    return np.geomspace(lo, hi, n)


def optimal_sensing(
    checker: CollisionChecker,
    W: FloatArray,
    xs: FloatArray,
    P0: FloatArray,
    levels: list[FloatArray],
    P_end: FloatArray,
    *,
    window: int | None = None,
) -> SensingPlan:
    """The fewest-bits safe sensing schedule along the points ``xs`` (exact on the levels).

    Args:
        checker: The map's collision checker.
        W: Process noise per metre, ``(d, d)``.
        xs: ``(n, d)`` points along the path, ``n >= 2``; consecutive points are joined by
            straight moves.
        P0: The covariance at ``xs[0]``.
        levels: ``n - 2`` arrays ``(J_m, d, d)``: the posteriors allowed at points
            ``1 .. n-2``.
        P_end: The posterior required at the last point.
        window: Consider measurements only at the last ``window`` points within reach of
            each state (and at the end); ``None``: everywhere (exact).

    Returns:
        The :class:`SensingPlan` (``bits = inf`` when no safe schedule exists).
    """
    n, d = xs.shape
    Wm = np.asarray(W, np.float64)
    seg = np.linalg.norm(np.diff(xs, axis=0), axis=-1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    states = [np.asarray(P0, np.float64)[None]] + [np.asarray(q, np.float64) for q in levels]
    states.append(np.asarray(P_end, np.float64)[None])
    # posteriors that are unsafe where they are taken are no states at all
    usable = [np.asarray(checker.beliefs_safe(np.broadcast_to(xs[m], (len(q), d)), q), bool)
              for m, q in enumerate(states)]
    value = [np.full(len(q), np.inf) for q in states]
    back: list[np.ndarray] = [np.full((len(q), 2), -1, dtype=np.int64) for q in states]
    value[0][:] = 0.0 if usable[0][0] else np.inf
    for k in range(n - 1):
        live = np.flatnonzero(np.isfinite(value[k]) & usable[k])
        if live.size == 0:
            continue
        Q = states[k][live]
        # reach: the pieces k -> k+1 -> ... travelled without sensing, all checked at once
        s0, s1 = arc[k:-1] - arc[k], arc[k + 1:] - arc[k]
        A = Q[:, None] + s0[None, :, None, None] * Wm
        Bc = Q[:, None] + s1[None, :, None, None] * Wm
        pieces = n - 1 - k
        ok = checker.edges_safe(np.broadcast_to(xs[k:-1], (live.size, pieces, d)), A,
                                np.broadcast_to(xs[k + 1:], (live.size, pieces, d)), Bc, Wm)
        ok = np.asarray(ok, bool).reshape(live.size, pieces)
        reach = k + np.where(ok.all(axis=1), pieces, np.argmin(ok, axis=1))
        for m in range(k + 1, int(reach.max()) + 1):
            rows = np.flatnonzero(reach >= m)
            if window is not None and m < n - 1:
                rows = rows[reach[rows] - m < window]
            if rows.size == 0:
                continue
            targets = states[m]
            prior = Q[rows] + (arc[m] - arc[k]) * Wm
            bits = info_cost(prior[:, None], targets[None], validate=False)
            total = value[k][live[rows]][:, None] + bits
            total[:, ~usable[m]] = np.inf
            best_row = np.argmin(total, axis=0)
            best = total[best_row, np.arange(len(targets))]
            better = best < value[m]
            if np.any(better):
                value[m][better] = best[better]
                back[m][better, 0] = k
                back[m][better, 1] = live[rows][best_row[better]]
    bits_total = float(value[n - 1][0])
    if not math.isfinite(bits_total):
        return SensingPlan(math.inf, ())
    events: list[tuple[int, FloatArray]] = []
    m, j = n - 1, 0
    while m > 0:
        events.append((m, states[m][j].copy()))
        m, j = int(back[m][j, 0]), int(back[m][j, 1])
    events.reverse()
    return SensingPlan(bits_total, tuple(events))


def sensing_waypoints(
    xs: FloatArray, corners: np.ndarray, P0: FloatArray, W: FloatArray, plan: SensingPlan
) -> tuple[Belief, ...]:
    """The waypoints of a sensing schedule: the corners and the measurement points.

    Between measurements the covariance propagates (``P + s W``), so the waypoints at
    corners without a measurement carry their prior and cost no bits.
    """
    sense = dict(plan.events)
    keep = sorted(set(corners.tolist()) | set(sense))
    seg = np.linalg.norm(np.diff(xs, axis=0), axis=-1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    out = [Belief(xs[0].copy(), np.asarray(P0, np.float64).copy())]
    P, last = np.asarray(P0, np.float64), 0
    for m in keep[1:]:
        prior = P + (arc[m] - arc[last]) * W
        P = sense.get(m, prior)
        P = np.asarray(P, np.float64).copy()
        out.append(Belief(xs[m].copy(), P))
        last = m
    return tuple(out)
