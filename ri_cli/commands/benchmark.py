"""``ri-gym benchmark``: every policy on the same seeds, against RI-RRT*, with CIs.

A thin layer on :func:`ri_gym.policy_bench.benchmark.run_benchmark` and
:func:`ri_gym.policy_bench.report.write_report` (with ``--suite NAME``:
:func:`ri_gym.policy_bench.suite.run_suite` and
:func:`~ri_gym.policy_bench.suite.write_suite_report`, every policy on every map of a map
suite). With no arguments it runs the default suite on the local backend with a progress
bar on stderr. Every argument (env ids, policy
specs, model files, the Ray address) is checked before anything runs, and the files
are written only at the end, so a bad argument or an interrupted run leaves none.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from ri_gym.cli.env_options import MAP_ENV, add_env_options, env_kwargs_from

__all__ = ["add_parser", "config_from_args", "run"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``benchmark`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "benchmark",
        help="compare policies with RI-RRT* on paired seeds",
        description="Run sensing policies on the same episode seeds (paired) and compare "
        "each with RI-RRT* (rrt): rates, cost, distance, bits, return, steps, senses and "
        "compute per episode with 95 % bootstrap CIs, IQMs, paired differences and the "
        "probability of improvement. Writes results.csv, results.json, results.md and "
        "figures into --out. With no arguments: the default suite (paper scenarios and "
        "random maps; rrt, rrt-replan, the heuristics and the zoo models).",
    )
    p.add_argument("--envs", nargs="+", metavar="ID", default=None,
                   help="env ids (default: Corridor1D DiagonalWall MultiObstacle "
                   "RandomObstacles)")
    p.add_argument("--policies", nargs="+", metavar="SPEC", default=None,
                   help="policy specs (default: rrt rrt-replan never always periodic:5 "
                   "threshold:2 and the zoo models)")
    p.add_argument("--episodes", type=int, default=None, metavar="N",
                   help="episodes per env (default: 100, 30 on random maps; --quick: 12, 6; "
                   "--suite: 50 per map, --quick 4)")
    p.add_argument("--seed", type=int, default=0, metavar="S",
                   help="episode k uses reset seed S + k for every policy")
    p.add_argument("--alpha", type=float, nargs="+", default=None, metavar="A",
                   help="alphas to run every policy at (default: each env's, plus the "
                   "trade-off sweep 0 0.1 0.3 1 for rrt and learned policies)")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="where the cells run (default %(default)s)")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="join this Ray cluster (default: start a local Ray)")
    p.add_argument("--out", default="results/benchmark", metavar="DIR", help="output folder")
    p.add_argument("--quick", action="store_true",
                   help="a small budget (under 5 minutes on 2 cores)")
    p.add_argument("--zoo", default=None, metavar="DIR",
                   help="model zoo folder (default: training/zoo); its models for each env "
                   "join the default policies")
    p.add_argument("--chunk", type=int, default=None, metavar="K",
                   help="seeds per cell, the unit of a Ray task (default 25; --suite: all "
                   "of a map's)")
    p.add_argument("--suite", default=None, metavar="NAME",
                   help="run a map suite instead (heldout: hand-built maps no training "
                   "uses): every policy on every map, against RI-RRT* in its best goal "
                   "variant per map; default policies: the zoo's generalist and the "
                   "heuristics")
    p.add_argument("--suite-maps", nargs="+", default=None, metavar="MAP",
                   help="with --suite: only these of its maps (e.g. zigzag hall)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    add_env_options(p)
    return p


def config_from_args(args: argparse.Namespace) -> Any:
    """The :class:`ri_gym.policy_bench.benchmark.BenchmarkConfig` the arguments describe."""
    from ri_gym.policy_bench.benchmark import (
        DEFAULT_ENVS,
        DEFAULT_POLICIES,
        BenchmarkConfig,
        default_zoo,
    )
    from ri_gym.policy_bench.specs import SpecError

    if args.ray_address is not None and args.backend != "ray":
        raise SpecError("--ray-address needs --backend ray")
    if args.suite is not None or args.suite_maps is not None:
        return _suite_config(args)
    zoo = Path(args.zoo) if args.zoo else (default_zoo() if args.policies is None else None)
    if args.zoo and not Path(args.zoo).is_dir():
        raise SpecError(f"zoo folder {args.zoo!r} not found")
    argv = list(getattr(args, "_argv", None) or ["benchmark"])
    env_kwargs = env_kwargs_from(args)
    envs = tuple(args.envs) if args.envs else (MAP_ENV,) if args.map else DEFAULT_ENVS
    return BenchmarkConfig(
        envs=envs,
        env_kwargs=env_kwargs or None,
        policies=tuple(args.policies) if args.policies else DEFAULT_POLICIES,
        episodes=args.episodes,
        seed=args.seed,
        alphas=tuple(args.alpha) if args.alpha else None,
        zoo=zoo,
        backend=args.backend,
        ray_address=args.ray_address,
        chunk=25 if args.chunk is None else args.chunk,
        quick=bool(args.quick),
        command=shlex.join(["ri-gym", *argv]),
    )


def _suite_config(args: argparse.Namespace) -> Any:
    """The :class:`ri_gym.policy_bench.suite.SuiteConfig` of ``--suite``."""
    from ri_gym.policy_bench.specs import SpecError
    from ri_gym.policy_bench.suite import SuiteConfig

    if args.suite is None:
        raise SpecError("--suite-maps needs --suite NAME")
    clash = [o for o, v in (("--envs", args.envs), ("--map", args.map)) if v]
    if clash:
        raise SpecError(f"--suite runs the suite's own maps: drop {' and '.join(clash)} "
                        "(or --suite)")
    if args.alpha is not None and len(args.alpha) > 1:
        raise SpecError("--suite runs at one alpha: give --alpha once")
    if args.zoo and not Path(args.zoo).is_dir():
        raise SpecError(f"zoo folder {args.zoo!r} not found")
    argv = list(getattr(args, "_argv", None) or ["benchmark"])
    return SuiteConfig(
        suite=args.suite,
        maps=tuple(args.suite_maps) if args.suite_maps else None,
        policies=tuple(args.policies) if args.policies else None,
        zoo=Path(args.zoo) if args.zoo else None,
        episodes=args.episodes,
        seed=args.seed,
        alpha=args.alpha[0] if args.alpha else None,
        backend=args.backend,
        ray_address=args.ray_address,
        chunk=args.chunk,
        quick=bool(args.quick),
        command=shlex.join(["ri-gym", *argv]),
        env_kwargs=env_kwargs_from(args) or None,
    )


def run(args: argparse.Namespace) -> int:
    """Run ``ri-gym benchmark``; print the Markdown report and where the files are."""
    from tqdm import tqdm

    from ri_gym.policy_bench.benchmark import run_benchmark
    from ri_gym.policy_bench.report import results_markdown, write_report
    from ri_gym.policy_bench.suite import (
        SuiteConfig,
        run_suite,
        suite_markdown,
        write_suite_report,
    )

    config = config_from_args(args)
    bar: Any = None

    def start(total: int) -> None:
        nonlocal bar
        bar = tqdm(total=total, unit="ep", file=sys.stderr, leave=False, dynamic_ncols=True,
                   disable=None)

    suite = isinstance(config, SuiteConfig)
    try:
        results = (run_suite if suite else run_benchmark)(
            config, on_start=start, on_episode=lambda: bar.update(1) if bar else None)
    finally:
        if bar is not None:
            bar.close()
    write = write_suite_report if suite else write_report
    paths = write(args.out, results, figures=not args.no_figures)
    print((suite_markdown if suite else results_markdown)(results))
    print(f"wrote {len(paths)} files into {args.out} in {results['seconds']:.1f} s")
    return 0
