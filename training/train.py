"""Train an SB3 agent on an ri_gym env: rl-zoo3's experiment manager plus what it lacks.

:func:`train` is a thin layer over :class:`rl_zoo3.exp_manager.ExperimentManager`: the
hyperparameters are rl-zoo3 YAML files keyed by env id (``training/hyperparams/<algo>.yml``;
``env_kwargs``, ``env_wrapper``, ``callback``, ``monitor_kwargs`` and ``normalize`` keys as
rl-zoo3 reads them), rl-zoo3 builds the envs (``DummyVecEnv`` with ``Monitor``), the
wrappers, the callbacks and the model, and saves its ``config.yml``/``args.yml``/
``command.txt``. We add:

* ``--shaping`` (:mod:`ri_gym.training.shaping`, as an ``env_wrapper`` entry, with ``gamma`` set
  to the algorithm's) and ``--bc-episodes``
  (:class:`ri_gym.training.demonstrations.BehaviourCloning`,
  as a ``callback`` entry): both stay in the saved hyperparameters, so rl-zoo3's own
  ``python -m rl_zoo3.train ... --conf-file`` retrains the same thing;
* a run folder of our own layout with our metrics (``evaluations.csv``: success and cost
  on a separate, seeded env), atomic checkpoints with the optimiser, replay buffer and RNG
  state, and :func:`resume` from the last one to the same timestep count (rl-zoo3's
  ``-i`` restarts the timestep counter);
* one-line errors for a bad env id, algorithm, hyperparameter file or action space.

A run folder holds: ``model.zip`` (final), ``best_model.zip`` (best evaluation),
``start_model.zip`` (the model at timestep 0: the clone, when the run clones),
``train_config.json`` (this config, versions, command), ``hyperparams.yml`` (the
resolved hyperparameters, rl-zoo3 format, keyed by env id), ``<EnvName>/`` (rl-zoo3's
config files), ``0.monitor.csv`` ... (one per env: episode return, length, time,
``episode_distance``, ``episode_bits``, ``episode_cost``, ``collision``, ``success``),
``evaluations.csv`` (success, arrival, SPC and cost on the held-out evaluation seeds),
``curves.png`` (those against timesteps), ``model.yml``/``best_model.yml``/
``start_model.yml`` (the cards),
``tb/`` (TensorBoard), ``checkpoints/`` and ``train.log``.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import difflib
import json
import os
import pickle
import shlex
import shutil
import sys
import time
import zipfile
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, replace
from importlib import metadata
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml

from ri_gym.fileio import atomic_write_text, yaml_text

__all__ = ["ALGOS", "HYPERPARAMS_DIR", "TrainConfig", "TrainError", "resume", "train"]

#: Algorithms ``ri-gym train`` offers (rl-zoo3 names), and the action spaces they fit.
#: ``ppo_mask`` is sb3-contrib's ``MaskablePPO``, which reads the env's
#: :meth:`ri_gym.envs.RIEnv.action_masks`; rl-zoo3 does not list it, so
#: :func:`rl_zoo3_algos` adds it to rl-zoo3's table under that name.
ALGOS: dict[str, type[gym.spaces.Space]] = {
    "ppo": gym.spaces.Space,
    "ppo_mask": gym.spaces.Discrete,
    "a2c": gym.spaces.Space,
    "dqn": gym.spaces.Discrete,
    "sac": gym.spaces.Box,
}
#: The default hyperparameter file of an algorithm that shares another's (MaskablePPO
#: takes PPO's hyperparameters).
DEFAULT_HYPERPARAMS = {"ppo_mask": "ppo"}
#: Algorithms of :data:`ALGOS` that rl-zoo3 itself does not know: name -> (module, class).
EXTRA_ALGOS = {"ppo_mask": ("sb3_contrib", "MaskablePPO")}
#: Where the default hyperparameter files live.
HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
#: ``--shaping`` choices.
SHAPINGS = ("none", "geodesic", "rrt")
SHAPING_CLASS = "ri_gym.training.shaping.PotentialShaping"
PENALTY_CLASS = "ri_gym.training.shaping.TrainingPenalty"
BC_CLASS = "ri_gym.training.demonstrations.BehaviourCloning"
#: A training env wrapper that puts the chi^2 shield between the learner and the env: a
#: model trained behind it is evaluated, selected and deployed behind it.
SHIELD_CLASS = "ri_gym.evaluation.shield.ShieldedEnv"
#: Monitor columns our wrappers' info carries at the end of an episode.
MONITOR_KEYWORDS = ("episode_distance", "episode_bits", "episode_cost", "collision", "success")


def monitor_kwargs(append: bool = False) -> str:
    """rl-zoo3's ``monitor_kwargs`` string: our info keywords (appending to old logs)."""
    extra = ", override_existing=False" if append else ""
    return f"dict(info_keywords={MONITOR_KEYWORDS!r}{extra})"


