"""RI-RRT*: planner invariants, the 1-D optimum, 2-D plan validity, smoothing.

The oracles here are independent of the planner: a dense chi^2 check of each edge
(sampled along the sweep, against densely sampled obstacle boundaries), scalar
validated ``ri_cost`` sums, and the closed-form single-wedge optimum in 1-D.
"""

import math

import numpy as np
import pytest

from ri_gym.baselines.rrt import (
    NoPlanFound,
    PlannerConfig,
    Progress,
    RIRRTStar,
    plan_path,
    smooth_path,
    smooth_plan,
)
from ri_gym.baselines.rrt.routes import geometric_routes, seed_plans
from ri_gym.baselines.rrt.smoothing import sense_polyline
from ri_gym.information import ri_cost
from ri_gym.maps import MapError, load_map, map_from_dict, random_obstacles
from ri_gym.shapes import Box, Circle, Polygon
from ri_gym.types import Belief


def line_map(*, alpha_name: str = "line", P0: float = 0.1, W: float = 0.75,
             P_goal: float = 0.5, start: float = 1.0, goal=(6.0, 7.0), bounds=(-5.0, 15.0),
             obstacles=()):
    """A 1-D map without obstacles (unless given)."""
    return map_from_dict({
        "name": alpha_name, "bounds": [list(bounds)],
        "obstacles": [{"type": "box", "min": [a], "max": [b]} for a, b in obstacles],
        "start": {"x": [start], "P": [[P0]]},
        "goal": {"min": [goal[0]], "max": [goal[1]], "P_max": [[P_goal]]},
        "W": [[W]], "confidence": 0.9, "robot_radius": 0.0,
    })


def box_map(obstacles, *, name="box_map", start=(1.0, 1.0), goal=((8.5, 8.5), (9.5, 9.5)),
            P0=1e-3, P_goal=5e-3, W=1e-3, robot_radius=0.0):
    """A 10 m x 10 m 2-D map with the given obstacle dicts."""
    return map_from_dict({
        "name": name, "bounds": [[0.0, 10.0], [0.0, 10.0]], "obstacles": list(obstacles),
        "start": {"x": list(start), "P": [[P0, 0.0], [0.0, P0]]},
        "goal": {"min": list(goal[0]), "max": list(goal[1]),
                 "P_max": [[P_goal, 0.0], [0.0, P_goal]]},
        "W": [[W, 0.0], [0.0, W]], "confidence": 0.9, "robot_radius": robot_radius,
    })


def wedge_optimum(x0: float, P0: float, W: float, lo: float, hi: float, P_goal: float,
                  alpha: float) -> float:
    """Single-wedge optimum in 1-D: L + alpha/2 log2(max(1, (P0 + L W) / P_goal))."""
    L = max(lo - x0, x0 - hi, 0.0)
    return L + 0.5 * alpha * np.log2(max(1.0, (P0 + L * W) / P_goal))


def _boundary_points(obs, spacing: float) -> np.ndarray:
    """Points densely along an obstacle's boundary (raw shapes, no inflation)."""
    if isinstance(obs, Circle):
        n = max(64, int(2 * np.pi * obs.radius / spacing))
        th = np.linspace(0, 2 * np.pi, n, endpoint=False)
        return np.asarray(obs.center) + obs.radius * np.stack([np.cos(th), np.sin(th)], -1)
    if isinstance(obs, Box):
        lo, hi = np.asarray(obs.min), np.asarray(obs.max)
        v = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    else:
        assert isinstance(obs, Polygon)
        v = np.asarray(obs.vertices, dtype=float)
    pts = []
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=False):
        n = max(2, int(np.linalg.norm(b - a) / spacing) + 1)
        s = np.linspace(0, 1, n)[:, None]
        pts.append(a + s * (b - a))
    return np.concatenate(pts)


