"""``ri-gym sweep FILE``: training sweeps over seeds and hyperparameters on Ray Tune.

A thin layer on :mod:`ri_gym.policy_bench.sweep` (the file format is documented there). Exit
codes: 0 every trial trained; 1 some trial failed (listed on stderr, one line each);
2 bad input (a bad sweep file, a missing training function, an unreachable Ray address).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``sweep`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "sweep",
        help="training sweeps over seeds and hyperparameters (Ray Tune)",
        description="Run one training trial per grid point and seed of a sweep file, as "
        "Ray Tune trials with one CPU and one torch thread each; each trial calls "
        "ri_gym.training.train.train(**kwargs) (or the file's train: module:function).",
    )
    p.add_argument("file", metavar="FILE", help="sweep file (YAML or JSON)")
    p.add_argument("--backend", choices=("ray", "local"), default="ray",
                   help="ray: Ray Tune trials (default); local: one after another, no Ray")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="join this Ray cluster (default: start a local Ray)")
    p.add_argument("--out", default=None, metavar="DIR", help="override the file's out")
    p.add_argument("--dry-run", action="store_true",
                   help="train nothing: each trial writes its keyword arguments instead")
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``ri-gym sweep``."""
    from dataclasses import replace

    from tqdm import tqdm

    from ri_gym.policy_bench.sweep import DRY_RUN_TRAIN, SweepError, load_sweep, run_sweep

    if args.ray_address is not None and args.backend != "ray":
        raise SweepError("--ray-address needs --backend ray")
    sweep = load_sweep(args.file, out=args.out)
    if args.dry_run:
        sweep = replace(sweep, train=DRY_RUN_TRAIN)
    with tqdm(total=len(sweep.trials), unit="trial", file=sys.stderr, leave=False,
              dynamic_ncols=True, disable=None) as bar:
        summary = run_sweep(sweep, backend=args.backend, address=args.ray_address,
                            on_trial=lambda: bar.update(1))
    for row in summary["trials"]:
        if row["status"] != "ok":
            print(f"ri-gym sweep: trial {row['name']} failed: {row.get('error')}",
                  file=sys.stderr)
    ok = len(summary["trials"]) - summary["failed"]
    print(f"{ok} of {len(summary['trials'])} trials trained; wrote "
          f"{sweep.out / 'sweep.json'}")
    return 1 if summary["failed"] else 0