class TrainError(ValueError):
    """A bad training request (one line naming the problem)."""


@dataclass(frozen=True)
class TrainConfig:
    """One training run; every field is a ``ri-gym train`` option."""

    env_id: str
    """A registered ri_gym id, e.g. ``ri_gym/MultiObstacle-v0``."""
    algo: str = "ppo"
    """``ppo``, ``a2c``, ``dqn`` (discrete actions) or ``sac`` (continuous actions)."""
    timesteps: int | None = None
    """Environment steps; ``None``: the hyperparameter file's ``n_timesteps``."""
    seed: int = 0
    """Seed of the model, the envs and the demonstrations."""
    n_envs: int | None = None
    """Parallel envs (``DummyVecEnv``); ``None``: the file's ``n_envs``."""
    env_kwargs: dict[str, Any] | None = None
    """``gymnasium.make`` keyword arguments on top of the file's ``env_kwargs`` (e.g.
    ``{"map": "my_map.json"}`` for ``ri_gym/Map-v0``); they go into the model's card."""
    shaping: str | None = None
    """``none``, ``geodesic`` or ``rrt``; ``None``: as the file says."""
    shaping_scale: float = 1.0
    """Multiplier of the shaping potential (with ``shaping``)."""
    bc_episodes: int | None = None
    """Expert episodes for behaviour cloning (``0``: none); ``None``: as the file says."""
    hyperparams: str | None = None
    """A hyperparameter file (rl-zoo3 YAML keyed by env id) or the name of one of ours
    (``ppo_scratch``: PPO from scratch); ``None``: ours for ``algo``."""
    overrides: dict[str, Any] | None = None
    """Hyperparameters that replace the file's (e.g. ``{"learning_rate": 3e-4}``)."""
    out: str | None = None
    """The run folder; ``None``: ``runs/<EnvName>/<algo>_seed<seed>``."""
    eval_freq: int = 10_000
    """Evaluate every this many timesteps (``0``: only at the start and the end)."""
    eval_episodes: int = 20
    """Episodes per evaluation."""
    eval_seed: int = 100_000
    """First reset seed of the evaluation episodes (training never resets with these)."""
    checkpoint_freq: int = 10_000
    """Checkpoint every this many timesteps (``0``: only at the end)."""
    select: str = "success"
    """What ``best_model.zip`` and the zoo's export select on: ``success`` (success rate,
    then cost of successes) or ``spc`` (SPC, then as ``success``)."""
    masks: bool = False
    """Evaluate, select and deploy the model over the env's action masks (its mode among
    the actions that change something, ``SB3Policy(masks=True)``); the card says
    ``masks: true`` and every loader runs it so (``MODEL.zip@mask``)."""
    progress: bool = True
    """Show a progress bar."""
    tensorboard: bool = True
    """Write TensorBoard logs to ``<run>/tb``."""

    def run_dir(self) -> Path:
        """The run folder this config writes to."""
        if self.out is not None:
            return Path(self.out)
        return Path("runs") / self.env_id.replace("/", "-") / f"{self.algo}_seed{self.seed}"


