"""The benchmark end to end: paired seeds, equality with evaluate, files, bad arguments."""

from __future__ import annotations

import csv
import json

import pytest

import ri_gym  # noqa: F401
from ri_gym.cli import main as cli
from ri_gym.policy_bench import benchmark as bench
from ri_gym.policy_bench import harness
from ri_gym.policy_bench.benchmark import BenchmarkConfig, run_benchmark

SMALL = ["--envs", "Corridor1D", "--policies", "rrt", "never", "periodic:3",
         "--episodes", "5", "--seed", "7", "--alpha", "1"]


def timing_free(d):
    return {k: v for k, v in d.items() if "seconds" not in k}


def run_cli(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "out"
    assert cli.main(["benchmark", *SMALL, "--chunk", "2", "--out", str(out)]) == 0
    return out


def test_benchmark_writes_every_file(small_run) -> None:
    names = sorted(p.relative_to(small_run).as_posix() for p in small_run.rglob("*")
                   if p.is_file())
    assert names == ["figures/bars_Corridor1D.png", "figures/trajectories_Corridor1D.png",
                     "results.csv", "results.json", "results.md"]
    assert not [p for p in small_run.parent.iterdir() if p.name.startswith(".")]
    rows = list(csv.DictReader((small_run / "results.csv").open()))
    assert [r["policy"] for r in rows] == ["rrt", "never", "periodic:3"]
    assert {r["episodes"] for r in rows} == {"5"}
    timing = [c for c in rows[0] if "seconds" in c]
    assert timing and all(c.startswith("policy_seconds") for c in timing)
    data = json.loads((small_run / "results.json").read_text())
    assert data["command"].startswith("ri-gym benchmark --envs Corridor1D")
    assert "--episodes 5" in data["command"]
    assert data["versions"]["numpy"]
    assert {r["seed"] for r in data["records"]} == set(range(7, 12))
    never = next(p for p in data["paired"] if p["policy"] == "never")
    assert never["seeds"] == list(range(7, 12)) and len(never["cost_diff"]) == 5
    md = (small_run / "results.md").read_text()
    assert "## ri_gym/Corridor1D-v0, alpha = 1" in md and "**" in md
    assert "| arrival |" in md and "| SPC |" in md
    for r in data["records"]:  # every episode carries its yardstick
        assert r["arrival"] == (r["true_in_goal"] and not r["collision"])
        assert 0.0 <= r["spc"] <= float(r["arrival"]) and r["c_ref"] > 0
    from ri_gym.policy_bench.report import headline_table

    head = headline_table(data).splitlines()
    assert len(head) == 2 + 3 and all("Corridor1D (1, 5)" in line for line in head[2:])


def test_benchmark_equals_evaluate_policy_by_policy(small_run, tmp_path, capsys) -> None:
    data = json.loads((small_run / "results.json").read_text())
    rows = {r["policy"]: r for r in data["rows"]}
    for policy in ("rrt", "never", "periodic:3"):
        out = tmp_path / f"{policy.replace(':', '_')}.json"
        code, _, err = run_cli(capsys, "evaluate", "--env", "Corridor1D", "--policy", policy,
                               "--episodes", "5", "--seed", "7", "--alpha", "1",
                               "--out", str(out))
        assert code == 0, err
        metrics = json.loads(out.read_text())["metrics"]
        row = rows[policy]
        assert timing_free(metrics) == {k: row[k] for k in timing_free(metrics)}


def test_paired_rows_compare_with_rrt(small_run) -> None:
    data = json.loads((small_run / "results.json").read_text())
    rows = {r["policy"]: r for r in data["rows"]}
    assert "cost_diff_mean" not in rows["rrt"]
    never, rrt = rows["never"], rows["rrt"]
    assert never["cost_diff_mean"] == pytest.approx(never["cost_mean"] - rrt["cost_mean"])
    assert 0.0 <= never["prob_improvement"] <= 1.0


@pytest.mark.slow
def test_same_arguments_same_numbers_whatever_the_chunks() -> None:
    cfg = BenchmarkConfig(envs=("MultiObstacle",), policies=("rrt:300", "threshold:2"),
                          episodes=3, alphas=(0.1,), chunk=1)
    a = run_benchmark(cfg)
    b = run_benchmark(BenchmarkConfig(**{**cfg.__dict__, "chunk": 3}))
    assert [timing_free(r) for r in a["rows"]] == [timing_free(r) for r in b["rows"]]


def test_default_suite_has_tradeoff_cells_and_zoo_models(tmp_path) -> None:
    cfg = bench.default_config(envs=("MultiObstacle",), episodes=2, zoo=tmp_path)
    plan = bench.plan_benchmark(cfg)
    alphas = {(c.spec.name, c.alpha) for c in plan.cells}
    assert ("rrt", 0.0) in alphas and ("rrt", 1.0) in alphas and ("never", 0.1) in alphas
    assert ("never", 1.0) not in alphas
    assert {c.spec.name for c in plan.cells} == set(bench.DEFAULT_POLICIES)
    assert plan.generalist is None


BAD = [
    (["--policies", "bogus"], "unknown policy spec 'bogus'"),
    (["--envs", "Nowhere"], "unknown env 'Nowhere'"),
    (["--policies", "missing.zip"], "model file 'missing.zip' not found"),
    (["--episodes", "0"], "--episodes must be >= 1"),
    (["--backend", "ray", "--ray-address", "127.0.0.1:9"], "Ray"),
]


@pytest.mark.parametrize("extra,fragment", BAD)
def test_bad_arguments_one_line_and_no_files(tmp_path, capsys, extra, fragment) -> None:
    out = tmp_path / "out"
    argv = ["benchmark", "--envs", "Corridor1D", "--policies", "never", "--episodes", "2",
            "--out", str(out)]
    code, stdout, err = run_cli(capsys, *argv, *extra)
    assert code == 2 and stdout == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err, err
    assert list(tmp_path.iterdir()) == []


def test_corrupt_model_and_spaces_mismatch(tmp_path, capsys) -> None:
    import gymnasium as gym
    from stable_baselines3 import PPO

    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"\x00" * 100)
    wide = tmp_path / "wide.zip"
    PPO("MlpPolicy", gym.make("ri_gym/MultiObstacle-v0"), n_steps=16, batch_size=16,
        device="cpu").save(str(wide))
    for model, fragment in ((bad, "corrupt"), (wide, "expects the observation space")):
        out = tmp_path / "out"
        for cmd in (["benchmark", "--envs", "Corridor1D", "--policies", str(model),
                     "--out", str(out)],
                    ["evaluate", "--env", "Corridor1D", "--policy", str(model),
                     "--out", str(out / "e.json")]):
            code, stdout, err = run_cli(capsys, *cmd)
            assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1
            assert not out.exists()