def dense_edge_safe(m, x, P, x1, P1, *, samples: int = 200, spacing: float = 0.01) -> bool:
    """Independent check of one move-and-sense edge: dense s, dense obstacle boundaries.

    For each sampled belief of the sweep (and the posterior) the chi^2 ellipse must not
    contain any boundary point, must keep its centre out of every obstacle, and must
    stay inside the walls. Only maps with robot_radius 0 are supported.
    """
    assert m.robot_radius == 0.0
    chi2 = m.chi2
    x, x1 = np.asarray(x, float), np.asarray(x1, float)
    P, P1, W = np.asarray(P, float), np.asarray(P1, float), np.asarray(m.W, float)
    L = np.linalg.norm(x1 - x)
    s = np.linspace(0.0, 1.0, samples)
    centres = np.concatenate([x + s[:, None] * (x1 - x), x1[None]])
    covs = np.concatenate([P + (s * L)[:, None, None] * W, P1[None]])
    lo, hi = m.bounds[:, 0], m.bounds[:, 1]
    half = np.sqrt(chi2 * np.diagonal(covs, axis1=1, axis2=2))
    if np.any(centres - half < lo - 1e-12) or np.any(centres + half > hi + 1e-12):
        return False
    if m.dim == 1:
        for obs in m.obstacles:
            a, b = float(obs.min[0]), float(obs.max[0])
            if np.any((centres[:, 0] + half[:, 0] >= a) & (centres[:, 0] - half[:, 0] <= b)):
                return False
        return True
    inv = np.linalg.inv(covs)
    for obs in m.obstacles:
        if np.any(obs.contains(centres)):
            return False
        pts = _boundary_points(obs, spacing)
        diff = pts[None, :, :] - centres[:, None, :]
        d2 = np.einsum("kni,kij,knj->kn", diff, inv, diff)
        if np.any(d2 < chi2 * (1 - 1e-9)):
            return False
    return True


def path_cost_scalar(waypoints, W, alpha):
    """Sum of scalar, validated ri_cost calls along a path (plain Python sum)."""
    from ri_gym.information import ri_cost

    total = 0.0
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=False):
        total += float(ri_cost(a.mean, b.mean, a.cov, b.cov, W, alpha))
    return total


def random_map(seed: int):
    """A 2-D map not shipped with the project: random boxes, circles and a triangle."""
    rng = np.random.default_rng(seed)
    while True:
        obs = []
        for _ in range(3):
            c, h = rng.uniform(2.5, 7.5, 2), rng.uniform(0.3, 1.0, 2)
            obs.append({"type": "box", "min": (c - h).tolist(), "max": (c + h).tolist()})
        for _ in range(2):
            obs.append({"type": "circle", "center": rng.uniform(2.5, 7.5, 2).tolist(),
                        "radius": float(rng.uniform(0.3, 0.8))})
        c = rng.uniform(3, 7, 2)
        tri = c + rng.uniform(-0.8, 0.8, (3, 2))
        obs.append({"type": "polygon", "vertices": tri.tolist()})
        try:
            return box_map(obs, name=f"random_{seed}")
        except MapError:
            continue


def assert_valid_plan(plan, m, *, dense=True):
    """Start at the start, end in the goal, exact cost, every edge densely safe."""
    wp = plan.waypoints
    np.testing.assert_array_equal(wp[0].mean, m.start.mean)
    np.testing.assert_array_equal(wp[0].cov, m.start.cov)
    assert m.goal.contains(wp[-1].mean, wp[-1].cov)
    assert plan.cost == pytest.approx(path_cost_scalar(wp, m.W, plan.alpha), rel=1e-9,
                                      abs=1e-12)
    for a, b in zip(wp[:-1], wp[1:], strict=False):
        np.testing.assert_allclose(b.cov, b.cov.T, atol=0)
        assert np.all(np.linalg.eigvalsh(b.cov) > 0)
        if dense:
            assert dense_edge_safe(m, a.mean, a.cov, b.mean, b.cov), "edge fails dense check"


# ------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def multi():
    return load_map("multi_obstacle")


@pytest.fixture(scope="module")
def solved(multi):
    planner = RIRRTStar(multi, PlannerConfig(alpha=0.1, max_nodes=1500, smooth=False),
                        np.random.default_rng(1))
    plan = planner.solve()
    return planner, plan