# ----------------------------------------------------------------- validation
def _check_env(env_id: str) -> str:
    """The registered id ``env_id`` names (any case, short names too)."""
    import ri_gym  # noqa: F401  (registers the ids)
    from ri_gym.envs import resolve_env_id

    try:
        return resolve_env_id(env_id)
    except ValueError as exc:
        raise TrainError(str(exc)) from None


def _hyperparams_file(cfg: TrainConfig) -> Path:
    """The file ``--hyperparams`` names: a path, or the name of one of ours (``ppo_scratch``)."""
    default = HYPERPARAMS_DIR / f"{DEFAULT_HYPERPARAMS.get(cfg.algo, cfg.algo)}.yml"
    path = Path(cfg.hyperparams) if cfg.hyperparams else default
    ours = HYPERPARAMS_DIR / f"{path.stem}.yml"
    if not path.is_file() and cfg.hyperparams and path.name == cfg.hyperparams and ours.is_file():
        return ours
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in HYPERPARAMS_DIR.glob("*.yml")))
        raise TrainError(f"{path}: no such hyperparameter file (ours: {known})")
    return path


def read_hyperparams(path: Path, env_id: str) -> dict[str, Any]:
    """The entry for ``env_id`` (else ``default``) of a rl-zoo3 hyperparameter file.

    Raises:
        TrainError: If the file is not YAML, not a mapping, or has no entry.
    """
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        first = " ".join(str(exc).split())
        raise TrainError(f"{path}: not valid YAML ({first})") from None
    if not isinstance(data, dict):
        raise TrainError(f"{path}: must map env ids to hyperparameters")
    entry = data.get(env_id, data.get("default"))
    if entry is None:
        raise TrainError(f"{path}: no hyperparameters for {env_id!r} (and no 'default')")
    if not isinstance(entry, dict):
        raise TrainError(f"{path}: the entry for {env_id!r} must be a mapping")
    if "n_timesteps" not in entry or "policy" not in entry:
        raise TrainError(f"{path}: the entry for {env_id!r} needs 'n_timesteps' and 'policy'")
    return copy.deepcopy(entry)


def _wrapper_entries(value: Any) -> list[Any]:
    if value is None:
        return []
    return list(value) if isinstance(value, list) else [value]


def _entry_name(entry: Any) -> str:
    return next(iter(entry)) if isinstance(entry, dict) else str(entry)