def test_interrupted_runs_leave_no_file(tmp_path, capsys, monkeypatch) -> None:
    out = tmp_path / "out"
    calls = []
    real = harness.run_cell

    def interrupt_second(cell, on_episode=None):
        calls.append(cell)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(cell, on_episode)

    monkeypatch.setattr(bench, "run_cell", interrupt_second)
    code, _, err = run_cli(capsys, "benchmark", "--envs", "Corridor1D", "--policies",
                           "never", "always", "--episodes", "2", "--out", str(out))
    assert code == 130 and "interrupted" in err
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setattr(bench, "run_cell", real)

    from ri_gym.policy_bench import figures

    def broken(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(figures, "benchmark_figures", broken)
    code, _, _ = run_cli(capsys, "benchmark", "--envs", "Corridor1D", "--policies",
                         "never", "--episodes", "2", "--out", str(out))
    assert code == 130 and not [p for p in out.rglob("*") if p.is_file()]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.slow
def test_zoo_models_tradeoff_and_generalisation(tmp_path) -> None:
    import gymnasium as gym
    from stable_baselines3 import PPO

    folder = tmp_path / "zoo" / "RandomObstacles"
    folder.mkdir(parents=True)
    PPO("MlpPolicy", gym.make("ri_gym/RandomObstacles-v0"), n_steps=16, batch_size=16,
        seed=0, device="cpu").save(str(folder / "ppo.zip"))
    (folder / "ppo.yml").write_text("algo: ppo\n")
    cfg = bench.default_config(envs=("RandomObstacles",), policies=("rrt:300", "never"),
                               episodes=2, zoo=tmp_path / "zoo")
    plan = bench.plan_benchmark(cfg)
    names = {(c.group, c.spec.name, c.alpha) for c in plan.cells}
    assert ("main", "ppo", 0.0) in names and ("main", "ppo", 1.0) in names
    assert ("main", "rrt:300", 1.0) in names and ("main", "never", 1.0) not in names
    assert ("generalisation", "generalist", None) in names
    assert ("generalisation", "rrt:300", None) in names
    seeds = {c.seeds for c in plan.cells if c.group == "generalisation"}
    assert seeds == {(bench.HELD_OUT_SEED, bench.HELD_OUT_SEED + 1)}
    results = run_benchmark(cfg)
    ppo = next(r for r in results["rows"] if r["policy"] == "ppo" and r["alpha"] == 0.1)
    assert "prob_improvement" in ppo  # compared with rrt:300 on the same seeds
    gen = results["generalisation"]
    assert gen["episodes"] == 2 and gen["model"] == "zoo/RandomObstacles/ppo.zip"  # not absolute
    from ri_gym.policy_bench.report import results_markdown, write_report

    assert "Generalisation: the zoo generalist" in results_markdown(results)
    written = write_report(tmp_path / "out", results)
    assert any(p.name == "tradeoff_RandomObstacles.png" for p in written)


def test_no_plan_is_a_failed_episode_on_the_same_seed() -> None:
    from ri_gym.policy_bench.benchmark import evaluate_spec

    # 1-D: no route seeds, so two tree vertices reach no goal
    result = evaluate_spec("Corridor1D", "rrt:2", episodes=2, seed=0)
    m = result["metrics"]
    assert m["no_plan_episodes"] == 2 and m["timeout_rate"] == 1.0 and m["success_rate"] == 0
    assert [r["seed"] for r in result["records"]] == [0, 1]


def test_an_env_that_draws_alpha_runs_once_per_cell_with_each_episodes_alpha() -> None:
    """RandomTasks draws alpha per reset: one row labelled "drawn", no trade-off sweep, each
    record keeps its episode's alpha, and --alpha is refused (it would not hold)."""
    from ri_gym.policy_bench.harness import Cell, alpha_text, run_cell
    from ri_gym.policy_bench.specs import SpecError, parse_spec

    cfg = bench.default_config(envs=("RandomTasks",), policies=("rrt:300", "never"), episodes=2)
    plan = bench.plan_benchmark(cfg)
    assert {c.alpha for c in plan.cells} == {None}
    assert plan.described["ri_gym/RandomTasks-v0"]["tradeoff_alphas"] == []
    with pytest.raises(SpecError, match="draws alpha at every reset"):
        bench.plan_benchmark(bench.default_config(envs=("RandomTasks",), policies=("never",),
                                                  alphas=(0.3,), episodes=2))
    res = run_cell(Cell("ri_gym/RandomTasks-v0", None, parse_spec("never"), (0, 1, 2, 3),
                        spc=False))
    alphas = [r["alpha"] for r in res.records]
    assert res.alpha is None and alpha_text(res.alpha) == "drawn"
    assert len(set(alphas)) == 4 and all(0.0 <= a <= 1.0 for a in alphas)
    for r in res.records:  # the cost charges the episode's own alpha
        assert r["cost"] == pytest.approx(r["distance"] + r["alpha"] * r["bits"])
