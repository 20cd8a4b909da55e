"""Run-management callbacks of training: progress, checkpoints, evaluation.

They serve :func:`ri_gym.training.train.train`.

All three act at the start of a rollout, when the model holds every update so far and
``num_timesteps`` is a whole number of rollouts, so a checkpoint taken there resumes to
exactly the timestep count of an uninterrupted run. Every file is written atomically
(temporary file or folder, then ``os.replace``).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import pickle
import random
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from ri_gym.baselines.reference import episode_spc, reference_cost
from ri_gym.evaluation import ChiSquareShield, EvaluationSummary, Policy, SB3Policy, rollout
from ri_gym.fileio import atomic_write, atomic_write_text

__all__ = ["AtomicCheckpoint", "PeriodicEvaluation", "ProgressBar", "latest_checkpoint",
           "SELECTIONS", "row_key", "selection_key"]

#: Columns of ``evaluations.csv``.
EVAL_COLUMNS = (
    "timesteps",
    "episodes",
    "success_rate",
    "arrival_rate",
    "spc",
    "collision_rate",
    "timeout_rate",
    "mean_return",
    "mean_cost",
    "success_cost",
    "success_bits",
)


#: What ``best_model.zip`` and the zoo's export select on (:func:`selection_key`).
SELECTIONS = ("success", "spc")


def selection_key(success: float, cost: float, spc: float = math.nan,
                  by: str = "success") -> tuple[float, ...]:
    """How evaluations rank for ``best_model.zip`` and the zoo's export.

    ``by="success"``: by success rate, then by the lower cost of successes (``nan``, no
    success, ranks last). ``by="spc"``: by SPC (arrival weighted by ``c_ref / cost``, the
    benchmark's headline metric), then as ``"success"``; a missing SPC ranks last.

    >>> selection_key(1.0, 10.7) > selection_key(0.985, 9.77)
    True
    >>> selection_key(1.0, 10.7, 0.806, "spc") > selection_key(0.985, 9.77, 0.857, "spc")
    False
    """
    if by not in SELECTIONS:
        raise ValueError(f"unknown selection {by!r}: one of {', '.join(SELECTIONS)}")
    key = (float(success), -float(cost) if math.isfinite(float(cost)) else -math.inf)
    if by == "spc":
        return (float(spc) if math.isfinite(float(spc)) else -math.inf, *key)
    return key


def row_key(row: Mapping[str, Any], by: str = "success") -> tuple[float, ...]:
    """:func:`selection_key` of an evaluation row (a CSV row's or a card's).

    A missing or empty ``success_cost`` means no success, a missing or empty ``spc`` no SPC.
    """
    def number(key: str) -> float:
        value = row.get(key)
        return math.nan if value in (None, "") else float(value)

    return selection_key(float(row["success_rate"]), number("success_cost"), number("spc"), by)


def atomic_save_model(model: Any, path: Path) -> None:
    """``model.save`` to ``path`` atomically (:func:`ri_gym.fileio.atomic_write`)."""
    atomic_write(path, model.save)


class ProgressBar(BaseCallback):
    """A tqdm bar over the run's timesteps (resumed runs start where they stopped).

    The bar opens at the first environment step, after what runs at the start of training
    (behaviour cloning shows its own bar), so its rate and time estimate are the RL
    phase's. An algorithm that rolls out past the requested total (PPO finishes its last
    rollout) stretches the bar to the count it really reached.
    """

    def __init__(self, total: int, desc: str = "training") -> None:
        super().__init__()
        self.total = int(total)
        self.desc = desc
        self._bar: Any = None

    def _on_step(self) -> bool:
        if self._bar is None:
            from tqdm.auto import tqdm

            start = max(0, int(self.model.num_timesteps) - int(self.model.n_envs))
            self._bar = tqdm(total=max(self.total, start), initial=start, desc=self.desc,
                             unit="step", dynamic_ncols=True)
        steps = int(self.model.num_timesteps)
        if steps > self._bar.total:
            self._bar.total = steps
        self._bar.update(steps - self._bar.n)
        return True

    def _on_training_end(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _rng_state(model: Any) -> dict[str, Any]:
    envs = getattr(model.get_env(), "envs", [])
    return {
        "torch": th.get_rng_state(),
        "numpy": np.random.get_state(),
        "random": random.getstate(),
        "envs": [e.unwrapped.np_random.bit_generator.state for e in envs],
        "action_space": [e.action_space.np_random.bit_generator.state for e in envs],
        "num_timesteps": int(model.num_timesteps),
        "episode_num": int(getattr(model, "_episode_num", 0)),
    }


def restore_rng_state(model: Any, state: dict[str, Any]) -> None:
    """Put back the generators a checkpoint saved (torch, numpy, random, every sub-env)."""
    th.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])
    random.setstate(state["random"])
    envs = getattr(model.get_env(), "envs", [])
    for env, s in zip(envs, state.get("envs", []), strict=False):
        env.unwrapped.np_random.bit_generator.state = s
    for env, s in zip(envs, state.get("action_space", []), strict=False):
        env.action_space.np_random.bit_generator.state = s
    model._episode_num = int(state.get("episode_num", 0))


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The newest complete checkpoint folder of a run, or ``None``."""
    pointer = run_dir / "checkpoints" / "latest.json"
    if not pointer.is_file():
        return None
    try:
        name = json.loads(pointer.read_text())["folder"]
    except (ValueError, KeyError, TypeError):
        return None
    folder = run_dir / "checkpoints" / str(name)
    return folder if (folder / "model.zip").is_file() else None


