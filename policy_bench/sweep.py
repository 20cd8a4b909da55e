"""Training sweeps over seeds and hyperparameters, as Ray Tune trials.

A sweep file (YAML or JSON) names the keyword arguments of every trial and what varies::

    out: sweeps/multi_ppo           # each trial trains into <out>/<trial name>
    base:                           # keyword arguments of ri_gym.training.train.train
      env_id: ri_gym/MultiObstacle-v0
      algo: ppo
      timesteps: 200000
      n_envs: 4
      shaping: geodesic
      bc_episodes: 0
    seeds: [0, 1, 2]                # every grid point runs once per seed
    grid:                           # the cartesian product of these lists
      hyperparams.learning_rate: [0.0003, 0.001]   # dotted keys fill nested dicts
      shaping: [none, geodesic]
    train: ri_gym.training.train:train     # optional: the training function (module:function)
    max_concurrent: 2               # optional: trials at once (default: the CPUs)

Each trial calls ``train(**kwargs) -> run_dir`` with ``seed`` and ``out`` added; the
training package is imported inside the trial (in the Ray worker), never here. Each trial
gets one CPU and one torch thread. ``--backend local`` runs the trials one after another
in this process, with nothing of Ray. :func:`echo_train` (``--dry-run``) stands in for the
real training: it writes each trial's keyword arguments to ``<run_dir>/kwargs.json``.
The sweep writes ``<out>/sweep.json`` (atomically): every trial's name, keyword
arguments, run folder, status and error.
"""

from __future__ import annotations

import importlib
import importlib.util
import itertools
import json
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ri_gym.fileio import atomic_write_text

__all__ = ["DEFAULT_TRAIN", "Sweep", "SweepError", "echo_train", "load_sweep", "run_sweep"]

DEFAULT_TRAIN = "ri_gym.training.train:train"
DRY_RUN_TRAIN = "ri_gym.policy_bench.sweep:echo_train"
_KEYS = {"out", "base", "seeds", "grid", "train", "max_concurrent"}


class SweepError(ValueError):
    """A bad sweep file or training function (one line)."""


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep: the trials' keyword arguments, where they go, what trains them."""

    out: Path
    trials: list[dict[str, Any]]
    train: str = DEFAULT_TRAIN
    max_concurrent: int | None = None
    names: list[str] = field(default_factory=list)


def _set(d: dict[str, Any], dotted: str, value: Any) -> None:
    *parents, last = dotted.split(".")
    for p in parents:
        nxt = d.setdefault(p, {})
        if not isinstance(nxt, dict):
            raise SweepError(f"grid key {dotted!r}: {p!r} is not a mapping in base")
        d = nxt
    d[last] = value


def _label(value: Any) -> str:
    text = str(value).replace("/", "-").replace(" ", "")
    return text[:24]


def load_sweep(path: str | os.PathLike[str], *, out: str | None = None) -> Sweep:
    """Read and check a sweep file.

    Raises:
        SweepError: On a missing file, bad YAML/JSON or a bad field.
    """
    import copy

    import yaml

    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"sweep file {str(p)!r} not found") from None
    except (OSError, yaml.YAMLError) as exc:
        raise SweepError(
            f"{p}: not a readable sweep file ({' '.join(str(exc).split())})"
        ) from None
    if not isinstance(data, dict):
        raise SweepError(f"{p}: a sweep file is a mapping with base, seeds and grid")
    unknown = sorted(set(data) - _KEYS)
    if unknown:
        raise SweepError(f"{p}: unknown key(s) {', '.join(map(repr, unknown))} "
                         f"(known: {', '.join(sorted(_KEYS))})")
    base = data.get("base") or {}
    if not isinstance(base, dict):
        raise SweepError(f"{p}: base must be a mapping of keyword arguments")
    seeds = data.get("seeds", [0])
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        seeds = [seeds]
    if not (isinstance(seeds, list) and seeds and all(
            isinstance(s, int) and not isinstance(s, bool) for s in seeds)):
        raise SweepError(f"{p}: seeds must be a non-empty list of integers")
    grid = data.get("grid") or {}
    if not isinstance(grid, dict) or not all(
            isinstance(v, list) and v for v in grid.values()):
        raise SweepError(f"{p}: grid must map keys to non-empty lists of values")
    for reserved in ("seed", "out"):
        if reserved in base or reserved in grid:
            raise SweepError(f"{p}: {reserved!r} is set by the sweep (use seeds / out)")
    train = str(data.get("train") or DEFAULT_TRAIN)
    if ":" not in train:
        raise SweepError(f"{p}: train must be module:function, got {train!r}")
    max_concurrent = data.get("max_concurrent")
    if max_concurrent is not None and (not isinstance(max_concurrent, int)
                                       or max_concurrent < 1):
        raise SweepError(f"{p}: max_concurrent must be an integer >= 1")
    folder = Path(out or data.get("out") or "sweeps")
    trials, names = [], []
    keys = list(grid)
    for i, point in enumerate(itertools.product(*(grid[k] for k in keys))):
        for seed in seeds:
            kwargs = copy.deepcopy(base)
            for k, v in zip(keys, point, strict=True):
                _set(kwargs, k, v)
            parts = [f"{k.split('.')[-1]}={_label(v)}" for k, v in zip(keys, point, strict=True)]
            name = "_".join([f"t{i:03d}", *parts, f"seed={seed}"])
            kwargs["seed"] = seed
            kwargs["out"] = str(folder / name)
            trials.append(kwargs)
            names.append(name)
    return Sweep(folder, trials, train, max_concurrent, names)


