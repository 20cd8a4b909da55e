"""``ri-gym reproduce``: the paper's three experiments, with figures and a Markdown table.

A thin layer on :func:`ri_gym.reproduction.reproduce.reproduce`; a progress bar over the planner
runs goes to stderr.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover - the experiments are imported when run
    from ri_gym.reproduction.reproduce import ReproduceConfig

#: Keep in step with ``ri_gym.reproduction.reproduce.EXPERIMENTS`` (not imported: --help
#: stays cheap).
EXPERIMENT_NAMES = "1d,wall,multi"

__all__ = ["add_parser", "config_from_args", "run"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``reproduce`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "reproduce",
        help="run the paper's three experiments",
        description="Reproduce the RI-RRT* paper's experiments (1-D wedge, diagonal wall, "
        "multiple obstacles); write results.json, results.md and PNG figures.",
    )
    p.add_argument("--quick", action="store_true",
                   help="a small budget (under 5 minutes on 2 cores)")
    p.add_argument("--out", default="results/reproduction", metavar="DIR", help="output folder")
    p.add_argument("--seeds", type=int, default=None, metavar="K",
                   help="runs (1-D) and seeds (wall, multi) per experiment "
                   "(default: the paper's 100/10/10; smaller with --quick)")
    p.add_argument("--experiments", default=EXPERIMENT_NAMES, metavar="LIST",
                   help=f"comma-separated subset of {EXPERIMENT_NAMES}")
    p.add_argument("--nodes", type=int, default=None, metavar="N",
                   help="override the tree size of every experiment (for smoke tests)")
    p.add_argument("--workers", type=int, default=1, metavar="W",
                   help="processes to spread the runs over (default 1)")
    p.add_argument("--no-smooth", action="store_true",
                   help="raw plans only: no smoothing in any experiment (the wall's planned "
                        "and forced corridors then compare raw plans)")
    p.add_argument("--preset", choices=("both", "default", "paper"), default="both",
                   help="'both' (default): every experiment with the default planner, and "
                        "the paper preset (Algorithm 1 alone) on a few seeds next to it; "
                        "'default' or 'paper': that preset only, in full")
    return p


def config_from_args(args: argparse.Namespace) -> ReproduceConfig:
    """Build the :class:`ReproduceConfig` that the arguments describe.

    Raises:
        ValueError: On an unknown experiment or a non-positive count.
    """
    from ri_gym.reproduction.reproduce import FULL, QUICK, ReproduceConfig, parse_experiments

    budget = QUICK if args.quick else FULL
    if args.seeds is not None:
        budget = budget.with_seeds(args.seeds)
    if args.nodes is not None:
        if args.nodes < 2:
            raise ValueError(f"--nodes must be >= 2, got {args.nodes}")
        budget = replace(budget, nodes_1d=args.nodes, nodes_wall=args.nodes,
                         nodes_multi=args.nodes)
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    return ReproduceConfig(
        out=Path(args.out),
        budget=budget,
        experiments=parse_experiments(args.experiments),
        workers=min(args.workers, os.cpu_count() or 1),
        smooth=not args.no_smooth,
        quick=bool(args.quick),
        presets={"both": ("default", "paper"), "default": ("default",),
                 "paper": ("paper",)}[getattr(args, "preset", "both")],
    )


def run(args: argparse.Namespace) -> int:
    """Run ``ri-gym reproduce``; print the Markdown table and where the files are."""
    from tqdm import tqdm

    from ri_gym.reproduction.reproduce import reproduce, results_markdown, task_count

    config = config_from_args(args)
    with tqdm(total=task_count(config), unit="run", file=sys.stderr, leave=False,
              dynamic_ncols=True, disable=None) as bar:
        results = reproduce(config, on_run_done=lambda: bar.update(1))
    print(results_markdown(results))
    print(f"wrote {config.out / 'results.json'}, {config.out / 'results.md'} and "
          f"{len(results['figures'])} figure(s) in {results['seconds']:.1f} s")
    return 0
