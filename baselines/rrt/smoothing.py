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

Every accepted move keeps all edges safe (checked with the map's
:meth:`CollisionChecker.edges_safe`) and strictly lowers the cost, so the cost never
increases; the start is kept and the last waypoint stays in the goal region.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from baselines.rrt.plan import Plan, path_totals
from ri_gym.information import ri_cost
from ri_gym.types import Belief, FloatArray

__all__ = ["smooth_path", "smooth_plan"]

#: Fractions of the way toward the looser covariance tried by the relax move.
RELAX_STEPS = (1.0, 0.75, 0.5, 0.25, 0.1)
_RTOL = 1e-12


class _Path:
    """Waypoints as arrays, with the per-edge costs."""

    def __init__(self, waypoints: Sequence[Belief], map: Any, alpha: float) -> None:
        self.x = [np.asarray(w.mean, np.float64) for w in waypoints]
        self.P = [np.asarray(w.cov, np.float64) for w in waypoints]
        self.W = np.asarray(map.W, np.float64)
        self.alpha = float(alpha)
        self.checker = map.checker
        self.goal = map.goal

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
            target = self.goal.P_max if last else self.P[k - 1] + dist * self.W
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
        lo = np.asarray(self.goal.min, np.float64)
        hi = np.asarray(self.goal.max, np.float64)
        prev_x, prev_P = self.x[-2], self.P[-2]
        target = np.minimum(np.maximum(prev_x, lo), hi)
        t = np.asarray(RELAX_STEPS)[:, None]
        xs = self.x[-1] + t * (target - self.x[-1])
        P_max = np.asarray(self.goal.P_max, np.float64)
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

    def waypoints(self) -> tuple[Belief, ...]:
        return tuple(Belief(x.copy(), P.copy()) for x, P in zip(self.x, self.P, strict=True))


def smooth_path(
    waypoints: Sequence[Belief], map: Any, alpha: float, *, max_rounds: int = 20
) -> tuple[Belief, ...]:
    """Shortcut and relax a waypoint path (see the module docstring).

    Args:
        waypoints: Beliefs from the start to the goal region, every edge safe.
        map: The :class:`ri_gym.maps.Map` the path lives on.
        alpha: Weight of one bit against one metre.
        max_rounds: Rounds of (shortcut, relax) at most.

    Returns:
        The smoothed waypoints: same first waypoint, last one in the goal region, every
        edge safe, cost never higher.
    """
    if len(waypoints) < 2:
        return tuple(Belief(np.asarray(w.mean, np.float64).copy(),
                            np.asarray(w.cov, np.float64).copy()) for w in waypoints)
    path = _Path(waypoints, map, alpha)
    for _ in range(max_rounds):
        changed = path.shortcut_pass()
        changed |= path.relax_pass()
        changed |= path.end_pass()
        if not changed:
            break
    return path.waypoints()


def smooth_plan(plan: Plan, map: Any, *, extra_seconds: float = 0.0) -> Plan:
    """:func:`smooth_path` applied to a :class:`Plan`; totals recomputed.

    Args:
        plan: A plan on ``map``.
        map: Its map.
        extra_seconds: Time already spent outside this call, added to ``seconds``.

    Returns:
        A new plan with ``smoothed=True`` (the input plan if smoothing did not help).
    """
    t0 = time.perf_counter()
    waypoints = smooth_path(plan.waypoints, map, plan.alpha)
    W = np.asarray(map.W, np.float64)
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
