"""Nearest and near-neighbour queries in the belief metric, through a k-d tree.

The metric of Algorithm 1 is ``D^(z, z') = ||x - x'|| + ||P - P'||_F`` on beliefs
``z = (x, P)``. It is not a norm a k-d tree knows, so the index works on an
*embedding* ``e(z) = [x, vech(P)]`` whose off-diagonal entries are scaled by
``sqrt(2)``: then ``||e_P - e_P'||_2 = ||P - P'||_F`` exactly, and with
``a = ||x - x'||``, ``b = ||P - P'||_F``::

    ||e(z) - e(z')||_2 = sqrt(a^2 + b^2) <= a + b = D^(z, z') <= sqrt(2) ||e(z) - e(z')||_2

A Euclidean ball of radius ``r`` in the embedding therefore contains every point within
``D^ <= r``; the index queries that ball and filters it exactly in ``D^``.

Insertion does not rebuild the tree each time: points live in a static
:class:`scipy.spatial.cKDTree` plus a buffer of recent points searched by brute force;
the static tree is rebuilt over everything when the buffer outgrows a fraction of it
(amortised ``O(log n)`` per insertion). Removal rebuilds at once, so the static tree
never holds removed points.

>>> import numpy as np
>>> index = NeighborIndex(dim=1)
>>> for x in (0.0, 1.0, 2.0):
...     _ = index.add(np.array([x]), np.array([[1.0]]))
>>> index.nearest(np.array([1.2]), np.array([[1.5]]))
(1, 0.7)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from itertools import chain
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from ri_gym.types import FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from ri_gym.maps import Map

__all__ = ["BeliefMetric", "NeighborIndex", "belief_distance", "default_cov_scale",
           "default_radius", "embed", "spd_log"]

#: Expected neighbours per query, per dimension ``d``, among :data:`REFERENCE_NODES`
#: uniformly spread beliefs; for a budget of ``N`` nodes the default radius expects
#: ``TARGET_NEIGHBORS[d] * log N / log REFERENCE_NODES`` of them (k-nearest RRT*'s
#: ``k ~ log n``). Tuned: in 1-D raw plans come within ~0.3 % of the single-wedge optimum
#: at 10,000 nodes; in 2-D 10,000 nodes of ``multi_obstacle`` take about 2 s on 2 cores
#: (smoothing removes the sense events the smaller neighbourhoods leave).
TARGET_NEIGHBORS = {1: 60, 2: 24}
REFERENCE_NODES = 10_000
_SQRT2 = float(np.sqrt(2.0))
#: Nearest-candidates taken from the k-d tree before the exact check.
_K = 8


def _slack(r: float) -> float:
    """A ball radius a hair larger than ``r`` (the k-d tree's norm is rounded too)."""
    return r * (1.0 + 1e-9) + 1e-300


def _slack_many(r: FloatArray) -> FloatArray:
    """:func:`_slack` on an array of radii."""
    return r * (1.0 + 1e-9) + 1e-300


def belief_distance(x: ArrayLike, P: ArrayLike, x2: ArrayLike, P2: ArrayLike) -> FloatArray:
    """The metric ``||x - x2|| + ||P - P2||_F`` of Algorithm 1, batched (reference form).

    Args:
        x: Positions, ``(..., d)`` [m].
        P: Covariances, ``(..., d, d)`` [m^2].
        x2: Positions, broadcastable to ``x``.
        P2: Covariances, broadcastable to ``P``.

    Returns:
        The distances, of the broadcast batch shape.
    """
    dx = np.asarray(x, np.float64) - np.asarray(x2, np.float64)
    dP = np.asarray(P, np.float64) - np.asarray(P2, np.float64)
    return np.linalg.norm(dx, axis=-1) + np.sqrt(np.sum(dP * dP, axis=(-2, -1)))


def embed(x: ArrayLike, P: ArrayLike) -> FloatArray:
    """Embedding ``[x, vech(P)]`` with off-diagonals times ``sqrt(2)``, batched.

    Args:
        x: Positions, ``(..., d)``.
        P: Symmetric covariances, ``(..., d, d)``.

    Returns:
        ``(..., d + d (d + 1) / 2)`` array whose 2-norm differences of the covariance
        part equal Frobenius differences of ``P``.
    """
    xa = np.asarray(x, np.float64)
    Pa = np.asarray(P, np.float64)
    d = xa.shape[-1]
    if d == 1:
        return np.concatenate([xa, Pa[..., 0, :]], axis=-1)
    if d == 2:
        return np.stack([xa[..., 0], xa[..., 1], Pa[..., 0, 0], Pa[..., 1, 1],
                         _SQRT2 * Pa[..., 0, 1]], axis=-1)
    rows, cols = np.triu_indices(d)
    scale = np.where(rows == cols, 1.0, _SQRT2)
    return np.concatenate([xa, Pa[..., rows, cols] * scale], axis=-1)


def spd_log(P: ArrayLike) -> FloatArray:
    """Matrix logarithm of SPD matrices ``(..., d, d)`` (through ``eigh``)."""
    Pa = np.asarray(P, np.float64)
    if Pa.shape[-1] == 1:
        return np.log(Pa)
    w, V = np.linalg.eigh(Pa)
    return (V * np.log(w)[..., None, :]) @ np.swapaxes(V, -1, -2)


def spd_exp(S: ArrayLike) -> FloatArray:
    """Matrix exponential of symmetric matrices ``(..., d, d)`` (through ``eigh``)."""
    Sa = np.asarray(S, np.float64)
    if Sa.shape[-1] == 1:
        return np.exp(Sa)
    w, V = np.linalg.eigh(0.5 * (Sa + np.swapaxes(Sa, -1, -2)))
    out = (V * np.exp(w)[..., None, :]) @ np.swapaxes(V, -1, -2)
    return 0.5 * (out + np.swapaxes(out, -1, -2))


class BeliefMetric:
    """A neighbour metric ``||x - x'|| + ||c(P) - c(P')||``, its embedding and Scale.

    * ``"paper"``: ``c(P) = vech(P)`` (off-diagonals times ``sqrt(2)``), so the covariance
      part is ``||P - P'||_F`` -- Algorithm 1's metric; Scale is the convex combination.
    * ``"log"``: ``c(P) = cov_scale * vech(log P)``: the log-Euclidean distance of the
      covariances, in metres through ``cov_scale``. Halving a covariance moves it as far as
      doubling it, however small it is, so near-neighbour queries see covariance where the
      paper's metric (covariance entries of ``1e-3`` against positions of metres) sees only
      position. Scale interpolates geodesically, ``exp((1 - t) log P + t log P')`` (SPD).

    Args:
        kind: ``"paper"`` or ``"log"``.
        cov_scale: Metres per unit of log-covariance (``"log"`` only).
    """

    def __init__(self, kind: str = "paper", cov_scale: float = 1.0) -> None:
        if kind not in ("paper", "log"):
            raise ValueError(f"unknown metric {kind!r}")
        self.kind = kind
        self.cov_scale = float(cov_scale)

    def embed(self, x: ArrayLike, P: ArrayLike) -> FloatArray:
        """The embedding ``[x, c(P)]``, batched (see :func:`embed`)."""
        if self.kind == "paper":
            return embed(x, P)
        xa = np.asarray(x, np.float64)
        e = embed(xa, spd_log(P))
        e[..., xa.shape[-1]:] *= self.cov_scale
        return e

    def distance(self, x: ArrayLike, P: ArrayLike, x2: ArrayLike, P2: ArrayLike) -> FloatArray:
        """The metric between beliefs, batched."""
        if self.kind == "paper":
            return belief_distance(x, P, x2, P2)
        d = np.asarray(x, np.float64).shape[-1]
        diff = self.embed(x, P) - self.embed(x2, P2)
        return np.linalg.norm(diff[..., :d], axis=-1) + np.linalg.norm(diff[..., d:], axis=-1)

    def interpolate(self, P: FloatArray, P2: FloatArray, t: FloatArray) -> FloatArray:
        """Scale's covariance: a fraction ``t`` ``(...,)`` of the way from ``P`` to ``P2``."""
        tt = np.asarray(t, np.float64)[..., None, None]
        if self.kind == "paper":
            return P + tt * (P2 - P)
        L1, L2 = spd_log(P), spd_log(P2)
        return spd_exp(L1 + tt * (L2 - L1))


class NeighborIndex:
    """A growing, prunable set of beliefs with exact ``D^`` nearest/near queries.

    Points get consecutive integer ids from 0 in insertion order (the planner uses the
    tree's node ids); removed ids are never reused.

    Args:
        dim: Dimension ``d`` of the positions.
        capacity: Initial storage (grows by doubling).
        rebuild_fraction: Rebuild the static tree when the buffer holds more than this
            fraction of the static points.
        min_buffer: ... and more than this many points.
        embedding: The embedding of the metric (default :func:`embed`, the paper's);
            queries must be embedded with the same function.
    """

    def __init__(
        self,
        dim: int,
        *,
        capacity: int = 1024,
        rebuild_fraction: float = 0.05,
        min_buffer: int = 64,
        embedding: Callable[[FloatArray, FloatArray], FloatArray] = embed,
    ) -> None:
        if dim < 1:
            raise ValueError(f"dim must be >= 1, got {dim!r}")
        self.dim = int(dim)
        self.embedding = embedding
        self.width = self.dim + self.dim * (self.dim + 1) // 2
        self._emb = np.zeros((max(int(capacity), 16), self.width))
        self._alive = np.zeros(self._emb.shape[0], dtype=bool)
        self._size = 0  # ids handed out
        self._count = 0  # alive points
        self._tree: cKDTree | None = None
        self._tree_ids = np.zeros(0, dtype=np.int64)
        self._buffer_start = 0  # ids >= this are in the brute-force buffer
        self._rebuild_fraction = float(rebuild_fraction)
        self._min_buffer = int(min_buffer)

    def __len__(self) -> int:
        return self._count

    # ----------------------------------------------------------------- updates
    def add(self, x: FloatArray, P: FloatArray) -> int:
        """Insert one belief; return its id."""
        if self._size == self._emb.shape[0]:
            grow = self._emb.shape[0]
            self._emb = np.concatenate([self._emb, np.zeros((grow, self.width))])
            self._alive = np.concatenate([self._alive, np.zeros(grow, dtype=bool)])
        i = self._size
        self._emb[i] = self.embedding(x, P)
        self._alive[i] = True
        self._size += 1
        self._count += 1
        buffered = self._size - self._buffer_start
        if buffered > max(self._min_buffer, self._rebuild_fraction * self._tree_ids.size):
            self._rebuild()
        return i

    def remove(self, ids: ArrayLike) -> None:
        """Remove points by id (ids already removed are ignored); rebuilds the tree."""
        idx = np.asarray(ids, dtype=np.int64).reshape(-1)
        if idx.size == 0:
            return
        if np.any((idx < 0) | (idx >= self._size)):
            raise IndexError("NeighborIndex.remove: id out of range")
        self._count -= int(np.count_nonzero(self._alive[idx]))
        self._alive[idx] = False
        self._rebuild()

    def _rebuild(self) -> None:
        ids = np.flatnonzero(self._alive[: self._size])
        self._tree_ids = ids
        self._tree = cKDTree(self._emb[ids]) if ids.size else None
        self._buffer_start = self._size

    # ----------------------------------------------------------------- queries
    def _exact(self, q: FloatArray, ids: np.ndarray) -> FloatArray:
        diff = self._emb[ids] - q
        d = self.dim
        return np.sqrt(np.einsum("ij,ij->i", diff[:, :d], diff[:, :d])) + np.sqrt(
            np.einsum("ij,ij->i", diff[:, d:], diff[:, d:])
        )

    def _buffer_ids(self) -> np.ndarray:
        # removal rebuilds the static tree, so every buffered point is alive
        return np.arange(self._buffer_start, self._size)

    def _exact_pairs(self, Q: FloatArray, rows: np.ndarray, ids: np.ndarray) -> FloatArray:
        diff = self._emb[ids] - Q[rows]
        d = self.dim
        return np.sqrt(np.einsum("ij,ij->i", diff[:, :d], diff[:, :d])) + np.sqrt(
            np.einsum("ij,ij->i", diff[:, d:], diff[:, d:])
        )

    def add_many(self, x: FloatArray, P: FloatArray) -> np.ndarray:
        """Insert beliefs ``(n, d)``, ``(n, d, d)``; return their ids."""
        e = self.embedding(x, P)
        n = e.shape[0]
        while self._size + n > self._emb.shape[0]:
            grow = self._emb.shape[0]
            self._emb = np.concatenate([self._emb, np.zeros((grow, self.width))])
            self._alive = np.concatenate([self._alive, np.zeros(grow, dtype=bool)])
        ids = np.arange(self._size, self._size + n)
        self._emb[ids] = e
        self._alive[ids] = True
        self._size += n
        self._count += n
        buffered = self._size - self._buffer_start
        if buffered > max(self._min_buffer, self._rebuild_fraction * self._tree_ids.size):
            self._rebuild()
        return ids

    def _exact_grid(self, Q: FloatArray, ids: np.ndarray) -> FloatArray:
        """``D^`` between every query row and point ``ids[b, j]`` (``ids`` is ``(B, m)``)."""
        diff = self._emb[ids] - Q[:, None, :]
        d = self.dim
        return np.sqrt(np.einsum("bij,bij->bi", diff[..., :d], diff[..., :d])) + np.sqrt(
            np.einsum("bij,bij->bi", diff[..., d:], diff[..., d:])
        )

    def nearest_many(self, Q: FloatArray) -> tuple[np.ndarray, FloatArray]:
        """Batched :meth:`nearest` over embedded queries ``Q`` (``(B, width)``, see :func:`embed`).

        Returns:
            ``(ids, distances)``, each ``(B,)``; ties go to the smallest id.
        """
        if self._count == 0:
            raise LookupError("NeighborIndex.nearest_many on an empty index")
        B = Q.shape[0]
        cols = [np.broadcast_to(self._buffer_ids(), (B, self._size - self._buffer_start))]
        n_static = self._tree_ids.size
        k = min(_K, n_static)
        if self._tree is not None:
            de, pos = self._tree.query(Q, k=k)
            de, pos = np.reshape(de, (B, k)), np.reshape(pos, (B, k))
            cols.append(self._tree_ids[pos])
        cand = np.concatenate(cols, axis=1)
        dist = self._exact_grid(Q, cand)
        best = dist.min(axis=1)
        ids = np.where(dist == best[:, None], cand, np.iinfo(np.int64).max).min(axis=1)
        if self._tree is not None and k < n_static:
            # points outside the k embedding-nearest may be nearer in D^: search the
            # embedding ball of radius `best` (it holds every point with D^ <= best)
            redo = np.flatnonzero(de[:, -1] <= best)
            if redo.size:
                hits = self._tree.query_ball_point(Q[redo], _slack_many(best[redo]))
                lens = np.fromiter((len(h) for h in hits), dtype=np.int64, count=redo.size)
                flat = np.fromiter(chain.from_iterable(hits), dtype=np.int64,
                                   count=int(lens.sum()))
                r = np.repeat(redo, lens)
                c = self._tree_ids[flat]
                dist = self._exact_pairs(Q, r, c)
                better = (dist < best[r]) | ((dist == best[r]) & (c < ids[r]))
                # fold candidates in: smallest distance, then smallest id, per row
                order = np.lexsort((c[better], dist[better], r[better]))
                rb, cb, db = r[better][order], c[better][order], dist[better][order]
                head = np.ones(rb.size, dtype=bool)
                head[1:] = rb[1:] != rb[:-1]
                ids[rb[head]], best[rb[head]] = cb[head], db[head]
        return ids, best

    def nearest_embedded(self, q: FloatArray) -> tuple[int, float]:
        """:meth:`nearest` for an embedded query ``q`` (``(width,)``)."""
        cand = [self._buffer_ids()]
        if self._tree is not None:
            n_static = self._tree_ids.size
            k = min(_K, n_static)
            de, pos = self._tree.query(q, k=k)
            cand.append(self._tree_ids[np.atleast_1d(pos)])
            ids = np.concatenate(cand)
            dist = self._exact(q, ids)
            bound = float(dist.min())
            if k < n_static and np.atleast_1d(de)[-1] <= bound:
                pos = np.asarray(self._tree.query_ball_point(q, _slack(bound)), dtype=np.int64)
                ids = np.concatenate([cand[0], self._tree_ids[pos]])
                dist = self._exact(q, ids)
        else:
            ids = cand[0]
            dist = self._exact(q, ids)
        best = dist.min()
        return int(ids[dist == best].min()), float(best)

    def within_many(
        self, Q: FloatArray, radius: float, *, sort: bool = True
    ) -> tuple[np.ndarray, np.ndarray, FloatArray]:
        """Batched :meth:`within` over embedded queries ``Q`` (``(B, width)``).

        Returns:
            ``(rows, ids, distances)`` of every pair with ``D^ <= radius``, sorted by
            query row, then id (``sort=False``: in no particular order, for callers that
            sort them themselves).
        """
        B = Q.shape[0]
        buf = self._buffer_ids()
        grid = self._exact_grid(Q, np.broadcast_to(buf, (B, buf.size)))
        br, bc = np.nonzero(grid <= radius)
        rows, cols, dists = [br], [buf[bc]], [grid[br, bc]]
        if self._tree is not None:
            hits = self._tree.query_ball_point(Q, _slack(radius))
            lens = np.fromiter((len(h) for h in hits), dtype=np.int64, count=B)
            total = int(lens.sum())
            if total:
                flat = np.fromiter(chain.from_iterable(hits), dtype=np.int64, count=total)
                r = np.repeat(np.arange(B), lens)
                c = self._tree_ids[flat]
                dist = self._exact_pairs(Q, r, c)
                keep = dist <= radius
                rows.append(r[keep])
                cols.append(c[keep])
                dists.append(dist[keep])
        r, c, dist = np.concatenate(rows), np.concatenate(cols), np.concatenate(dists)
        if not sort:
            return r, c, dist
        order = np.lexsort((c, r))
        return r[order], c[order], dist[order]

    def nearest(self, x: FloatArray, P: FloatArray) -> tuple[int, float]:
        """The id of the point nearest to ``(x, P)`` in ``D^``, and its distance.

        Ties are broken by the smallest id.

        Raises:
            LookupError: If the index is empty.
        """
        if self._count == 0:
            raise LookupError("NeighborIndex.nearest on an empty index")
        return self.nearest_embedded(self.embedding(x, P))

    def within(self, x: FloatArray, P: FloatArray, radius: float) -> tuple[np.ndarray, FloatArray]:
        """Ids (sorted ascending) and distances of all points with ``D^ <= radius``."""
        q = self.embedding(x, P)
        parts = [self._buffer_ids()]
        if self._tree is not None:
            pos = self._tree.query_ball_point(q, _slack(radius))
            parts.append(self._tree_ids[np.asarray(pos, dtype=np.int64)])
        ids = np.concatenate(parts)
        dist = self._exact(q, ids)
        keep = dist <= radius
        ids, dist = ids[keep], dist[keep]
        order = np.argsort(ids, kind="stable")
        return ids[order], dist[order]


def default_cov_scale(map_: Map, cov_range: tuple[float, float]) -> float:
    """The ``"log"`` metric's default ``cov_scale`` [m].

    A tenth of the map's diagonal spread over the sampled covariances' log range,
    ``0.1 diag / log(hi / lo)``.
    """
    bounds = np.asarray(map_.bounds, np.float64)
    diag = float(np.linalg.norm(bounds[:, 1] - bounds[:, 0]))
    return 0.1 * diag / max(math.log(cov_range[1] / cov_range[0]), 1.0)


def default_radius(map_: Map, cov_range: tuple[float, float], max_nodes: int,
                   metric: BeliefMetric | None = None) -> float:
    """The default ``ED_nbors`` for a tree budget of ``N = max_nodes``.

    The quantile ``k / N`` of the pairwise metric distance between 500 beliefs drawn
    like the planner's samples (from a fixed seed, so it depends only on the map,
    ``cov_range``, the metric and ``N``; cached), with ``k = TARGET_NEIGHBORS[d] log N /
    log REFERENCE_NODES`` expected neighbours; capped at a fifth of the map's diagonal.
    """
    metric = metric or BeliefMetric()
    key = (float(cov_range[0]), float(cov_range[1]), metric.kind, metric.cov_scale)
    try:
        dist = _cached_distances(map_, key)
    except TypeError:  # an unhashable map-like object
        dist = _distances(map_, key)
    n = max(int(max_nodes), 2)
    k = TARGET_NEIGHBORS.get(int(map_.dim), 24) * math.log(n) / math.log(REFERENCE_NODES)
    bounds = np.asarray(map_.bounds, np.float64)
    cap = 0.2 * float(np.linalg.norm(bounds[:, 1] - bounds[:, 0]))
    return float(min(np.quantile(dist, min(k / n, 1.0)), cap))


def _distances(map_: Map, key: tuple[float, float, str, float]) -> FloatArray:
    lo, hi, kind, cov_scale = key
    from ri_gym.baselines.rrt.sampler import BeliefSampler

    sampler = BeliefSampler(map_, (lo, hi), 0.0, np.random.default_rng(20240601), block=500)
    pts = sampler.draw(500)
    xs = np.stack([s.x for s in pts])
    Ps = np.stack([s.P for s in pts])
    iu = np.triu_indices(len(pts), k=1)
    metric = BeliefMetric(kind, cov_scale)
    dist = metric.distance(xs[iu[0]], Ps[iu[0]], xs[iu[1]], Ps[iu[1]])
    dist.sort()
    dist.setflags(write=False)
    return dist


_cached_distances = lru_cache(maxsize=16)(_distances)
