"""``ri-gym benchmark --suite``: per-map rows, RI-RRT*'s best variant, the summary, errors."""

from __future__ import annotations

import csv
import json
import math

import pytest

import ri_gym  # noqa: F401
from ri_gym.cli import main as cli
from ri_gym.policy_bench import suite as suite_mod
from ri_gym.policy_bench.harness import CellResult, env_kwargs_for
from ri_gym.policy_bench.specs import PolicySpec
from ri_gym.policy_bench.suite import (
    SUITE_COLUMNS,
    SuiteConfig,
    plan_suite,
    suite_generalist,
)

MAPS = ["hall", "u_turn"]


def run_cli(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# ------------------------------------------------------------ fast: the logic
def test_the_default_learned_policy_prefers_random_tasks(tmp_path) -> None:
    assert suite_generalist(tmp_path) is None
    (tmp_path / "RandomObstacles").mkdir()
    (tmp_path / "RandomObstacles" / "ppo.zip").write_bytes(b"")
    assert suite_generalist(tmp_path) == tmp_path / "RandomObstacles" / "ppo.zip"
    (tmp_path / "RandomTasks").mkdir()
    (tmp_path / "RandomTasks" / "ppo.zip").write_bytes(b"")
    assert suite_generalist(tmp_path) == tmp_path / "RandomTasks" / "ppo.zip"


def test_a_suite_map_replaces_a_cards_random_map_and_keeps_its_settings() -> None:
    card = PolicySpec("m.zip", "m", "model", {"random_map": {"pool": None},
                                              "n_headings": 16, "goal_confidence": 0.9})
    kw = env_kwargs_for(card, 0.1, {"map": "heldout/hall"})
    assert kw == {"map": "heldout/hall", "n_headings": 16, "goal_confidence": 0.9,
                  "alpha": 0.1}
    assert env_kwargs_for(card, None, {})["random_map"] == {"pool": None}  # no map: kept


@pytest.mark.parametrize("paper,confident,chosen", [
    ((0.3, 0.3), (0.9, 0.8), "rrt@confident"),   # arrives more
    ((0.9, 0.5), (0.9, 0.8), "rrt@confident"),   # tie on arrival: the higher SPC
    ((0.9, 0.8), (0.9, 0.8), "rrt@paper"),       # full tie: the paper's
    ((0.95, 0.9), (0.9, 0.9), "rrt@paper"),
])
def test_the_best_variant_arrives_more(paper, confident, chosen) -> None:
    rows = {"rrt@paper": {"arrival_rate": paper[0], "spc_mean": paper[1]},
            "rrt@confident": {"arrival_rate": confident[0], "spc_mean": confident[1]}}
    assert suite_mod._best_variant(rows, ["rrt@paper", "rrt@confident"]) == chosen


def test_the_generalist_runs_with_its_cards_settings_on_every_map() -> None:
    planner, others, learned = suite_mod._policies(SuiteConfig())
    assert planner.name == "rrt" and learned is not None
    model = others[0]
    assert model.name in ("RandomObstacles/ppo", "RandomTasks/ppo")
    assert model.env_kwargs["n_headings"] == 16  # the card's, not the env's default
    assert [s.name for s in others[1:]] == list(suite_mod.SUITE_POLICIES)
    kwargs = env_kwargs_for(model, 0.1, {"map": "heldout/hall"})
    assert kwargs["map"] == "heldout/hall" and "random_map" not in kwargs
    plan = plan_suite(SuiteConfig(maps=("hall",), policies=("never",), episodes=3))
    assert [s.name for s in plan.specs] == ["rrt@paper", "rrt@confident", "never"]
    assert plan.variants[1].env_kwargs["goal_confidence"] == 0.9
    assert "goal_confidence" not in plan.variants[0].env_kwargs
    assert {c.group for c in plan.cells} == {"heldout/hall"}
    assert all(dict(c.env_kwargs)["map"] == "heldout/hall" and c.seeds == (0, 1, 2)
               for c in plan.cells)  # one cell per map and policy: each plan made once
    assert plan.described["heldout/hall"]["time_limit"] == 400


def _fake_records(cell) -> list[dict]:
    """Deterministic episodes: on hall the confident goal arrives more, on u_turn the paper's."""
    name, m = cell.spec.name, cell.group
    arrive = {("rrt@paper", "heldout/hall"): 0.25, ("rrt@confident", "heldout/hall"): 1.0,
              ("rrt@paper", "heldout/u_turn"): 1.0, ("rrt@confident", "heldout/u_turn"): 0.75}
    cost = {"rrt@paper": 10.0, "rrt@confident": 11.0, "never": 12.0}[name]
    out = []
    for k, seed in enumerate(cell.seeds):
        arrived = k < round(arrive.get((name, m), 0.5) * len(cell.seeds))
        crash = name == "never" and not arrived
        out.append({"seed": seed, "success": not crash, "arrival": arrived,
                    "collision": crash, "truncated": False, "cost": cost, "spc": 0.5,
                    "distance": cost, "bits": 0.0, "ret": -cost, "steps": 10, "senses": 1,
                    "policy_seconds": 0.01, "no_plan": False, "c_ref": 9.0,
                    "true_in_goal": arrived})
    return out


def test_per_map_rows_choice_and_summary(tmp_path, capsys, monkeypatch) -> None:
    def fake_run_cells(cells, backend, ray_address, *, on_start=None, on_episode=None):
        return [CellResult(c, 0.1, _fake_records(c)) for c in cells]

    monkeypatch.setattr(suite_mod, "run_cells", fake_run_cells)
    out = tmp_path / "out"
    code, stdout, err = run_cli(capsys, "benchmark", "--suite", "heldout", "--suite-maps",
                                *MAPS, "--policies", "never", "--episodes", "4",
                                "--no-figures", "--out", str(out))
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["results.csv", "results.json",
                                                      "results.md"]
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert list(rows[0]) == SUITE_COLUMNS
    assert [(r["map"], r["policy"]) for r in rows] == [
        (m, p) for m in ("heldout/hall", "heldout/u_turn")
        for p in ("rrt@paper", "rrt@confident", "never")]
    data = json.loads((out / "results.json").read_text())
    assert data["suite"]["rrt_variant"] == {"heldout/hall": "rrt@confident",
                                            "heldout/u_turn": "rrt@paper"}
    by = {(r["map"], r["policy"]): r for r in data["rows"]}
    hall_never = by[("heldout/hall", "never")]
    assert hall_never["rrt_variant"] == "rrt@confident" and not hall_never["baseline"]
    assert hall_never["success_cost_ratio"] == pytest.approx(12.0 / 11.0)
    assert by[("heldout/u_turn", "never")]["success_cost_ratio"] == pytest.approx(1.2)
    assert hall_never["arrival_gap"] == pytest.approx(0.5 - 1.0)
    assert hall_never["collision_gap"] == pytest.approx(0.5) and not hall_never["meets_targets"]
    assert by[("heldout/hall", "rrt@confident")]["baseline"]
    assert by[("heldout/hall", "rrt@paper")]["meets_targets"] is None  # a variant, not a policy
    summary = {s["policy"]: s for s in data["suite"]["summary"]}
    assert summary["rrt (best)"]["arrival_mean"] == pytest.approx(1.0)
    assert summary["never"]["arrival_mean"] == pytest.approx(0.5)
    assert summary["never"]["success_cost_ratio_gmean"] == pytest.approx(
        math.sqrt(12.0 / 11.0 * 1.2))
    assert summary["never"]["maps_all_ok"] == 0 and summary["never"]["maps_compared"] == 2
    assert summary["rrt@paper"]["chosen_on"] == 1
    md = (out / "results.md").read_text()
    assert "## Summary over the 2 maps" in md and "## Per map" in md
    assert "| hall | `rrt@confident` (**rrt**) |" in md
    assert "## u_turn (10 x 10 m" in md and "`rrt` = `rrt@paper`" in md
    assert stdout.startswith("# ri-gym benchmark: suite `heldout`")


SUITE_BAD = [
    (["--suite", "heldout", "--envs", "MultiObstacle"], "--suite runs the suite's own maps: "
     "drop --envs"),
    (["--suite", "heldout", "--map", "m.json"], "drop --map"),
    (["--suite", "nope"], "unknown map suite 'nope' (known suites: heldout)"),
    (["--suite", "heldout", "--suite-maps", "nowhere"], "suite 'heldout' has no map "
     "'nowhere' (its maps: cluttered, "),
    (["--suite-maps", "hall"], "--suite-maps needs --suite NAME"),
    (["--suite", "heldout", "--env-kwargs", "goal_confidence=0.5"], "--suite sets "
     "goal_confidence itself"),
    (["--suite", "heldout", "--alpha", "0", "1"], "--suite runs at one alpha"),
    (["--suite", "heldout", "--policies", "rrt", "rrt:500"], "give RI-RRT* once"),
]


@pytest.mark.parametrize("argv,fragment", SUITE_BAD)
def test_bad_suite_arguments_one_line_and_no_files(tmp_path, capsys, argv, fragment) -> None:
    out = tmp_path / "out"
    policies = [] if "--policies" in argv else ["--policies", "never"]
    code, stdout, err = run_cli(capsys, "benchmark", *argv, *policies, "--episodes", "1",
                                "--out", str(out))
    assert code == 2 and stdout == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err, err
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------ slow: the real thing
@pytest.mark.slow
def test_suite_quick_end_to_end(tmp_path, capsys) -> None:
    out = tmp_path / "out"
    code, stdout, err = run_cli(capsys, "benchmark", "--suite", "heldout", "--quick",
                                "--suite-maps", *MAPS, "--episodes", "2", "--out", str(out))
    assert code == 0, err
    files = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
    assert files == ["figures/bars_heldout_hall.png", "figures/bars_heldout_u_turn.png",
                     "figures/suite_heldout.png", "figures/trajectories_heldout_hall.png",
                     "figures/trajectories_heldout_u_turn.png", "results.csv",
                     "results.json", "results.md"]
    data = json.loads((out / "results.json").read_text())
    rows = data["rows"]
    learned = data["suite"]["learned_policies"]
    assert learned and all(any(r["policy"] == n for r in rows) for n in learned)
    for m in ("heldout/hall", "heldout/u_turn"):
        mine = {r["policy"]: r for r in rows if r["map"] == m}
        variant = data["suite"]["rrt_variant"][m]
        other = next(v for v in ("rrt@paper", "rrt@confident") if v != variant)
        assert mine[variant]["baseline"] and mine[variant]["arrival_rate"] >= \
            mine[other]["arrival_rate"]
        assert all(r["rrt_variant"] == variant for r in mine.values())
        assert {r["episodes"] for r in mine.values()} == {2}
    seeds = {}
    for r in data["records"]:
        seeds.setdefault((r["map"], r["policy"]), []).append(r["seed"])
    assert set(map(tuple, seeds.values())) == {(0, 1)}  # paired seeds, every map and policy
    assert data["command"].startswith("ri-gym benchmark --suite heldout --quick")
