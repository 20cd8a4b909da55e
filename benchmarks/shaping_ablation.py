r"""The shaping ablation from scratch: how fast PPO learns under each potential.

For each group of run folders (``--runs LABEL=DIR,DIR,...``; e.g. ``none``, ``geodesic``,
``rrt``, trained with ``ri-gym train --hyperparams ppo_scratch --shaping KIND --seed S``),
it reads the training episodes of every ``Monitor`` CSV in order of their end time (the
timestep of an episode's end is the sum of the lengths of the episodes that ended before
it, over all envs) and reports the first timestep at which the success rate of the last
``--window`` training episodes reaches ``--target``, and the last evaluation of the run
(``evaluations.csv``: success, arrival, cost of successes). Mean over seeds, and each
seed. ``--figure`` draws the evaluations of each group, mean and bootstrap band
(:func:`ri_gym.training.curves.plot_seeds`). ``--versus LABEL`` adds, for every other
group, the difference of its mean timesteps to the target from ``LABEL``'s, with Welch's
95 % interval over the seeds (:func:`ri_gym.policy_bench.stats.mean_difference_ci`; the
seeds that reached the target, counted in the line).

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
    parser.add_argument("--versus", default=None, metavar="LABEL",
                        help="compare every other group's timesteps to the target with it")
    args = parser.parse_args(argv)
    groups: dict[str, list[Path]] = {}
    for item in args.runs:
        label, _, folders = item.partition("=")
        groups[label] = [Path(p) for p in folders.split(",") if p]
    if args.versus is not None and args.versus not in groups:
        parser.error(f"--versus {args.versus!r} names no --runs group")
    # timesteps to the target per run (nan: never), read once for the table and --versus
    hits_of = {label: [steps_to(r, args.target, args.window) for r in runs]
               for label, runs in groups.items()}
    print(f"| shaping | seeds | timesteps to {args.target:.0%} training success "
          f"(last {args.window} episodes), mean (per seed) | final evaluation: success "
          "| arrival | cost of successes |")
    print("|---|---:|---|---:|---:|---:|")
    for label, runs in groups.items():
        hits = hits_of[label]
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
    if args.versus is not None:
        from ri_gym.policy_bench.stats import mean_difference_ci

        reached_of = {label: [h for h in hits if math.isfinite(h)]
                      for label, hits in hits_of.items()}
        base = reached_of[args.versus]
        print()
        for label, hits in reached_of.items():
            if label == args.versus or not hits or not base:
                continue
            diff, low, high = mean_difference_ci(hits, base)
            print(f"- `{label}` - `{args.versus}`, timesteps to {args.target:.0%}: "
                  f"{diff:+,.0f} [{low:+,.0f}, {high:+,.0f}] ({len(hits)} and {len(base)} "
                  f"seeds, Welch's 95 % CI; {diff / np.mean(base):+.0%})")
    if args.figure is not None:
        from ri_gym.training.curves import plot_seeds

        env_id = _env_id(next(iter(groups.values()))[0])
        plot_seeds({k: [str(p) for p in v] for k, v in groups.items()}, args.figure, None,
                   f"PPO from scratch on {env_id}: shaping ablation")
    return 0


def _env_id(run: Path) -> str:
    """The env id a run trained on (its ``train_config.json``), without the namespace."""
    import json

    try:
        env_id = json.loads((run / "train_config.json").read_text())["config"]["env_id"]
    except (OSError, ValueError, KeyError):
        return "?"
    return str(env_id).split("/")[-1]


if __name__ == "__main__":
    raise SystemExit(main())
