"""Maps: schema validation (one error per kind of bad map), built-ins, random maps, goals."""

import copy
import dataclasses
import json
import pickle

import numpy as np
import pytest

from ri_gym.information import ri_cost
from ri_gym.maps import (
    GoalRegion,
    Map,
    MapError,
    load_map,
    map_from_dict,
    random_obstacles,
    random_obstacles_with_path,
    save_map,
    scenario_names,
    scenario_path,
)
from ri_gym.shapes import Box, Circle, Polygon
from ri_gym.types import Belief

BUILTINS = ["corridor_1d", "diagonal_wall", "diagonal_wall_swapped", "multi_obstacle"]


def base_map():
    """A small valid 2-D map with one obstacle of each type."""
    return {
        "name": "t",
        "bounds": [[0.0, 10.0], [0.0, 10.0]],
        "obstacles": [
            {"type": "box", "min": [4.0, 4.0], "max": [6.0, 6.0]},
            {"type": "circle", "center": [8.0, 2.0], "radius": 0.5},
            {"type": "polygon", "vertices": [[1.0, 7.0], [2.0, 7.0], [1.5, 8.0]]},
        ],
        "start": {"x": [1.0, 1.0], "P": [[0.01, 0.0], [0.0, 0.01]]},
        "goal": {"min": [8.0, 8.0], "max": [9.0, 9.0], "P_max": [[0.01, 0.0], [0.0, 0.01]]},
        "W": [[0.001, 0.0], [0.0, 0.001]],
        "confidence": 0.9,
        "robot_radius": 0.0,
    }


def base_map_1d():
    return {
        "name": "t1",
        "bounds": [[0.0, 10.0]],
        "obstacles": [{"type": "box", "min": [1.0], "max": [1.5]}],
        "start": {"x": [3.0], "P": [[0.01]]},
        "goal": {"min": [8.0], "max": [9.0], "P_max": [[0.1]]},
        "W": [[0.1]],
        "confidence": 0.9,
        "robot_radius": 0.0,
    }


def setp(d, path, value):
    """Set d[path...] = value (path: keys / list indices); value None deletes."""
    *head, last = path
    for k in head:
        d = d[k]
    if value is _DELETE:
        del d[last]
    else:
        d[last] = value


_DELETE = object()

