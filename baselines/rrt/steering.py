"""Extensions of the tree: Scale, no-sense moves and sense-then-extend (batched).

* :func:`scale`: Algorithm 1's Scale, ``z_new = z_near + ED_min / D^ (z_i - z_near)`` when
  the sample is farther than ``ED_min`` in the metric (the covariance interpolated in the
  metric's coordinates, so it stays SPD).
* :func:`no_sense_moves`: step ``ED_min`` towards the sampled position and take the
  covariance ``z_near`` propagates to, ``P_near + L W``: an edge free of bits.
* :func:`sense_then_extend`: when the move from ``z_near`` to ``x_new`` is unsafe, the
  loosest measurement at ``x_near`` after which the no-sense move is safe -- bisection on
  the scale ``c`` of the variance across the motion (``P_s = M P M^T``,
  ``M = I + (sqrt(c) - 1) n n^T``, ``n`` the unit normal), then, where that is not enough,
  of the whole covariance (``P_s = c P``). The returned edges are checked with
  :meth:`~ri_gym.geometry.CollisionChecker.edges_safe`, so they are never unsafe.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ri_gym.types import FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from ri_gym.baselines.rrt.neighbors import BeliefMetric
    from ri_gym.geometry import CollisionChecker

__all__ = ["BISECTION_STEPS", "SensedMove", "no_sense_moves", "scale", "sense_then_extend"]

#: Bisection steps on ``log c`` of sense-then-extend (``c`` found to a factor
#: ``(1 / c_min) ** (2 ** -BISECTION_STEPS)``).
BISECTION_STEPS = 6


def scale(metric: BeliefMetric, x_near: FloatArray, P_near: FloatArray, xs: FloatArray,
          Ps: FloatArray, d_near: FloatArray, step: float) -> tuple[FloatArray, FloatArray]:
    """Algorithm 1's Scale, batched: ``(x_new, P_new)``."""
    far = d_near > step
    frac = np.where(far, step / np.maximum(d_near, 1e-300), 1.0)
    x_new = np.where(far[:, None], x_near + frac[:, None] * (xs - x_near), xs)
    P_new = np.where(far[:, None, None], metric.interpolate(P_near, Ps, frac), Ps)
    return x_new, P_new


def no_sense_moves(x_near: FloatArray, P_near: FloatArray, xs: FloatArray, W: FloatArray,
                   step: float) -> tuple[FloatArray, FloatArray]:
    """Move at most ``step`` [m] towards ``xs``, propagating the covariance: ``(x, P)``."""
    dx = xs - x_near
    dlen = np.sqrt(np.sum(dx * dx, axis=-1))
    frac = np.minimum(1.0, step / np.maximum(dlen, 1e-300))
    return x_near + frac[:, None] * dx, P_near + (frac * dlen)[:, None, None] * W


class SensedMove(NamedTuple):
    """The result of :func:`sense_then_extend` for a batch of extensions.

    Attributes:
        ok: ``(n,)`` whether a measurement was found that makes the move safe.
        P_sense: ``(n, d, d)`` the posterior of the measurement at ``x_near`` (the input
            covariance where not ``ok``).
        P_moved: ``(n, d, d)`` the covariance at ``x_new``, ``P_sense + L W``.
    """

    ok: np.ndarray
    P_sense: FloatArray
    P_moved: FloatArray


def _across(P: FloatArray, normal: FloatArray, c: FloatArray) -> FloatArray:
    """``M P M^T`` with ``M = I + (sqrt(c) - 1) n n^T`` (variance across scaled by ``c``)."""
    k = (np.sqrt(c) - 1.0)[:, None, None]
    M = np.eye(P.shape[-1]) + k * normal[:, :, None] * normal[:, None, :]
    out = M @ P @ np.swapaxes(M, -1, -2)
    return 0.5 * (out + np.swapaxes(out, -1, -2))


def _family(P: FloatArray, normal: FloatArray | None, c: FloatArray) -> FloatArray:
    if normal is None:
        return c[:, None, None] * P
    return _across(P, normal, c)


def sense_then_extend(
    checker: CollisionChecker,
    W: FloatArray,
    x_near: FloatArray,
    P_near: FloatArray,
    x_new: FloatArray,
    min_var: float,
) -> SensedMove:
    """The loosest measurement at ``x_near`` that makes the no-sense move to ``x_new`` safe.

    Args:
        checker: The map's collision checker.
        W: Process noise per metre, ``(d, d)``.
        x_near: ``(n, d)`` positions of the nodes extended from.
        P_near: ``(n, d, d)`` their covariances.
        x_new: ``(n, d)`` the positions to reach.
        min_var: The smallest variance a measurement may sense down to [m^2].

    Returns:
        A :class:`SensedMove`; where ``ok``, the edges ``(x_near, P_near) -> (x_near,
        P_sense)`` and ``(x_near, P_sense) -> (x_new, P_moved)`` are both safe under
        ``checker.edges_safe``.
    """
    n, d = x_near.shape
    ok = np.zeros(n, dtype=bool)
    P_sense = P_near.copy()
    if n == 0:
        return SensedMove(ok, P_sense, P_sense.copy())
    dx = x_new - x_near
    L = np.sqrt(np.sum(dx * dx, axis=-1))
    grow = L[:, None, None] * W
    families: list[FloatArray | None] = [None]
    var_of: list[FloatArray] = [np.asarray(np.linalg.eigvalsh(P_near)[:, 0], np.float64)]
    if d == 2:
        u = dx / np.maximum(L, 1e-300)[:, None]
        normal = np.stack([-u[:, 1], u[:, 0]], axis=-1)
        families.insert(0, normal)
        var_of.insert(0, np.einsum("ni,nij,nj->n", normal, P_near, normal))
    todo = np.flatnonzero(L > 0)
    for normal_all, var in zip(families, var_of, strict=True):
        if todo.size == 0:
            break
        c_min = np.minimum(1.0, min_var / np.maximum(var[todo], 1e-300))
        sub: FloatArray | None = None if normal_all is None else normal_all[todo]

        def safe(c: FloatArray, rows: np.ndarray, nrm: FloatArray | None) -> np.ndarray:
            Ps = _family(P_near[rows], nrm, c)
            return checker.edges_safe(x_near[rows], Ps, x_new[rows], Ps + grow[rows], W)

        feasible = (c_min < 1.0) & safe(c_min, todo, sub)
        rows = todo[feasible]
        nrm = None if sub is None else sub[feasible]
        lo = np.log(c_min[feasible])  # safe
        hi = np.zeros(rows.size)  # c = 1: the unsafe straight move
        for _ in range(BISECTION_STEPS):
            if rows.size == 0:
                break
            mid = 0.5 * (lo + hi)
            good = safe(np.exp(mid), rows, nrm)
            lo = np.where(good, mid, lo)
            hi = np.where(good, hi, mid)
        if rows.size:
            P_s = _family(P_near[rows], nrm, np.exp(lo))
            # the measurement itself: its posterior at x_near must be safe too
            fine = checker.edges_safe(x_near[rows], P_near[rows], x_near[rows], P_s, W)
            ok[rows[fine]] = True
            P_sense[rows[fine]] = P_s[fine]
        todo = np.setdiff1d(todo, rows[fine] if rows.size else rows)
    return SensedMove(ok, P_sense, P_sense + grow)