# ------------------------------------------------------------ tree invariants
def _check_tree_costs(planner, m, alpha):
    view = planner.tree
    n = view.positions.shape[0]
    expected = np.full(n, np.nan)
    expected[view.parents < 0] = 0.0
    for _ in range(n):  # fill from the root downwards
        todo = np.flatnonzero(np.isnan(expected) & (view.parents >= 0))
        if todo.size == 0:
            break
        ready = todo[~np.isnan(expected[view.parents[todo]])]
        for i in ready:
            p = view.parents[i]
            expected[i] = expected[p] + float(ri_cost(view.positions[p], view.positions[i],
                                                      view.covs[p], view.covs[i], m.W, alpha))
    assert not np.any(np.isnan(expected))
    np.testing.assert_allclose(view.costs, expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("batch", [1, None])
def test_every_node_cost_is_its_path_sum_after_rewiring(multi, batch):
    planner = RIRRTStar(multi, PlannerConfig(alpha=0.3, max_nodes=500, batch=batch),
                        np.random.default_rng(5))
    planner.solve()
    assert planner.search_tree.size >= 500  # every node added is checked, pruned or not
    _check_tree_costs(planner, multi, 0.3)


def test_pruning_never_removes_the_best_path(multi):
    planner = RIRRTStar(multi, PlannerConfig(alpha=0.1, max_nodes=1500),
                        np.random.default_rng(2))
    original = planner.prune
    calls = []

    def checked_prune():
        best, cost = planner.best_node, planner.best_cost
        path = planner.search_tree.path(best)
        removed = original()
        calls.append(removed)
        assert planner.best_node == best and planner.best_cost == cost
        assert planner.search_tree.alive[path].all()
        return removed

    planner.prune = checked_prune
    plan = planner.solve()
    assert calls and sum(calls) > 0  # pruning did happen
    assert planner.pruned == sum(calls)
    _check_tree_costs(planner, multi, 0.1)
    assert_valid_plan(plan, multi, dense=False)


def test_cost_to_go_bound_is_admissible(solved, multi):
    planner, plan = solved
    wp = plan.waypoints
    rest = 0.0
    for k in range(len(wp) - 1, -1, -1):  # exact remaining cost along the plan
        h = float(planner.cost_to_go_bound(wp[k].mean, wp[k].cov))
        assert h <= rest + 1e-9
        if k:
            rest += float(ri_cost(wp[k - 1].mean, wp[k].mean, wp[k - 1].cov, wp[k].cov,
                                  multi.W, 0.1))
    # random free-space chains ending in the goal region never beat the bound
    rng = np.random.default_rng(0)
    for _ in range(200):
        chain = []
        for _ in range(int(rng.integers(1, 5))):
            A = rng.normal(size=(2, 2)) * 0.05
            chain.append(Belief(rng.uniform(0, 10, 2), A @ A.T + 1e-4 * np.eye(2)))
        g = rng.uniform(multi.goal.min, multi.goal.max)
        S = rng.uniform(0.2, 1.0)
        chain.append(Belief(g, S * multi.goal.P_max))
        cost = path_cost_scalar(chain, multi.W, 0.1)
        assert float(planner.cost_to_go_bound(chain[0].mean, chain[0].cov)) <= cost + 1e-12


def test_same_seed_same_tree_and_plan(multi):
    runs = []
    for seed in (7, 7, 8):
        planner = RIRRTStar(multi, PlannerConfig(alpha=0.1, max_nodes=400, route_seeds=0),
                            np.random.default_rng(seed))
        runs.append((planner.solve(), planner.tree))
    (p1, t1), (p2, t2), (p3, _) = runs
    assert p1.to_dict() | {"seconds": 0} == p2.to_dict() | {"seconds": 0}
    for a, b in zip(t1, t2, strict=False):
        np.testing.assert_array_equal(a, b)
    assert p3.waypoints[1].mean.tolist() != p1.waypoints[1].mean.tolist()


def test_history_and_callback(solved):
    planner, plan = solved
    its, best = planner.history
    assert its.tolist() == list(range(1, plan.iterations + 1))
    finite = np.isfinite(best)
    assert not finite[0] and finite[-1]  # inf before the first solution
    assert np.all(finite[np.argmax(finite):])
    assert np.all(np.diff(best[finite]) <= 0)  # anytime: never worse
    assert best[-1] == pytest.approx(plan.cost, rel=1e-9)
    seen = []
    m = load_map("corridor_1d")
    plan2 = plan_path(m, alpha=1.0, nodes=300, seed=0, callback=seen.append, smooth=False)
    assert all(isinstance(p, Progress) for p in seen) and len(seen) >= 2
    assert [p.iteration for p in seen] == sorted(p.iteration for p in seen)
    assert seen[-1].nodes == plan2.nodes and seen[-1].iteration == plan2.iterations
    assert seen[-1].best_cost == pytest.approx(plan2.cost, rel=1e-9)


# ------------------------------------------------------------------ 1-D optimum
ONE_D_CASES = [  # (alpha, W, P0, P_goal): the paper's, then others
    (1.0, 0.75, 0.1, 0.5),
    (0.3, 0.2, 0.05, 0.1),
    (3.0, 1.5, 0.2, 1.0),
]


@pytest.mark.parametrize("alpha, W, P0, P_goal", ONE_D_CASES)
@pytest.mark.slow
def test_one_d_raw_plan_reaches_the_single_wedge_optimum(alpha, W, P0, P_goal):
    """The raw tree path (no smoothing) converges on these maps."""
    m = line_map(P0=P0, W=W, P_goal=P_goal)
    opt = wedge_optimum(1.0, P0, W, 6.0, 7.0, P_goal, alpha)
    for seed in range(5):
        plan = plan_path(m, alpha=alpha, nodes=10_000, seed=seed, smooth=False)
        assert not plan.smoothed
        assert plan.cost >= opt * (1 - 1e-9)  # nothing beats the optimum
        assert plan.cost <= 1.02 * opt, f"seed {seed}: {plan.cost} vs optimum {opt}"
        assert_valid_plan(plan, m)


ONE_D_GEOMETRIES = [  # (start, goal box, bounds, alpha, W, P0, P_goal): unlike the maps above
    (1.0, (9.0, 10.0), (0.0, 12.0), 0.5, 0.1, 0.01, 0.05),  # long, low noise: raw plans ~3 % off
    (9.0, (1.0, 2.5), (-1.0, 12.0), 2.0, 0.4, 0.05, 0.3),  # moving left
    (2.0, (5.0, 6.0), (0.0, 8.0), 1.0, 0.05, 0.5, 2.0),  # no measurement needed at all
]


@pytest.mark.parametrize("start, goal, bounds, alpha, W, P0, P_goal", ONE_D_GEOMETRIES)
@pytest.mark.slow
def test_one_d_default_plan_reaches_the_optimum_on_other_geometries(start, goal, bounds, alpha,
                                                                    W, P0, P_goal):
    """The plan the planner returns by default (its best smoothed solution), 5 seeds."""
    m = line_map(P0=P0, W=W, P_goal=P_goal, start=start, goal=goal, bounds=bounds)
    opt = wedge_optimum(start, P0, W, goal[0], goal[1], P_goal, alpha)
    for seed in range(5):
        plan = plan_path(m, alpha=alpha, nodes=10_000, seed=seed)
        assert plan.smoothed
        assert plan.cost >= opt * (1 - 1e-9)
        assert plan.cost <= 1.02 * opt, f"seed {seed}: {plan.cost} vs optimum {opt}"
        assert_valid_plan(plan, m)


def test_one_d_without_goal_connection_is_algorithm_1_and_still_close():
    m = line_map()
    opt = wedge_optimum(1.0, 0.1, 0.75, 6.0, 7.0, 0.5, 1.0)
    plan = plan_path(m, alpha=1.0, nodes=3000, seed=0, goal_connect=False, batch=1,
                     propagate_bias=0.0, smooth=False)
    assert opt <= plan.cost <= 1.15 * opt
    assert_valid_plan(plan, m)


def test_one_d_obstacle_blocks_and_no_plan_found():
    m = line_map(obstacles=[(3.0, 3.5)])
    with pytest.raises(NoPlanFound, match="no plan reached the goal region") as err:
        plan_path(m, alpha=1.0, nodes=300, seed=0)
    assert "\n" not in str(err.value) and err.value.nodes == 300
    assert isinstance(err.value, ValueError)


# ----------------------------------------------------------------- 2-D plans
@pytest.mark.parametrize("alpha", [0.0, 0.3])
@pytest.mark.slow
def test_multi_obstacle_plans_are_valid(multi, alpha):
    plan = plan_path(multi, alpha=alpha, nodes=1000, seed=0)
    assert_valid_plan(plan, multi)
    smoothed = smooth_plan(plan, multi)
    assert smoothed.smoothed and smoothed.cost <= plan.cost
    assert_valid_plan(smoothed, multi)


@pytest.mark.parametrize(("source", "seed"), [("test", 11), ("test", 12), ("generator", 3),
                                              ("generator", 4)])
def test_plans_on_unseen_random_maps_are_valid(source, seed):
    """Maps no file ships: this test's own, and ri_gym's generator (feasible by construction)."""
    m = random_map(seed) if source == "test" else random_obstacles(seed)
    plan = plan_path(m, alpha=0.2, nodes=1500, seed=seed)  # NoPlanFound fails the test
    assert plan.smoothed
    assert_valid_plan(plan, m)


def test_wall_across_the_map_raises_no_plan_found():
    m = box_map([{"type": "box", "min": [4.5, 0.0], "max": [5.5, 10.0]}], name="walled")
    with pytest.raises(NoPlanFound, match="'walled'"):
        plan_path(m, alpha=0.1, nodes=400, seed=0)


def test_start_in_goal_gives_a_one_waypoint_plan():
    m = box_map([], start=(9.0, 9.0))
    plan = plan_path(m, alpha=0.1, nodes=100, seed=0)
    assert len(plan.waypoints) == 1 and plan.cost == 0.0


@pytest.mark.slow
def test_shrinking_radius_and_sequential_batches(multi):
    planner = RIRRTStar(multi, PlannerConfig(alpha=0.1, max_nodes=400, shrinking_radius=True,
                                             batch=1), np.random.default_rng(0))
    assert planner.radius(10) > planner.radius(100) > planner.radius(400)
    assert planner.radius(400) == pytest.approx(planner.neighbor_radius)
    assert_valid_plan(planner.solve(), multi)


# ------------------------------------------------------------------ smoothing
def test_smoothing_a_raw_one_d_plan_gives_the_wedge():
    m = line_map()
    plan = plan_path(m, alpha=1.0, nodes=1000, seed=0, goal_connect=False, smooth=False)
    wp = smooth_path(plan.waypoints, m, 1.0)
    assert len(wp) == 2  # one move, one measurement
    smoothed = smooth_plan(plan, m)
    assert smoothed.cost == pytest.approx(wedge_optimum(1.0, 0.1, 0.75, 6, 7, 0.5, 1.0),
                                          rel=1e-6)


def test_smoothing_never_increases_cost_and_keeps_safety():
    m = random_map(3)
    rng = np.random.default_rng(0)
    # a safe zig-zag with a measurement at every corner, built by hand
    wp = [m.start]
    x = m.start.mean.copy()
    for target in ([2.0, 1.2], [2.5, 0.6], [3.0, 1.3], [0.7, 2.5], [0.6, 6.0], [1.5, 9.3],
                   [5.0, 9.4], [8.0, 9.0], [9.0, 9.0]):
        x = np.asarray(target)
        P = np.diag(rng.uniform(5e-4, 3e-3, 2))
        wp.append(Belief(x, P))
    wp[-1] = Belief(np.array([9.0, 9.0]), 0.5 * m.goal.P_max)
    for a, b in zip(wp[:-1], wp[1:], strict=False):
        assert dense_edge_safe(m, a.mean, a.cov, b.mean, b.cov)
    before = path_cost_scalar(wp, m.W, 0.3)
    out = smooth_path(wp, m, 0.3)
    after = path_cost_scalar(out, m.W, 0.3)
    assert after < before
    np.testing.assert_array_equal(out[0].mean, m.start.mean)
    assert m.goal.contains(out[-1].mean, out[-1].cov)
    for a, b in zip(out[:-1], out[1:], strict=False):
        assert dense_edge_safe(m, a.mean, a.cov, b.mean, b.cov)


# ---------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"alpha": -1.0}, "alpha"),
        ({"alpha": math.nan}, "alpha"),
        ({"max_nodes": 0}, "max_nodes"),
        ({"max_iterations": 2.5}, "max_iterations"),
        ({"goal_bias": 1.5}, "goal_bias"),
        ({"step": 0.0}, "step"),
        ({"neighbor_radius": -1.0}, "neighbor_radius"),
        ({"time_limit": math.inf}, "time_limit"),
        ({"cov_range": (1.0, 0.5)}, "cov_range"),
        ({"cov_range": "wide"}, "cov_range"),
        ({"prune": 1}, "prune"),
        ({"batch": 0}, "batch"),
    ],
)
def test_bad_config_raises_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PlannerConfig(**kwargs)


