"""Training sweeps: the file format, the trials' keyword arguments, local and Ray Tune."""

from __future__ import annotations

import json
import sys
import types

import pytest

from ri_gym.cli import main as cli
from ri_gym.policy_bench.sweep import SweepError, load_sweep, run_sweep


@pytest.fixture(scope="module", autouse=True)
def _stop_ray_after_this_module():
    yield
    ray = sys.modules.get("ray")
    if ray is not None and ray.is_initialized():
        ray.shutdown()


SWEEP = """
base:
  env_id: ri_gym/MultiObstacle-v0
  algo: ppo
  timesteps: 1000
  n_envs: 2
  shaping: geodesic
  bc_episodes: 0
  hyperparams: {gamma: 0.99}
seeds: [0, 1]
grid:
  hyperparams.learning_rate: [0.0003, 0.001]
"""


@pytest.fixture
def sweep_file(tmp_path):
    path = tmp_path / "sweep.yml"
    path.write_text(SWEEP + f"out: {tmp_path / 'runs'}\n")
    return path


def test_trials_are_the_grid_times_the_seeds(sweep_file, tmp_path) -> None:
    sweep = load_sweep(sweep_file)
    assert len(sweep.trials) == 4
    lrs = sorted({t["hyperparams"]["learning_rate"] for t in sweep.trials})
    assert lrs == [0.0003, 0.001]
    assert all(t["hyperparams"]["gamma"] == 0.99 for t in sweep.trials)
    assert sorted(t["seed"] for t in sweep.trials) == [0, 0, 1, 1]
    assert len({t["out"] for t in sweep.trials}) == 4
    assert all(t["out"].startswith(str(tmp_path / "runs")) for t in sweep.trials)


@pytest.mark.parametrize(
    "text,fragment",
    [("- 1\n- 2\n", "a sweep file is a mapping"),
     ("bogus: 1\n", "unknown key(s) 'bogus'"),
     ("seeds: [a]\n", "seeds must be a non-empty list of integers"),
     ("grid: {lr: 3}\n", "grid must map keys to non-empty lists"),
     ("base: {seed: 1}\n", "'seed' is set by the sweep"),
     ("train: nocolon\n", "train must be module:function")],
)
def test_bad_sweep_files(tmp_path, text, fragment) -> None:
    path = tmp_path / "bad.yml"
    path.write_text(text)
    with pytest.raises(SweepError) as info:
        load_sweep(path)
    assert fragment in str(info.value)
    with pytest.raises(SweepError, match="not found"):
        load_sweep(tmp_path / "none.yml")


def test_local_sweep_calls_training_train_lazily(sweep_file, tmp_path, monkeypatch) -> None:
    calls = []

    def fake_train(**kwargs):
        calls.append(kwargs)
        return kwargs["out"]

    package = types.ModuleType("training")
    package.__path__ = []  # type: ignore[attr-defined]
    module = types.ModuleType("ri_gym.training.train")
    module.train = fake_train  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "training", package)
    monkeypatch.setitem(sys.modules, "ri_gym.training.train", module)
    monkeypatch.setattr("ri_gym.policy_bench.sweep.check_train", lambda train: None)
    summary = run_sweep(load_sweep(sweep_file), backend="local")
    assert summary["failed"] == 0 and len(calls) == 4
    assert set(calls[0]) == {"env_id", "algo", "timesteps", "n_envs", "shaping",
                             "bc_episodes", "hyperparams", "seed", "out"}
    written = json.loads((tmp_path / "runs" / "sweep.json").read_text())
    assert [t["run_dir"] for t in written["trials"]] == [c["out"] for c in calls]


def test_missing_training_function_is_one_line(sweep_file, capsys) -> None:
    path = sweep_file.parent / "missing.yml"
    path.write_text(SWEEP + "train: no_such_training_pkg.train:train\n")
    code = cli.main(["sweep", str(path), "--backend", "local"])
    err = capsys.readouterr().err
    assert code == 2 and "is not available" in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
@pytest.mark.xdist_group("ray")  # one local Ray per worker: both on the same one
def test_ray_tune_sweep_dry_run(local_ray, sweep_file, tmp_path, capsys) -> None:
    code = cli.main(["sweep", str(sweep_file), "--dry-run"])
    out = capsys.readouterr().out
    assert code == 0, out
    summary = json.loads((tmp_path / "runs" / "sweep.json").read_text())
    assert summary["backend"] == "ray" and summary["failed"] == 0
    for trial in summary["trials"]:
        written = json.loads((tmp_path / "runs" / trial["name"] / "kwargs.json").read_text())
        assert written["seed"] == trial["kwargs"]["seed"]
