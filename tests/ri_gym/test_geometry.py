"""The chi^2 safety check against an independent dense-sampling oracle."""

import numpy as np
import pytest

from ri_gym.geometry import CollisionChecker, chi2_threshold
from ri_gym.shapes import Box, Circle, Polygon

CHI2_2D = chi2_threshold(0.9, 2)
CHI2_1D = chi2_threshold(0.9, 1)


def random_spd2(rng, n, lo, hi):
    ang = rng.uniform(0, np.pi, n)
    R = np.stack([np.cos(ang), -np.sin(ang), np.sin(ang), np.cos(ang)], -1).reshape(n, 2, 2)
    ev = 10 ** rng.uniform(lo, hi, (n, 2))
    return np.einsum("nij,nj,nkj->nik", R, ev, R)


def random_moves(rng, n, lo, hi, reach, clip):
    """``n`` moves from points uniform in ``[lo, hi]^2``, of length up to ``reach``, clipped."""
    x = rng.uniform(lo, hi, (n, 2))
    step = rng.normal(size=(n, 2))
    step *= (rng.uniform(0, reach, n) / np.linalg.norm(step, axis=1))[:, None]
    return x, np.clip(x + step, *clip)


# ------------------------------------------------------------------ the oracle
def grown_obstacle_points(obstacles, rho, n=120):
    """Points of the obstacles grown by rho (exact Minkowski sum, sampled on boundaries)."""
    pts = []
    ring = np.stack([np.cos(np.linspace(0, 2 * np.pi, n)), np.sin(np.linspace(0, 2 * np.pi, n))], 1)
    for o in obstacles:
        if isinstance(o, Circle):
            pts.append(o.center + (o.radius + rho) * ring)
            continue
        if isinstance(o, Box):
            v = np.array([[o.min[0], o.min[1]], [o.max[0], o.min[1]],
                          [o.max[0], o.max[1]], [o.min[0], o.max[1]]])
        else:
            v = np.asarray(o.vertices)
        t = np.linspace(0, 1, n)[:, None]
        for a, b in zip(v, np.roll(v, -1, 0), strict=True):
            seg = a + t * (b - a)
            pts.append(seg)
            if rho > 0:
                tang = (b - a) / np.linalg.norm(b - a)
                nrm = np.array([-tang[1], tang[0]])
                pts.extend([seg + rho * nrm, seg - rho * nrm])
                pts.append(a + rho * ring)
    return np.concatenate(pts)


def oracle_violates(x, P, x1, P1, W, bounds, obstacles, rho, chi2, n_s=121, pts=None):
    """True when the dense check finds an obstacle point or wall inside some ellipse."""
    if pts is None:
        pts = grown_obstacle_points(obstacles, rho)
    L = np.linalg.norm(x1 - x)
    s = np.linspace(0, 1, n_s)
    centres = x + s[:, None] * (x1 - x)
    covs = P + (s * L)[:, None, None] * W
    centres = np.concatenate([centres, x1[None]])
    covs = np.concatenate([covs, P1[None]])
    reach = np.linalg.norm(x1 - x) / 2 + np.sqrt(chi2 * np.linalg.eigvalsh(covs).max())
    pts = pts[np.linalg.norm(pts - (x + x1) / 2, axis=1) <= reach]
    inv = np.linalg.inv(covs)
    d = pts[None, :, :] - centres[:, None, :]
    m2 = np.einsum("spi,sij,spj->sp", d, inv, d)
    if np.any(m2 < chi2):
        return True
    ext = np.sqrt(chi2 * np.diagonal(covs, axis1=1, axis2=2))
    lo, hi = bounds[:, 0] + rho, bounds[:, 1] - rho
    if np.any(centres - ext < lo) or np.any(centres + ext > hi):
        return True
    inside = np.zeros(len(centres), bool)
    for o in obstacles:
        if isinstance(o, Box):
            inside |= np.all((centres >= o.min - rho) & (centres <= o.max + rho), axis=1)
        else:
            inside |= o.contains(centres)
    return bool(inside.any())


def make_map(rng):
    obstacles = [
        Box([2.0, 2.0], [3.5, 4.0]),
        Circle([6.5, 3.0], 1.0),
        Polygon([[4.0, 6.0], [7.0, 6.5], [5.0, 7.0], [6.0, 9.0], [3.5, 8.5]]),  # non-convex
        Polygon([[8.0, 7.0], [9.0, 8.5], [7.5, 9.0]]),
    ]
    return np.array([[0.0, 10.0], [0.0, 10.0]]), obstacles