def test_plan_path_rejects_unknown_options(multi):
    with pytest.raises(ValueError, match="invalid planner option"):
        plan_path(multi, nodes=10, colour="red")


def test_time_limit_and_iteration_budget_stop_the_search(multi):
    planner = RIRRTStar(multi, PlannerConfig(max_nodes=10_000, max_iterations=50,
                                             route_seeds=0),
                        np.random.default_rng(0))
    with pytest.raises(NoPlanFound):
        planner.solve()
    assert planner.iterations == 50


def test_a_route_seed_is_returned_when_the_tree_reaches_no_goal(multi):
    planner = RIRRTStar(multi, PlannerConfig(alpha=0.1, max_nodes=10_000, max_iterations=50),
                        np.random.default_rng(0))
    plan = planner.solve()
    assert planner.best_node < 0 and planner.iterations == 50
    assert_valid_plan(plan, multi)
    assert plan.smoothed and plan.nodes == planner.nodes


def test_smoothed_solve_returns_the_best_smoothed_solution(multi):
    """With ``smooth=True`` the plan is no worse than smoothing the raw-best path."""
    planner = RIRRTStar(multi, PlannerConfig(alpha=0.1, max_nodes=1500, smooth=True),
                        rng=np.random.default_rng(4))
    plan = planner.solve()
    assert plan.smoothed
    assert_valid_plan(plan, multi)
    assert plan.cost <= smooth_plan(planner.best_plan(), multi).cost + 1e-9
    assert plan.cost <= planner.best_cost + 1e-9


