"""Sensing along a path (the DP), sense-then-extend, the log metric and the paper preset.

Oracles independent of the code under test: brute force over every sensing schedule
of a small case, and a dense chi^2 check of edges (sampled sweep, sampled boundaries).
"""

import itertools
import math

import numpy as np
import pytest

from ri_gym.baselines.rrt import PlannerConfig, RIRRTStar, plan_path, smooth_path
from ri_gym.baselines.rrt.neighbors import BeliefMetric, NeighborIndex
from ri_gym.baselines.rrt.plan import path_totals
from ri_gym.baselines.rrt.sensing import densify, optimal_sensing, sensing_levels, variance_grid
from ri_gym.baselines.rrt.steering import sense_then_extend
from ri_gym.information import info_cost
from ri_gym.maps import load_map, map_from_dict
from ri_gym.shapes import Box, Circle


def _map_2d(obstacles, *, start=(1.0, 5.0), P0=1e-4, goal=((8.5, 4.5), (9.5, 5.5)),
            P_goal=1e-2):
    return map_from_dict({
        "name": "t", "bounds": [[0.0, 10.0], [0.0, 10.0]], "obstacles": obstacles,
        "start": {"x": list(start), "P": [[P0, 0.0], [0.0, P0]]},
        "goal": {"min": list(goal[0]), "max": list(goal[1]),
                 "P_max": [[P_goal, 0.0], [0.0, P_goal]]},
        "W": [[1e-3, 0.0], [0.0, 1e-3]], "confidence": 0.9, "robot_radius": 0.0,
    })


def _slit():
    """Two boxes leaving a 0.2 m gap at y in [4.9, 5.1] across x in [4, 6]."""
    return _map_2d([{"type": "box", "min": [4.0, 0.0], "max": [6.0, 4.9]},
                    {"type": "box", "min": [4.0, 5.1], "max": [6.0, 10.0]}])


def _map_1d():
    return map_from_dict({
        "name": "t1", "bounds": [[0.0, 10.0]],
        "obstacles": [{"type": "box", "min": [3.0], "max": [3.2]}],
        "start": {"x": [4.0], "P": [[0.01]]},
        "goal": {"min": [8.0], "max": [9.0], "P_max": [[0.05]]},
        "W": [[0.2]], "confidence": 0.9, "robot_radius": 0.0,
    })


def dense_edge_safe(m, x, P, x1, P1, samples=200, spacing=0.005):
    """Chi^2 ellipses along the sweep (and the posterior) miss dense boundary points."""
    x, x1 = np.asarray(x, float), np.asarray(x1, float)
    L = np.linalg.norm(x1 - x)
    s = np.linspace(0.0, 1.0, samples)
    centres = np.concatenate([x + s[:, None] * (x1 - x), x1[None]])
    covs = np.concatenate([P + (s * L)[:, None, None] * m.W, np.asarray(P1)[None]])
    half = np.sqrt(m.chi2 * np.diagonal(covs, axis1=1, axis2=2))
    if np.any(centres - half < m.bounds[:, 0]) or np.any(centres + half > m.bounds[:, 1]):
        return False
    if m.dim == 1:
        return not any(np.any((centres[:, 0] + half[:, 0] >= o.min[0]) &
                              (centres[:, 0] - half[:, 0] <= o.max[0])) for o in m.obstacles)
    inv = np.linalg.inv(covs)
    for o in m.obstacles:
        if isinstance(o, Circle):
            th = np.linspace(0, 2 * np.pi, int(2 * np.pi * o.radius / spacing) + 8)
            pts = np.asarray(o.center) + o.radius * np.stack([np.cos(th), np.sin(th)], -1)
        else:
            if isinstance(o, Box):
                lo, hi = np.asarray(o.min), np.asarray(o.max)
                v = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
            else:
                v = np.asarray(o.vertices, float)
            pts = np.concatenate([
                a + np.linspace(0, 1, int(np.linalg.norm(b - a) / spacing) + 2)[:, None]
                * (b - a) for a, b in zip(v, np.roll(v, -1, 0), strict=True)])
        if np.any(o.contains(centres)):
            return False
        reach = half.max(axis=0)  # only boundary points the ellipses could touch
        near = np.all((pts >= centres.min(axis=0) - reach) & (pts <= centres.max(axis=0) + reach),
                      axis=1)
        diff = pts[near][None] - centres[:, None]
        if np.any(np.einsum("kni,kij,knj->kn", diff, inv, diff) < m.chi2):
            return False
    return True


