"""The speed benchmarks run as the README says (as scripts, with tiny budgets)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _run(script: str, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
        check=False,
    )


def test_bench_env_runs_and_writes_its_rows(tmp_path) -> None:
    out = tmp_path / "bench.json"
    proc = _run("bench_env.py", "--steps", "200", "--repeats", "1", "--ids",
                "ri_gym/Corridor1D-v0", "--no-ppo", "--resets", "3", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    result = json.loads(out.read_text())
    rows = result["steps"]
    assert rows[0]["id"] == "ri_gym/Corridor1D-v0" and rows[0]["make_steps_per_s"] > 0
    assert result["resets"]["resets"] == 3 and result["resets"]["ms_per_reset"] > 0
    assert "| reset, 3 from an empty map pool |" in proc.stdout


def test_bench_policy_times_every_path_on_the_states_of_deployed_episodes(tmp_path) -> None:
    out = tmp_path / "policy.json"
    proc = _run("bench_policy.py", "--episodes", "2", "--repeats", "1", "--out", str(out))
    assert proc.returncode == 0, proc.stderr  # it fails where two paths disagree
    result = json.loads(out.read_text())
    assert result["states"] > 10 and 0 < result["checked_moves"] <= result["states"]
    assert set(result["us"]) == {"predict", "mode", "mode, modules", "deployed", "edge_safe",
                                 "edges_safe"}
    assert all(t > 0 for t in result["us"].values())
    assert "| deployed: `ChiSquareShield` around it |" in proc.stdout


def test_bench_planner_runs_and_times_the_plain_planner(tmp_path) -> None:
    out = tmp_path / "planner.json"
    proc = _run("bench_planner.py", "--nodes", "300", "--seeds", "1", "--ompl-seeds", "0",
                "--maps", "corridor_1d:1", "--json", str(out))
    assert proc.returncode == 0, proc.stderr
    case = json.loads(out.read_text())["cases"][0]
    assert case["map"] == "corridor_1d" and 1 < case["ours"]["nodes"] <= 300
    # counting the edges and the callback change nothing of the search: the same plan
    assert case["plain_finals"] == [run["final"] for run in case["ours_runs"]]
    assert "RI-RRT* without edge counting, 300 nodes" in proc.stdout


def test_generalist_stalls_counts_every_episode_and_samples_reproducibly(
        tmp_path, bare_generalist) -> None:
    model = str(bare_generalist)
    runs = []
    for k, args in enumerate((["--sample"], ["--sample"], [], ["--mask"])):
        out = tmp_path / f"stalls{k}.json"
        proc = _run("generalist_stalls.py", model, "--episodes", "3", "--seed", "69",
                    "--out", str(out), *args)
        assert proc.returncode == 0, proc.stderr
        runs.append(json.loads(out.read_text())[0])
    sampled, again, greedy, masked = runs
    for r in runs:
        assert abs(r["success"] + r["collision"] + r["timeout"] - 1.0) < 1e-9
        assert len(r["timeouts"]) == round(r["timeout"] * 3)
    assert sampled == again  # seeded per episode
    assert sampled["sample"] and not greedy["sample"]
    # reset seed 69's task: the deterministic policy stands at the goal's edge until the
    # timeout, sensing in place; drawn from the same policy, the actions arrive
    stuck = [t for t in greedy["timeouts"] if t["seed"] == 69]
    assert stuck and stuck[0]["stays"] and stuck[0]["cost_to_go"] < 1.0
    assert all(t["seed"] != 69 for t in sampled["timeouts"])
    # its mode over the actions that change something moves on too
    assert masked["mask"] and not greedy["mask"]
    assert all(t["seed"] != 69 for t in masked["timeouts"])


def test_generalist_stalls_runs_a_continuous_model_behind_its_shield(tmp_path) -> None:
    """An untrained PPO on the continuous actions, with a card saying so and ``shield``:
    every episode is counted, and a timeout reports the repeated action and whether it
    moves, with no probabilities (a Gaussian has none per action)."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    import ri_gym  # noqa: F401  (registers the envs)

    kwargs = {"action_type": "continuous", "goal_confidence": 0.9}
    model = PPO("MlpPolicy", gym.make("ri_gym/RandomTasks-v0", **kwargs), seed=0,
                policy_kwargs={"net_arch": [8]}, device="cpu")
    model.save(tmp_path / "m.zip")
    (tmp_path / "m.yml").write_text("algo: ppo\nenv_id: ri_gym/RandomTasks-v0\nshield: true\n"
                                    "env_kwargs: {action_type: continuous, goal_confidence: 0.9}\n")
    out = tmp_path / "stalls.json"
    proc = _run("generalist_stalls.py", str(tmp_path / "m.zip"), "--episodes", "2",
                "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    r = json.loads(out.read_text())[0]
    assert r["shield"] and abs(r["success"] + r["collision"] + r["timeout"] - 1.0) < 1e-9
    assert len(r["timeouts"]) == round(r["timeout"] * 2)
    for t in r["timeouts"]:
        assert len(t["action"]) == 3 and t["probability"] is None
        assert isinstance(t["stays"], bool)


def test_scratch_results_takes_a_zoo_zip_and_pairs_it_with_both_planners(tmp_path) -> None:
    out = tmp_path / "scratch.json"
    zoo = ROOT / "training" / "zoo" / "Corridor1D" / "ppo.zip"
    proc = _run("scratch_results.py", "--run", f"Corridor1D={zoo}", "--run",
                f"Corridor1D={zoo}@mask@shield", "--episodes", "4", "--seed", "920000",
                "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(out.read_text())["ri_gym/Corridor1D-v0"]
    assert [r["label"] for r in rows] == ["`rrt` (paper goal)", "`rrt` (confident goal)",
                                         "`Corridor1D/ppo`", "`Corridor1D/ppo@mask@shield`"]
    assert "| Corridor1D-v0 | `Corridor1D/ppo` |" in proc.stdout
    assert rows[3]["result"]["policy"] == "ppo@mask@shield"  # the suffixes reach the spec
    spc = [[rec["spc"] for rec in r["result"]["records"]] for r in rows[:3]]
    seeds = [[rec["seed"] for rec in r["result"]["records"]] for r in rows]
    assert seeds == [list(range(920000, 920004))] * 4  # paired on the same reset seeds
    paper, sure, _ = rows[2]["paired"]
    for ref, p in ((spc[0], paper), (spc[1], sure)):
        diff = sum(a - b for a, b in zip(spc[2], ref, strict=True)) / 4
        assert abs(p["spc_diff_mean"] - diff) < 1e-9


def test_scratch_results_pairs_fine_tune_runs_with_their_clones_and_sums_up_the_recipe(
    tmp_path,
) -> None:
    zoo = ROOT / "training" / "zoo" / "Corridor1D"
    runs = []
    for k, clone in enumerate(("ppo.zip", "dqn.zip")):  # run 0: fine-tuning changed nothing
        run = tmp_path / f"ft_s{k}"
        run.mkdir()
        shutil.copy(zoo / "ppo.zip", run / "model.zip")
        shutil.copy(zoo / "ppo.yml", run / "model.yml")
        shutil.copy(zoo / clone, run / "start_model.zip")
        shutil.copy(zoo / clone.replace(".zip", ".yml"), run / "start_model.yml")
        (run / "evaluations.csv").write_text(
            "timesteps,success_rate,arrival_rate,spc,success_cost\n0,0.5,0.4,0.3,9.0\n"
            "1000,0.9,0.5,0.4,8.8\n")
        runs.append(run)
    scratch = tmp_path / "mo_s0"  # a from-scratch run on a second env
    scratch.mkdir()
    for name in ("ppo.zip", "ppo.yml"):
        shutil.copy(ROOT / "training" / "zoo" / "MultiObstacle" / name,
                    scratch / name.replace("ppo", "model"))
    shutil.copy(runs[0] / "evaluations.csv", scratch / "evaluations.csv")
    out, figures = tmp_path / "ft.json", tmp_path / "figures"
    proc = _run("scratch_results.py", *[f"--finetune=Corridor1D={r}" for r in runs],
                "--run", f"MultiObstacle={scratch}",
                "--episodes", "4", "--out", str(out), "--figures", str(figures))
    assert proc.returncode == 0, proc.stderr
    report = json.loads(out.read_text())
    rows = {r["label"]: r for r in report["ri_gym/Corridor1D-v0"]}
    gains = [rows[f"`ft_s{k}` fine-tuned"]["paired"][2]["spc_diff_mean"] for k in (0, 1)]
    assert gains[0] == 0.0  # the same model as its clone
    recipe = report["recipes"]["ri_gym/Corridor1D-v0"]
    assert recipe["runs"] == 2 and recipe["spc_diff_mean"] == pytest.approx(sum(gains) / 2)
    assert recipe["spc_diff_low"] <= recipe["spc_diff_mean"] <= recipe["spc_diff_high"]
    assert "Corridor1D-v0: fine-tuned - clone, SPC over 2 runs" in proc.stdout
    assert "ri_gym/MultiObstacle-v0" not in report["recipes"]  # no fine-tune runs there
    assert (figures / "scratch_Corridor1D.png").is_file()
    assert (figures / "scratch_all.png").is_file()  # both envs, a row each


def _fake_run(folder: Path, episodes: list[tuple[float, int, bool]]) -> Path:
    """A run folder with one Monitor CSV of ``(end time, length, success)`` episodes."""
    folder.mkdir()
    lines = ['#{"t_start": 0, "env_id": "ri_gym/Corridor1D-v0"}',
             "r,l,t,episode_distance,episode_bits,episode_cost,collision,success"]
    lines += [f"0,{n},{t},0,0,0,{not ok},{ok}" for t, n, ok in episodes]
    (folder / "0.monitor.csv").write_text("\n".join(lines) + "\n")
    (folder / "evaluations.csv").write_text(
        "timesteps,episodes,success_rate,arrival_rate,spc,success_cost\n"
        "100,10,1.0,0.9,0.8,5.0\n")
    (folder / "train_config.json").write_text(
        json.dumps({"config": {"env_id": "ri_gym/Corridor1D-v0"}}))
    return folder


def test_shaping_ablation_counts_timesteps_to_the_target_and_compares_groups(tmp_path) -> None:
    # window 2, target 1.0: run a reaches it at the end of its 3rd episode (10 + 10 + 10
    # steps), run b at its 5th (its first two successes in a row: 5 x 20), run c never
    a = _fake_run(tmp_path / "a", [(1, 10, False), (2, 10, True), (3, 10, True)])
    b = _fake_run(tmp_path / "b", [(1, 20, False), (2, 20, True), (3, 20, False),
                                   (4, 20, True), (5, 20, True)])
    c = _fake_run(tmp_path / "c", [(1, 10, False), (2, 10, True), (3, 10, False)])
    a2 = _fake_run(tmp_path / "a2", [(1, 10, True), (2, 10, True)])  # 20
    b2 = _fake_run(tmp_path / "b2", [(1, 20, False), (2, 20, False), (3, 20, True),
                                     (4, 20, True)])  # 80
    proc = _run("shaping_ablation.py", "--target", "1.0", "--window", "2",
                "--runs", f"fast={a},{a}", "--runs", f"slow={b},{b}", "--runs", f"never={c}",
                "--runs", f"mixed={a2},{a}", "--runs", f"slower={b2},{b}", "--versus", "fast")
    assert proc.returncode == 0, proc.stderr
    assert "| `fast` | 2 | 30 (30, 30) | 1.000 | 0.900 | 5.000 |" in proc.stdout
    assert "| `slow` | 2 | 100 (100, 100) |" in proc.stdout
    assert "| `never` | 1 | not reached in 1 of 1 (-) |" in proc.stdout
    assert "| `mixed` | 2 | 25 (20, 30) |" in proc.stdout
    assert "- `slow` - `fast`, timesteps to 100%: +70 [+70, +70]" in proc.stdout
    assert "`never` - `fast`" not in proc.stdout  # no seed reached the target
    # Welch's interval of (80, 100) against (30, 30): 60 +- t(0.975, df 1) * sqrt(200 / 2)
    line = next(x for x in proc.stdout.splitlines() if x.startswith("- `slower`"))
    half = 12.706 * 10.0
    assert f"+60 [{60 - half:+,.0f}, {60 + half:+,.0f}]" in line and "(2 and 2 seeds" in line
    import importlib.util

    spec = importlib.util.spec_from_file_location("shaping_ablation",
                                                  ROOT / "benchmarks" / "shaping_ablation.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module._env_id(a) == "Corridor1D-v0"  # the figure's title
    assert module._env_id(tmp_path) == "?"  # no train_config.json
    bad = _run("shaping_ablation.py", "--runs", f"fast={a}", "--versus", "other")
    assert bad.returncode == 2 and "names no --runs group" in bad.stderr