@pytest.mark.parametrize("bias", [0.0, 1.0])
def test_propagate_bias_extremes_give_valid_trees(multi, bias):
    planner = RIRRTStar(multi, PlannerConfig(alpha=0.1, max_nodes=600, propagate_bias=bias),
                        rng=np.random.default_rng(5))
    try:
        planner.solve()
    except NoPlanFound:
        pass  # a pure no-sense tree may not reach the goal; the tree must still be right
    _check_tree_costs(planner, multi, 0.1)


def test_propagate_bias_is_validated():
    with pytest.raises(ValueError, match="propagate_bias"):
        PlannerConfig(propagate_bias=1.5)


# ------------------------------------------------------------- route seeds
def _barrier_crossing(points: np.ndarray) -> float:
    """Height at which a polyline crosses x = 5 (the multi_obstacle barrier's middle)."""
    for a, b in zip(points[:-1], points[1:], strict=False):
        if (a[0] - 5.0) * (b[0] - 5.0) <= 0 and a[0] != b[0]:
            return float(a[1] + (5.0 - a[0]) / (b[0] - a[0]) * (b[1] - a[1]))
    return float("nan")


def test_routes_pass_each_gap_of_the_barrier_once(multi) -> None:
    routes = geometric_routes(multi, 3)
    ys = sorted(_barrier_crossing(r) for r in routes)
    # wide (below 3.95), narrow (4.94-5.06), medium (5.7-5.9)
    assert ys[0] < 3.95 and 4.94 < ys[1] < 5.06 and 5.7 < ys[2] < 5.9
    for r in routes:
        np.testing.assert_array_equal(r[0], multi.start.mean)
        assert np.all((r[-1] >= multi.goal.min) & (r[-1] <= multi.goal.max))
        assert np.all(multi.checker.points_free(r))