# ------------------------------------------------------------ the sensing DP
def _brute_force(m, xs, P0, levels, P_end):
    """Fewest bits over every schedule: a subset of points, one level at each."""
    n = xs.shape[0]
    seg = np.linalg.norm(np.diff(xs, axis=0), axis=-1)
    best = math.inf
    inner = list(range(1, n - 1))
    for r in range(len(inner) + 1):
        for where in itertools.combinations(inner, r):
            for choice in itertools.product(*[range(len(levels[k - 1])) for k in where]):
                post = dict(zip(where, (levels[k - 1][j] for k, j in zip(where, choice,
                                                                         strict=True)),
                                strict=True))
                post[n - 1] = P_end
                P, bits, ok = np.asarray(P0), 0.0, True
                for i in range(n - 1):
                    prior = P + seg[i] * m.W
                    ok = bool(m.checker.edges_safe(xs[i], P, xs[i + 1], prior, m.W))
                    if not ok:
                        break
                    P = post.get(i + 1, prior)
                    if i + 1 in post:
                        ok = bool(m.checker.beliefs_safe(xs[i + 1], P))
                        if not ok:
                            break
                        bits += float(info_cost(prior, P))
                if ok:
                    best = min(best, bits)
    return best


@pytest.mark.parametrize("case", ["2d", "1d"])
def test_sensing_dp_is_optimal_against_brute_force(case):
    if case == "2d":
        m = _slit()
        xs = np.array([[1.0, 5.0], [3.5, 5.0], [5.0, 5.0], [6.5, 5.0], [8.5, 5.0]])
        grid = np.array([4e-4, 1.5e-3])
    else:
        m = _map_1d()
        xs, _ = densify(np.array([[4.0], [8.0]]), 0.8)
        grid = np.array([0.02, 0.06, 0.15])
    levels = sensing_levels(xs, m.start.cov, m.W, grid)
    assert 5 <= xs.shape[0] <= 6
    plan = optimal_sensing(m.checker, m.W, xs, m.start.cov, levels, m.goal.P_max)
    expected = _brute_force(m, xs, m.start.cov, levels, m.goal.P_max)
    assert math.isfinite(expected) and expected > 0
    assert plan.bits == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert plan.events[-1][0] == xs.shape[0] - 1


def test_sensing_dp_without_a_safe_schedule_returns_inf():
    m = _slit()
    xs, _ = densify(np.array([[1.0, 5.0], [8.5, 5.0]]), 1.0)
    levels = sensing_levels(xs, m.start.cov, m.W, np.array([5e-2]))  # all too loose
    plan = optimal_sensing(m.checker, m.W, xs, m.start.cov, levels, m.goal.P_max)
    assert math.isinf(plan.bits) and plan.events == ()


@pytest.mark.parametrize("name,alpha,seed", [("multi_obstacle", 0.1, 1),
                                             ("multi_obstacle", 0.3, 0), ("corridor_1d", 1.0, 0)])
def test_smoothing_with_the_dp_never_raises_cost_and_stays_safe(name, alpha, seed):
    m = load_map(name)
    raw = plan_path(m, alpha=alpha, nodes=1500, seed=seed, smooth=False)
    without = smooth_path(raw.waypoints, m, alpha, sensing=False)
    out = smooth_path(raw.waypoints, m, alpha)
    cost = path_totals(out, m.W, alpha)[0]
    assert cost <= path_totals(without, m.W, alpha)[0] + 1e-9 <= raw.cost + 2e-9
    assert m.goal.contains(out[-1].mean, out[-1].cov)
    for a, b in zip(out[:-1], out[1:], strict=True):
        assert dense_edge_safe(m, a.mean, a.cov, b.mean, b.cov)


def test_variance_grid_spacing():
    g = variance_grid(1e-4, 1e-2, 16)
    assert g[0] == pytest.approx(1e-4) and g[-1] == pytest.approx(1e-2) and g.size == 33


# -------------------------------------------------------- sense-then-extend
def test_sense_then_extend_never_returns_an_unsafe_edge():
    m = _slit()
    rng = np.random.default_rng(0)
    n = 80
    x0 = np.stack([rng.uniform(3.0, 4.0, n), rng.uniform(4.7, 5.3, n)], -1)
    x1 = x0 + np.stack([rng.uniform(0.1, 0.6, n), rng.uniform(-0.1, 0.1, n)], -1)
    free = m.checker.points_free(x0) & m.checker.points_free(x1)
    x0, x1 = x0[free], x1[free]
    P0 = np.broadcast_to(np.diag([3e-3, 2e-3]), (x0.shape[0], 2, 2)).copy()
    P0 = P0[m.checker.beliefs_safe(x0, P0)]
    x0, x1 = x0[: P0.shape[0]], x1[: P0.shape[0]]
    moves = sense_then_extend(m.checker, m.W, x0, P0, x1, 2.5e-5)
    assert moves.ok.sum() >= 5
    for i in np.flatnonzero(moves.ok):
        assert dense_edge_safe(m, x0[i], P0[i], x0[i], moves.P_sense[i])
        assert dense_edge_safe(m, x0[i], moves.P_sense[i], x1[i], moves.P_moved[i])
        L = np.linalg.norm(x1[i] - x0[i])
        np.testing.assert_allclose(moves.P_moved[i], moves.P_sense[i] + L * m.W)