@pytest.mark.parametrize("rho", [0.0, 0.25])
@pytest.mark.slow
def test_2d_edges_no_false_safe_against_dense_sampling(rho):
    rng = np.random.default_rng(int(rho * 100) + 1)
    bounds, obstacles = make_map(rng)
    checker = CollisionChecker(bounds, obstacles, robot_radius=rho, confidence=0.9)
    n = 2500
    x, x1 = random_moves(rng, n, 0.5, 9.5, 3, (0.3, 9.7))
    P = random_spd2(rng, n, -3.5, -1)
    P1 = random_spd2(rng, n, -3.5, -1)
    Ws = random_spd2(rng, n, -3, -1.3)
    safe = np.concatenate([checker.edges_safe(x[i:i + 1], P[i:i + 1], x1[i:i + 1], P1[i:i + 1],
                                              Ws[i])
                           for i in range(n)])
    # the batched call with one W agrees with per-edge calls
    np.testing.assert_array_equal(
        checker.edges_safe(x[:300], P[:300], x1[:300], P1[:300], Ws[0]),
        np.array([checker.edges_safe(x[i], P[i], x1[i], P1[i], Ws[0]) for i in range(300)]),
    )
    pts = grown_obstacle_points(obstacles, rho)
    violates = np.array([oracle_violates(x[i], P[i], x1[i], P1[i], Ws[i], bounds, obstacles, rho,
                                         CHI2_2D, pts=pts) for i in range(n)])
    false_safe = np.flatnonzero(safe & violates)
    assert false_safe.size == 0, f"unsafe edges called safe: {false_safe[:10]}"
    # both outcomes occur, and the check is not wildly conservative
    assert 0.15 < safe.mean() < 0.85
    oracle_safe = ~violates
    assert np.mean(~safe[oracle_safe]) < 0.1, np.mean(~safe[oracle_safe])


def test_2d_beliefs_and_clearance_agree():
    rng = np.random.default_rng(5)
    bounds, obstacles = make_map(rng)
    checker = CollisionChecker(bounds, obstacles, confidence=0.9)
    n = 3000
    m = rng.uniform(0, 10, (n, 2))
    P = random_spd2(rng, n, -3, -0.5)
    safe = checker.beliefs_safe(m, P)
    clearance = checker.mahalanobis_clearance(m, P)
    # the clearance is exact for polygons, so it agrees with the belief check
    # except within the circle-polygon approximation band
    assert np.mean(safe == (clearance >= 1)) > 0.995
    assert not np.any(safe & (clearance < 1 - 1e-9))
    for i in range(0, n, 7):
        violates = oracle_violates(m[i], P[i], m[i], P[i], np.eye(2) * 1e-9, bounds, obstacles,
                                   0.0, CHI2_2D, n_s=2)
        assert not (safe[i] and violates)


def test_points_free_and_euclidean_clearance():
    checker = CollisionChecker([[0, 10], [0, 10]], [Box([4, 4], [6, 6]), Circle([2, 8], 1)],
                               robot_radius=0.5)
    pts = np.array([[5.0, 5.0], [3.6, 5.0], [3.4, 5.0], [0.4, 5.0], [2.0, 8.0], [8.0, 2.0]])
    np.testing.assert_array_equal(checker.points_free(pts), [False, False, True, False, False,
                                                             True])
    clear = checker.euclidean_clearance(pts)
    assert clear[0] == 0 and clear[1] == 0
    assert clear[2] == pytest.approx(0.1)
    assert clear[5] == pytest.approx(1.5)  # the shrunk walls at 0.5 are nearest


def test_1d_exact_sweep_against_dense_sampling():
    rng = np.random.default_rng(9)
    bounds = np.array([[0.0, 10.0]])
    obstacles = [Box([4.0], [4.5]), Box([7.0], [7.2])]
    for rho in (0.0, 0.1):
        checker = CollisionChecker(bounds, obstacles, robot_radius=rho)
        n = 4000
        x = rng.uniform(0, 10, (n, 1))
        x1 = np.clip(x + rng.normal(0, 2, (n, 1)), 0, 10)
        P = 10 ** rng.uniform(-4, -0.5, (n, 1, 1))
        P1 = 10 ** rng.uniform(-4, -0.5, (n, 1, 1))
        W = np.array([[10 ** rng.uniform(-3, -0.5)]])
        safe = checker.edges_safe(x, P, x1, P1, W)
        s = np.linspace(0, 1, 401)
        L = np.abs(x1 - x)[:, 0]
        c = x[:, 0, None] + s * (x1 - x)[:, 0, None]
        sd = np.sqrt(P[:, 0, 0, None] + s * L[:, None] * W[0, 0])
        c = np.concatenate([c, x1], 1)
        sd = np.concatenate([sd, np.sqrt(P1[:, 0])], 1)
        r = np.sqrt(CHI2_1D)
        lo, hi = c - r * sd, c + r * sd
        bad = (lo < rho).any(1) | (hi > 10 - rho).any(1)
        for o in obstacles:
            bad |= ((lo <= o.max[0] + rho) & (hi >= o.min[0] - rho)).any(1)
        assert not np.any(safe & bad)
        # exact in 1-D: the only disagreements are sampling misses near the boundary
        assert np.mean(safe != ~bad) < 0.01
        assert 0.1 < safe.mean() < 0.9


