"""The reproduction: corridor classifier, analytic optimum, and a tiny end-to-end run."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ri_gym.maps import load_map
from ri_gym.reproduction.reproduce import (
    Budget,
    ReproduceConfig,
    RunTask,
    _monotone,
    corridor_blocker,
    corridor_probe,
    corridor_side,
    funnel_labels,
    parse_experiments,
    reproduce,
    results_markdown,
    run_task,
    single_wedge_optimum,
    wall_center,
    with_obstacle,
    write_json_atomic,
)

# ----------------------------------------------------------- corridor classifier


def _detour(start, corner, goal, n=20):
    """A polyline start -> corner -> goal with n points per leg."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    a = np.asarray(start) + s * (np.asarray(corner) - np.asarray(start))
    b = np.asarray(corner) + s * (np.asarray(goal) - np.asarray(corner))
    return np.concatenate([a, b[1:]])


def test_corridor_side_tells_the_two_sides_apart():
    c = (5.0, 5.0)
    below = _detour((0, 0), (10, 0), (10, 10))  # right of the centre, going up: ccw
    above = _detour((0, 0), (0, 10), (10, 10))
    assert corridor_side(below, c) == 1
    assert corridor_side(above, c) == -1


def test_corridor_side_flips_with_direction_and_not_with_resampling():
    c = (5.0, 5.0)
    path = _detour((1, 2), (9, 1), (8, 9), n=5)
    dense = _detour((1, 2), (9, 1), (8, 9), n=200)
    assert corridor_side(path, c) == corridor_side(dense, c)
    assert corridor_side(path[::-1], c) == -corridor_side(path, c)


def test_corridor_side_off_the_chord_and_wiggly():
    # The centre is off the start-goal line; the paths wiggle but stay on one side.
    rng = np.random.default_rng(0)
    c = np.array([4.0, 6.0])
    base = _detour((0, 0), (2, 9), (10, 10), n=40)
    wiggly = base + rng.normal(0.0, 0.2, base.shape) * np.array([[1.0, 0.0]])
    wiggly[0], wiggly[-1] = base[0], base[-1]
    other = _detour((0, 0), (9, 2), (10, 10), n=40)
    assert corridor_side(wiggly, c) == corridor_side(base, c)
    assert corridor_side(other, c) == -corridor_side(base, c)


def test_corridor_side_rejects_bad_shapes():
    with pytest.raises(ValueError, match="shape"):
        corridor_side(np.zeros((1, 2)), (0, 0))
    assert corridor_side(np.array([[0.0, 0.0], [1.0, 1.0]]), (0.0, 0.0)) == 0


def test_wall_center_is_inside_the_wall_of_the_shipped_map():
    m = load_map("diagonal_wall")
    c = wall_center(m)
    assert any(bool(o.contains(c)) for o in m.obstacles)


def _funnel_map():
    """A vertical wall x in [4, 6]; right corridor narrow at the bottom, left uniform."""
    return load_map({
        "name": "funnel", "bounds": [[0.0, 10.0], [0.0, 10.0]],
        "obstacles": [
            {"type": "box", "min": [4.8, 2.0], "max": [5.2, 8.0]},
            {"type": "polygon", "vertices": [[5.5, 2.0], [10.0, 2.0], [10.0, 8.0], [6.5, 8.0]]},
            {"type": "box", "min": [0.0, 2.0], "max": [3.8, 8.0]},
        ],
        "start": {"x": [5.0, 1.0], "P": [[0.001, 0.0], [0.0, 0.001]]},
        "goal": {"min": [4.5, 8.5], "max": [5.5, 9.5], "P_max": [[0.01, 0.0], [0.0, 0.01]]},
        "W": [[0.001, 0.0], [0.0, 0.001]], "confidence": 0.9, "robot_radius": 0.0,
    })


def test_corridor_probe_blocker_and_funnel_labels_on_a_synthetic_map():
    m = _funnel_map()
    c = wall_center(m)
    np.testing.assert_allclose(c, [5.0, 5.0])
    # travelling up (+y), the right (ccw) side is +x: gap 5.2 -> polygon edge
    mid, width = corridor_probe(m, c, 1, along=0.5)
    assert mid[0] > 5.2 and width == pytest.approx(0.3 + 0.5, abs=0.01)
    _, w_left = corridor_probe(m, c, -1)
    assert w_left == pytest.approx(1.0, abs=0.01)
    labels = funnel_labels(m, c)
    assert labels[1] == "B"  # the right corridor widens toward the goal
    blocked = with_obstacle(m, corridor_blocker(m, c, 1), "x")
    assert len(blocked.obstacles) == len(m.obstacles) + 1
    assert not blocked.checker.points_free(mid[None, :])[0]
    assert corridor_probe(blocked, c, -1)[1] == pytest.approx(w_left, abs=0.01)