def test_planner_with_sense_then_extend_keeps_every_tree_edge_safe():
    m = _slit()
    planner = RIRRTStar(m, PlannerConfig(alpha=0.1, max_nodes=800, smooth=False,
                                         sense_extend=True),
                        np.random.default_rng(3))
    try:
        planner.solve()
    except Exception:  # noqa: BLE001 - the tree is what is checked
        pass
    assert planner.sensed_extensions > 0
    view = planner.tree
    for i in np.flatnonzero(view.parents >= 0)[::7]:
        p = view.parents[i]
        assert dense_edge_safe(m, view.positions[p], view.covs[p], view.positions[i],
                               view.covs[i], samples=60, spacing=0.02)


# ---------------------------------------------------------------- log metric
def test_log_metric_index_matches_brute_force():
    rng = np.random.default_rng(1)
    metric = BeliefMetric("log", 0.3)
    xs = rng.uniform(0, 1, (60, 2))
    A = rng.normal(size=(60, 2, 2)) * 0.05
    Ps = A @ np.swapaxes(A, -1, -2) + 1e-4 * np.eye(2)
    index = NeighborIndex(2, embedding=metric.embed)
    index.add_many(xs, Ps)
    q, qP = xs[:5] + 0.01, Ps[:5] * 1.3
    ids, best = index.nearest_many(metric.embed(q, qP))
    dist = metric.distance(q[:, None], qP[:, None], xs[None], Ps[None])
    np.testing.assert_allclose(best, dist.min(axis=1), rtol=1e-9)
    assert np.all(ids == dist.argmin(axis=1))
    mid = metric.interpolate(Ps[:5], Ps[5:10], np.full(5, 0.5))
    assert np.all(np.linalg.eigvalsh(mid) > 0)
    assert metric.distance(xs[0], Ps[0], xs[0], 2 * Ps[0]) == pytest.approx(
        metric.distance(xs[0], Ps[0], xs[0], 0.5 * Ps[0]))


def test_planner_runs_with_the_log_metric():
    m = load_map("multi_obstacle")
    plan = plan_path(m, alpha=0.1, nodes=800, seed=0, metric="log", smooth=False)
    assert m.goal.contains(plan.waypoints[-1].mean, plan.waypoints[-1].cov)


# ------------------------------------------------------------- paper preset
def test_paper_preset_runs_the_plain_loop(monkeypatch):
    m = load_map("multi_obstacle")
    cfg = PlannerConfig.paper(alpha=0.1, max_nodes=400)
    assert (cfg.goal_bias, cfg.batch, cfg.propagate_bias, cfg.informed, cfg.goal_connect,
            cfg.smooth, cfg.sense_extend, cfg.metric) == (0.0, 1, 0.0, False, False, False,
                                                         False, "paper")
    planner = RIRRTStar(m, cfg, np.random.default_rng(0))
    assert planner.sampler.score is None  # no informed rejection sampling
    drawn = []
    refill = planner.sampler._refill

    def spy(threshold=np.inf):
        refill(threshold)
        drawn.append(planner.sampler._goal.copy())
        assert threshold == np.inf

    monkeypatch.setattr(planner.sampler, "_refill", spy)
    sizes = []
    round_ = planner._round
    monkeypatch.setattr(planner, "_round", lambda b: (sizes.append(b), round_(b))[1])
    try:
        planner.solve()
    except Exception:  # noqa: BLE001 - a 400-node paper run may not reach the goal
        pass
    assert drawn and not np.any(np.concatenate(drawn))  # no goal sample ever drawn
    assert set(sizes) == {1}
    assert planner.sensed_extensions == 0 and planner.sampler.skipped == 0
    assert planner.nodes == 400 or planner.iterations == cfg.iteration_budget


def test_preset_by_name():
    assert PlannerConfig.preset("paper", alpha=0.3).alpha == 0.3
    assert PlannerConfig.preset("default") == PlannerConfig()
    with pytest.raises(ValueError, match="preset"):
        PlannerConfig.preset("fast")
    with pytest.raises(ValueError, match="metric"):
        PlannerConfig(metric="cosine")