def resolve_hyperparams(cfg: TrainConfig, entry: dict[str, Any]) -> dict[str, Any]:
    """Apply ``--n-envs``, ``--shaping`` and ``--bc-episodes`` to a file's entry.

    The shaping wrapper's ``gamma`` is set to the algorithm's discount. The result is
    still rl-zoo3's format (``env_wrapper`` and ``callback`` entries).
    """
    hp = copy.deepcopy(entry)
    hp.update(copy.deepcopy(dict(cfg.overrides or {})))
    if cfg.timesteps is not None:
        hp["n_timesteps"] = int(cfg.timesteps)
    if cfg.n_envs is not None:
        hp["n_envs"] = int(cfg.n_envs)
    if cfg.env_kwargs:
        hp["env_kwargs"] = {**dict(hp.get("env_kwargs") or {}), **dict(cfg.env_kwargs)}
    gamma = float(hp.get("gamma", 0.99))
    wrappers = _wrapper_entries(hp.get("env_wrapper"))
    if cfg.shaping is not None:
        # the file's shaping keeps its discount (1: progress shaping) under another potential
        file_shaping = entry_kwargs(wrappers, SHAPING_CLASS) or {}
        wrappers = [w for w in wrappers if _entry_name(w) != SHAPING_CLASS]
        if cfg.shaping != "none":
            scale = float(cfg.shaping_scale) if cfg.shaping_scale != 1.0 else float(
                file_shaping.get("scale", 1.0))
            kwargs = {**file_shaping, "potential": cfg.shaping,
                      "gamma": float(file_shaping.get("gamma", gamma)), "scale": scale}
            wrappers.append({SHAPING_CLASS: kwargs})
    for w in wrappers:
        if _entry_name(w) == SHAPING_CLASS and isinstance(w, dict):
            kw = w[SHAPING_CLASS] or {}
            g = float(kw.get("gamma", 0.99))
            if abs(g - gamma) > 1e-12 and g != 1.0:
                raise TrainError(
                    f"the shaping wrapper's gamma {kw.get('gamma', 0.99)} is neither the "
                    f"algorithm's gamma {gamma} (policy-invariant shaping) nor 1 (progress "
                    "shaping, no reward for standing still)"
                )
    if wrappers:
        hp["env_wrapper"] = wrappers
    else:
        hp.pop("env_wrapper", None)
    callbacks = _wrapper_entries(hp.get("callback"))
    if cfg.bc_episodes is not None:
        old = [c[BC_CLASS] or {} for c in callbacks
               if isinstance(c, dict) and _entry_name(c) == BC_CLASS]
        callbacks = [c for c in callbacks if _entry_name(c) != BC_CLASS]
        if cfg.bc_episodes > 0:  # the file's other cloning settings (nodes, epochs) stay
            kwargs = {**(old[0] if old else {}), "episodes": int(cfg.bc_episodes)}
            if "dagger_episodes" in kwargs:  # DAgger rounds no larger than the cloning
                kwargs["dagger_episodes"] = min(int(kwargs["dagger_episodes"]),
                                                int(cfg.bc_episodes))
            callbacks.insert(0, {BC_CLASS: kwargs})
    if callbacks:
        hp["callback"] = callbacks
    else:
        hp.pop("callback", None)
    hp.setdefault("monitor_kwargs", monitor_kwargs())
    return hp