# ------------------------------------------------------------- analytic optimum


def _map_1d(x0, P0, gmin, gmax, pg, w):
    return load_map({
        "name": "wedge", "bounds": [[0.0, 20.0]], "obstacles": [],
        "start": {"x": [x0], "P": [[P0]]},
        "goal": {"min": [gmin], "max": [gmax], "P_max": [[pg]]},
        "W": [[w]], "confidence": 0.9, "robot_radius": 0.0,
    })


@pytest.mark.parametrize(
    ("x0", "P0", "gmin", "gmax", "pg", "w", "alpha"),
    [(1.0, 0.1, 8.0, 9.0, 0.5, 0.75, 1.0),
     (15.0, 0.2, 3.0, 5.0, 1.0, 0.3, 2.5),     # goal to the left
     (2.0, 0.1, 4.0, 6.0, 5.0, 0.1, 1.0)],     # P_goal loose: no bits at all
)
def test_single_wedge_optimum_matches_the_closed_form(x0, P0, gmin, gmax, pg, w, alpha):
    L = gmin - x0 if x0 < gmin else x0 - gmax
    expected = L + alpha / 2.0 * math.log2(max(1.0, (P0 + L * w) / pg))
    assert single_wedge_optimum(_map_1d(x0, P0, gmin, gmax, pg, w), alpha) == \
        pytest.approx(expected, rel=1e-12)


def test_single_wedge_optimum_is_for_1d_maps():
    with pytest.raises(ValueError, match="1-D"):
        single_wedge_optimum(load_map("multi_obstacle"), 1.0)


# --------------------------------------------------------------- small helpers


def test_monotone_check():
    def row(a, d, b):
        return {"alpha": a, "distance": {"mean": d}, "bits": {"mean": b}}

    good = [row(0.0, 10.0, 99.0), row(0.1, 11.0, 8.0), row(0.3, 12.0, 5.0)]
    assert _monotone(good, "")["both"]
    bad_d = [row(0.0, 10.0, 9.0), row(0.1, 9.0, 8.0), row(0.3, 12.0, 5.0)]
    assert not _monotone(bad_d, "")["distance_nondecreasing"]
    bad_b = [row(0.0, 10.0, 1.0), row(0.1, 11.0, 5.0), row(0.3, 12.0, 8.0)]
    out = _monotone(bad_b, "")
    assert out["distance_nondecreasing"] and not out["bits_nonincreasing"]


def test_parse_experiments():
    assert parse_experiments("multi, 1d") == ("1d", "multi")
    with pytest.raises(ValueError, match="unknown experiment"):
        parse_experiments("1d,walls")
    with pytest.raises(ValueError):
        parse_experiments(" , ")


def test_write_json_atomic_refuses_nan_and_leaves_no_file(tmp_path):
    path = tmp_path / "r.json"
    with pytest.raises(ValueError):
        write_json_atomic(path, {"x": float("nan")})
    assert not path.exists() and list(tmp_path.iterdir()) == []
    write_json_atomic(path, {"x": 1})
    assert json.loads(path.read_text()) == {"x": 1}


# ------------------------------------------------------------------ end to end

TINY = Budget(runs_1d=2, nodes_1d=250, seeds_wall=1, nodes_wall=300, seeds_multi=1,
              nodes_multi=300)


@pytest.mark.slow
def test_reproduce_tiny_writes_results_and_figures(tmp_path):
    out = tmp_path / "repro"
    results = reproduce(ReproduceConfig(out=out, budget=TINY, quick=True))
    data = json.loads((out / "results.json").read_text())
    assert data["experiments"] == ["1d", "wall", "multi"]
    assert data["1d"]["runs"] == 2 and data["1d"]["nodes"] == 250
    # the optimum in results.json is the closed form on the shipped map
    m = load_map("corridor_1d")
    x0, P0 = float(m.start.mean[0]), float(m.start.cov[0, 0])
    L = max(float(m.goal.min[0]) - x0, x0 - float(m.goal.max[0]), 0.0)
    opt = L + 0.5 * math.log2(max(1.0, (P0 + L * float(m.W[0, 0])) / float(m.goal.P_max[0, 0])))
    assert data["1d"]["optimum"] == pytest.approx(opt, rel=1e-12)
    if data["1d"]["found"]:
        assert data["1d"]["gap_worst"] >= data["1d"]["gap_mean"] >= -1e-9
    assert {r["alpha"] for r in data["multi"]["rows"]} == {0.0, 0.1, 0.3}
    wall = data["wall"]
    assert wall["labels"]["forward"] == {"ccw": "B", "cw": "A"}
    assert wall["labels"]["swapped"] == {"ccw": "A", "cw": "B"}
    for direction in ("forward", "swapped"):
        d = wall[direction]
        assert d["planned"]["ccw"] + d["planned"]["cw"] <= d["planned"]["found"] <= 1
        assert d["forced"]["ccw_cheaper"] <= d["forced"]["pairs"] <= 1
    for name in data["figures"]:
        png = (out / name).read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 1000
    assert set(data["figures"]) == {"fig_1d.png", "fig_wall.png", "fig_multi.png"}
    md = (out / "results.md").read_text()
    assert md == results_markdown(results)
    assert "## 1-D" in md and "## Diagonal wall" in md and "## Multiple obstacles" in md
    assert not list(out.glob(".*"))  # no temporary files left
    # the paper preset (Algorithm 1 alone) is reported next to the default
    assert data["presets"] == ["default", "paper"]
    assert data["1d"]["paper"]["runs"] == 2
    assert [r["alpha"] for r in data["multi"]["paper_rows"]] == [0.0, 0.1, 0.3]
    assert all(wall[d]["paper"]["runs"] == 1 for d in ("forward", "swapped"))
    assert "| paper |" in md and "project's choice" in md


