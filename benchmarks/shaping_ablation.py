r"""The shaping ablation from scratch: how fast PPO learns under each potential.

For each group of run folders (``--runs LABEL=DIR,DIR,...``; e.g. ``none``, ``geodesic``,
``rrt``, trained with ``ri-gym train --hyperparams ppo_scratch --shaping KIND --seed S``),
it reads the training episodes of every ``Monitor`` CSV in order of their end time (the
timestep of an episode's end is the sum of the lengths of the episodes that ended before
it, over all envs) and reports the first timestep at which the success rate of the last
``--window`` training episodes reaches ``--target``, and the last evaluation of the run
(``evaluations.csv``: success, arrival, cost of successes). Mean over seeds, and each
seed. ``--figure`` draws the evaluations of each group, mean and bootstrap band
(:func:`ri_gym.training.curves.plot_seeds`).

Usage::

    python benchmarks/shaping_ablation.py --runs none=runs/none_s0,runs/none_s1 \\
        --runs geodesic=runs/geo_s0,runs/geo_s1 --figure docs/figures/shaping_ablation.png
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path
from typing import Any

import numpy as np


def training_success(run: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(timesteps at each episode's end, success 0/1)`` of a run's training episodes."""
    episodes: list[tuple[float, int, float]] = []
    for path in sorted(run.glob("*.monitor.csv")):
        with open(path, newline="") as f:
            next(f)  # the Monitor's JSON header line
            for row in csv.DictReader(f):
                episodes.append((float(row["t"]), int(row["l"]),
                                 1.0 if row.get("success") in ("True", "1", "1.0") else 0.0))
    episodes.sort()
    steps = np.cumsum([e[1] for e in episodes])
    return steps, np.array([e[2] for e in episodes])


def steps_to(run: Path, target: float, window: int) -> float:
    """The first timestep at which the last ``window`` training episodes reach ``target``."""
    steps, success = training_success(run)
    if len(success) < window:
        return math.nan
    rolling = np.convolve(success, np.ones(window) / window, mode="valid")
    hit = np.nonzero(rolling >= target)[0]
    return float(steps[hit[0] + window - 1]) if len(hit) else math.nan


def last_evaluation(run: Path) -> dict[str, Any]:
    """The last row of a run's ``evaluations.csv``."""
    with open(run / "evaluations.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return rows[-1]


def main(argv: list[str] | None = None) -> int:
    """Print the ablation's Markdown table."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--runs", action="append", default=[], metavar="LABEL=DIR,DIR",
                        help="a group of run folders (one per seed; repeatable)")
    parser.add_argument("--target", type=float, default=0.9)
    parser.add_argument("--window", type=int, default=100)
    parser.add_argument("--figure", type=Path, default=None)
    args = parser.parse_args(argv)
    groups: dict[str, list[Path]] = {}
    for item in args.runs:
        label, _, folders = item.partition("=")
        groups[label] = [Path(p) for p in folders.split(",") if p]
    print(f"| shaping | seeds | timesteps to {args.target:.0%} training success "
          f"(last {args.window} episodes), mean (per seed) | final evaluation: success "
          "| arrival | cost of successes |")
    print("|---|---:|---|---:|---:|---:|")
    for label, runs in groups.items():
        hits = [steps_to(r, args.target, args.window) for r in runs]
        finals = [last_evaluation(r) for r in runs]
        reached = [h for h in hits if math.isfinite(h)]
        mean = f"{np.mean(reached):,.0f}" if len(reached) == len(hits) else (
            f"not reached in {len(hits) - len(reached)} of {len(hits)}")
        each = ", ".join("-" if not math.isfinite(h) else f"{h:,.0f}" for h in hits)
        costs = [float(f["success_cost"]) for f in finals if f["success_cost"] not in ("", "nan")]
        cost = f"{np.mean(costs):.3f}" if costs else "-"
        print(f"| `{label}` | {len(runs)} | {mean} ({each}) "
              f"| {np.mean([float(f['success_rate']) for f in finals]):.3f} "
              f"| {np.mean([float(f['arrival_rate']) for f in finals]):.3f} | {cost} |")
    if args.figure is not None:
        from ri_gym.training.curves import plot_seeds

        plot_seeds({k: [str(p) for p in v] for k, v in groups.items()}, args.figure, None,
                   "PPO from scratch on MultiObstacle-v0 (confident goal): shaping ablation")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