def validate(cfg: TrainConfig) -> dict[str, Any]:
    """Check a config before anything is written; return the resolved hyperparameters.

    Raises:
        TrainError: Naming the first problem.
    """
    if cfg.algo not in ALGOS:
        close = difflib.get_close_matches(cfg.algo, list(ALGOS), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise TrainError(f"unknown algorithm {cfg.algo!r}{hint}; choose from {', '.join(ALGOS)}")
    _check_env(cfg.env_id)
    if cfg.shaping is not None and cfg.shaping not in SHAPINGS:
        raise TrainError(f"unknown shaping {cfg.shaping!r}; choose from {', '.join(SHAPINGS)}")
    for name in ("timesteps", "n_envs"):
        value = getattr(cfg, name)
        if value is not None and (not isinstance(value, int) or value < 1):
            raise TrainError(f"{name} must be an integer >= 1, got {value!r}")
    if cfg.bc_episodes is not None and cfg.bc_episodes < 0:
        raise TrainError(f"bc_episodes must be >= 0, got {cfg.bc_episodes!r}")
    from ri_gym.training.callbacks import SELECTIONS

    if cfg.select not in SELECTIONS:
        raise TrainError(f"unknown selection {cfg.select!r}: one of {', '.join(SELECTIONS)}")
    if cfg.eval_episodes < 1:
        raise TrainError(f"eval_episodes must be >= 1, got {cfg.eval_episodes!r}")
    hp = resolve_hyperparams(cfg, read_hyperparams(_hyperparams_file(cfg), cfg.env_id))
    env_kwargs = dict(hp.get("env_kwargs") or {})
    try:
        probe = gym.make(cfg.env_id, **env_kwargs)
    except (TypeError, ValueError) as exc:
        raise TrainError(f"cannot make {cfg.env_id} with env_kwargs {env_kwargs}: {exc}") from None
    space = probe.action_space
    probe.close()
    needed = ALGOS[cfg.algo]
    if not isinstance(space, needed):
        kind = "discrete" if needed is gym.spaces.Discrete else "continuous (Box)"
        raise TrainError(
            f"{cfg.algo} needs {kind} actions, but {cfg.env_id} with env_kwargs {env_kwargs} "
            f"has {space}"
        )
    return hp


# ------------------------------------------------------------------- running
def _versions() -> dict[str, str]:
    out = {"python": sys.version.split()[0]}
    for dist in ("ri-gym", "gymnasium", "stable-baselines3", "sb3-contrib", "rl-zoo3", "torch",
                 "numpy", "pymunk"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def command_for(cfg: TrainConfig) -> str:
    """The ``ri-gym train`` command line of a config (options that differ from defaults)."""
    parts = ["ri-gym", "train", "--env", cfg.env_id, "--algo", cfg.algo, "--seed", str(cfg.seed)]
    defaults = TrainConfig(env_id=cfg.env_id)
    for flag, name in (("--timesteps", "timesteps"), ("--n-envs", "n_envs"),
                       ("--shaping", "shaping"), ("--shaping-scale", "shaping_scale"),
                       ("--bc-episodes", "bc_episodes"), ("--hyperparams", "hyperparams"),
                       ("--out", "out"), ("--eval-freq", "eval_freq"),
                       ("--eval-episodes", "eval_episodes"),
                       ("--checkpoint-freq", "checkpoint_freq"), ("--select", "select")):
        value = getattr(cfg, name)
        if value is not None and value != getattr(defaults, name):
            parts += [flag, str(value)]
    if cfg.masks:
        parts.append("--masks")
    if cfg.env_kwargs:
        parts += ["--env-kwargs", *(f"{k}={json.dumps(v)}" for k, v in cfg.env_kwargs.items())]
    return shlex.join(parts)


def rl_zoo3_algos() -> dict[str, Any]:
    """rl-zoo3's algorithm table (``rl_zoo3.utils.ALGOS``) with :data:`EXTRA_ALGOS` added.

    The experiment manager, ``zoo export`` and ``zoo verify`` look algorithms up there.
    """
    import importlib

    from rl_zoo3.utils import ALGOS as zoo_algos

    for name, (module, cls) in EXTRA_ALGOS.items():
        if name not in zoo_algos:
            zoo_algos[name] = getattr(importlib.import_module(module), cls)
    return zoo_algos


def rl_zoo3_command(cfg: TrainConfig, hyperparams_file: str) -> str:
    """rl-zoo3's own command that retrains the same run from a hyperparameter file.

    For an algorithm of :data:`EXTRA_ALGOS` it runs rl-zoo3's ``train()`` after
    :func:`rl_zoo3_algos` has added the algorithm to rl-zoo3's table.
    """
    head = "python -m rl_zoo3.train"
    if cfg.algo in EXTRA_ALGOS:
        head = ('python -c "from ri_gym.training.train import rl_zoo3_algos; rl_zoo3_algos(); '
                'from rl_zoo3.train import train; train()"')
    return (
        f"{head} --algo {cfg.algo} --env {cfg.env_id} "
        f"--gym-packages ri_gym --conf-file {hyperparams_file} --seed {cfg.seed} "
        f"--vec-env dummy --num-threads 1"
    )


def _manager(cfg: TrainConfig, run_dir: Path, hp_file: Path, trained_agent: str) -> Any:
    from rl_zoo3.exp_manager import ExperimentManager

    rl_zoo3_algos()
    args = argparse.Namespace(**{k: v for k, v in asdict(cfg).items()})
    mgr = ExperimentManager(
        args,
        cfg.algo,
        cfg.env_id,
        log_folder=str(run_dir / ".rl_zoo3"),
        tensorboard_log=str(run_dir / "tb") if cfg.tensorboard else "",
        n_timesteps=0,
        eval_freq=-1,  # our evaluation: success and cost, see PeriodicEvaluation
        save_freq=-1,  # our checkpoints: atomic, with RNG state
        config=str(hp_file),
        trained_agent=trained_agent,
        seed=cfg.seed,
        verbose=0,
        vec_env_type="dummy",
        device="cpu",
        show_progress=False,
        hyperparams={"monitor_kwargs": monitor_kwargs(append=True)} if trained_agent else None,
    )
    mgr.save_path = str(run_dir)
    mgr.params_path = str(run_dir / mgr.env_name)
    return mgr


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _write_hyperparams(path: Path, env_id: str, hp: dict[str, Any]) -> None:
    atomic_write_text(path, yaml_text({env_id: hp}, sort_keys=True))


def _run(cfg: TrainConfig, run_dir: Path, hp: dict[str, Any], resume_from: Path | None,
         callbacks: list[Any]) -> Path:
    import torch as th

    from ri_gym.training.callbacks import (
        AtomicCheckpoint,
        PeriodicEvaluation,
        ProgressBar,
        atomic_save_model,
        restore_rng_state,
    )

    th.set_num_threads(1)
    hp_file = run_dir / "hyperparams.yml"
    total = int(hp["n_timesteps"])
    trained = str(resume_from / "model.zip") if resume_from else ""
    with open(run_dir / "train.log", "a", encoding="utf-8") as log, contextlib.redirect_stdout(log):
        try:
            mgr = _manager(cfg, run_dir, hp_file, trained)
            model, _ = mgr.setup_experiment()
        except (TypeError, ValueError, KeyError, AttributeError, ImportError, SyntaxError,
                NameError) as exc:
            what = (f"corrupt checkpoint {trained}" if trained
                    else f"bad hyperparameters in {hp_file}")
            raise TrainError(f"{what}: {type(exc).__name__}: {_one_line(exc)}") from None
        except (zipfile.BadZipFile, EOFError, pickle.UnpicklingError) as exc:
            raise TrainError(f"corrupt checkpoint {trained}: {_one_line(exc)}") from None
    if resume_from is not None:  # (BehaviourCloning skips itself: num_timesteps > 0)
        with open(resume_from / "state.pkl", "rb") as f:
            restore_rng_state(model, pickle.load(f))
    env_kwargs = dict(hp.get("env_kwargs") or {})
    for cb in mgr.callbacks:  # (CloneRegulariser finds the run's start_model.zip there)
        if hasattr(cb, "run_dir") and cb.run_dir is None:
            cb.run_dir = run_dir
    checkpoint = AtomicCheckpoint(run_dir, cfg.checkpoint_freq)
    evaluation = PeriodicEvaluation(run_dir, cfg.env_id, env_kwargs, cfg.eval_freq,
                                    cfg.eval_episodes, cfg.eval_seed, cfg.select,
                                    shield=behind_shield(hp), masks=cfg.masks)
    run_callbacks = [*mgr.callbacks, checkpoint, evaluation, *callbacks]
    if cfg.progress:
        run_callbacks.insert(0, ProgressBar(total, desc=f"{cfg.algo} {cfg.env_id}"))
    remaining = total - int(model.num_timesteps)
    clock = time.perf_counter()
    if remaining > 0:
        model.learn(remaining, callback=run_callbacks, reset_num_timesteps=resume_from is None,
                    tb_log_name="run")
    checkpoint.model = model
    evaluation.model = model
    checkpoint.save()
    if evaluation._last != int(model.num_timesteps):
        evaluation.evaluate_now()
    atomic_save_model(model, run_dir / "model.zip")
    previous = {}
    if (run_dir / "summary.json").is_file():
        with contextlib.suppress(ValueError):
            previous = json.loads((run_dir / "summary.json").read_text())
    bc = [cb.stats for cb in mgr.callbacks if type(cb).__name__ == "BehaviourCloning"]
    summary = {
        "timesteps": int(model.num_timesteps),
        "wall_seconds": round(float(previous.get("wall_seconds", 0.0))
                              + time.perf_counter() - clock, 1),
        "behaviour_cloning": (bc[0] or previous.get("behaviour_cloning")) if bc else None,
        "evaluations": evaluation.rows[-1] if evaluation.rows else None,
        "best": evaluation.best,
    }
    atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=2, default=float))
    write_cards(run_dir, cfg, hp, int(model.num_timesteps), evaluation.rows, evaluation.best)
    if evaluation.rows:
        from ri_gym.training.curves import plot_run

        plot_run(run_dir)  # curves.png: success, arrival, SPC, cost of successes
    with contextlib.suppress(Exception):
        model.get_env().close()
    return run_dir


