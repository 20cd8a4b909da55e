"""The rationally inattentive (RI) cost: the one implementation everything uses.

The information cost of going from a prior covariance ``P_prior`` to a posterior
``P_post`` is the max-det program of the paper (eq. ``d_info_general``)::

    min_Q  1/2 log2 det P_prior - 1/2 log2 det Q   s.t.  0 <= Q <= P_post, Q <= P_prior

It has a closed form: with ``lambda_i`` the generalized eigenvalues of
``P_post v = lambda P_prior v``, the optimum is ``1/2 sum_i log2 max(1, 1/lambda_i)``
bits. (In the eigenbasis every feasible ``Q`` has diagonal entries
``<= min(1, lambda_i)``; Hadamard's inequality bounds ``det Q`` by their product and
the diagonal choice attains it.) The convex program is kept only as a test oracle.

All functions are batched over leading axes: covariances are ``(..., d, d)`` arrays,
positions ``(..., d)`` arrays, and results have the broadcast batch shape.

>>> import numpy as np
>>> float(info_cost(np.array([[4.0]]), np.array([[1.0]])))  # halve the std: 1 bit
1.0
>>> float(info_cost(np.eye(2), 2 * np.eye(2)))  # a looser posterior is free
0.0
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ri_gym.types import FloatArray

__all__ = [
    "check_alpha",
    "check_covariance",
    "edge_terms",
    "info_cost",
    "info_cost_2x2",
    "propagate",
    "ri_cost",
]

_SYM_RTOL = 1e-8
_sqrt, _hypot, _log2 = math.sqrt, math.hypot, math.log2


def _as_float(a: ArrayLike, name: str) -> FloatArray:
    try:
        arr = np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array, got {type(a).__name__}") from exc
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite entries")
    return arr


def check_covariance(P: ArrayLike, name: str = "covariance") -> FloatArray:
    """Return ``P`` as a float array after checking it is a batch of SPD matrices.

    Args:
        P: Array of shape ``(..., d, d)``.
        name: What to call the matrix in the error message.

    Returns:
        The validated array (float64).

    Raises:
        ValueError: If ``P`` is not square, has NaN/inf, is not symmetric, or is not
            positive definite. The message names the problem.
    """
    arr = _as_float(P, name)
    if arr.ndim < 2 or arr.shape[-1] != arr.shape[-2]:
        raise ValueError(f"{name} must have shape (..., d, d), got {arr.shape}")
    if arr.shape[-1] == 0:
        raise ValueError(f"{name} must be at least 1x1")
    scale = np.maximum(np.abs(arr).max(axis=(-2, -1), keepdims=True), 1e-300)
    asym = np.abs(arr - np.swapaxes(arr, -1, -2)) / scale
    if np.any(asym > _SYM_RTOL):
        raise ValueError(f"{name} is not symmetric (relative asymmetry {asym.max():.2e})")
    if arr.shape[-1] == 1:
        ok = arr[..., 0, 0] > 0
    elif arr.shape[-1] == 2:
        ok = (arr[..., 0, 0] > 0) & (arr[..., 0, 0] * arr[..., 1, 1] - arr[..., 0, 1] ** 2 > 0)
    else:
        ok = np.linalg.eigvalsh(arr)[..., 0] > 0
    if not np.all(ok):
        raise ValueError(f"{name} is not positive definite")
    return arr


def check_alpha(alpha: Any) -> float:
    """``alpha`` as a float, checked once for every caller (env, planner, benchmark).

    >>> check_alpha(0.1)
    0.1

    Raises:
        ValueError: Unless ``alpha`` is a finite number ``>= 0`` (booleans are not).
    """
    ok = not isinstance(alpha, bool) and isinstance(alpha, (int, float, np.integer,
                                                           np.floating))
    if not ok or not np.isfinite(float(alpha)) or float(alpha) < 0:
        raise ValueError(f"alpha must be a finite number >= 0, got {alpha!r}")
    return float(alpha)


def _whitened_eigs_2x2(b11, b12, b22, a11, a12, a22, sqrt, hypot):  # type: ignore[no-untyped-def]
    """Generalized eigenvalues ``(small, big)`` of a 2x2 pair, ``A = P_post``, ``B = P_prior``.

    Whitens with the Cholesky factor of the prior, ``B = C C^T``, ``M = C^-1 A C^-T``; the
    eigenvalues of the symmetric 2x2 ``M`` are ``mid +- hypot(half-difference, m12)``,
    which keeps full precision when they are nearly equal. Written with operators and the
    given ``sqrt``/``hypot`` only, so that numpy arrays (the batched path) and Python
    floats (the scalar path) share this one formula.
    """
    c11 = sqrt(b11)
    c21 = b12 / c11
    c22 = sqrt(b22 - c21 * c21)
    # C^-1 = [[1, 0], [u, 1]] scaled row-wise by 1/c11 and 1/c22, u = -c21 / c11
    u = -c21 / c11
    m11 = a11 / b11
    m12 = (a12 + u * a11) / (c11 * c22)
    m22 = (a22 + 2.0 * u * a12 + u * u * a11) / (c22 * c22)
    big = 0.5 * (m11 + m22) + hypot(0.5 * (m11 - m22), m12)
    small = (m11 * m22 - m12 * m12) / big  # product of the eigenvalues, no cancellation
    return small, big


def _generalized_eigvals(P_prior: FloatArray, P_post: FloatArray) -> FloatArray:
    """Generalized eigenvalues of ``P_post v = lambda P_prior v``, shape ``(..., d)``.

    For ``d = 1`` and ``d >= 3``; :func:`info_cost` takes 2x2 pairs through
    :func:`_whitened_eigs_2x2` itself.
    """
    d = P_prior.shape[-1]
    if d == 1:
        return P_post[..., 0, :] / P_prior[..., 0, :]
    chol = np.linalg.cholesky(P_prior)
    inv = np.linalg.inv(chol)
    whitened = inv @ P_post @ np.swapaxes(inv, -1, -2)
    sym = 0.5 * (whitened + np.swapaxes(whitened, -1, -2))
    return np.asarray(np.linalg.eigvalsh(sym), dtype=np.float64)


def _info_cost_scalar(prior: FloatArray, post: FloatArray) -> float | None:
    """:func:`info_cost` of one unbatched 1x1 or 2x2 pair in float math (the env's hot path).

    The same formula as the batched path (:func:`_whitened_eigs_2x2`, then
    ``1/2 sum log2 max(1, 1/lambda)``), without numpy's per-call overhead; the tests check
    it against the batched path. ``None`` for a degenerate (not positive definite) pair,
    which the batched path then handles.
    """
    if prior.shape[0] == 1:
        p, q = float(prior[0, 0]), float(post[0, 0])
        if not (p > 0.0 and q > 0.0):
            return None
        return 0.5 * math.log2(max(1.0, 1.0 / (q / p)))
    (b11, b12), (_, b22) = prior.tolist()
    (a11, a12), (_, a22) = post.tolist()
    return info_cost_2x2(b11, b12, b22, a11, a12, a22)


def info_cost_2x2(
    b11: float, b12: float, b22: float, a11: float, a12: float, a22: float
) -> float | None:
    """:func:`info_cost` of a 2x2 pair given as floats (the env's step keeps them so).

    The prior is ``[[b11, b12], [b12, b22]]``, the posterior ``[[a11, a12], [a12, a22]]``.

    The scalar path of :func:`info_cost` (the same operations); ``None`` for a degenerate
    (not positive definite) pair, for which :func:`info_cost` takes the batched path.
    """
    if not (b11 > 0.0 and b22 - (b12 / _sqrt(b11)) ** 2 > 0.0):
        return None
    small, big = _whitened_eigs_2x2(b11, b12, b22, a11, a12, a22, _sqrt, _hypot)
    if not (big > 0.0 and small > 0.0):
        return None
    inv_small, inv_big = 1.0 / small, 1.0 / big  # max(1, .) as conditionals: no call
    return 0.5 * (_log2(inv_small if inv_small > 1.0 else 1.0)
                  + _log2(inv_big if inv_big > 1.0 else 1.0))


def info_cost(P_prior: ArrayLike, P_post: ArrayLike, *, validate: bool = True) -> FloatArray:
    """Bits needed to go from prior ``P_prior`` to posterior ``P_post``.

    Args:
        P_prior: Prior covariance(s), shape ``(..., d, d)``, SPD.
        P_post: Posterior covariance(s), broadcastable to ``P_prior``, SPD.
        validate: Check shapes, symmetry and definiteness (turn off only in hot loops
            whose inputs are valid by construction).

    Returns:
        Information cost in bits, shape = broadcast batch shape; ``>= 0``, and ``0``
        exactly when ``P_post >= P_prior`` in the Loewner order.

    Raises:
        ValueError: On mismatched shapes, NaN, non-symmetric or non-PD input.
    """
    if validate:
        prior = check_covariance(P_prior, "P_prior")
        post = check_covariance(P_post, "P_post")
        if prior.shape[-1] != post.shape[-1]:
            raise ValueError(
                f"P_prior and P_post have different dimensions: {prior.shape} vs {post.shape}"
            )
        try:
            np.broadcast_shapes(prior.shape, post.shape)
        except ValueError as exc:
            raise ValueError(
                f"P_prior and P_post batch shapes do not broadcast: {prior.shape} vs {post.shape}"
            ) from exc
    else:
        prior = np.asarray(P_prior, dtype=np.float64)
        post = np.asarray(P_post, dtype=np.float64)
    if prior.shape == post.shape and prior.shape in ((2, 2), (1, 1)):
        bits = _info_cost_scalar(prior, post)
        if bits is not None:
            return np.float64(bits)
    if prior.shape[-1] == 2 and post.shape[-1] == 2:
        # the sum below for the two eigenvalues, without stacking them (the same floats)
        small, big = _whitened_eigs_2x2(
            prior[..., 0, 0], prior[..., 0, 1], prior[..., 1, 1],
            post[..., 0, 0], post[..., 0, 1], post[..., 1, 1], np.sqrt, np.hypot,
        )  # fmt: skip
        return 0.5 * (np.log2(np.maximum(1.0, 1.0 / small)) + np.log2(np.maximum(1.0, 1.0 / big)))
    prior, post = np.broadcast_arrays(prior, post)
    lam = _generalized_eigvals(prior, post)
    return 0.5 * np.sum(np.log2(np.maximum(1.0, 1.0 / lam)), axis=-1)


def propagate(P: ArrayLike, distance: ArrayLike, W: ArrayLike) -> FloatArray:
    """Covariance after travelling ``distance`` without sensing: ``P + distance * W``.

    Args:
        P: Covariance(s), shape ``(..., d, d)``.
        distance: Travelled distance(s) [m], shape ``(...)``, ``>= 0``.
        W: Process-noise intensity per unit distance, shape ``(d, d)`` [m^2/m].

    Returns:
        The propagated covariance(s), shape ``(..., d, d)``.
    """
    dist = np.asarray(distance, dtype=np.float64)
    return np.asarray(P, dtype=np.float64) + dist[..., None, None] * np.asarray(W, np.float64)


def edge_terms(
    x: ArrayLike,
    x_next: ArrayLike,
    P: ArrayLike,
    P_next: ArrayLike,
    W: ArrayLike,
    *,
    validate: bool = True,
) -> tuple[FloatArray, FloatArray]:
    """Distance [m] and bits of the move-and-sense edge ``(x, P) -> (x_next, P_next)``.

    The robot travels straight from ``x`` to ``x_next`` without sensing (covariance
    ``P + L W``, ``L = ||x_next - x||``), then one measurement brings it to ``P_next``.

    Returns:
        ``(distance, bits)``, each of the broadcast batch shape.
    """
    if validate:
        xa, xb = _as_float(x, "x"), _as_float(x_next, "x_next")
        Pa, Pb = check_covariance(P, "P"), check_covariance(P_next, "P_next")
        Wa = check_covariance(W, "W")
        d = Wa.shape[-1]
        for arr, name in ((xa, "x"), (xb, "x_next")):
            if arr.ndim < 1 or arr.shape[-1] != d:
                raise ValueError(f"{name} must have shape (..., {d}), got {arr.shape}")
        for arr, name in ((Pa, "P"), (Pb, "P_next")):
            if arr.shape[-1] != d:
                raise ValueError(f"{name} must have shape (..., {d}, {d}), got {arr.shape}")
        if Wa.ndim != 2:
            raise ValueError(f"W must have shape ({d}, {d}), got {Wa.shape}")
    else:
        xa, xb = np.asarray(x, np.float64), np.asarray(x_next, np.float64)
        Pa, Pb, Wa = np.asarray(P, np.float64), np.asarray(P_next, np.float64), np.asarray(W)
    dist = np.linalg.norm(xb - xa, axis=-1)
    bits = info_cost(propagate(Pa, dist, Wa), Pb, validate=False)
    dist, bits = np.broadcast_arrays(dist, bits)
    return dist, bits


def ri_cost(
    x: ArrayLike,
    x_next: ArrayLike,
    P: ArrayLike,
    P_next: ArrayLike,
    W: ArrayLike,
    alpha: float,
    *,
    validate: bool = True,
) -> FloatArray:
    """RI cost ``||x_next - x|| + alpha * info_cost(P + ||x_next - x|| W, P_next)``.

    Args:
        x: Start position(s), shape ``(..., d)`` [m].
        x_next: End position(s), shape ``(..., d)`` [m].
        P: Start covariance(s), ``(..., d, d)`` [m^2].
        P_next: Covariance(s) after the measurement at ``x_next``, ``(..., d, d)``.
        W: Process-noise intensity per unit distance, ``(d, d)``.
        alpha: Weight of one bit against one metre, ``>= 0``.
        validate: Check the inputs (off only in hot loops).

    Returns:
        The edge cost(s), of the broadcast batch shape.

    >>> import numpy as np
    >>> c = ri_cost([0.0], [3.0], [[1.0]], [[1.0]], [[1.0]], alpha=2.0)
    >>> round(float(c), 6)  # 3 m plus 2 * 1/2 log2(4) bits
    5.0
    """
    a = check_alpha(alpha) if validate else float(alpha)
    dist, bits = edge_terms(x, x_next, P, P_next, W, validate=validate)
    return dist + a * bits
