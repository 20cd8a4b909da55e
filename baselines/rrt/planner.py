"""RI-RRT* (Algorithm 1 of the paper), with a k-d tree index and branch-and-bound.

One iteration of :meth:`RIRRTStar.solve`:

1. **Generate** a belief ``z_i = (x_i, P_i)`` (:class:`~baselines.rrt.sampler.BeliefSampler`).
2. **Nearest** node ``z_near`` in ``D^(z, z') = ||x - x'|| + ||P - P'||_F``
   (:class:`~baselines.rrt.neighbors.NeighborIndex`).
3. **Scale**: ``z_new = z_near + ED_min / D^ (z_i - z_near)`` when ``D^ > ED_min``
   (a convex combination, so ``P_new`` stays SPD).
4. **ObsCheck** of the move-and-sense sweep ``z_near -> z_new``; if unsafe, the
   iteration adds nothing.
5. **Neighbor**: all nodes with ``D^ <= ED_nbors`` (``z_near`` always included); the
   parent is the one minimising ``Path_j + D(z_j, z_new)`` over safe edges
   ``z_j -> z_new``.
6. **Rewire**: each neighbour ``z_j`` whose cost drops through ``z_new`` is re-parented
   if the *reverse* sweep ``z_new -> z_j`` is safe (the cost and the sweep are
   asymmetric); **UpdateDes** then updates all its descendants.
7. **Branch and bound** (``prune``): with ``Path_min`` the best goal node's cost,
   every so often all nodes with ``Path_z + h(z) > Path_min`` are deleted with their
   subtrees -- never a node of the best path. The same bound also rejects, before any
   work, samples that no plan through them could use (informed sampling:
   ``D(z_start, z) + h(z) > Path_min``) and new nodes with ``Path_new + h > Path_min``;
   the search stops early when fewer than one sample in :data:`INFORMED_RATIO` is left.

``h`` is the lower bound of :meth:`RIRRTStar.cost_to_go_bound`.

Two additions to Algorithm 1, both on by default and both switchable:

* ``goal_connect``: new nodes within ``ED_min`` of the goal box also try the one edge
  that ends a plan most cheaply (to the box, sensing down to exactly ``P_max``).
* ``batch``: iterations run in vectorised rounds of up to :data:`MAX_BATCH` samples, each
  connected to the tree as it stood at the start of its round (all ObsChecks and costs
  of a round are one batched call each); while the tree is small the rounds hold one
  sample, and ``batch=1`` is Algorithm 1 to the letter.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from functools import lru_cache
from typing import Any

import numpy as np

from baselines.rrt.config import NoPlanFound, PlannerConfig, Progress
from baselines.rrt.neighbors import NeighborIndex, belief_distance, embed
from baselines.rrt.plan import Plan, path_totals
from baselines.rrt.sampler import BeliefSampler, default_cov_range
from baselines.rrt.tree import SearchTree, TreeView
from ri_gym.information import info_cost, ri_cost
from ri_gym.types import Belief, FloatArray

__all__ = ["NoPlanFound", "PlannerConfig", "Progress", "RIRRTStar", "default_radius"]

#: Expected neighbours per query, per dimension ``d``, among :data:`REFERENCE_NODES`
#: uniformly spread beliefs; for a budget of ``N`` nodes the default radius expects
#: ``TARGET_NEIGHBORS[d] * log N / log REFERENCE_NODES`` of them (k-nearest RRT*'s
#: ``k ~ log n``). Tuned: in 1-D raw plans come within ~0.3 % of the single-wedge optimum
#: at 10,000 nodes; in 2-D 10,000 nodes of ``multi_obstacle`` take about 2 s on 2 cores
#: (smoothing removes the sense events the smaller neighbourhoods leave).
TARGET_NEIGHBORS = {1: 60, 2: 24}
REFERENCE_NODES = 10_000
#: Iterations between two branch-and-bound passes (run only when the best cost dropped).
PRUNE_EVERY = 200
#: Largest automatic batch (samples per vectorised round).
MAX_BATCH = 64
#: Iterations between two progress callbacks (one also follows every new best cost).
REPORT_EVERY = 100
#: The search stops (converged) once fewer than one sample in this many could still
#: improve the best plan, i.e. the informed set ``D(z_start, z) + h(z) <= Path_min`` is
#: nearly empty.
INFORMED_RATIO = 200
_REWIRE_RTOL = 1e-12


def default_radius(map: Any, cov_range: tuple[float, float], max_nodes: int) -> float:
    """The default ``ED_nbors`` for a tree budget of ``N = max_nodes``.

    The quantile ``k / N`` of the pairwise metric distance between 500 beliefs drawn
    like the planner's samples (from a fixed seed, so it depends only on the map,
    ``cov_range`` and ``N``; cached), with ``k = TARGET_NEIGHBORS[d] log N / log
    REFERENCE_NODES`` expected neighbours; capped at a fifth of the map's diagonal.
    """
    try:
        dist = _cached_distances(map, (float(cov_range[0]), float(cov_range[1])))
    except TypeError:  # an unhashable map-like object
        dist = _distances(map, cov_range)
    n = max(int(max_nodes), 2)
    k = TARGET_NEIGHBORS.get(int(map.dim), 24) * math.log(n) / math.log(REFERENCE_NODES)
    bounds = np.asarray(map.bounds, np.float64)
    cap = 0.2 * float(np.linalg.norm(bounds[:, 1] - bounds[:, 0]))
    return float(min(np.quantile(dist, min(k / n, 1.0)), cap))


def _distances(map: Any, cov_range: tuple[float, float]) -> FloatArray:
    sampler = BeliefSampler(map, cov_range, 0.0, np.random.default_rng(20240601), block=500)
    pts = sampler.draw(500)
    xs = np.stack([s.x for s in pts])
    Ps = np.stack([s.P for s in pts])
    iu = np.triu_indices(len(pts), k=1)
    dist = belief_distance(xs[iu[0]], Ps[iu[0]], xs[iu[1]], Ps[iu[1]])
    dist.sort()
    dist.setflags(write=False)
    return dist


_cached_distances = lru_cache(maxsize=16)(_distances)


class RIRRTStar:
    """The RI-RRT* planner on one map.

    Args:
        map: The :class:`ri_gym.maps.Map` (bounds, obstacles, start, goal, W, chi^2).
        config: The parameters.
        rng: The generator every random draw comes from.
        seed: The seed ``rng`` was made from, recorded in the plans (optional).

    Raises:
        ValueError: If the start belief is not chi^2-safe.
    """

    def __init__(
        self,
        map: Any,
        config: PlannerConfig,
        rng: np.random.Generator,
        *,
        seed: int | None = None,
    ) -> None:
        if not isinstance(config, PlannerConfig):
            raise ValueError(f"config must be a PlannerConfig, got {type(config).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy Generator, got {type(rng).__name__}")
        self.map = map
        self.config = config
        self.rng = rng
        self.seed = seed
        self.checker = map.checker
        self.W = np.asarray(map.W, np.float64)
        self.alpha = float(config.alpha)
        self.dim = int(map.dim)
        self.goal = map.goal
        self._goal_lo = np.asarray(map.goal.min, np.float64)
        self._goal_hi = np.asarray(map.goal.max, np.float64)
        self._P_max = np.asarray(map.goal.P_max, np.float64)
        start = Belief(np.asarray(map.start.mean, np.float64), np.asarray(map.start.cov,
                                                                        np.float64))
        if not bool(self.checker.beliefs_safe(start.mean, start.cov)):
            raise ValueError("the start belief's chi^2 ellipse touches an obstacle or wall")
        self.start = start
        cov_range = config.cov_range or default_cov_range(map)
        self.cov_range = (float(cov_range[0]), float(cov_range[1]))
        self.neighbor_radius = float(
            config.neighbor_radius or default_radius(map, self.cov_range, config.max_nodes)
        )
        self.step = float(config.step or self.neighbor_radius)
        self.belief_dim = self.dim + self.dim * (self.dim + 1) // 2
        n_max = max(int(config.max_nodes), 2)
        self._gamma = self.neighbor_radius / (math.log(n_max) / n_max) ** (1.0 / self.belief_dim)
        self.sampler = BeliefSampler(map, self.cov_range, config.goal_bias, rng)
        if config.prune:
            self.sampler.score = self._informed_score
        self._exhausted = False
        #: Candidate parent edges examined so far (diagnostics: mean neighbours per sample).
        self.candidate_pairs = 0
        cap = int(config.max_nodes) + 16
        self._tree = SearchTree(start, capacity=cap)
        self.index = NeighborIndex(self.dim, capacity=cap)
        self.index.add(start.mean, start.cov)
        self._goal_nodes: list[int] = []
        if self.goal.contains(start.mean, start.cov):
            self._goal_nodes.append(0)
        self.best_node = 0 if self._goal_nodes else -1
        self.best_cost = 0.0 if self._goal_nodes else math.inf
        self.iterations = 0
        self.nodes = 1
        self.pruned = 0
        self._hist_cost: list[float] = []
        self._solved = False
        self._smoothed: Plan | None = None
        self._smoothed_from = math.inf  # raw best cost whose path was smoothed last

    # ------------------------------------------------------------------ views
    @property
    def tree(self) -> TreeView:
        """Read-only view of the live tree: positions, covs, parents, costs, ids."""
        return self._tree.view()

    @property
    def search_tree(self) -> SearchTree:
        """The mutable tree (for tests and diagnostics; do not modify)."""
        return self._tree

    @property
    def history(self) -> tuple[np.ndarray, FloatArray]:
        """``(iterations, best_cost)`` after every iteration (``inf`` before a solution)."""
        cost = np.asarray(self._hist_cost, dtype=np.float64)
        return np.arange(1, cost.size + 1), cost

    def radius(self, n: int) -> float:
        """``ED_nbors`` for a tree of ``n`` nodes (fixed, or RRT*'s shrinking radius)."""
        if not self.config.shrinking_radius:
            return self.neighbor_radius
        n = max(n, 2)
        return self._gamma * (math.log(n) / n) ** (1.0 / self.belief_dim)

    def cost_to_go_bound(self, x: FloatArray, P: FloatArray) -> FloatArray:
        """Admissible, consistent lower bound ``h(z)`` of the cost from ``z`` to the goal.

        ``h(x, P) = L + alpha * info_cost(P + L W, P_max)`` with ``L`` the Euclidean
        distance from ``x`` to the goal box.

        Why it is a lower bound: in free space the move-and-sense edge is the cheapest
        path between two beliefs (the RI cost satisfies the triangle inequality, paper
        Sec. III-D), so any path from ``z`` to a goal belief ``(x', P')`` costs at least
        ``D(z, (x', P')) = ||x' - x|| + alpha * info(P + ||x' - x|| W, P')``; obstacles
        only remove paths, so this holds on every map. ``info`` decreases as ``P'``
        grows and every goal ``P' <= P_max``, so ``P' = P_max`` is cheapest; ``info``
        grows with the prior ``P + l W`` (``l = ||x' - x||``), and ``||x' - x|| >= L``,
        so both terms are smallest at ``l = L``. The same triangle inequality makes
        ``h`` consistent (``h(z) <= D(z, z') + h(z')``), so ``Path + h`` never decreases
        from a node to its children.

        Args:
            x: Positions ``(..., d)``.
            P: Covariances ``(..., d, d)``.

        Returns:
            The bounds, of the batch shape.
        """
        xa = np.asarray(x, np.float64)
        gap = np.maximum(np.maximum(self._goal_lo - xa, xa - self._goal_hi), 0.0)
        L = np.linalg.norm(gap, axis=-1)
        prior = np.asarray(P, np.float64) + L[..., None, None] * self.W
        return L + self.alpha * info_cost(prior, self._P_max, validate=False)

    # ------------------------------------------------------------------- loop
    def solve(self, callback: Callable[[Progress], None] | None = None) -> Plan:
        """Grow the tree until the node, iteration or time budget is spent.

        Calling it again continues the search with the budgets counted from the start.

        Args:
            callback: Called with a :class:`Progress` every :data:`REPORT_EVERY`
                iterations, after each new best cost, and once at the end.

        Returns:
            The best plan (the start-to-goal path of the best goal node).

        Raises:
            NoPlanFound: If no node reached the goal region.
        """
        cfg = self.config
        t0 = time.perf_counter()
        max_nodes, max_it = int(cfg.max_nodes), cfg.iteration_budget
        deadline = math.inf if cfg.time_limit is None else t0 + float(cfg.time_limit)
        last_prune_best, last_prune_it = math.inf, -PRUNE_EVERY
        next_report = self.iterations + REPORT_EVERY
        while self.nodes < max_nodes and self.iterations < max_it and self.best_cost > 0.0:
            if self._exhausted or time.perf_counter() >= deadline:
                break
            budget = min(self.batch_size(), max_it - self.iterations, max_nodes - self.nodes)
            before = self.best_cost
            done, improved = self._round(budget)
            self.iterations += done
            if done:
                self._hist_cost.extend([before] * (done - 1) + [self.best_cost])
            if (
                cfg.prune
                and self.best_cost < last_prune_best
                and self.iterations - last_prune_it >= PRUNE_EVERY
            ):
                self.prune()
                last_prune_best, last_prune_it = self.best_cost, self.iterations
            if improved and cfg.smooth:
                self._keep_smoothed()
            if callback is not None and (improved or self.iterations >= next_report):
                next_report = self.iterations + REPORT_EVERY
                callback(Progress(self.iterations, self.nodes, self.best_cost,
                                  time.perf_counter() - t0))
        seconds = time.perf_counter() - t0
        if callback is not None:
            callback(Progress(self.iterations, self.nodes, self.best_cost, seconds))
        if self.best_node < 0:
            raise NoPlanFound(
                f"no plan reached the goal region of map {self.map.name!r} within "
                f"{self.iterations} iterations and {self.nodes} nodes ({seconds:.1f} s)",
                iterations=self.iterations, nodes=self.nodes, seconds=seconds,
            )
        if not cfg.smooth:
            return self.best_plan(seconds=seconds)
        self._keep_smoothed()
        assert self._smoothed is not None
        return replace(self._smoothed, nodes=self.nodes, iterations=self.iterations,
                       seconds=time.perf_counter() - t0)

    def _keep_smoothed(self) -> None:
        """Smooth the current best path; keep it if it beats every smoothed one so far.

        Smoothing keeps a plan's corridor, and raw RRT* paths carry needless sense
        events, so the raw-best path of a run can lie in a corridor whose smoothed plan
        is worse than an earlier solution's. Smoothing every new best solution (as
        OMPL simplifies intermediate solutions) and keeping the cheapest result makes
        the returned plan the best smoothed solution the search has seen.
        """
        from baselines.rrt.smoothing import smooth_plan

        if self.best_cost == self._smoothed_from:
            return  # this best path was smoothed when it was found
        self._smoothed_from = self.best_cost
        plan = smooth_plan(self.best_plan(), self.map)
        if self._smoothed is None or plan.cost < self._smoothed.cost:
            self._smoothed = plan

    def best_plan(self, seconds: float = 0.0) -> Plan:
        """The current best path as a :class:`Plan` (raises NoPlanFound if none)."""
        if self.best_node < 0:
            raise NoPlanFound(f"no plan reached the goal region of map {self.map.name!r}",
                              iterations=self.iterations, nodes=self.nodes)
        ids = self._tree.path(self.best_node)
        t = self._tree
        waypoints = tuple(Belief(t.x[i].copy(), t.P[i].copy()) for i in ids)
        cost, dist, bits = path_totals(waypoints, self.W, self.alpha)
        return Plan(
            map_name=self.map.name,
            alpha=self.alpha,
            cost=cost,
            distance=dist,
            bits=bits,
            nodes=self.nodes,
            iterations=self.iterations,
            seed=self.seed,
            seconds=seconds,
            waypoints=waypoints,
            smoothed=False,
            map_fingerprint=self.map.fingerprint(),
            W=self.W.copy(),
        )

    def _informed_score(self, xs: FloatArray, Ps: FloatArray) -> FloatArray:
        """Lower bound of any plan through each sample: ``D(z_start, z) + h(z)``."""
        g = ri_cost(self.start.mean, xs, self.start.cov, Ps, self.W, self.alpha,
                    validate=False)
        return g + self.cost_to_go_bound(xs, Ps)

    def batch_size(self) -> int:
        """Samples per round: ``config.batch``, or ``clip(nodes // 64, 1, MAX_BATCH)``."""
        if self.config.batch is not None:
            return int(self.config.batch)
        return int(min(MAX_BATCH, max(1, self.nodes // 64)))

    def _round(self, budget: int) -> tuple[int, bool]:
        """Run up to ``budget`` iterations of Algorithm 1 as one vectorised round.

        Every sample of the round is connected to the tree as it stood at the start
        of the round (with one sample per round this is Algorithm 1 exactly).

        Returns:
            ``(iterations done, whether the best cost dropped)``.
        """
        t = self._tree
        W, alpha, d = self.W, self.alpha, self.dim
        cfg = self.config
        informed = cfg.prune and self.best_node >= 0
        threshold = self.best_cost if informed else math.inf
        xs, Ps = self.sampler.take(budget, threshold, limit=INFORMED_RATIO * budget)
        B = xs.shape[0]
        if B < budget:
            self._exhausted = True
        if B == 0:
            return 0, False
        near, d_near = self.index.nearest_many(embed(xs, Ps))
        far = d_near > self.step
        frac = np.where(far, self.step / np.maximum(d_near, 1e-300), 1.0)
        x_near, P_near = t.x[near], t.P[near]
        x_new = np.where(far[:, None], x_near + frac[:, None] * (xs - x_near), xs)
        P_new = np.where(far[:, None, None], P_near + frac[:, None, None] * (Ps - P_near), Ps)
        if cfg.propagate_bias > 0:
            # no-sense extensions: step towards the sampled position only, and take the
            # covariance z_near propagates to there (the edge z_near -> z_new is free of
            # bits), so that the tree holds the long unsensed stretches optimal plans have
            prop = self.rng.random(B) < cfg.propagate_bias
            dx = xs[prop] - x_near[prop]
            dlen = np.sqrt(np.sum(dx * dx, axis=-1))
            scale = np.minimum(1.0, self.step / np.maximum(dlen, 1e-300))
            x_new[prop] = x_near[prop] + scale[:, None] * dx
            P_new[prop] = P_near[prop] + (scale * dlen)[:, None, None] * W
        rows, ids, _ = self.index.within_many(embed(x_new, P_new), self.radius(self.nodes))
        # z_near is always a candidate parent
        key = np.unique(np.concatenate([rows * t.size + ids, np.arange(B) * t.size + near]))
        rows, ids = key // t.size, key % t.size
        near_pair = np.searchsorted(key, np.arange(B) * t.size + near)
        first = np.searchsorted(rows, np.arange(B))
        self.candidate_pairs += ids.size
        X, P = t.x[ids], t.P[ids]
        xb, Pb = x_new[rows], P_new[rows]
        n = ids.size
        # forward edges z_j -> z_new and reverse edges z_new -> z_j, costed in one call
        both = ri_cost(np.concatenate([X, xb]), np.concatenate([xb, X]),
                       np.concatenate([P, Pb]), np.concatenate([Pb, P]), W, alpha,
                       validate=False)
        fwd, rev = both[:n], both[n:]
        cost_ids = t.cost[ids]
        through = cost_ids + fwd
        lower = np.minimum.reduceat(through, first)  # Path_new for the best parent
        h = self.cost_to_go_bound(x_new, P_new)
        active = d_near > 0.0
        if informed:  # branch and bound: these could never improve the best plan
            active &= lower + h <= self.best_cost
        # goal connection: z_new -> (x_new projected on the goal box, P_max)
        gx = np.minimum(np.maximum(x_new, self._goal_lo), self._goal_hi)
        connect = np.zeros(B, dtype=bool)
        if cfg.goal_connect:
            connect = active & (np.linalg.norm(x_new - gx, axis=-1) <= self.step)
        # rewire candidates under the most optimistic Path_new, checked in the same call
        gain = cost_ids - (lower[rows] + rev)
        cand = np.flatnonzero(active[rows] & (gain > _REWIRE_RTOL * np.maximum(cost_ids, 1.0)))
        pf = np.flatnonzero(active[rows])
        gc = np.flatnonzero(connect)
        nf, nc = pf.size, cand.size
        if nf == 0:
            return B, False
        P_goal = np.broadcast_to(self._P_max, (gc.size, d, d))
        safe = self.checker.edges_safe(
            np.concatenate([X[pf], x_new[rows[cand]], x_new[gc]]),
            np.concatenate([P[pf], P_new[rows[cand]], P_new[gc]]),
            np.concatenate([xb[pf], X[cand], gx[gc]]),
            np.concatenate([Pb[pf], P[cand], P_goal]),
            W,
        )
        fwd_safe = np.zeros(n, dtype=bool)
        fwd_safe[pf] = safe[:nf]
        rev_safe, goal_safe = safe[nf : nf + nc], safe[nf + nc :]
        accept = active & fwd_safe[near_pair]  # ObsCheck(z_near, z_new)
        through = np.where(fwd_safe, through, np.inf)
        order = np.lexsort((through, rows))
        parent_pair = order[np.searchsorted(rows[order], np.arange(B))]
        max_nodes = int(cfg.max_nodes)
        new_id = np.full(B, -1, dtype=np.int64)
        for b in np.flatnonzero(accept).tolist():
            if self.nodes >= max_nodes:
                break
            pp = int(parent_pair[b])
            parent = int(ids[pp])
            if informed and t.cost[parent] + fwd[pp] + h[b] > self.best_cost:
                continue
            new_id[b] = t.add(x_new[b], P_new[b], parent, float(fwd[pp]))
            self.nodes += 1
        added = np.flatnonzero(new_id >= 0)
        if added.size == 0:
            return B, False
        self.index.add_many(x_new[added], P_new[added])
        # rewire: neighbours whose cost drops through z_new, if the reverse sweep is safe
        rewired = False
        cost = t.cost
        for c, ok in zip(cand.tolist(), rev_safe.tolist(), strict=True):
            if not ok:
                continue
            new = int(new_id[rows[c]])
            node = int(ids[c])
            if new < 0 or node == t.parent[new]:
                continue
            if cost[node] - (cost[new] + rev[c]) > _REWIRE_RTOL * max(cost[node], 1.0):
                t.set_parent(node, new, float(rev[c]), check=False)
                rewired = True
        # goal membership of the new nodes, then goal connections
        in_box = np.all((x_new[added] >= self._goal_lo) & (x_new[added] <= self._goal_hi),
                        axis=-1)
        is_goal = np.zeros(added.size, dtype=bool)
        if np.any(in_box):
            is_goal[in_box] = self.goal.contains_many(x_new[added][in_box],
                                                      P_new[added][in_box])
        self._goal_nodes.extend(new_id[added[is_goal]].tolist())
        goal_rows = gc[goal_safe]
        goal_rows = goal_rows[(new_id[goal_rows] >= 0) & ~np.isin(goal_rows, added[is_goal])]
        if goal_rows.size:
            edge = ri_cost(x_new[goal_rows], gx[goal_rows], P_new[goal_rows], self._P_max, W,
                           alpha, validate=False)
            ok = self.goal.contains_many(gx[goal_rows], P_goal[: goal_rows.size])
            g_ids = []
            for b, e, good in zip(goal_rows.tolist(), edge.tolist(), ok.tolist(), strict=True):
                new = int(new_id[b])
                if good and self.nodes < max_nodes and cost[new] + e < self.best_cost:
                    g_ids.append(t.add(gx[b], self._P_max, new, e))
                    self.nodes += 1
            if g_ids:
                self.index.add_many(t.x[g_ids], t.P[g_ids])
                self._goal_nodes.extend(g_ids)
        improved = False
        if self._goal_nodes and (rewired or added.size):
            goal_ids = np.asarray(self._goal_nodes)
            costs = cost[goal_ids]
            j = int(np.argmin(costs))
            if costs[j] < self.best_cost:
                self.best_cost = float(costs[j])
                self.best_node = int(goal_ids[j])
                improved = True
        return B, improved

    def prune(self) -> int:
        """Branch and bound: delete nodes with ``Path_z + h(z) > Path_min``.

        The nodes of the best path are never deleted (for them ``Path_z + h(z) <=
        Path_min`` holds anyway since ``h`` is admissible; they are protected
        explicitly against rounding). Returns the number of nodes deleted.
        """
        if self.best_node < 0:
            return 0
        t = self._tree
        ids = np.flatnonzero(t.alive[: t.size])
        f = t.cost[ids] + self.cost_to_go_bound(t.x[ids], t.P[ids])
        bad = f > self.best_cost * (1.0 + 1e-9) + 1e-12
        if not np.any(bad):
            return 0
        protected = np.zeros(t.size, dtype=bool)
        protected[self._tree.path(self.best_node)] = True
        bad &= ~protected[ids]
        roots = ids[bad]
        # only subtree roots whose parent stays (the rest go with their ancestors)
        parent_bad = np.zeros(t.size, dtype=bool)
        parent_bad[roots] = True
        top = roots[~parent_bad[np.maximum(t.parent[roots], 0)]]
        removed = t.remove_subtrees(top.tolist())
        if removed.size == 0:
            return 0
        self.index.remove(removed)
        alive = t.alive
        self._goal_nodes = [g for g in self._goal_nodes if alive[g]]
        self.pruned += int(removed.size)
        return int(removed.size)
