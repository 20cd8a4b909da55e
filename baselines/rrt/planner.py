"""RI-RRT* (Algorithm 1 of the paper), with a k-d tree index and branch-and-bound.

One iteration of :meth:`RIRRTStar.solve`:

1. **Generate** a belief ``z_i = (x_i, P_i)``
   (:class:`~ri_gym.baselines.rrt.sampler.BeliefSampler`).
2. **Nearest** node ``z_near`` in ``D^(z, z') = ||x - x'|| + ||P - P'||_F``
   (:class:`~ri_gym.baselines.rrt.neighbors.NeighborIndex`).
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
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ri_gym.baselines.rrt.config import NoPlanFound, PlannerConfig, Progress
from ri_gym.baselines.rrt.neighbors import (
    BeliefMetric,
    NeighborIndex,
    default_cov_scale,
    default_radius,
)
from ri_gym.baselines.rrt.plan import Plan, path_totals
from ri_gym.baselines.rrt.sampler import BeliefSampler, default_cov_range
from ri_gym.baselines.rrt.smoothing import RouteCandidates
from ri_gym.baselines.rrt.steering import no_sense_moves, scale, sense_then_extend
from ri_gym.baselines.rrt.tree import SearchTree, TreeView
from ri_gym.information import info_cost, ri_cost
from ri_gym.types import Belief, FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from ri_gym.maps import Map

__all__ = ["NoPlanFound", "PlannerConfig", "Progress", "RIRRTStar", "default_radius"]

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
#: Refused extensions per round that try sense-then-extend (each costs a bisection).
MAX_SENSED_PER_ROUND = 2
#: Shortcut solutions that :meth:`RIRRTStar.solve` hands to the full smoother.
SMOOTH_CANDIDATES = 4
_REWIRE_RTOL = 1e-12


class _Pairs(NamedTuple):
    """The candidate parent edges of a round: (sample row, tree node) pairs, by row."""

    rows: np.ndarray  # sample row of each pair
    ids: np.ndarray  # tree node of each pair
    near_pair: np.ndarray  # (B,) the pair of each row's z_near
    fwd: FloatArray  # D(z_j, z_new)
    rev: FloatArray  # D(z_new, z_j)
    through: FloatArray  # Path_j + D(z_j, z_new)
    lower: FloatArray  # (B,) the smallest ``through`` of each row (safe or not)


class RIRRTStar:
    """The RI-RRT* planner on one map.

    Args:
        map_: The :class:`ri_gym.maps.Map` (bounds, obstacles, start, goal, W, chi^2).
        config: The parameters.
        rng: The generator every random draw comes from.
        seed: The seed ``rng`` was made from, recorded in the plans (optional).

    Raises:
        ValueError: If the start belief is not chi^2-safe.
    """

    def __init__(
        self,
        map_: Map,
        config: PlannerConfig,
        rng: np.random.Generator,
        *,
        seed: int | None = None,
    ) -> None:
        if not isinstance(config, PlannerConfig):
            raise ValueError(f"config must be a PlannerConfig, got {type(config).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy Generator, got {type(rng).__name__}")
        self.map = map_
        self.config = config
        self.rng = rng
        self.seed = seed
        self.checker = map_.checker
        self.W = np.asarray(map_.W, np.float64)
        self.alpha = float(config.alpha)
        self.dim = int(map_.dim)
        self.goal = map_.goal
        self._goal_lo = np.asarray(map_.goal.min, np.float64)
        self._goal_hi = np.asarray(map_.goal.max, np.float64)
        self._target_lo, self._target_hi = map_.goal.target_box
        #: the goal-connection posterior: P_max, or tighter for a confident goal
        self._P_goal = np.asarray(map_.goal.target_cov, np.float64)
        self._P_max = np.asarray(map_.goal.P_max, np.float64)
        start = Belief(np.asarray(map_.start.mean, np.float64), np.asarray(map_.start.cov,
                                                                        np.float64))
        if not bool(self.checker.beliefs_safe(start.mean, start.cov)):
            raise ValueError("the start belief's chi^2 ellipse touches an obstacle or wall")
        self.start = start
        cov_range = config.cov_range or default_cov_range(map_)
        self.cov_range = (float(cov_range[0]), float(cov_range[1]))
        self.metric = BeliefMetric(
            config.metric, config.cov_scale or default_cov_scale(map_, self.cov_range))
        self.neighbor_radius = float(
            config.neighbor_radius
            or default_radius(map_, self.cov_range, config.max_nodes, self.metric)
        )
        self.step = float(config.step or self.neighbor_radius)
        self.belief_dim = self.dim + self.dim * (self.dim + 1) // 2
        n_max = max(int(config.max_nodes), 2)
        self._gamma = self.neighbor_radius / (math.log(n_max) / n_max) ** (1.0 / self.belief_dim)
        self.sampler = BeliefSampler(map_, self.cov_range, config.goal_bias, rng)
        if config.prune and config.informed:
            self.sampler.score = self._informed_score
        self._exhausted = False
        #: Candidate parent edges examined so far (diagnostics: mean neighbours per sample).
        self.candidate_pairs = 0
        cap = int(config.max_nodes) + 16
        self._tree = SearchTree(start, capacity=cap)
        self.index = NeighborIndex(self.dim, capacity=cap, embedding=self.metric.embed)
        self.index.add(start.mean, start.cov)
        self._goal_nodes: list[int] = []
        if self.goal.contains(start.mean, start.cov):
            self._goal_nodes.append(0)
        self.best_node = 0 if self._goal_nodes else -1
        self.best_cost = 0.0 if self._goal_nodes else math.inf
        self.iterations = 0
        self.nodes = 1
        self.pruned = 0
        #: Extensions made by sense-then-extend (each added two nodes).
        self.sensed_extensions = 0
        self._pending = False  # nodes added outside the round's main insertion
        self._rewire_cand = np.zeros(0, dtype=np.int64)
        self._ste_used = np.zeros(cap + 2, dtype=bool)  # nodes sense-then-extend came from
        self._hist_cost: list[float] = []
        self._solved = False
        self._candidates = RouteCandidates(map_, SMOOTH_CANDIDATES + int(config.route_seeds))
        self._seeded = False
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
        if cfg.smooth:
            self._offer_seeds()
        if self.best_node < 0 and len(self._candidates) and cfg.smooth:
            # no tree path reached the goal, but a seeded route did
            return replace(self._candidates.best(None), nodes=self.nodes,
                           iterations=self.iterations, seconds=time.perf_counter() - t0)
        if self.best_node < 0:
            raise NoPlanFound(
                f"no plan reached the goal region of map {self.map.name!r} within "
                f"{self.iterations} iterations and {self.nodes} nodes ({seconds:.1f} s)",
                iterations=self.iterations, nodes=self.nodes, seconds=seconds,
            )
        if not cfg.smooth:
            return self.best_plan(seconds=seconds)
        return replace(self._best_smoothed(), nodes=self.nodes, iterations=self.iterations,
                       seconds=time.perf_counter() - t0)

    def _keep_smoothed(self) -> None:
        """Shortcut the current best path into the route candidates (once per best cost)."""
        if self.best_cost == self._smoothed_from:
            return  # this best path was smoothed when it was found
        self._smoothed_from = self.best_cost
        self._candidates.offer(self.best_plan())

    def _offer_seeds(self) -> None:
        """Offer the route seeds to the route candidates (once per planner)."""
        if self._seeded or self.config.route_seeds <= 0 or self.map.dim != 2 or \
                self.best_cost <= 0.0:  # (a start in the goal region needs no route)
            return
        from ri_gym.baselines.rrt.routes import seed_plans

        self._seeded = True
        for plan in seed_plans(self.map, self.alpha, int(self.config.route_seeds), self.seed):
            self._candidates.offer(plan)

    def _best_smoothed(self) -> Plan:
        """The full smoother on the route candidates and the final best path: the best."""
        self._keep_smoothed()
        return self._candidates.best(self.best_plan())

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

    # ------------------------------------------------------------ one round
    def _round(self, budget: int) -> tuple[int, bool]:
        """Run up to ``budget`` iterations of Algorithm 1 as one vectorised round.

        Every sample of the round is connected to the tree as it stood at the start
        of the round (with one sample per round this is Algorithm 1 exactly). The steps
        are the methods below, in order: Generate, Nearest + Scale, Neighbor, edge costs,
        ObsCheck (one batched call), parent choice and insertion, sense-then-extend for
        the extensions ObsCheck refused, rewire (with UpdateDes), goal bookkeeping.

        Returns:
            ``(iterations done, whether the best cost dropped)``.
        """
        xs, Ps = self._generate(budget)
        B = xs.shape[0]
        if B == 0:
            return 0, False
        near, d_near, x_new, P_new = self._extend(xs, Ps)
        pairs = self._neighbours(near, x_new, P_new)
        h = self.cost_to_go_bound(x_new, P_new)
        active = d_near > 0.0
        if self._bounded:  # branch and bound: these could never improve the best plan
            active &= pairs.lower + h <= self.best_cost
        if not np.any(active[pairs.rows]):
            return B, False
        fwd_safe, rev_safe, goal_rows = self._check_edges(pairs, active, x_new, P_new)
        new_id = self._insert(pairs, fwd_safe, active, x_new, P_new, h)
        if self.config.sense_extend:
            refused = np.flatnonzero(active & ~fwd_safe[pairs.near_pair])
            # each node senses-then-extends once at most (else they pile up at corridors)
            refused = refused[~self._ste_used[near[refused]]]
            refused = refused[np.unique(near[refused], return_index=True)[1]]
            if refused.size > MAX_SENSED_PER_ROUND:
                refused = np.sort(self.rng.choice(refused, MAX_SENSED_PER_ROUND, replace=False))
            self._sense_then_extend(near[refused], x_new[refused])
        added = np.flatnonzero(new_id >= 0)
        if added.size:
            self.index.add_many(x_new[added], P_new[added])
        rewired = self._rewire(pairs, rev_safe, new_id)
        if added.size:
            self._record_goal_nodes(new_id[added])
            self._connect_goal(new_id[goal_rows])
        return B, self._update_best(rewired or added.size > 0 or bool(self._pending))

    @property
    def _bounded(self) -> bool:
        """Whether the informed bound applies this round (a solution exists)."""
        return self.config.prune and self.config.informed and self.best_node >= 0

    def _generate(self, budget: int) -> tuple[FloatArray, FloatArray]:
        """Generate: up to ``budget`` samples (informed: only those under the bound)."""
        threshold = self.best_cost if self._bounded else math.inf
        limit = INFORMED_RATIO * budget if self._bounded else None
        xs, Ps = self.sampler.take(budget, threshold, limit=limit)
        if xs.shape[0] < budget:
            self._exhausted = True
        return xs, Ps

    def _extend(self, xs: FloatArray, Ps: FloatArray) -> tuple[np.ndarray, FloatArray,
                                                                FloatArray, FloatArray]:
        """Nearest, then Scale (a ``propagate_bias`` share as no-sense moves)."""
        t = self._tree
        near, d_near = self.index.nearest_many(self.metric.embed(xs, Ps))
        x_near, P_near = t.x[near], t.P[near]
        x_new, P_new = scale(self.metric, x_near, P_near, xs, Ps, d_near, self.step)
        bias = self.config.propagate_bias
        if bias > 0:
            # no-sense extensions: step towards the sampled position only, and take the
            # covariance z_near propagates to there (the edge z_near -> z_new is free of
            # bits), so that the tree holds the long unsensed stretches optimal plans have
            prop = self.rng.random(xs.shape[0]) < bias
            x_new[prop], P_new[prop] = no_sense_moves(x_near[prop], P_near[prop], xs[prop],
                                                      self.W, self.step)
        return near, d_near, x_new, P_new

    def _neighbours(self, near: np.ndarray, x_new: FloatArray, P_new: FloatArray) -> _Pairs:
        """Neighbor (``z_near`` always included) and the costs of both edge directions."""
        t = self._tree
        B = near.size
        rows, ids, _ = self.index.within_many(self.metric.embed(x_new, P_new),
                                              self.radius(self.nodes), sort=False)
        key = np.concatenate([rows * t.size + ids, np.arange(B) * t.size + near])
        key.sort()
        key = key[np.concatenate(([True], key[1:] != key[:-1]))]  # np.unique, cheaper
        rows, ids = key // t.size, key % t.size
        near_pair = np.searchsorted(key, np.arange(B) * t.size + near)
        first = np.searchsorted(rows, np.arange(B))
        self.candidate_pairs += ids.size
        X, P = t.x[ids], t.P[ids]
        xb, Pb = x_new[rows], P_new[rows]
        n = ids.size
        # forward edges z_j -> z_new and reverse edges z_new -> z_j, costed in one call
        both = ri_cost(np.concatenate([X, xb]), np.concatenate([xb, X]),
                       np.concatenate([P, Pb]), np.concatenate([Pb, P]), self.W, self.alpha,
                       validate=False)
        fwd, rev = both[:n], both[n:]
        through = t.cost[ids] + fwd
        lower = np.minimum.reduceat(through, first)  # Path_new for the best parent
        return _Pairs(rows, ids, near_pair, fwd, rev, through, lower)

    def _check_edges(self, pairs: _Pairs, active: np.ndarray, x_new: FloatArray,
                     P_new: FloatArray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """ObsCheck of the round's candidate edges, batched, the forward ones lazily.

        The parent choice needs, per active row, the cheapest safe forward edge, and
        Algorithm 1 needs ``z_near``'s: so the first call checks each active row's
        ``z_near`` edge and its cheapest edge (by ``Path_j + D``, ties by pair order, as
        :meth:`_insert` orders them), the reverse edges of the rewire candidates (under
        the most optimistic ``Path_new``) and the goal connections; a second call checks,
        for the rows whose cheapest edge was unsafe while ``z_near``'s is safe, every
        edge cheaper than ``z_near``'s. Every edge before a row's chosen parent is thus
        checked, so the parent (the first safe edge in that order) is the one checking
        them all would give; the edges left unchecked are reported unsafe and are never
        any row's cheapest safe edge.

        Returns:
            ``(forward safe per pair, reverse safe per pair, rows whose goal edge is safe)``.
        """
        t = self._tree
        rows, ids = pairs.rows, pairs.ids
        B, n = x_new.shape[0], ids.size
        cost_ids = t.cost[ids]
        gain = cost_ids - (pairs.lower[rows] + pairs.rev)
        self._rewire_cand = np.flatnonzero(
            active[rows] & (gain > _REWIRE_RTOL * np.maximum(cost_ids, 1.0)))
        cand = self._rewire_cand
        # each pair's rank in its row, cheapest first (rows are sorted, so the rows of
        # the lexsorted order are `rows` again)
        first = np.searchsorted(rows, np.arange(B))
        order = np.lexsort((pairs.through, rows))
        rank = np.empty(n, dtype=np.int64)
        rank[order] = np.arange(n) - first[rows]
        near_pair = pairs.near_pair
        first_checks = active[rows] & (rank == 0)
        first_checks[near_pair[active]] = True
        pf = np.flatnonzero(first_checks)
        gx = self._goal_point(x_new)
        gc = np.zeros(0, dtype=np.int64)
        if self.config.goal_connect:
            gc = np.flatnonzero(active & (np.linalg.norm(x_new - gx, axis=-1) <= self.step))
        X, P = t.x[ids], t.P[ids]
        P_goal = np.broadcast_to(self._P_goal, (gc.size, self.dim, self.dim))
        safe = self.checker.edges_safe(
            np.concatenate([X[pf], x_new[rows[cand]], x_new[gc]]),
            np.concatenate([P[pf], P_new[rows[cand]], P_new[gc]]),
            np.concatenate([x_new[rows[pf]], X[cand], gx[gc]]),
            np.concatenate([P_new[rows[pf]], P[cand], P_goal]),
            self.W,
        )
        nf, nc = pf.size, cand.size
        fwd_safe = np.zeros(n, dtype=bool)
        fwd_safe[pf] = safe[:nf]
        rev_safe = np.zeros(n, dtype=bool)
        rev_safe[cand] = safe[nf: nf + nc]
        # rows whose cheapest edge is unsafe but z_near's is safe: the edges in between
        cheapest = order[first]  # (B,) each row's cheapest pair (every row has z_near)
        todo = active & fwd_safe[near_pair] & ~fwd_safe[cheapest]
        more = np.flatnonzero(todo[rows] & (rank > 0) & (rank < rank[near_pair][rows]))
        if more.size:
            fwd_safe[more] = self.checker.edges_safe(
                X[more], P[more], x_new[rows[more]], P_new[rows[more]], self.W
            )
        return fwd_safe, rev_safe, gc[safe[nf + nc:]]

    def _insert(self, pairs: _Pairs, fwd_safe: np.ndarray, active: np.ndarray,
                x_new: FloatArray, P_new: FloatArray, h: FloatArray) -> np.ndarray:
        """Choose each new node's parent (cheapest safe ``Path_j + D``) and add it.

        Returns:
            ``(B,)`` the new node ids (``-1`` where nothing was added).
        """
        t = self._tree
        rows, ids = pairs.rows, pairs.ids
        B = x_new.shape[0]
        accept = active & fwd_safe[pairs.near_pair]  # ObsCheck(z_near, z_new)
        through = np.where(fwd_safe, pairs.through, np.inf)
        order = np.lexsort((through, rows))
        parent_pair = order[np.searchsorted(rows[order], np.arange(B))]
        max_nodes = int(self.config.max_nodes)
        new_id = np.full(B, -1, dtype=np.int64)
        bounded = self._bounded
        for b in np.flatnonzero(accept).tolist():
            if self.nodes >= max_nodes:
                break
            pp = int(parent_pair[b])
            parent = int(ids[pp])
            edge = float(pairs.fwd[pp])
            if bounded and t.cost[parent] + edge + h[b] > self.best_cost:
                continue
            new_id[b] = t.add(x_new[b], P_new[b], parent, edge)
            self.nodes += 1
        return new_id

    def _sense_then_extend(self, near: np.ndarray, x_to: FloatArray) -> None:
        """Add a measurement node and a no-sense move for extensions ObsCheck refused."""
        t = self._tree
        if near.size == 0 or self.nodes + 2 > int(self.config.max_nodes):
            return
        moves = sense_then_extend(self.checker, self.W, t.x[near], t.P[near], x_to,
                                  self.cov_range[0])
        rows = np.flatnonzero(moves.ok)
        if rows.size == 0:
            return
        x0, P0 = t.x[near[rows]], t.P[near[rows]]
        sense = ri_cost(x0, x0, P0, moves.P_sense[rows], self.W, self.alpha, validate=False)
        dist = np.linalg.norm(x_to[rows] - x0, axis=-1)
        h = self.cost_to_go_bound(x_to[rows], moves.P_moved[rows])
        added: list[int] = []
        bounded = self._bounded
        self._ste_used[near] = True
        for k, b in enumerate(rows.tolist()):
            if self.nodes + 2 > int(self.config.max_nodes):
                break
            parent = int(near[b])
            through = t.cost[parent] + sense[k] + dist[k]
            if bounded and through + h[k] > self.best_cost:
                continue
            s_id = t.add(t.x[parent].copy(), moves.P_sense[b], parent, float(sense[k]))
            added += [s_id, t.add(x_to[b], moves.P_moved[b], s_id, float(dist[k]))]
            self._ste_used[s_id] = True  # a measurement node is not measured again
            self.nodes += 2
        if added:
            self.index.add_many(t.x[added], t.P[added])
            self._record_goal_nodes(np.asarray(added[1::2]))
            self._pending = True
            self.sensed_extensions += len(added) // 2

    def _rewire(self, pairs: _Pairs, rev_safe: np.ndarray, new_id: np.ndarray) -> bool:
        """Rewire neighbours whose cost drops through ``z_new`` (reverse sweep safe)."""
        t = self._tree
        cost = t.cost
        rewired = False
        for c in self._rewire_cand.tolist():
            if not rev_safe[c]:
                continue
            new = int(new_id[pairs.rows[c]])
            node = int(pairs.ids[c])
            if new < 0 or node == t.parent[new]:
                continue
            rev = float(pairs.rev[c])
            if cost[node] - (cost[new] + rev) > _REWIRE_RTOL * max(cost[node], 1.0):
                t.set_parent(node, new, rev, check=False)
                rewired = True
        return rewired

    def _goal_point(self, x: FloatArray) -> FloatArray:
        """The points of the goal's target box nearest to ``x`` (where ``P_max`` meets it)."""
        return np.minimum(np.maximum(x, self._target_lo), self._target_hi)

    def _record_goal_nodes(self, ids: np.ndarray) -> None:
        """Remember the new nodes that lie in the goal region."""
        t = self._tree
        ids = ids[ids >= 0]
        x = t.x[ids]
        in_box = np.all((x >= self._goal_lo) & (x <= self._goal_hi), axis=-1)
        if np.any(in_box):
            inside = self.goal.contains_many(x[in_box], t.P[ids[in_box]])
            self._goal_nodes.extend(ids[in_box][np.asarray(inside, bool)].tolist())

    def _connect_goal(self, ids: np.ndarray) -> None:
        """goal_connect: add the edge ``z -> (x on the goal's target box, target_cov)``.

        Without a goal confidence that is ``(x projected on the goal box, P_max)``.
        """
        t = self._tree
        ids = ids[ids >= 0]
        ids = ids[~np.isin(ids, self._goal_nodes)]
        if ids.size == 0:
            return
        gx = self._goal_point(t.x[ids])
        edge = ri_cost(t.x[ids], gx, t.P[ids], self._P_goal, self.W, self.alpha, validate=False)
        ok = self.goal.contains_many(gx, np.broadcast_to(self._P_goal, (ids.size,) +
                                                         self._P_goal.shape))
        g_ids = []
        for k, (node, e, good) in enumerate(zip(ids.tolist(), edge.tolist(), ok.tolist(),
                                                strict=True)):
            if good and self.nodes < int(self.config.max_nodes) and \
                    t.cost[node] + e < self.best_cost:
                g_ids.append(t.add(gx[k], self._P_goal, node, e))
                self.nodes += 1
        if g_ids:
            self.index.add_many(t.x[g_ids], t.P[g_ids])
            self._goal_nodes.extend(g_ids)

    def _update_best(self, changed: bool) -> bool:
        """Update the best goal node; whether its cost dropped."""
        self._pending = False
        if not (self._goal_nodes and changed):
            return False
        goal_ids = np.asarray(self._goal_nodes)
        costs = self._tree.cost[goal_ids]
        j = int(np.argmin(costs))
        if costs[j] < self.best_cost:
            self.best_cost = float(costs[j])
            self.best_node = int(goal_ids[j])
            return True
        return False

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
