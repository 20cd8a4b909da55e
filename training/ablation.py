"""The training ablation: plain, shaping, BC, shaping + BC, over seeds, against timesteps.

``python -m ri_gym.training.ablation --env ri_gym/Corridor1D-v0 --timesteps 50000 --seeds 3
--out runs/ablation`` trains the four variants of PPO (the hyperparameters of
``training/hyperparams/ppo.yml``, with ``--shaping`` and ``--bc-episodes`` overridden) for
each seed, one run after the other (a finished run is kept, an interrupted one resumed),
then writes ``ablation.png`` (success rate and mean cost of successful episodes against
timesteps, on the runs' held-out evaluation episodes: mean over seeds, band from min to
max) and ``ablation.md`` (each variant's final and best evaluation, mean and spread).
"""

from __future__ import annotations

import argparse
import csv
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from ri_gym.fileio import atomic_write_text

__all__ = ["VARIANTS", "main", "run_ablation", "summarise"]

#: Variant name -> (shaping, behaviour-cloning episodes).
VARIANTS: dict[str, tuple[str, int]] = {
    "plain": ("none", 0),
    "shaping": ("geodesic", 0),
    "bc": ("none", 60),
    "shaping+bc": ("geodesic", 60),
}


def _read(run: Path) -> list[dict[str, float]]:
    path = run / "evaluations.csv"
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def run_ablation(env_id: str, timesteps: int, seeds: int, out: Path, algo: str = "ppo",
                 eval_freq: int = 5000, eval_episodes: int = 30) -> dict[str, list[Path]]:
    """Train every variant for every seed (skipping finished runs, resuming cut ones)."""
    from ri_gym.training.callbacks import latest_checkpoint
    from ri_gym.training.train import resume, train

    runs: dict[str, list[Path]] = {}
    for name, (shaping, bc) in VARIANTS.items():
        for seed in range(seeds):
            run = out / f"{name}_seed{seed}"
            runs.setdefault(name, []).append(run)
            if (run / "model.zip").is_file():
                continue
            if (run / "train_config.json").is_file():
                if latest_checkpoint(run) is not None:
                    resume(run)
                    continue
                shutil.rmtree(run)  # cut before its first checkpoint: start it again
            train(env_id, algo, timesteps=timesteps, seed=seed, shaping=shaping,
                  bc_episodes=bc, out=str(run), eval_freq=eval_freq,
                  eval_episodes=eval_episodes, progress=False)
    return runs


def summarise(runs: dict[str, list[Path]]) -> dict[str, Any]:
    """Per variant: the timesteps, and success/cost curves of every seed."""
    out: dict[str, Any] = {}
    for name, paths in runs.items():
        curves = [_read(p) for p in paths]
        curves = [c for c in curves if c]
        if not curves:
            continue
        n = min(len(c) for c in curves)
        steps = np.array([curves[0][i]["timesteps"] for i in range(n)])
        success = np.array([[c[i]["success_rate"] for i in range(n)] for c in curves])
        cost = np.array([[c[i]["success_cost"] for i in range(n)] for c in curves])
        out[name] = {"timesteps": steps, "success": success, "cost": cost}
    return out


def _fmt(values: np.ndarray, digits: int = 2) -> str:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return "n/a"
    return f"{v.mean():.{digits}f} ({v.min():.{digits}f}-{v.max():.{digits}f})"


def write_report(curves: dict[str, Any], out: Path, env_id: str) -> None:
    """``ablation.png`` and ``ablation.md`` in ``out``."""
    from matplotlib.figure import Figure

    from ri_gym.plotting import save_figure

    fig = Figure(figsize=(11.0, 4.0))
    ax_s, ax_c = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for name, c in curves.items():
        t = c["timesteps"] / 1000.0
        for ax, key in ((ax_s, "success"), (ax_c, "cost")):
            data = c[key]
            with np.errstate(all="ignore"):
                mean = np.nanmean(np.where(np.isfinite(data), data, np.nan), axis=0)
                lo = np.nanmin(np.where(np.isfinite(data), data, np.nan), axis=0)
                hi = np.nanmax(np.where(np.isfinite(data), data, np.nan), axis=0)
            (line,) = ax.plot(t, mean, label=name)
            ax.fill_between(t, lo, hi, color=line.get_color(), alpha=0.2)
    ax_s.set(xlabel="timesteps [k]", ylabel="success rate", title=f"{env_id}: success",
             ylim=(-0.02, 1.02))
    ax_c.set(xlabel="timesteps [k]", ylabel="mean cost of successful episodes",
             title="cost (distance + alpha bits)")
    ax_s.legend(loc="lower right")
    save_figure(fig, out / "ablation.png")
    lines = [
        f"# Ablation on `{env_id}` (PPO; mean over seeds, min-max in brackets)",
        "",
        "| variant | seeds | success at start | final success | final cost | best success "
        "| cost at best |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, c in curves.items():
        s, k = c["success"], c["cost"]
        best = np.argmax(np.where(np.isfinite(k), s - 1e-6 * k, s - 1.0), axis=1)
        rows = np.arange(s.shape[0])
        lines.append(
            f"| {name} | {s.shape[0]} | {_fmt(s[:, 0])} | {_fmt(s[:, -1])} | {_fmt(k[:, -1])} "
            f"| {_fmt(s[rows, best])} | {_fmt(k[rows, best])} |"
        )
    atomic_write_text(out / "ablation.md", "\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    p = argparse.ArgumentParser(prog="python -m ri_gym.training.ablation", description=__doc__)
    p.add_argument("--env", default="ri_gym/Corridor1D-v0")
    p.add_argument("--algo", default="ppo")
    p.add_argument("--timesteps", type=int, default=50_000)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--eval-freq", type=int, default=5000)
    p.add_argument("--eval-episodes", type=int, default=30)
    p.add_argument("--out", type=Path, default=Path("runs/ablation"))
    p.add_argument("--report-only", action="store_true", help="only redraw from finished runs")
    args = p.parse_args(argv)
    if args.report_only:
        runs = {name: [args.out / f"{name}_seed{s}" for s in range(args.seeds)]
                for name in VARIANTS}
    else:
        runs = run_ablation(args.env, args.timesteps, args.seeds, args.out, args.algo,
                            args.eval_freq, args.eval_episodes)
    curves = summarise(runs)
    if not curves or not all(math.isfinite(float(c["timesteps"][-1])) for c in curves.values()):
        print("no finished evaluations to report")
        return 1
    write_report(curves, args.out, args.env)
    print(args.out / "ablation.md")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
