"""Belief updates of the env: moves, and senses that realise a chosen posterior.

A move that ends in a crash is executed only up to the contact: :func:`executed_fraction`
tells how much of it, and the env moves the belief by that part.

A sense targets a covariance ``T``. A measurement can only shrink the covariance, so the
posterior it realises is the largest ``Q`` with ``Q <= P`` and ``Q <= T`` in the sense of
the max-det program of :mod:`ri_gym.information`: with ``P = L L^T`` and
``L^-1 T L^-T = V diag(lam) V^T``, ``Q = L V diag(min(1, lam)) V^T L^T``. Its cost in bits
is ``info_cost(P, Q)`` (equal to ``info_cost(P, T)``).

The measurement is ``y = x + v``, ``v ~ N(0, R)`` with ``R = (Q^-1 - P^-1)^-1`` on the
directions where ``lam < 1`` (no measurement along the others), followed by the Kalman
update. We draw it in an equivalent closed form: the posterior mean is
``m' = m + K (x - m) + L V sqrt(D - D^2) xi``, ``K = I - Q P^-1``, ``D = diag(min(1, lam))``,
``xi ~ N(0, I)``, which has exactly the distribution of the Kalman estimate.

>>> import numpy as np
>>> Q = realisable_posterior(np.diag([4.0, 1.0]), np.eye(2))
>>> np.round(Q, 12).tolist()  # tighter along x only: the prior already beats T along y
[[1.0, 0.0], [0.0, 1.0]]
"""

from __future__ import annotations

import math
import operator

import numpy as np
from numpy.typing import ArrayLike

from ri_gym.types import FloatArray

__all__ = [
    "SenseUpdate",
    "belief_arrays",
    "belief_floats",
    "executed_fraction",
    "realisable_posterior",
    "sense_1d",
    "sense_2d",
    "sense_update",
    "waypoint_move",
]

#: A belief as the env's step carries it, in floats: ``(m0, m1, p11, p12, p21, p22)`` in
#: 2-D (the mean, then the covariance row by row), ``(m0, p11)`` in 1-D.
BeliefFloats = tuple[float, ...]