def behind_shield(hp: dict[str, Any]) -> bool:
    """Whether the run's learner acts through the chi^2 shield (:data:`SHIELD_CLASS`).

    >>> behind_shield({"env_wrapper": ["ri_gym.evaluation.shield.ShieldedEnv"]})
    True
    >>> behind_shield({"env_wrapper": [{"ri_gym.training.shaping.TrainingPenalty": {}}]})
    False
    """
    return any(_entry_name(e) == SHIELD_CLASS for e in _wrapper_entries(hp.get("env_wrapper")))


def entry_kwargs(entries: Any, name: str) -> dict[str, Any] | None:
    """The keyword arguments of the ``name`` entry of an ``env_wrapper``/``callback`` list."""
    for e in _wrapper_entries(entries):
        if _entry_name(e) == name:
            return dict((e[name] if isinstance(e, dict) else None) or {})
    return None


def write_cards(run_dir: Path, cfg: TrainConfig, hp: dict[str, Any], timesteps: int,
                rows: list[dict[str, Any]], best: tuple[float, ...] | None) -> list[Path]:
    """Write ``model.yml`` (and ``best_model.yml``) beside the zips: the model's card.

    A card is what ``ri-gym evaluate`` and ``ri-gym benchmark`` read beside a zip: the env
    id and keyword arguments the model was trained with (so its spaces fit), the algorithm,
    the model's own timesteps, the demonstrations and shaping, the effective
    hyperparameters, the commands and the versions.
    """
    from ri_gym.training.callbacks import row_key

    demonstrations = entry_kwargs(hp.get("callback"), BC_CLASS)
    base: dict[str, Any] = {
        "format": "ri-gym-model-card",
        "env_id": cfg.env_id,
        "algo": cfg.algo,
        "env_kwargs": dict(hp.get("env_kwargs") or {}),
        "trained": {
            "seed": cfg.seed,
            "run_timesteps": int(hp["n_timesteps"]),
            "demonstrations": demonstrations,
            "shaping": entry_kwargs(hp.get("env_wrapper"), SHAPING_CLASS),
        },
        "commands": {"ri_gym": command_for(cfg),
                     "rl_zoo3": rl_zoo3_command(cfg, str(run_dir / "hyperparams.yml"))},
        "hyperparams": hp,
        "versions": _versions(),
    }
    if behind_shield(hp):  # it learned behind the shield: every loader runs it there
        base["shield"] = True
    if cfg.masks:  # it was evaluated and selected over the masks: it runs over them
        base["masks"] = True
    vecnormalize = sorted(run_dir.rglob("vecnormalize.pkl"))
    if vecnormalize:
        base["vecnormalize"] = str(vecnormalize[0].relative_to(run_dir))
    written = []
    cards = [("model", timesteps, rows[-1] if rows else None)]
    if (run_dir / "best_model.zip").is_file() and rows and best is not None:
        chosen = next((r for r in rows if row_key(r, cfg.select) == best), rows[-1])
        cards.append(("best_model", int(float(chosen["timesteps"])), chosen))
    if (run_dir / "start_model.zip").is_file():
        first = next((r for r in rows if int(float(r["timesteps"])) == 0), None)
        cards.append(("start_model", 0, first))
    for name, steps, row in cards:
        card: dict[str, Any] = copy.deepcopy(base)
        suffix = {"model": "", "best_model": "-best", "start_model": "-start"}[name]
        card["name"] = f"{cfg.algo}-{cfg.env_id.split('/')[-1]}{suffix}"
        card["trained"]["timesteps"] = steps
        card["trained"]["pure_clone"] = bool(steps == 0 and demonstrations is not None)
        card["training_evaluation"] = ({k: (v if isinstance(v, (int, float, str)) else str(v))
                                        for k, v in row.items()} if row else None)
        path = run_dir / f"{name}.yml"
        atomic_write_text(path, yaml_text(card))
        written.append(path)
    return written


