"""``ri-gym plan`` in-process: output, plan file, figure, and every bad-input path."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ri_gym.baselines.rrt import load_plan
from ri_gym.cli.main import main
from ri_gym.information import ri_cost
from ri_gym.maps import load_map

PNG = b"\x89PNG\r\n\x1a\n"


def _fields(stdout: str) -> dict[str, str]:
    out = {}
    for line in stdout.splitlines():
        parts = line.split(None, 1)
        if len(parts) == 2:
            out[parts[0]] = parts[1].strip()
    return out


def _recomputed_cost(plan, W, alpha):
    """Independent sum of ri_cost over the edges, one edge at a time."""
    return math.fsum(
        float(ri_cost(a.mean, b.mean, a.cov, b.cov, W, alpha))
        for a, b in zip(plan.waypoints[:-1], plan.waypoints[1:], strict=True)
    )


def test_plan_1d_prints_saves_and_draws(tmp_path, capsys):
    out, fig = tmp_path / "plan.json", tmp_path / "tree.png"
    rc = main(["plan", "--scenario", "corridor_1d", "--alpha", "1", "--nodes", "300",
               "--seed", "3", "--out", str(out), "--plot", str(fig)])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    f = _fields(captured.out)
    for key in ("cost", "distance", "bits", "nodes", "iterations", "seconds"):
        assert key in f, f"{key} missing from the output"
    plan = load_plan(out)
    m = load_map("corridor_1d")
    assert plan.map_name == m.name and plan.seed == 3 and plan.alpha == 1.0
    assert int(f["nodes"]) == plan.nodes <= 300
    assert int(f["iterations"]) == plan.iterations >= plan.nodes - 1
    assert float(f["cost"]) == pytest.approx(plan.cost, abs=1e-6)
    assert float(f["distance"]) + float(f["bits"]) == pytest.approx(plan.cost, abs=1e-5)
    assert plan.cost == pytest.approx(_recomputed_cost(plan, m.W, 1.0), rel=1e-12)
    np.testing.assert_array_equal(plan.waypoints[0].mean, m.start.mean)
    last = plan.waypoints[-1]
    assert m.goal.contains(last.mean, last.cov)
    assert fig.read_bytes()[:8] == PNG


def test_plan_2d_map_file_with_smoothing_and_figure(tmp_path, capsys):
    spec = {
        "name": "open_box", "bounds": [[0.0, 4.0], [0.0, 4.0]],
        "obstacles": [{"type": "box", "min": [1.8, 0.0], "max": [2.2, 2.0]}],
        "start": {"x": [0.6, 0.6], "P": [[0.004, 0.0], [0.0, 0.004]]},
        "goal": {"min": [2.8, 0.3], "max": [3.7, 1.2], "P_max": [[0.02, 0.0], [0.0, 0.02]]},
        "W": [[0.001, 0.0], [0.0, 0.001]], "confidence": 0.9, "robot_radius": 0.0,
    }
    map_file = tmp_path / "open_box.json"
    map_file.write_text(json.dumps(spec))
    out, fig = tmp_path / "p.json", tmp_path / "t.png"
    rc = main(["plan", "--map", str(map_file), "--alpha", "0.1", "--nodes", "600", "--smooth",
               "--out", str(out), "--plot", str(fig)])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    plan = load_plan(out)
    assert plan.smoothed and _fields(captured.out)["smoothed"] == "yes"
    m = load_map(map_file)
    assert plan.cost == pytest.approx(_recomputed_cost(plan, m.W, 0.1), rel=1e-12)
    xs = np.array([w.mean for w in plan.waypoints])
    Ps = np.array([w.cov for w in plan.waypoints])
    assert np.all(m.checker.edges_safe(xs[:-1], Ps[:-1], xs[1:], Ps[1:], m.W))
    assert fig.read_bytes()[:8] == PNG


def _one_line_error(capsys, rc_expected, argv, needle):
    rc = main(argv)
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert rc == rc_expected, captured
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in captured.err + captured.out
    assert needle in err.lower()
    return err


def test_unknown_scenario(capsys):
    _one_line_error(capsys, 2, ["plan", "--scenario", "no_such_map", "--nodes", "10"],
                    "unknown scenario")


def test_scenario_and_map_both_or_neither(capsys, tmp_path):
    _one_line_error(capsys, 2, ["plan", "--nodes", "10"], "exactly one")
    _one_line_error(capsys, 2, ["plan", "--scenario", "corridor_1d", "--map",
                                str(tmp_path / "m.json")], "exactly one")


@pytest.mark.parametrize(
    ("content", "needle"),
    [("{not json", "invalid json"),
     (json.dumps({"name": "x", "bounds": [[0, 1]]}), "missing key")],
)
def test_bad_map_file(capsys, tmp_path, content, needle):
    path = tmp_path / "bad.json"
    path.write_text(content)
    err = _one_line_error(capsys, 2, ["plan", "--map", str(path), "--nodes", "10"], needle)
    assert "bad.json" in err


def test_missing_map_file(capsys, tmp_path):
    _one_line_error(capsys, 2, ["plan", "--map", str(tmp_path / "nope.json")], "nope.json")


def test_negative_alpha(capsys):
    _one_line_error(capsys, 2, ["plan", "--scenario", "corridor_1d", "--alpha", "-1",
                                "--nodes", "10"], "alpha")


def test_unreachable_goal_exits_1_with_one_line(capsys, tmp_path):
    # A wall across the 1-D corridor: the map is valid but the goal cannot be reached.
    spec = {
        "name": "walled", "bounds": [[0.0, 10.0]],
        "obstacles": [{"type": "box", "min": [4.0], "max": [5.0]}],
        "start": {"x": [1.0], "P": [[0.05]]},
        "goal": {"min": [8.0], "max": [9.0], "P_max": [[0.5]]},
        "W": [[0.1]], "confidence": 0.9, "robot_radius": 0.0,
    }
    path = tmp_path / "walled.json"
    path.write_text(json.dumps(spec))
    fig = tmp_path / "t.png"
    _one_line_error(capsys, 1, ["plan", "--map", str(path), "--nodes", "100", "--plot",
                                str(fig)], "no plan")
    assert fig.read_bytes()[:8] == PNG  # the tree is still drawn


def test_budget_too_small_exits_1(capsys):
    _one_line_error(capsys, 1, ["plan", "--scenario", "multi_obstacle", "--nodes", "2",
                                "--route-seeds", "0"],
                    "no plan")


def test_plan_preset_paper_runs_algorithm_1_unsmoothed(capsys, monkeypatch):
    import ri_gym.baselines.rrt as rrt

    seen = []
    init = rrt.RIRRTStar.__init__

    def spy(self, map_, config, rng, **kw):
        seen.append(config)
        init(self, map_, config, rng, **kw)

    monkeypatch.setattr(rrt.RIRRTStar, "__init__", spy)
    rc = main(["plan", "--scenario", "corridor_1d", "--alpha", "1", "--nodes", "300",
               "--preset", "paper"])
    assert rc == 0
    assert seen[0] == rrt.PlannerConfig.paper(alpha=1.0, max_nodes=300)
    assert _fields(capsys.readouterr().out)["smoothed"] == "no"
    main(["plan", "--scenario", "corridor_1d", "--alpha", "1", "--nodes", "300",
          "--preset", "paper", "--smooth"])
    assert seen[1].smooth and seen[1].goal_bias == 0.0


def test_route_seeds_flag(capsys):
    # 2 tree vertices reach no goal; the route seeds still give a plan (the 20 cm gap)
    assert main(["plan", "--scenario", "multi_obstacle", "--nodes", "2", "--route-seeds",
                 "0"]) == 1
    assert "no plan found" in capsys.readouterr().err
    assert main(["plan", "--scenario", "multi_obstacle", "--nodes", "2"]) == 0
    assert float(_fields(capsys.readouterr().out)["cost"]) < 7.751
    assert main(["plan", "--scenario", "multi_obstacle", "--route-seeds", "-1"]) == 2
    assert "route_seeds must be an integer >= 0" in capsys.readouterr().err
