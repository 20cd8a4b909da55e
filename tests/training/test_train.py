"""Training: smoke runs of every algorithm, determinism, resume, one-line errors."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from sb3_contrib import MaskablePPO
from stable_baselines3 import A2C, DQN, PPO, SAC
from stable_baselines3.common.callbacks import BaseCallback

import ri_gym  # noqa: F401
from ri_gym.cli.main import main as cli
from ri_gym.training.callbacks import latest_checkpoint
from ri_gym.training.train import TrainError, resume, train

LOADERS = {"ppo": PPO, "ppo_mask": MaskablePPO, "a2c": A2C, "dqn": DQN, "sac": SAC}
FAST = {"eval_freq": 0, "eval_episodes": 2, "progress": False, "tensorboard": False}


def _params(model) -> dict[str, np.ndarray]:
    return {k: v.detach().cpu().numpy().copy() for k, v in model.policy.state_dict().items()}


@pytest.mark.parametrize(
    ("algo", "env_kwargs"),
    [("ppo", None), ("ppo_mask", None), pytest.param("dqn", None, marks=pytest.mark.slow),
     pytest.param("a2c", None, marks=pytest.mark.slow),
     pytest.param("ppo", "continuous", marks=pytest.mark.slow),
     pytest.param("sac", "continuous", marks=pytest.mark.slow)],
)
def test_every_algorithm_trains_a_few_hundred_steps_and_loads_back(tmp_path, algo, env_kwargs):
    hp = None
    if env_kwargs == "continuous" and algo == "ppo":
        hp = tmp_path / "ppo_cont.yml"
        hp.write_text(
            "ri_gym/Corridor1D-v0:\n  n_envs: 2\n  n_timesteps: 256\n  policy: MlpPolicy\n"
            "  n_steps: 64\n  batch_size: 64\n  env_kwargs: {action_type: continuous}\n"
        )
    out = tmp_path / "run"
    run = train("ri_gym/Corridor1D-v0", algo, timesteps=256, bc_episodes=2, out=str(out),
                hyperparams=str(hp) if hp else None, **FAST)
    for name in ("model.zip", "best_model.zip", "train_config.json", "hyperparams.yml",
                 "evaluations.csv", "summary.json", "0.monitor.csv", "curves.png", "model.yml",
                 "best_model.yml"):
        assert (run / name).is_file(), name
    with open(run / "evaluations.csv", newline="") as f:
        evals = list(csv.DictReader(f))
    assert evals and all(0.0 <= float(r["spc"]) <= float(r["arrival_rate"]) + 1e-12
                         for r in evals)
    model = LOADERS[algo].load(run / "model.zip")
    env = gym.make("ri_gym/Corridor1D-v0",
                   **({"action_type": "continuous"} if env_kwargs else {}))
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(np.asarray(action).astype(env.action_space.dtype)
                                     if env_kwargs else int(action))
    monitor = (run / "0.monitor.csv").read_text().splitlines()
    assert monitor[1].split(",")[3:] == [
        "episode_distance", "episode_bits", "episode_cost", "collision", "success"
    ]
    record = json.loads((run / "train_config.json").read_text())
    assert record["versions"]["stable-baselines3"] and "rl_zoo3.train" in record["rl_zoo3_command"]


@pytest.mark.slow
def test_training_twice_with_one_seed_gives_identical_parameters(tmp_path) -> None:
    a = train("ri_gym/Corridor1D-v0", "ppo", timesteps=512, seed=3, bc_episodes=2,
              out=str(tmp_path / "a"), **FAST)
    b = train("ri_gym/Corridor1D-v0", "ppo", timesteps=512, seed=3, bc_episodes=2,
              out=str(tmp_path / "b"), **FAST)
    pa, pb = _params(PPO.load(a / "model.zip")), _params(PPO.load(b / "model.zip"))
    assert pa.keys() == pb.keys()
    assert all(np.array_equal(pa[k], pb[k]) for k in pa)
    c = train("ri_gym/Corridor1D-v0", "ppo", timesteps=512, seed=4, bc_episodes=2,
              out=str(tmp_path / "c"), **FAST)
    pc = _params(PPO.load(c / "model.zip"))
    assert any(not np.array_equal(pa[k], pc[k]) for k in pa)


class _Interrupt(BaseCallback):
    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.at:
            raise KeyboardInterrupt
        return True


@pytest.mark.parametrize("algo", ["ppo", "dqn"])
@pytest.mark.slow
def test_resume_after_an_interruption_ends_at_the_uninterrupted_timestep_count(tmp_path, algo):
    kw = {"timesteps": 2560, "seed": 1, "bc_episodes": 2, "checkpoint_freq": 256,
          "eval_freq": 512, "eval_episodes": 2, "progress": False, "tensorboard": False}
    whole = train("ri_gym/Corridor1D-v0", algo, out=str(tmp_path / "whole"), **kw)
    out = tmp_path / "cut"
    with pytest.raises(KeyboardInterrupt):
        train("ri_gym/Corridor1D-v0", algo, out=str(out), callbacks=[_Interrupt(1100)], **kw)
    ckpt = latest_checkpoint(out)
    assert ckpt is not None and not (out / "model.zip").exists()
    assert not list((out / "checkpoints").glob(".*"))  # no half-written checkpoint
    if algo == "dqn":
        assert (ckpt / "replay_buffer.pkl").is_file()
    episodes_before = len((out / "0.monitor.csv").read_text().splitlines())
    resume(out)
    n_whole = LOADERS[algo].load(whole / "model.zip").num_timesteps
    n_cut = LOADERS[algo].load(out / "model.zip").num_timesteps
    assert n_cut == n_whole >= 2560
    assert len((out / "0.monitor.csv").read_text().splitlines()) > episodes_before
    with open(out / "evaluations.csv", newline="") as f:
        steps = [int(r["timesteps"]) for r in csv.DictReader(f)]
    assert steps == sorted(steps) and steps[0] == 0 and steps[-1] == n_cut


@pytest.mark.slow
def test_behaviour_cloning_imitates_the_expert(tmp_path) -> None:
    run = train("ri_gym/Corridor1D-v0", "ppo", timesteps=64, n_envs=1, bc_episodes=20,
                out=str(tmp_path / "bc"), **FAST)
    bc = json.loads((run / "summary.json").read_text())["behaviour_cloning"]
    assert bc["accuracy"] > 0.9 and bc["demo_successes"] >= 15


def _cli(capsys, *argv: str) -> tuple[int, str]:
    code = cli(list(argv))
    return code, capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--env", "ri_gym/Corridor1D-v0", "--algo", "ppx"], "unknown algorithm 'ppx'"),
        (["--env", "ri_gym/Coridor1D-v0"],
         "unknown env 'ri_gym/Coridor1D-v0' (did you mean 'ri_gym/Corridor1D-v0'?)"),
        (["--env", "ri_gym/Corridor1D-v0", "--algo", "sac", "--hyperparams",
          "training/hyperparams/ppo.yml"], "sac needs continuous"),
        (["--env", "ri_gym/Corridor1D-v0", "--shaping", "magic"], "unknown shaping"),
        (["--env", "ri_gym/Corridor1D-v0", "--hyperparams", "nope.yml"], "no such hyperparameter"),
    ],
)
def test_bad_requests_get_one_line_and_leave_nothing(tmp_path, capsys, argv, message) -> None:
    out = tmp_path / "run"
    code, err = _cli(capsys, "train", *argv, "--out", str(out), "--no-progress")
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert "Traceback" not in err and not out.exists()


def test_dqn_on_the_continuous_variant_and_bad_files_are_one_line(tmp_path, capsys) -> None:
    cont = tmp_path / "dqn.yml"
    cont.write_text("default:\n  n_timesteps: 100\n  policy: MlpPolicy\n"
                    "  env_kwargs: {action_type: continuous}\n")
    code, err = _cli(capsys, "train", "--env", "ri_gym/Corridor1D-v0", "--algo", "dqn",
                     "--hyperparams", str(cont), "--out", str(tmp_path / "a"))
    assert code == 2 and "dqn needs discrete actions" in err
    broken = tmp_path / "broken.yml"
    broken.write_text("default: [unclosed\n")
    code, err = _cli(capsys, "train", "--env", "ri_gym/Corridor1D-v0", "--hyperparams",
                     str(broken), "--out", str(tmp_path / "b"))
    assert code == 2 and "not valid YAML" in err and len(err.strip().splitlines()) == 1
    typo = tmp_path / "typo.yml"
    typo.write_text("default:\n  n_timesteps: 100\n  policy: MlpPolicy\n  learning_rat: 0.1\n")
    code, err = _cli(capsys, "train", "--env", "ri_gym/Corridor1D-v0", "--hyperparams",
                     str(typo), "--out", str(tmp_path / "c"), "--bc-episodes", "0")
    assert code == 2 and "learning_rat" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "c").exists()


def test_a_corrupt_checkpoint_is_one_line(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train("ri_gym/Corridor1D-v0", "ppo", timesteps=3072, bc_episodes=0, out=str(out),
              checkpoint_freq=256, callbacks=[_Interrupt(1100)], **FAST)
    ckpt = latest_checkpoint(out)
    assert ckpt is not None
    (ckpt / "model.zip").write_bytes(b"not a zip")
    code, err = _cli(capsys, "train", "--resume", str(out))
    assert code == 2 and "corrupt checkpoint" in err and "Traceback" not in err
    code, err = _cli(capsys, "train", "--resume", str(tmp_path / "nothing"))
    assert code == 2 and "no training run here" in err


def test_a_run_folder_refuses_a_second_run(tmp_path) -> None:
    out = tmp_path / "run"
    train("ri_gym/Corridor1D-v0", "ppo", timesteps=64, n_envs=1, bc_episodes=0, out=str(out),
          **FAST)
    assert th.get_num_threads() == 1  # training runs on one torch thread
    with pytest.raises(TrainError, match="already holds a run"):
        train("ri_gym/Corridor1D-v0", "ppo", timesteps=64, out=str(out), **FAST)
    assert Path(out / "model.zip").is_file()


def test_demonstration_envs_keep_the_time_limit_of_the_training_env() -> None:
    from stable_baselines3.common.monitor import Monitor

    from ri_gym.training.demonstrations import _rebuild_env
    from ri_gym.training.shaping import PotentialShaping

    base = PotentialShaping(Monitor(gym.make("ri_gym/Corridor1D-v0", max_episode_steps=7)),
                            potential="geodesic", gamma=0.97)
    fresh = _rebuild_env(base)
    assert isinstance(fresh, PotentialShaping) and fresh.gamma == 0.97
    fresh.reset(seed=0)
    stay = fresh.unwrapped.discrete_action(fresh.unwrapped.n_headings - 1, 0)
    steps, truncated = 0, False
    while not truncated:
        *_, truncated, _ = fresh.step(stay)
        steps += 1
    assert steps == 7


def test_hyperparameter_overrides_as_a_dict_reach_the_model(tmp_path) -> None:
    run = train("ri_gym/Corridor1D-v0", "ppo", timesteps=64, n_envs=1, bc_episodes=0,
                hyperparams={"learning_rate": 0.00123, "n_steps": 64, "batch_size": 64},
                out=str(tmp_path / "o"), **FAST)
    model = PPO.load(run / "model.zip")
    assert model.n_steps == 64 and abs(model.lr_schedule(1.0) - 0.00123) < 1e-12
    record = json.loads((run / "train_config.json").read_text())
    assert record["hyperparams"]["learning_rate"] == 0.00123


def test_selecting_on_spc_keeps_the_cheaper_arrivals_where_success_keeps_the_safest(tmp_path):
    from ri_gym.training.callbacks import EVAL_COLUMNS, PeriodicEvaluation, row_key
    from ri_gym.training.train import TrainConfig, command_for, validate

    # two evaluations of DiagonalWall-v0 as measured: every episode arrives at 10.7 a
    # success, or 98.5 % do at 9.77
    rows = [{"timesteps": 100, "episodes": 200, "success_rate": 1.0, "arrival_rate": 1.0,
             "spc": 0.806, "success_cost": 10.7},
            {"timesteps": 200, "episodes": 200, "success_rate": 0.985, "arrival_rate": 0.97,
             "spc": 0.857, "success_cost": 9.77}]
    with open(tmp_path / "evaluations.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(EVAL_COLUMNS), restval="")
        writer.writeheader()
        writer.writerows(rows)
    best = {}
    for by in ("success", "spc"):  # a resumed run ranks its history as it was selected
        ev = PeriodicEvaluation(tmp_path, "ri_gym/DiagonalWall-v0", {}, 10, 2, 0, select=by)
        best[by] = next(int(r["timesteps"]) for r in ev.rows if row_key(r, by) == ev.best)
    assert best == {"success": 100, "spc": 200}
    # an evaluation without SPC ranks below every one with it
    assert row_key({"success_rate": 1.0, "success_cost": 5.0, "spc": ""}, "spc") \
        < row_key(rows[0], "spc")
    cfg = TrainConfig(env_id="ri_gym/DiagonalWall-v0", select="spc")
    assert "--select spc" in command_for(cfg)
    assert "--select" not in command_for(TrainConfig(env_id="ri_gym/DiagonalWall-v0"))
    with pytest.raises(TrainError, match="unknown selection 'arrival'"):
        validate(TrainConfig(env_id="ri_gym/DiagonalWall-v0", select="arrival"))
    with pytest.raises(ValueError, match="unknown selection"):
        PeriodicEvaluation(tmp_path, "ri_gym/DiagonalWall-v0", {}, 10, 2, 0, select="best")


@pytest.mark.slow
def test_rl_zoo3s_own_command_trains_maskable_ppo_too(tmp_path) -> None:
    """rl-zoo3 does not list MaskablePPO: the card's rl-zoo3 command registers it first."""
    import shlex
    import subprocess
    import sys

    run = train("ri_gym/Corridor1D-v0", "ppo_mask", timesteps=128, bc_episodes=0,
                out=str(tmp_path / "run"), **FAST)
    command = json.loads((run / "train_config.json").read_text())["rl_zoo3_command"]
    argv = shlex.split(command)
    assert argv[:2] == ["python", "-c"]
    done = subprocess.run([sys.executable, *argv[1:], "-n", "128", "-f", str(tmp_path / "zoo")],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    (saved,) = (tmp_path / "zoo" / "ppo_mask").glob("*/*.zip")
    assert MaskablePPO.load(saved).num_timesteps >= 128


def test_a_run_trained_behind_the_shield_is_evaluated_and_deployed_behind_it(tmp_path):
    """ShieldedEnv among the training wrappers: the run's evaluations, its card and every
    loader of the model put the chi^2 shield in front of it (the oracle: the same episodes
    evaluated by hand behind the shield, and unshielded, which differ)."""
    from ri_gym.evaluation import ChiSquareShield, SB3Policy, evaluate
    from ri_gym.policy_bench.specs import parse_spec
    from ri_gym.training.train import SHIELD_CLASS

    env_id = "ri_gym/DiagonalWall-v0"
    run = train(env_id, "ppo", timesteps=128, n_envs=1, bc_episodes=0, shaping="none",
                hyperparams={"n_steps": 64, "batch_size": 64, "env_wrapper": [SHIELD_CLASS]},
                out=str(tmp_path / "o"), eval_episodes=4, eval_freq=0, progress=False,
                tensorboard=False)
    with open(run / "evaluations.csv", newline="") as f:
        final = list(csv.DictReader(f))[-1]
    model = PPO.load(run / "model.zip", device="cpu")
    import yaml

    card = yaml.safe_load((run / "model.yml").read_text())
    kwargs = card["env_kwargs"]
    behind = evaluate(env_id, ChiSquareShield(SB3Policy(model)), 4, 100_000, env_kwargs=kwargs)
    bare = evaluate(env_id, SB3Policy(model), 4, 100_000, env_kwargs=kwargs)
    assert float(final["mean_cost"]) == pytest.approx(behind.mean_cost, rel=1e-12)
    assert float(final["collision_rate"]) == behind.collision_rate
    assert (bare.collision_rate, bare.mean_cost) != (behind.collision_rate, behind.mean_cost)
    assert card["shield"] is True
    # the export's selection evaluates the candidates behind it too
    from ri_gym.training.zoo import select_model

    _, rows = select_model(run, episodes=4)
    model_row = next(r for r in rows if r["name"] == "model")
    assert model_row["success_rate"] == behind.success_rate
    assert model_row["arrival_rate"] == behind.arrival_rate
    spec = parse_spec(str(run / "model.zip"))
    assert spec.params["shield"] is True
    assert isinstance(spec.make(env_id), ChiSquareShield)
    # without the wrapper, no shield anywhere
    plain = train(env_id, "ppo", timesteps=64, n_envs=1, bc_episodes=0, shaping="none",
                  hyperparams={"n_steps": 64, "batch_size": 64}, out=str(tmp_path / "p"),
                  **FAST)
    assert "shield" not in yaml.safe_load((plain / "model.yml").read_text())
    assert not isinstance(parse_spec(str(plain / "model.zip")).make(env_id), ChiSquareShield)


def test_a_run_with_masks_is_evaluated_selected_and_deployed_over_the_action_masks(tmp_path):
    """``masks=True`` (``--masks``): the run's evaluations are the model's mode over the
    env's action masks (the oracle: the same episodes evaluated by hand with
    ``SB3Policy(masks=True)``), its card says so and a policy spec of it acts over them."""
    import yaml

    from ri_gym.evaluation import SB3Policy, evaluate
    from ri_gym.policy_bench.specs import parse_spec
    from ri_gym.training.train import TrainConfig, command_for

    env_id = "ri_gym/DiagonalWall-v0"
    run = train(env_id, "ppo", timesteps=64, n_envs=1, bc_episodes=0, shaping="none",
                hyperparams={"n_steps": 64, "batch_size": 64}, out=str(tmp_path / "m"),
                masks=True, eval_episodes=3, eval_freq=0, progress=False, tensorboard=False)
    with open(run / "evaluations.csv", newline="") as f:
        final = list(csv.DictReader(f))[-1]
    card = yaml.safe_load((run / "model.yml").read_text())
    model = PPO.load(run / "model.zip", device="cpu")
    masked = evaluate(env_id, SB3Policy(model, masks=True), 3, 100_000,
                      env_kwargs=card["env_kwargs"])
    assert float(final["mean_cost"]) == pytest.approx(masked.mean_cost, rel=1e-12)
    # this untrained model's unmasked mode stands still until the timeout
    bare = evaluate(env_id, SB3Policy(model), 3, 100_000, env_kwargs=card["env_kwargs"])
    assert bare.timeout_rate == 1.0 and masked.timeout_rate < 1.0
    assert card["masks"] is True and "--masks" in card["commands"]["ri_gym"]
    spec = parse_spec(str(run / "model.zip"))
    assert spec.params["mask"] is True and spec.make(env_id)._policy.masked
    assert "--masks" not in command_for(TrainConfig(env_id=env_id))


def test_the_exports_selection_on_spc_plans_c_ref_per_task_on_random_maps(tmp_path) -> None:
    """On random maps the selection ranks by SPC too (c_ref planned per episode's map), as
    the training evaluations do: the final model's row equals evaluate_with_spc of it."""
    from ri_gym.evaluation import SB3Policy
    from ri_gym.training.callbacks import evaluate_with_spc
    from ri_gym.training.zoo import select_model

    env_id = "ri_gym/RandomObstacles-v0"
    run = train(env_id, "ppo", timesteps=64, n_envs=1, bc_episodes=0, shaping="none",
                hyperparams={"n_steps": 64, "batch_size": 64}, out=str(tmp_path / "r"),
                select="spc", **FAST)
    _, rows = select_model(run, episodes=2)
    final = next(r for r in rows if r["name"] == "model")
    record = json.loads((run / "train_config.json").read_text())
    model = PPO.load(run / "model.zip", device="cpu")
    _, spc = evaluate_with_spc(env_id, SB3Policy(model), 2, 100_000,
                               record["hyperparams"].get("env_kwargs"))
    assert final["spc"] is not None and final["spc"] == pytest.approx(spc, rel=1e-12)


@pytest.mark.parametrize("env_id", ["ri_gym/MultiObstacle-v0", "ri_gym/DiagonalWall-v0"])
def test_the_shield_files_entries_are_ppo_scratchs_behind_the_shield(env_id) -> None:
    """ppo_scratch_shield (the shaping ablation behind the shield) is ppo_scratch's entry
    with ShieldedEnv first and its own budget, and nothing else changed."""
    from ri_gym.training.train import HYPERPARAMS_DIR, SHIELD_CLASS, behind_shield, read_hyperparams

    shielded = read_hyperparams(HYPERPARAMS_DIR / "ppo_scratch_shield.yml", env_id)
    plain = read_hyperparams(HYPERPARAMS_DIR / "ppo_scratch.yml", env_id)
    assert behind_shield(shielded) and not behind_shield(plain)
    assert shielded["env_wrapper"][0] == SHIELD_CLASS
    assert shielded["env_wrapper"][1:] == plain["env_wrapper"]
    drop = ("env_wrapper", "n_timesteps")
    assert {k: v for k, v in shielded.items() if k not in drop} == \
        {k: v for k, v in plain.items() if k not in drop}
    assert shielded["n_timesteps"] < plain["n_timesteps"]