@pytest.mark.parametrize("name", ["multi_obstacle", "diagonal_wall"])
def test_seeded_plans_are_safe_under_the_dense_oracle(name) -> None:
    m = load_map(name)
    plans = seed_plans(m, alpha=0.1, k=3)
    assert len(plans) >= 2
    for plan in plans:
        assert_valid_plan(plan, m)


def test_a_polyline_through_a_wall_has_no_sensing(multi) -> None:
    straight = np.array([multi.start.mean, [7.0, 1.0], [9.0, 5.0]])  # through the barrier
    assert sense_polyline(straight, multi.start.cov, multi) is None


@pytest.mark.slow
def test_the_planner_takes_the_cheapest_of_tree_and_seeds(multi) -> None:
    costs = {}
    for seeds in (0, 3):
        planner = RIRRTStar(multi, PlannerConfig(alpha=0.1, max_nodes=1500, route_seeds=seeds),
                            np.random.default_rng(2))
        plan = planner.solve()
        assert_valid_plan(plan, multi)
        costs[seeds] = plan.cost
    best_seed = min(p.cost for p in seed_plans(multi, 0.1, 3))
    assert costs[3] <= min(costs[0], best_seed) + 1e-9
    # at alpha = 0.1 that is the 20 cm gap, below the hand-built 7.751
    assert costs[3] < 7.751


