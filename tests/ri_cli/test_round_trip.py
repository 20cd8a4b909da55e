"""train -> evaluate with no extra flags, --map and --env-kwargs, and refused models."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from ri_gym.cli.main import main as cli

ROOT = Path(__file__).resolve().parents[2]
TINY = ["--timesteps", "256", "--bc-episodes", "0", "--eval-freq", "0", "--eval-episodes", "2",
        "--checkpoint-freq", "0", "--no-progress", "--n-envs", "1"]


def _train(tmp_path: Path, capsys, *argv: str) -> Path:
    out = tmp_path / "run"
    assert cli(["train", *argv, *TINY, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "ri-gym train:" in printed and "env_kwargs:" in printed  # the effective config
    assert "final evaluation at" in printed and "arrival" in printed
    return out


@pytest.mark.parametrize(("env", "algo", "extra"), [
    ("multiobstacle", "ppo", ()),              # the hyperparameters inject n_headings: 16
    ("MultiObstacle", "a2c", ()),
    ("ri_gym/MultiObstacle-v0", "dqn", ()),
    ("corridor1d", "sac", ("--env-kwargs", "action_type=continuous")),
])
@pytest.mark.slow
def test_a_trained_model_evaluates_with_no_extra_flags(tmp_path, capsys, env, algo, extra):
    run = _train(tmp_path, capsys, "--env", env, "--algo", algo, *extra)
    card = yaml.safe_load((run / "model.yml").read_text())
    assert card["env_id"].startswith("ri_gym/") and card["algo"] == algo
    assert card["trained"]["timesteps"] >= 256 and card["trained"]["demonstrations"] is None
    assert card["versions"]["stable-baselines3"]
    if algo == "sac":
        assert card["env_kwargs"] == {"action_type": "continuous"}
    out = tmp_path / "eval.json"
    assert cli(["evaluate", "--policy", str(run / "model.zip"), "--episodes", "2",
                "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["env"] == card["env_id"] and result["episodes"] == 2
    assert {"arrival_rate", "spc_mean"} <= set(result["metrics"])
    # the same with the env named, in another spelling
    assert cli(["evaluate", "--env", env, "--policy", str(run / "model.zip"),
                "--episodes", "1"]) == 0


def test_a_model_for_another_env_is_refused_in_one_line(tmp_path, capsys) -> None:
    run = _train(tmp_path, capsys, "--env", "MultiObstacle", "--algo", "ppo")
    code = cli(["evaluate", "--env", "DiagonalWall", "--policy", str(run / "model.zip"),
                "--episodes", "1"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert "trained on ri_gym/MultiObstacle-v0" in err and "DiagonalWall" in err


def _map_file(tmp_path: Path) -> Path:
    """multi_obstacle without its barrier: a map no built-in id has."""
    data = json.loads((ROOT / "ri_gym" / "scenarios" / "multi_obstacle.json").read_text())
    data["name"] = "open_field"
    data["obstacles"] = [o for o in data["obstacles"] if o["type"] != "box"]
    path = tmp_path / "open_field.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.slow
def test_map_evaluates_rrt_and_the_zoo_generalist_on_a_map_file(tmp_path, capsys) -> None:
    path = _map_file(tmp_path)
    out = tmp_path / "rrt.json"
    assert cli(["evaluate", "--map", str(path), "--policy", "rrt", "--episodes", "2",
                "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["env"] == "ri_gym/Map-v0" and result["env_kwargs"] == {"map": str(path)}
    assert result["metrics"]["success_rate"] == 1.0  # an open field, the expert gets there
    generalist = ROOT / "training" / "zoo" / "RandomObstacles" / "ppo.zip"
    out = tmp_path / "zoo.json"
    assert cli(["evaluate", "--map", str(path), "--policy", str(generalist), "--episodes", "2",
                "--out", str(out)]) == 0
    assert json.loads(out.read_text())["metrics"]["episodes"] == 2


def test_a_model_evaluates_with_drawn_actions_the_same_on_the_same_seeds(
        tmp_path, bare_generalist) -> None:
    generalist = bare_generalist
    runs = {}
    for name, spec in (("a", f"{generalist}@sample"), ("b", f"{generalist}@sample"),
                       ("mode", str(generalist))):
        out = tmp_path / f"{name}.json"
        # the env comes from the card, through the suffix
        assert cli(["evaluate", "--policy", spec, "--episodes", "3", "--seed", "69",
                    "--out", str(out)]) == 0
        runs[name] = json.loads(out.read_text())
    assert runs["a"]["env"] == "ri_gym/RandomTasks-v0" and runs["a"]["policy"] == "ppo@sample"
    def timeless(run):
        return [{k: v for k, v in r.items() if k != "policy_seconds"} for r in run["records"]]

    assert timeless(runs["a"]) == timeless(runs["b"])
    # reset seed 69: the mode stands at the goal's edge until the timeout; the draws arrive
    assert runs["mode"]["records"][0]["truncated"] and runs["a"]["records"][0]["success"]


def test_env_kwargs_that_contradict_the_policy_are_refused(capsys) -> None:
    code = cli(["evaluate", "--env", "MultiObstacle", "--policy", "rrt", "--episodes", "1",
                "--env-kwargs", "action_type=discrete"])
    err = capsys.readouterr().err
    assert code == 2 and "needs action_type='waypoint'" in err
    assert cli(["evaluate", "--env", "MultiObstacle", "--policy", "never",
                "--env-kwargs", "n_headings"]) == 2
    assert "KEY=VALUE" in capsys.readouterr().err


def test_env_ids_are_case_insensitive_with_did_you_mean(capsys) -> None:
    for command in (["evaluate", "--policy", "never", "--episodes", "1"],
                    ["train", "--no-progress"], ["benchmark", "--policies", "never"]):
        flag = "--envs" if command[0] == "benchmark" else "--env"
        assert cli([*command, flag, "MultiObstacel"]) == 2
        err = capsys.readouterr().err
        assert "did you mean 'ri_gym/MultiObstacle-v0'?" in err, (command, err)


def test_rl_zoo3s_own_config_stands_in_for_a_missing_card(tmp_path, capsys) -> None:
    run = _train(tmp_path, capsys, "--env", "MultiObstacle", "--algo", "ppo")
    (run / "model.yml").unlink()  # left: rl-zoo3's <run>/<env>/config.yml and args.yml
    out = tmp_path / "eval.json"
    assert cli(["evaluate", "--policy", str(run / "model.zip"), "--episodes", "1",
                "--out", str(out)]) == 0  # Discrete(85): n_headings 16 from config.yml
    assert json.loads(out.read_text())["env"] == "ri_gym/MultiObstacle-v0"
    capsys.readouterr()
    assert cli(["evaluate", "--env", "DiagonalWall", "--policy", str(run / "model.zip")]) == 2
    assert "config.yml" in capsys.readouterr().err