def _resolve(train: str) -> Callable[..., Any]:
    module, _, func = train.partition(":")
    fn = getattr(importlib.import_module(module), func, None)
    if not callable(fn):
        raise SweepError(f"{module!r} has no function {func!r}")
    return fn


def check_train(train: str) -> None:
    """Check that ``train``'s module can be found, without importing it.

    Raises:
        SweepError: If the module does not exist.
    """
    module = train.partition(":")[0]
    try:
        found = importlib.util.find_spec(module)
    except (ImportError, ValueError):
        found = None
    if found is None:
        hint = (" (the training package does not provide it yet)"
                if module.startswith("training") else "")
        raise SweepError(f"the training function {train!r} is not available{hint}")


def run_trial(train: str, kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """One trial in this process: one torch thread, then ``train(**kwargs)``."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover - torch is a dependency
        pass
    fn = _resolve(train)  # the training package is imported here, lazily
    run_dir = fn(**dict(kwargs))
    return {"run_dir": str(run_dir)}


def echo_train(**kwargs: Any) -> str:
    """A stand-in for ``ri_gym.training.train.train``: write the kwargs, return the run folder."""
    run_dir = Path(kwargs["out"])
    atomic_write_text(run_dir / "kwargs.json", json.dumps(kwargs, indent=1, sort_keys=True))
    return str(run_dir)


def _tune_trial(config: dict[str, Any]) -> dict[str, Any]:
    trial = config["trial"]
    return run_trial(trial["train"], trial["kwargs"])


def run_sweep(sweep: Sweep, *, backend: str = "ray", address: str | None = None,
              on_trial: Callable[[], None] | None = None) -> dict[str, Any]:
    """Run every trial; write and return the summary (``<out>/sweep.json``).

    Raises:
        SweepError: If the training function cannot be found.
        RayBackendError: If Ray is missing or the cluster cannot be reached.
    """
    check_train(sweep.train)
    out = sweep.out.resolve()
    rows: list[dict[str, Any]] = []
    if backend == "local":
        for name, kwargs in zip(sweep.names, sweep.trials, strict=True):
            row: dict[str, Any] = {"name": name, "kwargs": kwargs}
            try:
                row.update(run_trial(sweep.train, kwargs), status="ok")
            except Exception as exc:  # a failed trial does not stop the sweep
                row.update(status="error", error=f"{type(exc).__name__}: {exc}")
            rows.append(row)
            if on_trial is not None:
                on_trial()
    elif backend == "ray":
        rows = _run_tune(sweep, out, address, on_trial)
    else:
        raise SweepError(f"unknown backend {backend!r} (local or ray)")
    summary = {"format": "ri-gym-sweep", "version": 1, "train": sweep.train,
               "backend": backend, "trials": rows,
               "failed": sum(r["status"] != "ok" for r in rows)}
    atomic_write_text(out / "sweep.json", json.dumps(summary, indent=1, default=str) + "\n")
    return summary


def _run_tune(sweep: Sweep, out: Path, address: str | None,
              on_trial: Callable[[], None] | None) -> list[dict[str, Any]]:
    from ri_gym.policy_bench.ray_backend import init_ray

    init_ray(address)
    from ray import tune

    configs = [{"train": sweep.train, "kwargs": {**k, "out": str(Path(k["out"]).resolve())},
                "name": n} for n, k in zip(sweep.names, sweep.trials, strict=True)]
    tuner = tune.Tuner(
        tune.with_resources(_tune_trial, {"cpu": 1}),
        param_space={"trial": tune.grid_search(configs)},
        tune_config=tune.TuneConfig(max_concurrent_trials=sweep.max_concurrent),
        run_config=tune.RunConfig(name="tune", storage_path=str(out), verbose=0),
    )
    grid = tuner.fit()
    rows = []
    for i in range(len(grid)):
        result = grid[i]
        cfg = result.config["trial"] if result.config else {}
        row: dict[str, Any] = {"name": cfg.get("name"), "kwargs": cfg.get("kwargs")}
        if result.error is not None:
            lines = [ln.strip() for ln in str(result.error).splitlines() if ln.strip()]
            row.update(status="error", error=(lines[-1] if lines else "failed")[:500])
        else:
            row.update(status="ok", run_dir=(result.metrics or {}).get("run_dir"))
        rows.append(row)
        if on_trial is not None:
            on_trial()
    order = {n: i for i, n in enumerate(sweep.names)}
    rows.sort(key=lambda r: order.get(r["name"], len(order)))
    return rows