def test_route_seeds_are_validated_and_off_in_the_paper_preset() -> None:
    with pytest.raises(ValueError, match="route_seeds"):
        PlannerConfig(route_seeds=-1)
    assert PlannerConfig.paper().route_seeds == 0


def test_routes_from_another_start_reuse_the_grid(multi) -> None:
    import dataclasses

    from ri_gym.baselines.rrt import routes

    geometric_routes(multi, 3)
    grids = dict(routes._GRIDS)
    moved = dataclasses.replace(multi, start=Belief(np.array([2.0, 3.0]), multi.start.cov))
    again = geometric_routes(moved, 3)
    assert routes._GRIDS.keys() == grids.keys()
    assert all(np.array_equal(r[0], [2.0, 3.0]) for r in again)


@pytest.mark.parametrize("name,alpha", [("multi_obstacle", 0.1), ("diagonal_wall", 1.0)])
def test_lazy_forward_checks_choose_the_parents_that_checking_every_edge_chooses(name, alpha):
    """Each new node's parent is the cheapest pair whose edge is safe under the checker."""
    m = load_map(name)

    class Checked(RIRRTStar):
        rounds = 0

        def _insert(self, pairs, fwd_safe, active, x_new, P_new, h):
            t = self._tree
            # every forward edge of every active row, checked by the checker itself
            pf = np.flatnonzero(active[pairs.rows])
            full = np.zeros(pairs.ids.size, dtype=bool)
            full[pf] = self.checker.edges_safe(t.x[pairs.ids[pf]], t.P[pairs.ids[pf]],
                                               x_new[pairs.rows[pf]], P_new[pairs.rows[pf]],
                                               self.W)
            assert np.all(fwd_safe <= full)  # what the planner calls safe is safe
            near_on = pairs.near_pair[active]
            assert np.array_equal(fwd_safe[near_on], full[near_on])  # z_near always checked
            expected = {}
            for b in np.flatnonzero(active & full[pairs.near_pair]).tolist():
                sel = np.flatnonzero((pairs.rows == b) & full)
                best = sel[np.argmin(pairs.through[sel])]  # the first of equal costs
                expected[b] = int(pairs.ids[best])
            new_id = super()._insert(pairs, fwd_safe, active, x_new, P_new, h)
            for b, node in enumerate(new_id.tolist()):
                if node >= 0:
                    assert self._tree.parent[node] == expected[b]
                    type(self).rounds += 1
            return new_id

    planner = Checked(m, PlannerConfig(alpha=alpha, max_nodes=1500, smooth=False),
                      np.random.default_rng(3))
    try:
        planner.solve()
    except NoPlanFound:  # diagonal_wall needs more nodes; the parents were checked
        pass
    assert Checked.rounds > 1000