def train(
    env_id: str,
    algo: str = "ppo",
    *,
    callbacks: list[Any] | None = None,
    on_start: Callable[[dict[str, Any]], None] | None = None,
    **options: Any,
) -> Path:
    """Train one agent; return its run folder (see the module docstring for its files).

    Args:
        env_id: A registered ri_gym id (any case; ``MultiObstacle`` will do).
        algo: ``ppo``, ``a2c``, ``dqn`` or ``sac``.
        callbacks: Extra SB3 callbacks for this run (not saved in its config).
        on_start: Called with the run's record (``train_config.json``: the config, the
            effective hyperparameters, the commands) once it is checked and written.
        **options: Any other :class:`TrainConfig` field; ``hyperparams`` may also be a dict,
            taken as ``overrides`` of the default file.

    Raises:
        TrainError: On a bad request (nothing is written then).
        KeyboardInterrupt: When interrupted; :func:`resume` continues from the last
            checkpoint.
    """
    hyperparams = options.get("hyperparams")
    if isinstance(hyperparams, Mapping):  # a dict: overrides on top of the default file
        options = {**options, "hyperparams": None,
                   "overrides": {**dict(options.get("overrides") or {}), **hyperparams}}
    env_id = _check_env(env_id)
    try:
        cfg = TrainConfig(env_id=env_id, algo=algo, **options)
    except TypeError as exc:
        raise TrainError(f"invalid training option: {exc}") from None
    hp = validate(cfg)
    run_dir = cfg.run_dir()
    if (run_dir / "train_config.json").exists():
        raise TrainError(f"{run_dir} already holds a run: resume it with --resume {run_dir}")
    fresh = not run_dir.exists()
    run_dir.mkdir(parents=True, exist_ok=True)
    _write_hyperparams(run_dir / "hyperparams.yml", cfg.env_id, hp)
    record = {
        "run_dir": str(run_dir),
        "config": asdict(cfg),
        "command": command_for(cfg),
        "rl_zoo3_command": rl_zoo3_command(cfg, str(run_dir / "hyperparams.yml")),
        "argv": list(sys.orig_argv) if hasattr(sys, "orig_argv") else list(sys.argv),
        "versions": _versions(),
        "hyperparams": hp,
    }
    atomic_write_text(run_dir / "train_config.json", json.dumps(record, indent=2, default=str))
    if on_start is not None:
        on_start(record)
    try:
        return _run(cfg, run_dir, hp, None, list(callbacks or []))
    except TrainError:
        if fresh:  # the run never started: leave nothing behind
            shutil.rmtree(run_dir, ignore_errors=True)
        raise


def resume(run_dir: str | os.PathLike[str], *, callbacks: list[Any] | None = None) -> Path:
    """Continue an interrupted run from its last checkpoint, to its planned timesteps.

    The model (with its optimiser), the replay buffer, the timestep counter and the
    generators (torch, numpy, random, every sub-env's) come back from the checkpoint;
    the episodes that were running restart.

    Raises:
        TrainError: If ``run_dir`` holds no run or no checkpoint.
    """
    from ri_gym.training.callbacks import latest_checkpoint

    folder = Path(run_dir)
    config_path = folder / "train_config.json"
    if not config_path.is_file():
        raise TrainError(f"{folder}: no training run here (no train_config.json)")
    try:
        record = json.loads(config_path.read_text())
        cfg = TrainConfig(**record["config"])
    except (ValueError, KeyError, TypeError) as exc:
        raise TrainError(f"{config_path}: corrupt run config ({exc})") from None
    ckpt = latest_checkpoint(folder)
    if ckpt is None:
        raise TrainError(f"{folder}: no checkpoint to resume from")
    cfg = replace(cfg, out=str(folder))
    hp = read_hyperparams(folder / "hyperparams.yml", cfg.env_id)
    return _run(cfg, folder, hp, ckpt, list(callbacks or []))
