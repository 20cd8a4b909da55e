"""Path smoothing: shortcut a plan's edges and relax its measurements.

Raw RI-RRT* plans carry needless sense events: every tree node is a measurement. Two
moves, repeated until neither helps, bring plans close to the move-and-sense optimum:

* **Shortcut**: replace the waypoints strictly between ``i`` and ``j > i + 1`` by one
  move-and-sense edge ``z_i -> z_j`` (dropping the intermediate measurements) when that
  edge's sweep is chi^2-safe and it costs less than the sub-path it replaces. From each
  ``i`` the shortcut saving the most is taken.
* **Relax**: sense less at a waypoint -- move its posterior ``P_k`` toward the
  propagated prior ``P_{k-1} + L W`` (toward ``P_max`` for the last waypoint, which
  stays in the goal region since it is a convex combination of two covariances below
  ``P_max``) -- when both edges touching it stay safe and their summed cost drops.
* **End**: slide the last waypoint toward the point of the goal box nearest to its
  predecessor (keeping its covariance or taking ``P_max``), when it stays in the goal
  region, its edge stays safe and costs less.
* **Sensing** (``sensing=True``): once the three moves above stop helping, the whole
  sensing of the path is re-chosen by the dynamic program of
  :mod:`~ri_gym.baselines.rrt.sensing` (the cheapest safe measurements on that geometric path);
  its waypoints replace the path when they cost less, and the moves above run again --
  shortcutting and the program alternate until the cost stops falling.

Every accepted move keeps all edges safe (checked with the map's
:meth:`CollisionChecker.edges_safe`) and strictly lowers the cost, so the cost never
increases; the start is kept and the last waypoint stays in the goal region.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ri_gym.baselines.rrt.plan import Plan, path_totals
from ri_gym.baselines.rrt.sensing import (
    SPACING,
    densify,
    optimal_sensing,
    sensing_levels,
    sensing_waypoints,
    variance_grid,
)
from ri_gym.information import ri_cost
from ri_gym.types import Belief, FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from ri_gym.maps import Map

__all__ = ["ROUTE_TOL", "RouteCandidates", "sense_polyline", "smooth_path", "smooth_plan"]

#: Plans closer than this everywhere (Hausdorff distance, [m]) take the same route;
#: :class:`RouteCandidates` keeps the cheapest plan of each route.
ROUTE_TOL = 0.3

#: Fractions of the way toward the looser covariance tried by the relax move.
RELAX_STEPS = (1.0, 0.75, 0.5, 0.25, 0.1)
#: Default window of the sensing program (measurements at the last few points in reach).
WINDOW = 4
_RTOL = 1e-12


class _Path:
    """Waypoints as arrays, with the per-edge costs."""

    def __init__(self, waypoints: Sequence[Belief], map_: Map, alpha: float) -> None:
        self.x = [np.asarray(w.mean, np.float64) for w in waypoints]
        self.P = [np.asarray(w.cov, np.float64) for w in waypoints]
        self.W = np.asarray(map_.W, np.float64)
        self.alpha = float(alpha)
        self.checker = map_.checker
        self.goal = map_.goal

    def edge_costs(self) -> FloatArray:
        xs, Ps = np.stack(self.x), np.stack(self.P)
        return ri_cost(xs[:-1], xs[1:], Ps[:-1], Ps[1:], self.W, self.alpha, validate=False)

    def shortcut_pass(self) -> bool:
        changed = False
        i = 0
        while i < len(self.x) - 2:
            cum = np.concatenate([[0.0], np.cumsum(self.edge_costs())])
            js = np.arange(i + 2, len(self.x))
            X, P = np.stack([self.x[j] for j in js]), np.stack([self.P[j] for j in js])
            direct = ri_cost(self.x[i], X, self.P[i], P, self.W, self.alpha, validate=False)
            saving = (cum[js] - cum[i]) - direct
            good = saving > _RTOL * max(1.0, float(cum[-1]))
            if np.any(good):
                good[good] = self.checker.edges_safe(self.x[i], self.P[i], X[good], P[good],
                                                     self.W)
            if np.any(good):
                j = int(js[np.argmax(np.where(good, saving, -np.inf))])
                del self.x[i + 1 : j]
                del self.P[i + 1 : j]
                changed = True
            else:
                i += 1
        return changed

    def relax_pass(self) -> bool:
        changed = False
        n = len(self.x)
        t = np.asarray(RELAX_STEPS)[:, None, None]
        for k in range(1, n):
            last = k == n - 1
            dist = float(np.linalg.norm(self.x[k] - self.x[k - 1]))
            target = self.goal.target_cov if last else self.P[k - 1] + dist * self.W
            Q = self.P[k] + t * (np.asarray(target, np.float64) - self.P[k])
            Q = 0.5 * (Q + np.swapaxes(Q, -1, -2))
            before = ri_cost(self.x[k - 1], self.x[k], self.P[k - 1], self.P[k], self.W,
                             self.alpha, validate=False)
            after = ri_cost(self.x[k - 1], self.x[k], self.P[k - 1], Q, self.W, self.alpha,
                            validate=False)
            if not last:
                before = before + ri_cost(self.x[k], self.x[k + 1], self.P[k], self.P[k + 1],
                                          self.W, self.alpha, validate=False)
                after = after + ri_cost(self.x[k], self.x[k + 1], Q, self.P[k + 1], self.W,
                                        self.alpha, validate=False)
            good = (before - after) > _RTOL * max(1.0, float(before))
            if not np.any(good):
                continue
            cand = np.flatnonzero(good)
            ok = self.checker.edges_safe(self.x[k - 1], self.P[k - 1], self.x[k], Q[cand],
                                         self.W)
            if not last:
                ok &= self.checker.edges_safe(self.x[k], Q[cand], self.x[k + 1],
                                              self.P[k + 1], self.W)
            else:
                ok &= np.asarray(self.goal.contains_many(self.x[k], Q[cand]), dtype=bool)
            if np.any(ok):
                c = cand[ok][np.argmin(after[cand[ok]])]
                self.P[k] = Q[c].copy()
                changed = True
        return changed

    def end_pass(self) -> bool:
        """Slide the last waypoint toward the goal-box point nearest to its predecessor."""
        if len(self.x) < 2:
            return False
        lo, hi = (np.asarray(b, np.float64) for b in self.goal.target_box)
        prev_x, prev_P = self.x[-2], self.P[-2]
        target = np.minimum(np.maximum(prev_x, lo), hi)
        t = np.asarray(RELAX_STEPS)[:, None]
        xs = self.x[-1] + t * (target - self.x[-1])
        P_max = np.asarray(self.goal.target_cov, np.float64)  # P_max without a confidence
        X = np.concatenate([xs, xs])
        P = np.concatenate([np.broadcast_to(self.P[-1], (len(xs),) + P_max.shape),
                            np.broadcast_to(P_max, (len(xs),) + P_max.shape)])
        before = float(ri_cost(prev_x, self.x[-1], prev_P, self.P[-1], self.W, self.alpha,
                               validate=False))
        after = ri_cost(prev_x, X, prev_P, P, self.W, self.alpha, validate=False)
        good = (before - after) > _RTOL * max(1.0, before)
        if not np.any(good):
            return False
        cand = np.flatnonzero(good)
        ok = np.asarray(self.goal.contains_many(X[cand], P[cand]), dtype=bool)
        ok &= self.checker.edges_safe(prev_x, prev_P, X[cand], P[cand], self.W)
        if not np.any(ok):
            return False
        c = cand[ok][np.argmin(after[cand[ok]])]
        self.x[-1], self.P[-1] = X[c].copy(), P[c].copy()
        return True

    def cost(self) -> float:
        return float(np.sum(self.edge_costs())) if len(self.x) > 1 else 0.0

    def sensing_pass(self, spacing: float, window: int | None) -> bool:
        """Re-choose all measurements on the current polyline (the sensing program)."""
        if len(self.x) < 2:
            return False
        wp = _sense(np.stack(self.x), self.P[0], self.checker, self.goal, self.W, spacing,
                    window)
        if wp is None:
            return False
        X, P = np.stack([w.mean for w in wp]), np.stack([w.cov for w in wp])
        new = float(np.sum(ri_cost(X[:-1], X[1:], P[:-1], P[1:], self.W, self.alpha,
                                   validate=False)))
        if new >= self.cost() - _RTOL * max(1.0, new):
            return False
        self.x, self.P = list(X), list(P)
        return True

    def waypoints(self) -> tuple[Belief, ...]:
        return tuple(Belief(x.copy(), P.copy()) for x, P in zip(self.x, self.P, strict=True))


def _sense(corners: FloatArray, P0: FloatArray, checker: Any, goal: Any, W: FloatArray,
           spacing: float, window: int | None) -> tuple[Belief, ...] | None:
    """The sensing program on a polyline: its safe waypoints, or ``None`` if it has none."""
    xs, idx = densify(corners, spacing)
    if xs.shape[0] > 400:  # a very long path: coarser points
        xs, idx = densify(corners, spacing * xs.shape[0] / 400)
    P0, P_max = np.asarray(P0, np.float64), np.asarray(goal.target_cov, np.float64)
    length = float(np.sum(np.linalg.norm(np.diff(xs, axis=0), axis=-1)))
    ev = np.linalg.eigvalsh(np.stack([P0, P_max, P0 + length * W]))
    grid = variance_grid(0.25 * float(ev[:2, 0].min()), float(ev[2, -1]))
    levels = sensing_levels(xs, P0, W, grid)
    plan = optimal_sensing(checker, W, xs, P0, levels, P_max, window=window)
    if not math.isfinite(plan.bits):
        return None
    wp = sensing_waypoints(xs, idx, P0, W, plan)
    X, P = np.stack([w.mean for w in wp]), np.stack([w.cov for w in wp])
    ok = checker.edges_safe(X[:-1], P[:-1], X[1:], P[1:], W)
    if not np.all(ok):  # merged stretches that fail the coarser check: keep their points
        kept = np.asarray(sorted(set(idx.tolist()) | {m for m, _ in plan.events}))
        extra = [np.arange(kept[e] + 1, kept[e + 1]) for e in np.flatnonzero(~ok)]
        wp = sensing_waypoints(xs, np.concatenate([kept, *extra]), P0, W, plan)
        X, P = np.stack([w.mean for w in wp]), np.stack([w.cov for w in wp])
        if not np.all(checker.edges_safe(X[:-1], P[:-1], X[1:], P[1:], W)):
            return None
    if not goal.contains(X[-1], P[-1]):
        return None
    return wp


def sense_polyline(corners: FloatArray, P0: FloatArray, map_: Map, *,
                   spacing: float = SPACING, window: int | None = WINDOW
                   ) -> tuple[Belief, ...] | None:
    """The cheapest safe sensing along a geometric polyline, as waypoints.

    Args:
        corners: ``(n, d)`` corners from the start mean to a point of the goal box.
        P0: The covariance at the start.
        map_: The map.
        spacing: Spacing of the measurement points [m].
        window: Window of the sensing program.

    Returns:
        Waypoints whose every edge is safe and whose last belief is in the goal region,
        or ``None`` when the polyline admits no safe sensing. The distance is fixed,
        so the fewest bits are the cheapest plan at any ``alpha``.
    """
    return _sense(np.asarray(corners, np.float64), P0, map_.checker, map_.goal,
                  np.asarray(map_.W, np.float64), spacing, window)


def smooth_path(
    waypoints: Sequence[Belief], map_: Map, alpha: float, *, max_rounds: int = 20,
    sensing: bool = True, spacing: float = SPACING, window: int | None = WINDOW,
    sensing_rounds: int = 4,
) -> tuple[Belief, ...]:
    """Shortcut and relax a waypoint path, alternating with the sensing program.

    Args:
        waypoints: Beliefs from the start to the goal region, every edge safe.
        map_: The :class:`ri_gym.maps.Map` the path lives on.
        alpha: Weight of one bit against one metre.
        max_rounds: Rounds of (shortcut, relax, end) at most, per alternation.
        sensing: Alternate with the sensing program (:mod:`~ri_gym.baselines.rrt.sensing`).
        spacing: Its spacing of the measurement points [m].
        window: Its window (``None``: exact on its levels; the default
            :data:`WINDOW` found the same plans 4-8 times faster on the built-in maps).
        sensing_rounds: Runs of the sensing program at most.

    Returns:
        The smoothed waypoints: same first waypoint, last one in the goal region, every
        edge safe, cost never higher.
    """
    if len(waypoints) < 2:
        return tuple(Belief(np.asarray(w.mean, np.float64).copy(),
                            np.asarray(w.cov, np.float64).copy()) for w in waypoints)
    path = _Path(waypoints, map_, alpha)
    for round_ in range(sensing_rounds + 1):
        for _ in range(max_rounds):
            changed = path.shortcut_pass()
            changed |= path.relax_pass()
            changed |= path.end_pass()
            if not changed:
                break
        if not sensing or round_ == sensing_rounds or \
                not path.sensing_pass(spacing, window):
            break
    return path.waypoints()


def smooth_plan(plan: Plan, map_: Map, *, extra_seconds: float = 0.0,
                sensing: bool = True) -> Plan:
    """:func:`smooth_path` applied to a :class:`Plan`; totals recomputed.

    Args:
        plan: A plan on ``map``.
        map_: Its map.
        extra_seconds: Time already spent outside this call, added to ``seconds``.
        sensing: Alternate with the sensing program (see :func:`smooth_path`).

    Returns:
        A new plan with ``smoothed=True`` (the input plan if smoothing did not help).
    """
    t0 = time.perf_counter()
    waypoints = smooth_path(plan.waypoints, map_, plan.alpha, sensing=sensing)
    W = np.asarray(map_.W, np.float64)
    cost, dist, bits = path_totals(waypoints, W, plan.alpha)
    if cost > plan.cost:  # rounding of the fsum: keep the original
        waypoints, cost, dist, bits = plan.waypoints, plan.cost, plan.distance, plan.bits
    return replace(
        plan,
        cost=cost,
        distance=dist,
        bits=bits,
        waypoints=waypoints,
        smoothed=True,
        seconds=plan.seconds + extra_seconds + time.perf_counter() - t0,
        W=W,
    )


def _same_route(a: Plan, b: Plan) -> bool:
    """Whether two plans run within :data:`ROUTE_TOL` of each other (Hausdorff distance)."""
    from scipy.spatial import cKDTree

    pa, _ = densify(np.stack([w.mean for w in a.waypoints]), 0.5 * ROUTE_TOL)
    pb, _ = densify(np.stack([w.mean for w in b.waypoints]), 0.5 * ROUTE_TOL)
    return bool(max(cKDTree(pb).query(pa)[0].max(), cKDTree(pa).query(pb)[0].max())
                <= ROUTE_TOL)


class RouteCandidates:
    """The cheapest shortcut plan of each of a few distinct routes, for the full smoother.

    Smoothing keeps a plan's corridor, and raw RRT* paths carry needless sense events,
    so a run's raw-best path can lie in a corridor whose smoothed plan is worse than an
    earlier solution's, and the sensing program often reorders routes. The planner
    :meth:`offer` s every new best solution (shortcut only, cheap; as OMPL simplifies
    intermediate solutions); :meth:`best` runs the full smoother (sensing program
    included) on the kept plans and returns the cheapest.

    Args:
        map_: The map the plans live on.
        size: Routes kept at most.
    """

    def __init__(self, map_: Map, size: int) -> None:
        self.map = map_
        self.size = int(size)
        self.plans: list[Plan] = []

    def __len__(self) -> int:
        return len(self.plans)

    def offer(self, raw: Plan) -> None:
        """Shortcut ``raw``; keep it if it is the cheapest of its route and of the best."""
        plan = smooth_plan(raw, self.map, sensing=False)
        same = [i for i, c in enumerate(self.plans) if _same_route(plan, c)]
        if any(self.plans[i].cost <= plan.cost for i in same):
            return
        for i in reversed(same):
            del self.plans[i]
        self.plans.append(plan)
        self.plans.sort(key=lambda p: p.cost)
        del self.plans[self.size:]

    def best(self, final: Plan | None) -> Plan:
        """The full smoother on the kept plans and on ``final`` (the run's best): the best."""
        extra: list[Plan] = []
        if final is not None:
            last = smooth_plan(final, self.map, sensing=False)
            extra = [] if any(c.cost == last.cost for c in self.plans) else [last]
        out: Plan | None = None
        for cand in [*self.plans, *extra]:
            plan = smooth_plan(cand, self.map)
            if out is None or plan.cost < out.cost:
                out = plan
        assert out is not None
        return out
