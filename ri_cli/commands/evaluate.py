"""``ri-gym evaluate``: one policy on one env, with bootstrap confidence intervals.

A thin layer on :func:`ri_gym.policy_bench.benchmark.evaluate_spec`: prints one line per metric
(mean and IQM, each with its 95 % CI) and, with ``--out``, writes the metrics and every
episode's record as JSON (atomically, only after all episodes ran).
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
from pathlib import Path
from typing import Any

from ri_gym.cli.env_options import add_env_options, env_id_from, env_kwargs_from

__all__ = ["add_parser", "format_metrics", "run"]

SPEC_HELP = ("rrt | rrt-replan | never | always | periodic:K | threshold:M (each [@shield]) | "
             "MODEL.zip | MODEL.zip[@sample][@mask][@shield] | module:Class")


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``evaluate`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "evaluate",
        help="evaluate one policy on one env (CIs, IQM)",
        description="Evaluate a sensing policy on an ri_gym env over seeded episodes "
        "(episode k uses reset seed SEED + k); print success (the belief), arrival (the true "
        "robot in the goal box), collision and timeout rates, SPC (arrival weighted by "
        "c_ref / cost), cost, distance, bits (all and successful episodes), return, steps, "
        "senses and compute per episode, each with a 95 % bootstrap CI and the interquartile mean.",
    )
    p.add_argument("--env", default=None, metavar="ID",
                   help="env id, e.g. ri_gym/MultiObstacle-v0 or multiobstacle (default with "
                   "--map: ri_gym/Map-v0); a model's card names the id it was trained on")
    p.add_argument("--policy", required=True, metavar="SPEC", help=SPEC_HELP)
    p.add_argument("--episodes", type=int, default=100, metavar="N",
                   help="episodes (default %(default)s)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="first reset seed")
    p.add_argument("--alpha", type=float, default=None, metavar="A",
                   help="weight of a bit (default: the env's)")
    p.add_argument("--out", metavar="FILE.json", help="write metrics and episodes as JSON")
    add_env_options(p)
    return p


def _num(x: Any, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits}f}"


def format_metrics(metrics: dict[str, Any]) -> str:
    """Aligned lines ``metric  mean [low, high]  IQM [low, high]``."""
    lines = [f"{'metric':<18}  {'mean [95% CI]':<28}  IQM [95% CI]"]
    for rate in ("success", "arrival", "collision", "timeout"):
        m = f"{rate}_rate"
        lines.append(f"{m:<18}  {_num(metrics[m])} [{_num(metrics[m + '_low'])}, "
                     f"{_num(metrics[m + '_high'])}]")
    for name in ("spc", "cost", "distance", "bits", "success_cost", "success_distance",
                 "success_bits", "return", "steps", "senses", "policy_seconds"):
        digits = 4 if name == "policy_seconds" else 3
        mean, iqm = (
            f"{_num(metrics[f'{name}_{s}'], digits)} [{_num(metrics[f'{name}_{s}_low'], digits)}, "
            f"{_num(metrics[f'{name}_{s}_high'], digits)}]"
            for s in ("mean", "iqm")
        )
        lines.append(f"{name:<18}  {mean:<28}  {iqm}")
    return "\n".join(lines)


def _jsonable(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    return x


def _env_id(args: argparse.Namespace) -> str:
    """``--env``; else ``ri_gym/Map-v0`` with ``--map``; else the env a model's card names."""
    from ri_gym.policy_bench.specs import split_model_suffixes

    model, _ = split_model_suffixes(str(args.policy))
    if not args.env and not args.map and model.endswith(".zip"):
        from ri_gym.policy_bench.specs import model_metadata

        trained_on = model_metadata(model).get("env_id") if Path(model).is_file() else None
        if trained_on:
            return str(trained_on)
    return env_id_from(args)


def run(args: argparse.Namespace) -> int:
    """Run ``ri-gym evaluate``."""
    from tqdm import tqdm

    from ri_gym.fileio import atomic_write_text
    from ri_gym.policy_bench.benchmark import evaluate_spec
    from ri_gym.policy_bench.harness import alpha_text

    command = shlex.join(["ri-gym", *(getattr(args, "_argv", None) or ["evaluate"])])
    with tqdm(total=args.episodes, unit="ep", file=sys.stderr, leave=False,
              dynamic_ncols=True, disable=None) as bar:
        result = evaluate_spec(_env_id(args), args.policy, episodes=args.episodes,
                               seed=args.seed, alpha=args.alpha,
                               env_kwargs=env_kwargs_from(args),
                               on_episode=lambda: bar.update(1), command=command)
    print(f"{result['policy']} on {result['env']} (alpha {alpha_text(result['alpha'])}), "
          f"{result['episodes']} episodes, seeds {args.seed}..{args.seed + args.episodes - 1}")
    print(format_metrics(result["metrics"]))
    if args.out:
        path = atomic_write_text(args.out, json.dumps(_jsonable(result), indent=1) + "\n")
        print(f"wrote {path}")
    return 0