def _decompose(P: FloatArray, T: FloatArray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(L, V, lam)`` with ``P = L L^T`` and ``L^-1 T L^-T = V diag(lam) V^T``."""
    L = np.linalg.cholesky(P)
    Linv = np.linalg.inv(L)
    S = Linv @ T @ Linv.T
    lam, V = np.linalg.eigh(0.5 * (S + S.T))
    return L, V, lam


def realisable_posterior(P_prior: FloatArray, P_target: FloatArray) -> FloatArray:
    """The posterior a measurement realises when it targets ``P_target`` from ``P_prior``.

    Args:
        P_prior: Prior covariance ``(d, d)``, SPD.
        P_target: Target covariance ``(d, d)``, SPD.

    Returns:
        ``Q`` with ``Q <= P_prior``, ``Q <= P_target`` (Loewner), of maximal determinant.
    """
    L, V, lam = _decompose(P_prior, P_target)
    M = L @ V
    Q = (M * np.minimum(lam, 1.0)) @ M.T
    return 0.5 * (Q + Q.T)


_sqrt, _hypot, _atan2, _cos, _sin = math.sqrt, math.hypot, math.atan2, math.cos, math.sin

#: A sense whose every generalized eigenvalue is at least ``1 - NO_INFO_RTOL`` takes no
#: measurement (the target is not tighter than the prior, up to rounding).
NO_INFO_RTOL = 1e-12


class SenseUpdate:
    """The outcome of a sense: posterior mean and covariance, and whether it measured.

    ``informative`` is ``False`` when the target is not tighter than the prior in any
    direction (up to ``NO_INFO_RTOL``): then no measurement is taken, the belief is
    unchanged and the sense costs 0 bits.
    """

    __slots__ = ("cov", "informative", "mean")

    def __init__(self, mean: FloatArray, cov: FloatArray, informative: bool = True) -> None:
        self.mean = mean
        self.cov = cov
        self.informative = informative


def belief_floats(mean: FloatArray, cov: FloatArray) -> BeliefFloats:
    """A belief given as arrays, as the floats the step carries (:data:`BeliefFloats`).

    >>> belief_floats(np.array([1.0, 2.0]), np.array([[3.0, 0.5], [0.5, 4.0]]))
    (1.0, 2.0, 3.0, 0.5, 0.5, 4.0)
    """
    return (*mean.tolist(), *cov.ravel().tolist())


def belief_arrays(belief: BeliefFloats) -> tuple[FloatArray, FloatArray]:
    """The mean ``(d,)`` and covariance ``(d, d)`` of a belief given in floats (new arrays)."""
    if len(belief) == 2:
        m0, p11 = belief
        return np.array((m0,)), np.array(((p11,),))
    m0, m1, p11, p12, p21, p22 = belief
    mean, cov = _EMPTY(2), _EMPTY((2, 2))  # faster than np.array of nested tuples
    mean[0] = m0
    mean[1] = m1
    cov[0, 0] = p11
    cov[0, 1] = p12
    cov[1, 0] = p21
    cov[1, 1] = p22
    return mean, cov


_EMPTY = np.empty


def sense_update(
    mean: FloatArray,
    P_prior: FloatArray,
    P_target: FloatArray,
    x_true: FloatArray,
    xi: FloatArray | None,
) -> SenseUpdate:
    """Kalman update of the belief by a measurement that realises ``P_target`` (1-D, 2-D).

    :func:`sense_1d` or :func:`sense_2d` (the env's step calls them) of a belief given as
    arrays.

    Args:
        mean: Prior mean ``(d,)``.
        P_prior: Prior covariance ``(d, d)``.
        P_target: Target posterior ``(d, d)`` (the realised one is
            :func:`realisable_posterior`).
        x_true: True position ``(d,)`` the measurement is taken around.
        xi: Standard normal draw ``(d,)`` for the measurement noise, or ``None`` for a
            noiseless measurement.

    Returns:
        The posterior belief.

    Raises:
        ValueError: For a dimension other than 1 or 2.
    """
    d = P_prior.shape[0]
    draw = None if xi is None else xi.tolist()
    if d == 1:
        post1 = sense_1d(float(mean[0]), float(P_prior[0, 0]), float(P_target[0, 0]),
                         float(x_true[0]), draw)
        if post1 is None:
            return SenseUpdate(mean, P_prior, informative=False)
        return SenseUpdate(np.array([post1[0]]), np.array([[post1[1]]]))
    if d != 2:
        raise ValueError(f"sense_update takes 1-D or 2-D beliefs, got dimension {d}")
    (a, b), (_, c) = P_prior.tolist()
    (t11, t12), (_, t22) = P_target.tolist()
    mx, my = mean.tolist()
    tx, ty = x_true.tolist()
    out = sense_2d(mx, my, a, b, c, t11, t12, t22, tx, ty, draw)
    if out is None:
        return SenseUpdate(mean, P_prior, informative=False)
    nx, ny, q11, q12, q22 = out
    return SenseUpdate(np.array([nx, ny]), np.array([[q11, q12], [q12, q22]]))


def sense_1d(
    m: float, p: float, t: float, x: float, xi: list[float] | None
) -> tuple[float, float] | None:
    """:func:`sense_update` in 1-D, in floats: mean ``m``, prior ``p``, target ``t``.

    ``x`` is the true position and ``xi`` the draw (one number in a list), or ``None``.

    Returns:
        ``(mean, variance)`` of the posterior, or ``None`` when the sense takes no
        measurement (see :class:`SenseUpdate`).

    >>> sense_1d(0.0, 4.0, 1.0, 2.0, None)  # a quarter of the variance: 3/4 of the way to x
    (1.5, 1.0)
    """
    D = min(t / p, 1.0)
    if D >= 1.0 - NO_INFO_RTOL:
        return None
    m_new = m + (1.0 - D) * (x - m)
    if xi is not None:
        m_new += math.sqrt(p * max(D - D * D, 0.0)) * xi[0]
    return m_new, p * D


def sense_2d(
    mx: float,
    my: float,
    a: float,
    b: float,
    c: float,
    t11: float,
    t12: float,
    t22: float,
    tx: float,
    ty: float,
    xi: list[float] | None,
) -> tuple[float, float, float, float, float] | None:
    """:func:`sense_update` in 2-D, in floats.

    The mean is ``(mx, my)``, the prior ``[[a, b], [b, c]]``, the target
    ``[[t11, t12], [t12, t22]]``, the true position ``(tx, ty)`` and ``xi`` the draw (a pair).

    Returns:
        ``(mean_x, mean_y, q11, q12, q22)`` of the posterior, or ``None`` when the sense
        takes no measurement (see :class:`SenseUpdate`).
    """
    # conditionals rather than min/max (the same values, NaN included; no call)
    l11 = _sqrt(a)
    l21 = b / l11
    g = c - l21 * l21
    l22 = _sqrt(1e-300 if 1e-300 > g else g)
    i11, i21, i22 = 1.0 / l11, -l21 / (l11 * l22), 1.0 / l22
    r11, r12 = i11 * t11, i11 * t12  # rows of L^-1 T
    r21, r22 = i21 * t11 + i22 * t12, i21 * t12 + i22 * t22
    s11 = r11 * i11
    s12 = r11 * i21 + r12 * i22
    s22 = r21 * i21 + r22 * i22
    half = 0.5 * (s11 - s22)
    mid, rad = 0.5 * (s11 + s22), _hypot(half, s12)
    th = 0.5 * _atan2(s12, half)
    cs, sn = _cos(th), _sin(th)
    D1, D2 = mid + rad, mid - rad
    D1 = 1.0 if 1.0 < D1 else D1  # min(., 1)
    D2 = 1.0 if 1.0 < D2 else D2
    if D2 >= 1.0 - NO_INFO_RTOL:
        return None
    # M = L V, V = [[cs, -sn], [sn, cs]]
    m11, m12 = l11 * cs, -l11 * sn
    m21, m22 = l21 * cs + l22 * sn, -l21 * sn + l22 * cs
    q11 = m11 * m11 * D1 + m12 * m12 * D2
    q12 = m11 * m21 * D1 + m12 * m22 * D2
    q22 = m21 * m21 * D1 + m22 * m22 * D2
    rx, ry = tx - mx, ty - my
    z1, z2 = i11 * rx, i21 * rx + i22 * ry  # L^-1 r
    w1 = (1.0 - D1) * (cs * z1 + sn * z2)  # (I - D) V^T L^-1 r
    w2 = (1.0 - D2) * (-sn * z1 + cs * z2)
    if xi is not None:
        xi1, xi2 = xi
        v1, v2 = D1 - D1 * D1, D2 - D2 * D2
        w1 += _sqrt(0.0 if 0.0 > v1 else v1) * xi1  # max(., 0)
        w2 += _sqrt(0.0 if 0.0 > v2 else v2) * xi2
    return mx + m11 * w1 + m12 * w2, my + m21 * w1 + m22 * w2, q11, q12, q22


def waypoint_move(
    mean: FloatArray, target: FloatArray, step_length: float
) -> tuple[FloatArray, bool]:
    """The displacement of one waypoint action and whether it arrives at the target.

    The belief mean moves straight towards ``target`` by at most ``step_length``; it
    arrives (and may sense) when the remaining distance is at most ``step_length``.
    Policies that drive waypoint actions call this to know when a step arrives.

    >>> u, arrives = waypoint_move(np.zeros(2), np.array([0.0, 10.0]), 4.0)
    >>> u.tolist(), arrives
    ([0.0, 4.0], False)
    """
    delta = np.asarray(target, dtype=np.float64) - mean
    rem = float(np.sqrt(delta @ delta))
    if rem <= step_length:
        return delta, True
    return delta * (step_length / rem), False


#: How far [m] the contact point may lie off the sub-step path (rounding) in
#: :func:`executed_fraction`.
_CONTACT_TOL = 1e-9


def executed_fraction(start: ArrayLike, increments: ArrayLike, contact: ArrayLike) -> float:
    """Fraction of a sub-stepped move executed before the robot stopped at ``contact``.

    The true path is the polyline ``start, start + inc_0, start + inc_0 + inc_1, ...``
    (``K`` sub-steps, each ``u / K`` plus its noise increment). The physics stops the
    robot where it first touches something, part ``a`` of the way along sub-step ``j``;
    the commanded move executed up to then is ``(j + a) / K`` of ``u``.

    Args:
        start: True position before the move ``(d,)``.
        increments: The sub-step displacements ``(K, d)``.
        contact: True position after the move (the contact point) ``(d,)``.

    Returns:
        The fraction in ``[0, 1]`` (1 if the contact lies on no sub-step, which the
        physics never produces).

    >>> executed_fraction(np.zeros(1), np.full((4, 1), 0.5), np.array([1.5]))
    0.75
    """
    rows = np.asarray(increments, dtype=np.float64).tolist()
    k = len(rows)
    p = np.asarray(start, dtype=np.float64).tolist()
    c = np.asarray(contact, dtype=np.float64).tolist()
    for j, inc in enumerate(rows):  # in floats: the path's own sums, one sub-step at a time
        # (plain loops: a comprehension or generator costs a frame; the sums start from
        # an exact 0, so they are the same floats as sum())
        rel = list(map(operator.sub, c, p))
        sq = dot = 0.0
        for r, v in zip(rel, inc, strict=True):
            sq += v * v
            dot += r * v
        a = min(max(dot / sq, 0.0), 1.0) if sq > 0 else 0.0
        off2 = 0.0
        for r, v in zip(rel, inc, strict=True):
            o = r - a * v
            off2 += o * o
        if math.sqrt(off2) <= _CONTACT_TOL:
            return (j + a) / k
        p = list(map(operator.add, p, inc))
    return 1.0