class AtomicCheckpoint(BaseCallback):
    """Every ``freq`` timesteps: model (with optimiser), replay buffer and RNG state.

    Each checkpoint is a folder ``checkpoints/step_<N>`` written under a temporary name
    and renamed when complete; ``checkpoints/latest.json`` then points at it (replaced
    atomically). The two newest folders are kept.
    """

    def __init__(self, run_dir: Path, freq: int, keep: int = 2) -> None:
        super().__init__()
        self.root = Path(run_dir) / "checkpoints"
        self.freq = int(freq)
        self.keep = int(keep)
        self._last = 0

    def _on_training_start(self) -> None:
        self._last = int(self.model.num_timesteps)

    def save(self) -> Path:
        """Write a checkpoint now and return its folder."""
        step = int(self.model.num_timesteps)
        name = f"step_{step:012d}"
        final = self.root / name
        self.root.mkdir(parents=True, exist_ok=True)
        if final.exists():
            return final
        tmp = Path(tempfile.mkdtemp(dir=self.root, prefix=f".{name}-"))
        try:
            self.model.save(tmp / "model.zip")
            if hasattr(self.model, "save_replay_buffer") and getattr(
                self.model, "replay_buffer", None
            ) is not None:
                self.model.save_replay_buffer(tmp / "replay_buffer.pkl")
            with open(tmp / "state.pkl", "wb") as f:
                pickle.dump(_rng_state(self.model), f)
            os.replace(tmp, final)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        pointer = json.dumps({"folder": name, "timesteps": step})
        atomic_write_text(self.root / "latest.json", pointer)
        old = sorted(p for p in self.root.glob("step_*") if p.is_dir())
        for p in old[: max(0, len(old) - self.keep)]:
            shutil.rmtree(p, ignore_errors=True)
        return final

    def _on_rollout_start(self) -> None:
        if self.freq > 0 and self.model.num_timesteps - self._last >= self.freq:
            self._last = int(self.model.num_timesteps)
            self.save()

    def _on_step(self) -> bool:
        return True


def deployed(model: Any, shield: bool = False, masks: bool = False) -> Policy:
    """The model as a policy, as a run evaluates it and the zoo runs it.

    Behind the chi^2 shield when it trained behind it
    (:class:`ri_gym.evaluation.shield.ShieldedEnv`; its card's ``shield``), over the
    env's action masks when its run was selected over them (``--masks``; ``masks``).
    """
    policy: Policy = SB3Policy(model, masks=True if masks else None)
    return ChiSquareShield(policy) if shield else policy


def evaluate_with_spc(env_id: str, policy: Policy, episodes: int, seed: int,
                      env_kwargs: Mapping[str, Any] | None = None,
                      ) -> tuple[EvaluationSummary, float]:
    """``episodes`` episodes from reset seed ``seed``: their summary and their mean SPC.

    Each episode's ``c_ref`` is :func:`ri_gym.baselines.reference.reference_cost` of its own
    map and alpha (planned once per map and alpha, so on random maps once per task), as
    the training evaluations and the export's selection on SPC both rank models.
    """
    import gymnasium as gym

    env = gym.make(env_id, **dict(env_kwargs or {}))
    results, spcs = [], []
    try:
        for k in range(seed, seed + episodes):
            r = rollout(env, policy, k)
            results.append(r)
            c_ref = reference_cost(env.unwrapped.map, env.unwrapped.alpha,  # type: ignore[attr-defined]
                                   env_id)
            spcs.append(episode_spc({"arrival": r.arrival, "cost": r.cost}, c_ref))
    finally:
        env.close()
    return EvaluationSummary.from_results(results), math.fsum(spcs) / len(spcs)