@pytest.mark.slow
def test_no_smooth_reaches_the_wall_experiment(monkeypatch, tmp_path):
    import ri_gym.reproduction.reproduce as rp

    seen = []
    run = rp.run_task
    monkeypatch.setattr(rp, "run_task", lambda task: (seen.append(task), run(task))[1])
    cfg = ReproduceConfig(out=tmp_path, budget=TINY, experiments=("wall",), smooth=False,
                          presets=("default",))
    data = reproduce(cfg)
    assert seen and not any(t.smooth for t in seen)
    assert data["wall"]["smooth"] is False and "raw cost via ccw" in results_markdown(data)


def test_reproduce_cli_subset(tmp_path, capsys):
    from ri_gym.cli.main import main

    out = tmp_path / "r"
    rc = main(["reproduce", "--quick", "--experiments", "1d", "--seeds", "1", "--nodes", "200",
               "--out", str(out)])
    assert rc == 0
    data = json.loads((out / "results.json").read_text())
    assert data["experiments"] == ["1d"] and "wall" not in data
    assert data["budget"]["runs_1d"] == 1 and data["budget"]["nodes_1d"] == 200
    assert (out / "fig_1d.png").exists()
    assert "## 1-D" in capsys.readouterr().out


def test_reproduce_cli_bad_experiment(tmp_path, capsys):
    from ri_gym.cli.main import main

    rc = main(["reproduce", "--experiments", "2d", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and "unknown experiment" in err
    assert "Traceback" not in err


# ------------------------------------------------------------ retried runs
def _flaky_planner(monkeypatch, failures):
    """Make the first ``failures`` planner runs raise NoPlanFound; record every rng."""
    import ri_gym.reproduction.reproduce as rp

    seen = []

    class Flaky(rp.RIRRTStar):
        def __init__(self, map_, config, rng):
            seen.append(rng.bit_generator.state["state"]["state"])
            super().__init__(map_, config, rng)

        def solve(self, callback=None):
            if len(seen) <= failures:
                raise rp.NoPlanFound("no plan (test)")
            return super().solve(callback)

    monkeypatch.setattr(rp, "RIRRTStar", Flaky)
    return rp, seen


def test_run_task_retries_with_a_fresh_seed(monkeypatch):
    rp, seen = _flaky_planner(monkeypatch, failures=2)
    task = rp.RunTask(load_map("corridor_1d"), 1.0, 300, 7, True, attempts=4)
    result = rp.run_task(task)
    assert result.found and result.extra["attempts"] == 3
    assert len(seen) == 3 and len(set(seen)) == 3  # three different generators
    assert seen[0] == np.random.default_rng(7).bit_generator.state["state"]["state"]
    assert result.smoothed_cost <= result.cost + 1e-9


def test_run_task_gives_up_after_its_attempts(monkeypatch):
    rp, seen = _flaky_planner(monkeypatch, failures=10)
    result = rp.run_task(rp.RunTask(load_map("corridor_1d"), 1.0, 300, 0, True, attempts=3))
    assert not result.found and result.extra["attempts"] == 3 and len(seen) == 3
    once = rp.run_task(rp.RunTask(load_map("corridor_1d"), 1.0, 300, 0, True))
    assert not once.found and once.extra["attempts"] == 1 and len(seen) == 4


def test_a_run_whose_tree_reaches_no_goal_returns_the_route_seed() -> None:
    m = load_map("multi_obstacle")
    r = run_task(RunTask(m, 0.1, 5, seed=0, smooth=True))
    assert r.found and not r.extra["tree_found"]
    assert r.plan is None and not math.isfinite(r.cost)
    assert r.smoothed_plan is not None and r.smoothed_cost < 7.751
    paper = run_task(RunTask(m, 0.1, 5, seed=0, smooth=True, preset="paper"))
    assert not paper.found  # Algorithm 1 has no route seeds
