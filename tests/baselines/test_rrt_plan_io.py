"""Plans: totals, JSON round trip, and clear errors on corrupt files."""

import json

import numpy as np
import pytest

from ri_gym.baselines.rrt import Plan, PlanError, load_plan, path_totals, plan_path, save_plan
from ri_gym.information import ri_cost
from ri_gym.maps import load_map


@pytest.fixture(scope="module")
def plan():
    return plan_path(load_map("corridor_1d"), alpha=1.0, nodes=400, seed=3)


def test_plan_records_its_run_and_exact_cost(plan):
    m = load_map("corridor_1d")
    assert plan.seed == 3 and plan.map_name == "corridor_1d"
    assert plan.map_fingerprint == m.fingerprint()
    assert plan.nodes <= 400 and plan.iterations >= 1 and plan.seconds > 0
    edges = plan.edges()
    assert len(edges) == len(plan.waypoints) - 1
    parts = [float(ri_cost(a.mean, b.mean, a.cov, b.cov, m.W, 1.0)) for a, b in edges]
    assert plan.cost == pytest.approx(sum(parts), rel=1e-12)
    assert plan.cost == pytest.approx(plan.distance + plan.bits, rel=1e-12)


def test_save_load_round_trip(plan, tmp_path):
    path = save_plan(plan, tmp_path / "sub" / "plan.json")
    assert [p.name for p in path.parent.iterdir()] == ["plan.json"]  # no temp file left
    data = json.loads(path.read_text())
    for key in ("map", "alpha", "cost", "distance", "bits", "nodes", "seed", "seconds",
                "waypoints"):
        assert key in data
    assert set(data["waypoints"][0]) == {"x", "P"}
    back = load_plan(path)
    assert back == plan
    assert back.cost == plan.cost  # bit-exact floats through JSON
    for a, b in zip(back.waypoints, plan.waypoints, strict=False):
        np.testing.assert_array_equal(a.mean, b.mean)
        np.testing.assert_array_equal(a.cov, b.cov)


def _write(tmp_path, obj, raw=False):
    p = tmp_path / "bad.json"
    p.write_text(obj if raw else json.dumps(obj))
    return p


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d.pop("waypoints"), "missing the field 'waypoints'"),
        (lambda d: d.update(cost="12"), "'cost' has the wrong type"),
        (lambda d: d.update(cost=d["cost"] + 1.0), "does not match its waypoints"),
        (lambda d: d.update(nodes=1.5), "'nodes' has the wrong type"),
        (lambda d: d.update(waypoints=[]), "no waypoints"),
        (lambda d: d["waypoints"][1].update(P=[[-1.0]]), "not positive definite"),
        (lambda d: d["waypoints"][0].update(x=[1.0, 2.0]), "inconsistent"),
        (lambda d: d["waypoints"][0].update(x=[float("nan")]), "NaN or infinite position"),
        (lambda d: d["waypoints"][0].pop("P"), "waypoint 0 is invalid"),
        (lambda d: d.update(format="something-else"), "not a plan file"),
        (lambda d: d.update(alpha=-1.0), "'alpha' must be finite and >= 0"),
    ],
)
def test_corrupt_plans_raise_one_clear_line(plan, tmp_path, mutate, message):
    data = plan.to_dict()
    mutate(data)
    with pytest.raises(PlanError, match=message) as err:
        load_plan(_write(tmp_path, data))
    assert "\n" not in str(err.value)


def test_unreadable_files_raise_plan_error(tmp_path):
    with pytest.raises(PlanError, match="not valid JSON"):
        load_plan(_write(tmp_path, "{not json", raw=True))
    with pytest.raises(PlanError, match="must be a JSON object"):
        load_plan(_write(tmp_path, [1, 2]))
    with pytest.raises(PlanError, match="cannot read plan file"):
        load_plan(tmp_path / "missing.json")
    assert issubclass(PlanError, ValueError)


def test_path_totals_of_a_single_waypoint_is_zero(plan):
    assert path_totals(plan.waypoints[:1], np.eye(1), 1.0) == (0.0, 0.0, 0.0)
    assert isinstance(Plan.from_dict(plan.to_dict()), Plan)
