"""The information cost against independent oracles (cvxpy max-det, the continuous integral)."""

import numpy as np
import pytest
from scipy.integrate import quad

from ri_gym.information import check_covariance, edge_terms, info_cost, propagate, ri_cost


def random_spd(rng, d, lo=-2.0, hi=1.0, size=()):
    """SPD matrices with log10-uniform eigenvalues in [lo, hi] and a random rotation."""
    n = int(np.prod(size)) if size else 1
    out = np.empty((n, d, d))
    for i in range(n):
        q, _ = np.linalg.qr(rng.normal(size=(d, d)))
        ev = 10 ** rng.uniform(lo, hi, size=d)
        m = (q * ev) @ q.T
        out[i] = 0.5 * (m + m.T)
    return out.reshape(size + (d, d)) if size else out[0]


@pytest.mark.parametrize("d", [pytest.param(1, marks=pytest.mark.slow), 2,
                               pytest.param(3, marks=pytest.mark.slow)])
def test_info_cost_matches_maxdet(d, maxdet_bits):
    rng = np.random.default_rng(100 + d)
    priors = random_spd(rng, d, size=(200,))
    posts = random_spd(rng, d, size=(200,))
    ours = info_cost(priors, posts)
    assert ours.shape == (200,)
    oracle = np.array([maxdet_bits(a, b) for a, b in zip(priors, posts, strict=True)])
    np.testing.assert_allclose(ours, oracle, atol=1e-4)
    # unbatched calls agree with the batched one
    assert info_cost(priors[3], posts[3]) == pytest.approx(ours[3], abs=1e-12)


@pytest.mark.parametrize("d", [1, 2, 3, 4])
def test_info_cost_nonnegative_and_zero_when_looser(d):
    rng = np.random.default_rng(d)
    priors = random_spd(rng, d, size=(500,))
    posts = random_spd(rng, d, size=(500,))
    bits = info_cost(priors, posts)
    assert np.all(bits >= 0)
    assert np.all(np.isfinite(bits))
    # a posterior that is the prior plus a PSD matrix is free
    extra = random_spd(rng, d, size=(500,))
    assert np.allclose(info_cost(priors, priors + extra), 0.0, atol=1e-12)
    assert np.allclose(info_cost(priors, priors), 0.0, atol=1e-12)
    # a strictly tighter posterior costs exactly the log-det ratio
    tight = priors - 0.5 * priors
    expected = 0.5 * d * np.log2(2.0)
    np.testing.assert_allclose(info_cost(priors, tight), expected, rtol=1e-9)


def test_info_cost_is_asymmetric():
    a, b = np.diag([1.0, 4.0]), np.diag([2.0, 1.0])
    forward, backward = info_cost(a, b), info_cost(b, a)
    assert forward == pytest.approx(1.0)  # only the second axis shrinks, by 4
    assert backward == pytest.approx(0.5)
    rng = np.random.default_rng(7)
    P, Q = random_spd(rng, 2, size=(200,)), random_spd(rng, 2, size=(200,))
    assert np.mean(np.abs(info_cost(P, Q) - info_cost(Q, P)) > 1e-6) > 0.9


