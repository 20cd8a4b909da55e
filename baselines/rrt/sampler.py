"""Generate: random beliefs ``(x, P)`` for RI-RRT*, drawn in blocks.

* ``x`` is uniform in the free space (uniform in the bounds, rejected where
  :meth:`CollisionChecker.points_free` says no; goal samples likewise in the goal box).
* ``P`` is ``R diag(lambda) R^T`` with eigenvalues log-uniform in a range
  ``[lo, hi]`` [m^2] and ``R`` a uniform (Haar) rotation.
* With probability ``goal_bias`` the sample is a goal sample instead: ``x`` uniform
  in the free part of the goal box and ``P <= P_max``: half of them exactly ``P_max``
  (the cheapest covariance to end on, since fewer bits buy a looser posterior), the
  others ``L S L^T`` with ``P_max = L L^T`` and ``S`` having eigenvalues log-uniform in
  ``(lo / lambda_max(P_max), 1]`` and a uniform rotation.

Random numbers are drawn in blocks (vectorised), all from the one generator given.
For informed sampling the planner sets a :attr:`BeliefSampler.score` (a lower bound of
the cost of any plan through the sample); :meth:`BeliefSampler.take` then skips the
samples whose score exceeds the best cost so far, vectorised over the block.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ri_gym.types import FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from ri_gym.maps import Map

__all__ = ["BeliefSampler", "Sample", "default_cov_range", "random_rotations"]


class Sample(NamedTuple):
    """One generated belief.

    Attributes:
        x: Position, ``(d,)`` [m].
        P: Covariance, ``(d, d)`` [m^2].
        goal: Whether it came from goal biasing.
    """

    x: FloatArray
    P: FloatArray
    goal: bool


def random_rotations(rng: np.random.Generator, n: int, d: int) -> FloatArray:
    """``n`` Haar-uniform rotation matrices, ``(n, d, d)``."""
    if d == 1:
        return np.ones((n, 1, 1))
    if d == 2:
        theta = rng.uniform(0.0, 2.0 * np.pi, size=n)
        c, s = np.cos(theta), np.sin(theta)
        return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    q, r = np.linalg.qr(rng.standard_normal((n, d, d)))
    return q * np.sign(np.diagonal(r, axis1=-2, axis2=-1))[:, None, :]


def _eigvals(P: FloatArray) -> FloatArray:
    return np.linalg.eigvalsh(np.asarray(P, np.float64))


def default_cov_range(map_: Map) -> tuple[float, float]:
    """The default eigenvalue range ``[lo, hi]`` [m^2] of sampled covariances.

    ``lo`` is a quarter of the smallest eigenvalue of the start covariance and of
    ``P_max``; ``hi`` is the largest covariance reachable without sensing along the
    map's diagonal (``lambda_max(P0) + diag * lambda_max(W)``), capped where even the
    map's half-width cannot hold the chi^2 ellipse, and at least ``4 lo``.
    """
    bounds = np.asarray(map_.bounds, np.float64)
    extent = bounds[:, 1] - bounds[:, 0]
    ev0 = _eigvals(map_.start.cov)
    evg = _eigvals(map_.goal.P_max)
    evw = _eigvals(map_.W)
    lo = 0.25 * float(min(ev0.min(), evg.min()))
    diag = float(np.linalg.norm(extent))
    hi = float(max(ev0.max(), evg.max()) + diag * evw.max())
    cap = float((0.5 * extent.min()) ** 2 / map_.chi2)
    hi = max(min(hi, cap), float(max(ev0.max(), evg.max())), 4.0 * lo)
    return lo, hi


class BeliefSampler:
    """Draws :class:`Sample` beliefs for a map (see the module docstring).

    Args:
        map_: The :class:`ri_gym.maps.Map`.
        cov_range: Eigenvalue range ``(lo, hi)`` [m^2], ``0 < lo <= hi``.
        goal_bias: Probability of a goal sample, in ``[0, 1]``.
        rng: The random generator (the only source of randomness).
        block: How many samples to draw at once.
    """

    def __init__(
        self,
        map_: Map,
        cov_range: tuple[float, float],
        goal_bias: float,
        rng: np.random.Generator,
        *,
        block: int = 512,
    ) -> None:
        lo, hi = float(cov_range[0]), float(cov_range[1])
        if not (0.0 < lo <= hi and np.isfinite(hi)):
            raise ValueError(f"cov_range must satisfy 0 < lo <= hi < inf, got {cov_range!r}")
        if not 0.0 <= goal_bias <= 1.0:
            raise ValueError(f"goal_bias must be in [0, 1], got {goal_bias!r}")
        self.map = map_
        self.dim = int(map_.dim)
        self.checker = map_.checker
        self.log_lo, self.log_hi = np.log(lo), np.log(hi)
        self.goal_bias = float(goal_bias)
        self.rng = rng
        self.block = int(block)
        bounds = np.asarray(map_.bounds, np.float64)
        self._lo, self._hi = bounds[:, 0], bounds[:, 1]
        target_lo, target_hi = map_.goal.target_box  # the box itself without a confidence
        gmin = np.maximum(np.asarray(target_lo, np.float64), self._lo)
        gmax = np.minimum(np.asarray(target_hi, np.float64), self._hi)
        self._goal_lo, self._goal_hi = gmin, gmax
        P_max = np.asarray(map_.goal.target_cov, np.float64)  # P_max without a confidence
        self._P_max = P_max
        self._L_max = np.linalg.cholesky(P_max)
        self._log_s_lo = min(np.log(lo / float(_eigvals(P_max).max())), np.log(0.5))
        #: Optional ``score(xs, Ps) -> (n,)`` for informed sampling (see :meth:`next`).
        self.score: Callable[[FloatArray, FloatArray], FloatArray] | None = None
        #: Samples skipped so far because their score exceeded the threshold.
        self.skipped = 0
        self._xs = np.zeros((0, self.dim))
        self._Ps = np.zeros((0, self.dim, self.dim))
        self._goal = np.zeros(0, dtype=bool)
        self._scores: FloatArray | None = None
        self._pos = 0
        self._pending_skips = 0
        self._empty_blocks = 0

    def _covariances(self, n: int) -> FloatArray:
        lam = np.exp(self.rng.uniform(self.log_lo, self.log_hi, size=(n, self.dim)))
        R = random_rotations(self.rng, n, self.dim)
        P = (R * lam[:, None, :]) @ np.swapaxes(R, -1, -2)
        return 0.5 * (P + np.swapaxes(P, -1, -2))

    def _goal_covariances(self, n: int) -> FloatArray:
        s = np.exp(self.rng.uniform(self._log_s_lo, 0.0, size=(n, self.dim)))
        s[self.rng.random(n) < 0.5] = 1.0  # exactly P_max
        R = random_rotations(self.rng, n, self.dim)
        S = (R * s[:, None, :]) @ np.swapaxes(R, -1, -2)
        P = self._L_max @ S @ self._L_max.T
        return 0.5 * (P + np.swapaxes(P, -1, -2))

    def _refill(self, threshold: float = np.inf) -> None:
        """Draw a block: uniform positions (goal box for goal samples) and covariances.

        Samples whose score exceeds ``threshold`` are dropped before the (costlier)
        free-space test -- both are rejections, so the order does not change the
        distribution, and thresholds only decrease -- then non-free positions.
        """
        n = self.block
        is_goal = self.rng.random(n) < self.goal_bias
        xs = self.rng.uniform(self._lo, self._hi, size=(n, self.dim))
        Ps = self._covariances(n)
        k = int(is_goal.sum())
        if k:
            xs[is_goal] = self.rng.uniform(self._goal_lo, self._goal_hi, size=(k, self.dim))
            Ps[is_goal] = self._goal_covariances(k)
        scores = None if self.score is None else np.asarray(self.score(xs, Ps))
        keep = np.ones(n, dtype=bool)
        if scores is not None and threshold < np.inf:
            keep = scores <= threshold
            self._pending_skips += int(n - keep.sum())
        idx = np.flatnonzero(keep)
        idx = idx[self.checker.points_free(xs[idx])]
        if idx.size == 0 and threshold == np.inf:
            self._empty_blocks += 1
            if self._empty_blocks > 50:
                raise ValueError("the map has no free space to sample")
        else:
            self._empty_blocks = 0
        self._xs, self._Ps, self._goal = xs[idx], Ps[idx], is_goal[idx]
        self._scores = None if scores is None else scores[idx]
        self._pos = 0

    def next(self) -> Sample:
        """The next sample (no informed filtering)."""
        while self._pos >= self._xs.shape[0]:
            self._refill()
        i = self._pos
        self._pos += 1
        return Sample(self._xs[i], self._Ps[i], bool(self._goal[i]))

    def take(
        self, n: int, threshold: float = np.inf, *, limit: int | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """The next ``n`` samples with score ``<= threshold``, as arrays (vectorised).

        Args:
            n: How many samples.
            threshold: Samples whose :attr:`score` exceeds it are skipped (informed
                sampling); ignored when no score function is set.
            limit: Stop early once this call has skipped this many samples.

        Returns:
            ``(xs, Ps)`` of shapes ``(m, d)`` and ``(m, d, d)``; ``m < n`` only when
            ``limit`` was reached.
        """
        xs, Ps = [], []
        have, skipped = 0, 0
        filtering = self.score is not None and threshold < np.inf
        while have < n:
            if limit is not None and skipped >= limit:
                break
            if self._pos >= self._xs.shape[0]:
                self._refill(threshold if filtering else np.inf)
                skipped += self._pending_skips
                self._pending_skips = 0
            i, end = self._pos, self._xs.shape[0]
            if filtering:
                assert self._scores is not None
                ok = i + np.flatnonzero(self._scores[i:] <= threshold)[: n - have]
                stop = end if ok.size < n - have else int(ok[-1]) + 1
                skipped += (stop - i) - ok.size
            else:
                stop = min(i + n - have, end)
                ok = np.arange(i, stop)
            self._pos = stop
            if ok.size:
                xs.append(self._xs[ok])
                Ps.append(self._Ps[ok])
                have += ok.size
        self.skipped += skipped
        if not xs:
            return np.zeros((0, self.dim)), np.zeros((0, self.dim, self.dim))
        return np.concatenate(xs), np.concatenate(Ps)

    def draw(self, n: int) -> list[Sample]:
        """The next ``n`` samples (no threshold)."""
        return [self.next() for _ in range(n)]