# (id, base factory, edits [(path, value)], expected message fragment)
BAD_MAPS = [
    ("missing_key", base_map, [(("W",), _DELETE)], "missing key(s) 'W'"),
    ("unknown_key", base_map, [(("colour",), "red")], "unknown key(s) 'colour'"),
    ("name_type", base_map, [(("name",), 3)], "name must be a non-empty string"),
    ("bounds_3_rows", base_map, [(("bounds",), [[0, 1], [0, 1], [0, 1]])], "bounds must be"),
    ("bounds_inverted", base_map, [(("bounds", 1), [10.0, 0.0])], "bounds is empty or inverted"),
    ("bounds_empty", base_map, [(("bounds", 0), [3.0, 3.0])], "bounds is empty or inverted"),
    ("bounds_string", base_map, [(("bounds", 0, 1), "10")], "must contain only numbers"),
    ("obstacles_not_list", base_map, [(("obstacles",), {})], "obstacles must be a list"),
    ("obstacle_unknown_type", base_map, [(("obstacles", 0, "type"), "triangle")],
     "unknown obstacle type 'triangle'"),
    ("obstacle_missing_key", base_map, [(("obstacles", 0, "max"), _DELETE)],
     "obstacles[0] is missing key(s) 'max'"),
    ("obstacle_extra_key", base_map, [(("obstacles", 1, "height"), 2.0)],
     "obstacles[1] has unknown key(s) 'height'"),
    ("box_inverted", base_map, [(("obstacles", 0, "max"), [3.0, 6.0])],
     "obstacles[0] (box) is empty or inverted"),
    ("box_wrong_dim", base_map, [(("obstacles", 0, "min"), [4.0])],
     "obstacles[0].min must have shape [2]"),
    ("circle_radius_zero", base_map, [(("obstacles", 1, "radius"), 0.0)],
     "obstacles[1].radius must be > 0"),
    ("circle_radius_negative", base_map, [(("obstacles", 1, "radius"), -1.0)],
     "obstacles[1].radius must be > 0"),
    ("polygon_two_vertices", base_map, [(("obstacles", 2, "vertices"), [[1, 7], [2, 7]])],
     "at least 3 vertices"),
    ("polygon_bowtie", base_map,
     [(("obstacles", 2, "vertices"), [[1, 7], [2, 8], [2, 7], [1, 8]])], "self-intersecting"),
    ("polygon_crossing_far_edges", base_map,
     [(("obstacles", 2, "vertices"), [[0, 6], [3, 6], [3, 9], [2, 9], [2, 5], [1, 5], [1, 9],
                                      [0, 9]])], "self-intersecting"),
    ("polygon_zero_area", base_map, [(("obstacles", 2, "vertices"), [[1, 7], [2, 7], [3, 7]])],
     "zero area"),
    ("polygon_repeated_vertex", base_map,
     [(("obstacles", 2, "vertices"), [[1, 7], [2, 7], [2, 7], [1.5, 8]])], "repeats vertex"),
    ("polygon_not_pairs", base_map, [(("obstacles", 2, "vertices"), [1, 7, 2])],
     "list of [x, y] pairs"),
    ("circle_in_1d", base_map_1d,
     [(("obstacles",), [{"type": "circle", "center": [5.0], "radius": 1.0}])], "2-D only"),
    ("polygon_in_1d", base_map_1d,
     [(("obstacles",), [{"type": "polygon", "vertices": [[0, 0], [1, 0], [0, 1]]}])],
     "2-D only"),
    ("start_x_string", base_map, [(("start", "x"), "abc")], "start.x must contain only numbers"),
    ("start_x_bool", base_map, [(("start", "x"), [True, 1.0])], "found a boolean"),
    ("start_x_null", base_map, [(("start", "x"), [None, 1.0])], "found null"),
    ("start_x_nan", base_map, [(("start", "x"), [float("nan"), 1.0])], "NaN or infinite"),
    ("W_inf", base_map, [(("W", 0, 0), float("inf"))], "NaN or infinite"),
    ("start_x_wrong_dim", base_map, [(("start", "x"), [1.0, 1.0, 1.0])],
     "start.x must have shape [2]"),
    ("start_missing_P", base_map, [(("start", "P"), _DELETE)], "start is missing key(s) 'P'"),
    ("start_not_object", base_map, [(("start",), [1, 2])], "start must be a JSON object"),
    ("P_asymmetric", base_map, [(("start", "P"), [[0.01, 0.001], [0.0, 0.01]])],
     "start.P is not symmetric"),
    ("P_not_pd", base_map, [(("start", "P"), [[0.01, 0.02], [0.02, 0.01]])],
     "start.P is not positive definite"),
    ("P_wrong_shape", base_map, [(("start", "P"), [[0.01]])], "start.P must have shape [2, 2]"),
    ("W_not_pd", base_map, [(("W",), [[0.0, 0.0], [0.0, 0.001]])], "W is not positive definite"),
    ("Pmax_not_pd", base_map, [(("goal", "P_max"), [[-1.0, 0.0], [0.0, 1.0]])],
     "goal.P_max is not positive definite"),
    ("goal_inverted", base_map, [(("goal", "min"), [9.5, 8.0])], "goal box is empty or inverted"),
    ("confidence_one", base_map, [(("confidence",), 1.0)], "confidence must be in (0, 1)"),
    ("confidence_zero", base_map, [(("confidence",), 0.0)], "confidence must be in (0, 1)"),
    ("confidence_string", base_map, [(("confidence",), "0.9")], "confidence must be a number"),
    ("robot_radius_negative", base_map, [(("robot_radius",), -0.1)], "robot_radius must be"),
    ("start_outside_bounds", base_map, [(("start", "x"), [-1.0, 1.0])], "outside the bounds"),
    ("goal_outside_bounds", base_map, [(("goal", "max"), [10.5, 9.0])],
     "goal box [8, 8]-[10.5, 9] is outside the bounds"),
    ("start_inside_obstacle", base_map, [(("start", "x"), [5.0, 5.0])],
     "start.x [5, 5] is inside obstacles[0]"),
    ("start_ellipse_touches_obstacle", base_map, [(("start", "x"), [3.9, 5.0])],
     "start chi^2 ellipse"),
    ("start_ellipse_touches_wall", base_map, [(("start", "x"), [0.1, 1.0])],
     "start chi^2 ellipse"),
    ("start_within_robot_radius", base_map,
     [(("robot_radius",), 0.5), (("start", "x"), [3.7, 5.0])], "within robot_radius"),
    ("start_ellipse_1d", base_map_1d, [(("start", "x"), [1.55])], "start chi^2 ellipse"),
    ("start_inside_obstacle_1d", base_map_1d, [(("start", "x"), [1.2])], "inside obstacles[0]"),
    ("goal_inside_obstacles", base_map, [(("goal", "min"), [4.2, 4.2]), (("goal", "max"),
                                                                         [5.8, 5.8])],
     "goal box lies entirely inside obstacles"),
]