def test_d2_fast_path_matches_general_path():
    rng = np.random.default_rng(3)
    P, Q = random_spd(rng, 2, -4, 3, size=(1000,)), random_spd(rng, 2, -4, 3, size=(1000,))
    chol = np.linalg.cholesky(P)
    inv = np.linalg.inv(chol)
    lam = np.linalg.eigvalsh(inv @ Q @ np.swapaxes(inv, -1, -2))
    general = 0.5 * np.log2(np.maximum(1, 1 / lam)).sum(-1)
    np.testing.assert_allclose(info_cost(P, Q), general, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("d", [1, 2])
def test_move_and_sense_triangle_inequality(d):
    """Paper §III-D: in free space the direct move-and-sense edge is optimal."""
    rng = np.random.default_rng(11 + d)
    n = 2000
    W = random_spd(rng, d, -2, 0)
    x = rng.uniform(-5, 5, size=(3, n, d))
    P = random_spd(rng, d, -2, 1, size=(3, n))
    for alpha in (0.0, 0.1, 1.0, 10.0):
        direct = ri_cost(x[0], x[2], P[0], P[2], W, alpha)
        via = ri_cost(x[0], x[1], P[0], P[1], W, alpha) + ri_cost(x[1], x[2], P[1], P[2], W, alpha)
        assert np.all(direct <= via + 1e-9)


def test_ri_cost_and_edge_terms():
    x, x1 = np.array([0.0, 0.0]), np.array([3.0, 4.0])
    P, W = np.eye(2), 0.2 * np.eye(2)
    P1 = 0.5 * np.eye(2)
    dist, bits = edge_terms(x, x1, P, P1, W)
    assert dist == pytest.approx(5.0)
    # prior 2 I -> posterior 0.5 I: a factor 4 per axis, 1 bit per axis
    assert bits == pytest.approx(2.0)
    assert ri_cost(x, x1, P, P1, W, 0.3) == pytest.approx(5.0 + 0.6)
    np.testing.assert_allclose(propagate(P, 5.0, W), 2 * np.eye(2))
    # batched over leading axes, broadcasting the start
    xs = np.stack([x1, 2 * x1])
    costs = ri_cost(x, xs, P, P1, W, 0.0)
    np.testing.assert_allclose(costs, [5.0, 10.0])


def _path(t):
    """A smooth unit-speed 2-D path (t is arc length) with dP/dt <= W (checked in the test)."""
    x = np.array([np.cos(t), np.sin(t)])
    dx = np.array([-np.sin(t), np.cos(t)])
    R = np.array([[np.cos(0.3 * t), -np.sin(0.3 * t)], [np.sin(0.3 * t), np.cos(0.3 * t)]])
    D = np.diag([0.4 + 0.1 * np.sin(t), 0.2 + 0.05 * t])
    P = R @ D @ R.T
    return x, dx, P


W_PATH = np.diag([1.0, 0.8])


def _dP(t, h=1e-6):
    return (_path(t + h)[2] - _path(t - h)[2]) / (2 * h)


def test_partition_converges_to_continuous_integral():
    T, alpha = 2.0, 0.7

    def integrand(t):
        _, dx, P = _path(t)
        info = 0.5 * np.trace((W_PATH - _dP(t)) @ np.linalg.inv(P)) / np.log(2)
        return np.linalg.norm(dx) + alpha * info

    for t in np.linspace(0, T, 50):  # the formula's precondition
        assert np.linalg.eigvalsh(W_PATH - _dP(t)).min() > 0
    exact, _ = quad(integrand, 0, T, limit=200, epsabs=1e-11)
    errors = []
    for n in (50, 500, 5000):
        ts = np.linspace(0, T, n + 1)
        xs, _, Ps = zip(*(_path(t) for t in ts), strict=True)
        xs, Ps = np.array(xs), np.array(Ps)
        total = ri_cost(xs[:-1], xs[1:], Ps[:-1], Ps[1:], W_PATH, alpha).sum()
        errors.append(abs(total - exact))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3 * exact


@pytest.mark.parametrize(
    ("prior", "post", "fragment"),
    [
        (np.array([[1.0, 0.5], [0.0, 1.0]]), np.eye(2), "not symmetric"),
        (np.array([[1.0, 2.0], [2.0, 1.0]]), np.eye(2), "not positive definite"),
        (np.eye(2), np.array([[np.nan, 0], [0, 1.0]]), "NaN"),
        (np.eye(2), np.eye(3), "different dimensions"),
        (np.ones(3), np.eye(3), "shape"),
        (np.eye(2), -np.eye(2), "P_post is not positive definite"),
    ],
)
def test_bad_input_raises_clear_error(prior, post, fragment):
    with pytest.raises(ValueError, match=fragment):
        info_cost(prior, post)


def test_bad_alpha_and_positions():
    with pytest.raises(ValueError, match="alpha"):
        ri_cost([0.0], [1.0], [[1.0]], [[1.0]], [[1.0]], alpha=-1)
    with pytest.raises(ValueError, match="alpha"):
        ri_cost([0.0], [1.0], [[1.0]], [[1.0]], [[1.0]], alpha=float("nan"))
    with pytest.raises(ValueError, match="x_next"):
        ri_cost([0.0, 0.0], [1.0], np.eye(2), np.eye(2), np.eye(2), alpha=1)
    with pytest.raises(ValueError, match="W"):
        ri_cost([0.0], [1.0], [[1.0]], [[1.0]], [[-1.0]], alpha=1)
    assert check_covariance([[2.0]]).shape == (1, 1)


def test_nearly_equal_prior_and_posterior_keep_precision():
    rng = np.random.default_rng(21)
    P = random_spd(rng, 2, -3, 1, size=(300,))
    eps = 1e-9
    # a posterior tighter by a factor (1 - eps) on every axis costs d/2 log2(1/(1-eps))
    expected = -np.log2(1 - eps)
    np.testing.assert_allclose(info_cost(P, (1 - eps) * P), expected, rtol=1e-3, atol=1e-12)
    # perturbations at rounding level give rounding-level bits, not sqrt(eps) ones
    tiny = np.diag([1e-17, -1e-17])
    assert np.all(info_cost(P + tiny, P) < 1e-12)