def test_zero_length_edge_is_the_belief_check():
    checker = CollisionChecker([[0, 10], [0, 10]], [Box([4, 4], [6, 6])])
    rng = np.random.default_rng(2)
    m = rng.uniform(0, 10, (500, 2))
    P = random_spd2(rng, 500, -3, -0.5)
    np.testing.assert_array_equal(checker.edges_safe(m, P, m, P, 1e-3 * np.eye(2)),
                                  checker.beliefs_safe(m, P))


def test_bad_construction():
    with pytest.raises(ValueError, match="bounds"):
        CollisionChecker([[0, 1, 2]])
    with pytest.raises(ValueError, match="1-D"):
        CollisionChecker([[0, 10]], [Circle([1, 1], 1)])
    with pytest.raises(ValueError, match="confidence"):
        CollisionChecker([[0, 10]], confidence=1.5)


def test_the_coarse_wall_box_never_changes_the_exact_wall_check():
    rng = np.random.default_rng(7)
    checker = CollisionChecker(np.array([[0.0, 10.0], [0.0, 10.0]]), [], robot_radius=0.1,
                               confidence=0.9)
    n = 4000
    x = rng.uniform(0.0, 10.0, (n, 2))
    x1 = np.clip(x + rng.normal(scale=1.5, size=(n, 2)), 0.0, 10.0)
    P = random_spd2(rng, n, -4, -0.5)
    grow = rng.uniform(0.0, 0.05, (n, 2))
    fast = checker._walls_sweep_safe(x, x1, P, grow)
    exact = checker._walls_sweep_exact(x, x1, P, grow)
    np.testing.assert_array_equal(fast, exact)
    assert 0.2 < fast.mean() < 0.95  # edges near the walls and away from them both occur


@pytest.mark.parametrize("rho", [0.0, 0.25])
def test_one_edge_on_floats_answers_as_the_batched_check(rho, monkeypatch):
    rng = np.random.default_rng(11)
    checker = CollisionChecker(*make_map(rng), robot_radius=rho, confidence=0.9)
    n = 3000
    x, x1 = random_moves(rng, n, 0.0, 10.0, 2, (0.0, 10.0))
    P, W = random_spd2(rng, n, -4, -1), random_spd2(rng, n, -3.5, -1.5)
    L = np.linalg.norm(x1 - x, axis=1)
    P1 = P + L[:, None, None] * W
    P1[::3] = random_spd2(rng, len(P1[::3]), -4, -1)  # a sense at the end, every third edge
    pieces = []
    original = CollisionChecker._pieces_clear
    monkeypatch.setattr(CollisionChecker, "_pieces_clear",
                        lambda self, *a: pieces.append(original(self, *a)) or pieces[-1])
    one = np.array([checker.edge_safe(x[i], P[i], x1[i], P1[i], W[i]) for i in range(n)])
    cut = np.concatenate(pieces)
    batched = np.concatenate([checker.edges_safe(x[i], P[i], x1[i], P1[i], W[i])[None]
                              for i in range(n)])
    np.testing.assert_array_equal(one, batched)
    assert 0.2 < one.mean() < 0.8
    assert cut.any() and not cut.all()  # sweeps cut into pieces both pass and fail
    # a 1-D checker answers through the batched check
    line = CollisionChecker([[0.0, 10.0]], [Box([4.0], [5.0])])
    assert line.edge_safe(np.array([1.0]), np.eye(1) * 1e-2, np.array([3.0]),
                          np.eye(1) * 1e-2, np.eye(1) * 1e-3)
    assert not line.edge_safe(np.array([1.0]), np.eye(1) * 1e-2, np.array([6.0]),
                              np.eye(1) * 1e-2, np.eye(1) * 1e-3)