@pytest.mark.parametrize("factory,edits,fragment", [b[1:] for b in BAD_MAPS],
                         ids=[b[0] for b in BAD_MAPS])
def test_bad_map_is_rejected_with_one_line(factory, edits, fragment):
    d = factory()
    for path, value in edits:
        setp(d, path, value)
    with pytest.raises(MapError) as info:
        map_from_dict(d)
    msg = str(info.value)
    assert fragment in msg
    assert "\n" not in msg


def test_base_maps_are_valid():
    assert map_from_dict(base_map()).dim == 2
    assert map_from_dict(base_map_1d()).dim == 1


@pytest.mark.parametrize("value", [[1, 2], "x", 3, None])
def test_map_must_be_an_object(value):
    with pytest.raises(MapError, match="map must be a JSON object"):
        map_from_dict(value)


def test_file_errors_name_the_file(tmp_path):
    bad = base_map()
    bad["confidence"] = 2.0
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    with pytest.raises(MapError, match=r"^.*bad\.json: confidence must be in \(0, 1\)"):
        load_map(str(path))


def test_bad_json_names_file_and_line(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{\n  "name": "x",\n  "bounds": [[0, 1],,\n}\n')
    with pytest.raises(MapError) as info:
        load_map(path)
    msg = str(info.value)
    assert "broken.json" in msg and "invalid JSON at line 3" in msg and "\n" not in msg


def test_nan_literal_in_json_is_rejected(tmp_path):
    path = tmp_path / "nan.json"
    path.write_text(json.dumps(base_map()).replace('"confidence": 0.9', '"confidence": NaN'))
    with pytest.raises(MapError, match="NaN or infinite"):
        load_map(path)


def test_unknown_sources(tmp_path):
    with pytest.raises(MapError, match="unknown map 'nope'.*corridor_1d"):
        load_map("nope")
    with pytest.raises(MapError, match="no such map file"):
        load_map(str(tmp_path / "missing.json"))
    with pytest.raises(MapError, match="is a directory"):
        load_map(tmp_path)
    with pytest.raises(MapError, match="cannot load a map from int"):
        load_map(3)
    with pytest.raises(MapError, match="unknown scenario"):
        scenario_path("nope")


# ---------------------------------------------------------------- built-ins
def test_builtin_names():
    assert scenario_names() == BUILTINS


@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_validates_and_round_trips(name, tmp_path):
    m = load_map(name)
    assert m.name == name
    again = map_from_dict(m.to_dict())
    assert again == m and hash(again) == hash(m)
    assert again.to_dict() == m.to_dict()
    assert json.loads(scenario_path(name).read_text()) == m.to_dict()  # files are canonical
    out = save_map(m, tmp_path / "copy.json")
    assert load_map(out) == m
    assert sorted(p.name for p in tmp_path.iterdir()) == ["copy.json"]  # no temp left
    clone = pickle.loads(pickle.dumps(m))
    assert clone == m and "checker" not in clone.__dict__
    assert bool(clone.checker.beliefs_safe(clone.start.mean, clone.start.cov))
    assert load_map(m) is m and load_map(m.to_dict()) == m


def test_diagonal_wall_swapped_is_the_swap():
    fwd, swp = load_map("diagonal_wall"), load_map("diagonal_wall_swapped")
    assert fwd.to_dict()["obstacles"] == swp.to_dict()["obstacles"]
    np.testing.assert_allclose(swp.start.mean, fwd.goal.center, atol=1e-9)
    np.testing.assert_allclose(fwd.start.mean, swp.goal.center, atol=1e-9)


def test_map_identity_and_replace():
    m = map_from_dict(base_map())
    other = map_from_dict({**base_map(), "name": "other"})
    assert m != other and len({m, map_from_dict(base_map()), other}) == 2
    assert m.fingerprint() == map_from_dict(base_map()).fingerprint()
    assert m.chi2 == pytest.approx(4.60517, rel=1e-5)
    with pytest.raises(MapError, match="inside obstacles"):
        dataclasses.replace(m, start=Belief(np.array([5.0, 5.0]), m.start.cov))
    with pytest.raises(ValueError):  # arrays are read-only
        m.bounds[0, 0] = 3.0


def test_map_accepts_shape_objects_directly():
    m = Map("direct", [[0, 4], [0, 4]], (Box([1, 1], [2, 2]), Circle([3, 3], 0.3),
                                         Polygon([[0.2, 3], [1, 3], [0.5, 3.8]])),
            Belief(np.array([0.5, 0.5]), 0.001 * np.eye(2)),
            GoalRegion([3, 0.5], [3.8, 1.5], 0.01 * np.eye(2)), 0.001 * np.eye(2), 0.9, 0.0)
    assert map_from_dict(m.to_dict()) == m


# ----------------------------------------------------------------- goal region
def test_goal_contains():
    g = GoalRegion([0.0, 0.0], [1.0, 2.0], np.diag([1.0, 0.5]))
    np.testing.assert_allclose(g.center, [0.5, 1.0])
    small = np.diag([0.5, 0.25])
    assert g.contains([0.5, 1.0], small)
    assert g.contains([1.0, 2.0], small)  # closed box
    assert not g.contains([1.0 + 1e-9, 1.0], small)
    assert g.contains([0.5, 1.0], np.diag([1.0, 0.5]))  # P == P_max
    assert g.contains([0.5, 1.0], np.diag([1.0, 0.5]) * (1 + 1e-14))  # within the tolerance
    assert not g.contains([0.5, 1.0], np.diag([1.0, 0.5]) * (1 + 1e-6))
    # diagonal entries below P_max's but not dominated in the Loewner order
    # (eigenvalues of P_max - P: a direct 2x2 computation gives a negative one)
    P = np.array([[0.9, 0.3], [0.3, 0.4]])
    D = np.diag([1.0, 0.5]) - P
    tr, det = np.trace(D), np.linalg.det(D)
    assert tr / 2 - np.sqrt(tr**2 / 4 - det) < 0
    assert not g.contains([0.5, 1.0], P)
    batch = g.contains_many([[0.5, 1.0], [0.5, 1.0], [3.0, 1.0]], np.stack([small, P, small]))
    assert batch.tolist() == [True, False, False]


def test_goal_region_validates():
    with pytest.raises(MapError, match="goal box is empty"):
        GoalRegion([0.0], [0.0], [[1.0]])
    with pytest.raises(MapError, match="goal.P_max is not positive definite"):
        GoalRegion([0.0], [1.0], [[0.0]])


# ---------------------------------------------------------------- random maps
def ellipse_points(mean, cov, chi2, n=48):
    """Boundary points of the chi^2 ellipse, and its centre."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    circle = np.stack([np.cos(t), np.sin(t)], axis=1) * np.sqrt(chi2)
    return np.vstack([mean[None], mean + circle @ np.linalg.cholesky(cov).T])


def sampled_free(m, points):
    """Independent oracle: inside the bounds and outside every raw obstacle."""
    lo, hi = m.bounds[:, 0], m.bounds[:, 1]
    ok = np.all((points >= lo) & (points <= hi), axis=-1)
    for obs in m.obstacles:
        ok &= ~obs.contains(points)
    return bool(np.all(ok))


@pytest.mark.slow
def test_random_obstacles_many_seeds():
    kinds = set()
    for seed in range(300):
        m, plan = random_obstacles_with_path(seed)
        assert len(m.obstacles) == 6 and m.dim == 2
        kinds |= {type(o).__name__ for o in m.obstacles}
        assert map_from_dict(m.to_dict()) == m
        assert np.linalg.norm(m.goal.center - m.start.mean) >= 6.0  # far apart
        assert sampled_free(m, ellipse_points(m.start.mean, m.start.cov, m.chi2))
        assert sampled_free(m, m.goal.center[None])
        assert m.goal.contains(plan[-1].mean, plan[-1].cov)
        # the witness plan, sampled densely along each edge's growing ellipse sweep
        pts = []
        for a, b in zip(plan[:-1], plan[1:], strict=True):
            length = np.linalg.norm(b.mean - a.mean)
            for s in np.linspace(0.0, 1.0, 25):
                x = a.mean + s * (b.mean - a.mean)
                pts.append(ellipse_points(x, a.cov + s * length * m.W, m.chi2))
        pts.append(ellipse_points(plan[-1].mean, plan[-1].cov, m.chi2))
        assert sampled_free(m, np.concatenate(pts))
    assert kinds == {"Box", "Circle", "Polygon"}


def test_random_obstacles_is_seeded():
    assert random_obstacles(7) == random_obstacles(7)
    assert random_obstacles(7) != random_obstacles(8)
    m = random_obstacles(5, n_obstacles=12, size=(20.0, 10.0), robot_radius=0.1)
    assert len(m.obstacles) == 12 and m.bounds.tolist() == [[0, 20], [0, 10]]
    assert random_obstacles(1, n_obstacles=0).obstacles == ()


@pytest.mark.parametrize(
    "kwargs,fragment",
    [({"n_obstacles": -1}, "n_obstacles"), ({"size": (0.0, 5.0)}, "size"),
     ({"size": (2.0, 2.0)}, "too small"), ({"W": 0.0}, "W must be")],
)
def test_random_obstacles_bad_arguments(kwargs, fragment):
    with pytest.raises(MapError, match=fragment):
        random_obstacles(0, **kwargs)


def test_random_obstacles_gives_up_on_a_blocked_map(monkeypatch):
    import ri_gym.maps.generator as rm

    # every draw is a wall across the middle of the map, so every draw blocks the witness
    wall = Box([4.8, -1.0], [5.2, 11.0])
    monkeypatch.setattr(rm, "_draw_obstacle", lambda rng, size, factor: wall)
    with pytest.raises(MapError, match="could not place obstacle 0 .* 500 draws"):
        random_obstacles(0, n_obstacles=1)


# ------------------------------------------- the scenarios show the paper's effects
# Hand-built move-and-sense plans: the yardsticks of the README's maps section.
def dense(points, step=0.25):
    pts = [np.asarray(points[0], float)]
    for a, b in zip(points[:-1], points[1:], strict=True):
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        pts += [a + (b - a) * k / n for k in range(1, n + 1)]
    return np.array(pts)


def lazy_sensing_plan(m, waypoints, frame, normal_var):
    """Follow the polyline; when the next 0.25 m edge is unsafe, sense the variance across
    the route (frame row 1) down to ``normal_var``; in the goal, sense down to P_max."""
    xs = dense(waypoints)
    P = m.start.cov.copy()
    Ps = [P]
    for k in range(len(xs) - 1):
        L = np.linalg.norm(xs[k + 1] - xs[k])
        if not m.checker.edges_safe(xs[k], P, xs[k + 1], P + L * m.W, m.W):
            Pf = frame @ P @ frame.T
            Pf[1, 1] = min(Pf[1, 1], normal_var)
            P = Ps[-1] = frame.T @ Pf @ frame
        P = P + L * m.W
        Ps.append(P)
    Pf, Gf = frame @ P @ frame.T, frame @ m.goal.P_max @ frame.T
    Ps[-1] = frame.T @ np.diag(np.minimum(np.diag(Pf), np.diag(Gf))) @ frame
    return xs, np.array(Ps)


def plan_terms(m, xs, Ps):
    """(metres, bits) of a plan, through the library's cost; asserts the plan is feasible."""
    assert np.all(m.checker.edges_safe(xs[:-1], Ps[:-1], xs[1:], Ps[1:], m.W))
    assert m.goal.contains(xs[-1], Ps[-1])
    metres = float(ri_cost(xs[:-1], xs[1:], Ps[:-1], Ps[1:], m.W, 0.0).sum())
    with_bits = float(ri_cost(xs[:-1], xs[1:], Ps[:-1], Ps[1:], m.W, 1.0).sum())
    return metres, with_bits - metres


def test_corridor_1d_single_wedge():
    m = load_map("corridor_1d")
    wedge = (np.array([[1.0], [6.0]]), np.array([[[0.1]], [[0.5]]]))
    metres, bits = plan_terms(m, *wedge)
    assert metres == pytest.approx(5.0)
    assert bits == pytest.approx(0.5 * np.log2((0.1 + 5 * 0.75) / 0.5))  # 1.472 bits
    two = (np.array([[1.0], [3.5], [6.0]]), np.array([[[0.1]], [[0.5]], [[0.5]]]))
    assert plan_terms(m, *two)[1] > bits + 0.6  # an extra measurement costs (paper, app. III)
    far = (np.array([[1.0], [7.0]]), np.array([[[0.1]], [[0.5]]]))
    assert not m.checker.edges_safe(far[0][0], far[1][0], far[0][1], far[1][1], m.W)


@pytest.mark.parametrize("name", ["diagonal_wall", "diagonal_wall_swapped"])
def test_diagonal_wall_prefers_leaving_the_funnel(name):
    m = load_map(name)
    eu, ev = np.array([1.0, 1.0]) / np.sqrt(2), np.array([-1.0, 1.0]) / np.sqrt(2)
    frame = np.stack([eu, ev])
    c = np.array([5.0, 5.0])

    def pt(u, v):
        return c + u * eu + v * ev

    routes = {"A": [pt(-4.5, 0), pt(-3, 0.7), pt(3, 0.7), pt(4.5, 0)],
              "B": [pt(-4.5, 0), pt(-3, -0.7), pt(3, -0.7), pt(4.5, 0)]}
    swapped = name.endswith("swapped")
    terms = {}
    for route, pts in routes.items():
        pts = pts[::-1] if swapped else pts
        funnel_ahead = (route == "A") != swapped
        terms[route] = plan_terms(m, *lazy_sensing_plan(m, pts, frame, 1.21e-3 if funnel_ahead
                                                          else 2e-4))
    assert terms["A"][0] == pytest.approx(terms["B"][0])  # equal length
    cheap, dear = ("A", "B") if swapped else ("B", "A")
    assert terms[cheap][1] == pytest.approx(0.649, abs=0.01)
    assert terms[dear][1] == pytest.approx(2.003, abs=0.02)


def test_multi_obstacle_alpha_picks_narrow_medium_wide():
    m = load_map("multi_obstacle")
    # (polyline through the gap, the across-variance sensed down to when the next edge is unsafe)
    routes = {
        "narrow": ([(1.0, 5.0), (8.55, 5.0)], 4.78e-4),  # the 12 cm slit, straight
        "medium": ([(1.0, 5.0), (4.5, 5.8), (5.5, 5.8), (8.55, 5.45)], 1.66e-3),  # 20 cm gap
        "wide": ([(1.0, 5.0), (4.5, 3.78), (5.5, 3.78), (8.55, 4.55)], 1e-3),  # 1.5 m gap
    }
    terms = {name: plan_terms(m, *lazy_sensing_plan(m, pts, np.eye(2), var))
             for name, (pts, var) in routes.items()}
    expected = {"narrow": (7.550, 2.87), "medium": (7.660, 0.90), "wide": (7.852, 0.0)}
    for name, (metres, bits) in expected.items():
        assert terms[name][0] == pytest.approx(metres, abs=2e-3)
        assert terms[name][1] == pytest.approx(bits, abs=0.02)
    for alpha, winner in ((0.0, "narrow"), (0.1, "medium"), (0.3, "wide")):
        cost = {k: metres + alpha * bits for k, (metres, bits) in terms.items()}
        assert min(cost, key=cost.get) == winner
        runner_up = sorted(cost.values())[1]
        assert runner_up - cost[winner] > 0.07  # a margin of at least 7 cm


def test_loader_does_not_mutate_its_input():
    d = base_map()
    snapshot = copy.deepcopy(d)
    map_from_dict(d)
    assert d == snapshot


def test_atomic_writes_create_folders_and_readable_files(tmp_path):
    import os
    import stat

    from ri_gym.fileio import atomic_write_text
    from ri_gym.maps import save_map
    from ri_gym.plotting import plot_map

    m = load_map("multi_obstacle")
    out = save_map(m, tmp_path / "new" / "deeper" / "m.json")
    assert load_map(out) == m
    png = plot_map(m, tmp_path / "figs" / "m.png")
    assert png.stat().st_size > 0
    mask = os.umask(0)
    os.umask(mask)
    for path in (out, png, atomic_write_text(tmp_path / "t.txt", "x")):
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask
    assert sorted(p.name for p in tmp_path.rglob(".*")) == []  # no temporary left behind