class PeriodicEvaluation(BaseCallback):
    """Every ``freq`` timesteps: evaluate on a separate, seeded env; keep the best model.

    Rows go to ``evaluations.csv`` (rewritten atomically); the best model by success
    rate, then mean cost of successful episodes, to ``best_model.zip``. The model as a
    fresh run starts (after cloning, when it clones) goes to ``start_model.zip``: the
    reference a run must not end below.

    Args:
        run_dir: The run folder.
        env_id: The env id (made with ``env_kwargs``, without the training wrappers: the
            true, unshaped costs).
        env_kwargs: Its keyword arguments.
        freq: Evaluation period [timesteps].
        episodes: Episodes per evaluation (reset seeds ``seed, seed + 1, ...``).
        seed: First reset seed.
        select: What ``best_model.zip`` is selected on (:func:`selection_key`'s ``by``).
        shield: Evaluate the model behind the chi^2 shield
            (:class:`ri_gym.evaluation.ChiSquareShield`), as a run trained behind it
            (:class:`ri_gym.evaluation.shield.ShieldedEnv`) is deployed.
        masks: Evaluate the model's mode over the env's action masks
            (``SB3Policy(masks=True)``), as a run with ``masks`` is deployed.
    """

    def __init__(
        self,
        run_dir: Path,
        env_id: str,
        env_kwargs: dict[str, Any],
        freq: int,
        episodes: int,
        seed: int,
        select: str = "success",
        shield: bool = False,
        masks: bool = False,
    ) -> None:
        super().__init__()
        self.shield = bool(shield)
        self.masks = bool(masks)
        self.run_dir = Path(run_dir)
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs)
        self.freq = int(freq)
        self.episodes = int(episodes)
        self.seed = int(seed)
        selection_key(0.0, math.nan, by=select)  # refuses an unknown selection
        self.select = select
        self.rows: list[dict[str, Any]] = []
        self._last = -1
        self.best: tuple[float, ...] | None = None
        path = self.run_dir / "evaluations.csv"
        if path.is_file():  # resumed: keep the history and the best so far
            with open(path, newline="") as f:
                self.rows = [dict(r) for r in csv.DictReader(f)]
            for r in self.rows:
                self._consider(row_key(r, self.select))

    def _consider(self, key: tuple[float, ...]) -> bool:
        if self.best is None or key > self.best:
            self.best = key
            return True
        return False

    def _episodes(self) -> tuple[EvaluationSummary, float]:
        """This evaluation's episodes: their summary and their mean SPC."""
        policy = deployed(self.model, self.shield, self.masks)
        return evaluate_with_spc(self.env_id, policy, self.episodes, self.seed,
                                 self.env_kwargs)

    def evaluate_now(self) -> dict[str, Any]:
        """Run one evaluation, record it, and save the model if it is the best so far."""
        summary, spc = self._episodes()
        row = {
            "timesteps": int(self.model.num_timesteps),
            "episodes": summary.episodes,
            "success_rate": summary.success_rate,
            "arrival_rate": summary.arrival_rate,
            "spc": spc,
            "collision_rate": summary.collision_rate,
            "timeout_rate": summary.timeout_rate,
            "mean_return": summary.mean_return,
            "mean_cost": summary.mean_cost,
            "success_cost": summary.success_cost,
            "success_bits": summary.success_bits,
        }
        self.rows = [r for r in self.rows if int(r["timesteps"]) != row["timesteps"]] + [row]
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(EVAL_COLUMNS))
        writer.writeheader()
        writer.writerows(self.rows)
        atomic_write_text(self.run_dir / "evaluations.csv", buf.getvalue())
        if self._consider(row_key(row, self.select)):
            atomic_save_model(self.model, self.run_dir / "best_model.zip")
        self.logger.record("eval/success_rate", summary.success_rate)
        self.logger.record("eval/arrival_rate", summary.arrival_rate)
        self.logger.record("eval/spc", spc)
        self.logger.record("eval/success_cost", summary.success_cost)
        self.logger.record("eval/mean_cost", summary.mean_cost)
        return row

    def _on_training_start(self) -> None:
        self._last = int(self.model.num_timesteps)
        if self._last == 0:  # the model training starts from (the clone, when cloning)
            atomic_save_model(self.model, self.run_dir / "start_model.zip")
        if self.freq > 0 and not self.rows:
            self.evaluate_now()

    def _on_rollout_start(self) -> None:
        if self.freq > 0 and self.model.num_timesteps - self._last >= self.freq:
            self._last = int(self.model.num_timesteps)
            self.evaluate_now()

    def _on_step(self) -> bool:
        return True
