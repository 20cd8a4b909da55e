"""``ri-gym train``: train an SB3 agent on an ri_gym env.

A thin layer on :mod:`ri_gym.training.train`.

* ``ri-gym train --env ID --algo ppo [--timesteps N] [--shaping rrt] [--bc-episodes 60]``
  trains into ``--out DIR`` (default ``runs/<EnvName>/<algo>_seed<S>``);
* ``ri-gym train --resume DIR`` continues an interrupted run from its last checkpoint.

Ctrl-C stops a run; its last checkpoint stays, and ``--resume`` continues it.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ri_gym.cli.env_options import add_env_options, env_id_from, env_kwargs_from

__all__ = ["add_parser", "run"]

#: Keep in step with ``ri_gym.training.train`` (not imported: ``--help`` stays cheap).
ALGO_NAMES = ("ppo", "ppo_mask", "a2c", "dqn", "sac")
SHAPING_NAMES = ("none", "geodesic", "rrt")
SELECTION_NAMES = ("success", "spc")


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``train`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "train",
        help="train an SB3 agent (rl-zoo3 hyperparameters, RI-RRT* shaping and demonstrations)",
        description="Train a Stable-Baselines3 agent on an ri_gym env with rl-zoo3's experiment "
        "manager, potential-based shaping and behaviour cloning on the RI-RRT* expert.",
    )
    p.add_argument("--env", metavar="ID",
                   help="env id, e.g. ri_gym/MultiObstacle-v0 or multiobstacle")
    p.add_argument("--algo", default="ppo", metavar="ALGO",
                   help=f"one of {', '.join(ALGO_NAMES)} (default ppo)")
    p.add_argument("--timesteps", type=int, default=None, metavar="N",
                   help="environment steps (default: the hyperparameter file's n_timesteps)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed (default 0)")
    p.add_argument("--n-envs", type=int, default=None, metavar="K",
                   help="parallel envs in a DummyVecEnv (default: the file's n_envs)")
    p.add_argument("--shaping", default=None, metavar="KIND",
                   help=f"one of {', '.join(SHAPING_NAMES)} (default: as the file says)")
    p.add_argument("--shaping-scale", type=float, default=1.0, metavar="C",
                   help="multiplier of the shaping potential (default 1)")
    p.add_argument("--bc-episodes", type=int, default=None, metavar="N",
                   help="expert episodes for behaviour cloning, 0 for none (default: the file's)")
    p.add_argument("--hyperparams", default=None, metavar="FILE",
                   help="rl-zoo3 hyperparameter YAML keyed by env id "
                   "(default: training/hyperparams/<algo>.yml)")
    p.add_argument("--out", default=None, metavar="DIR", help="run folder")
    p.add_argument("--resume", default=None, metavar="DIR",
                   help="continue the run in DIR from its last checkpoint")
    p.add_argument("--eval-freq", type=int, default=10_000, metavar="N",
                   help="evaluate every N timesteps (default 10000)")
    p.add_argument("--eval-episodes", type=int, default=20, metavar="N",
                   help="episodes per evaluation (default 20)")
    p.add_argument("--checkpoint-freq", type=int, default=10_000, metavar="N",
                   help="checkpoint every N timesteps (default 10000)")
    p.add_argument("--select", choices=SELECTION_NAMES, default="success",
                   help="what best_model.zip and the zoo's export select on: success "
                        "(then cost of successes) or spc (default success)")
    p.add_argument("--masks", action="store_true",
                   help="evaluate, select and deploy the model over the env's action masks "
                        "(its card says masks: true)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_env_options(p)
    return p


def announce(record: dict[str, Any]) -> None:
    """Print the effective config of a run as it starts."""
    from ri_gym.training.train import (
        BC_CLASS,
        PENALTY_CLASS,
        SHAPING_CLASS,
        behind_shield,
        entry_kwargs,
    )

    def entry(entries: Any, name: str) -> str:
        kwargs = entry_kwargs(entries, name)
        return "none" if kwargs is None else f"{name.rpartition('.')[2]} {kwargs}"

    cfg, hp = record["config"], record["hyperparams"]
    print(f"ri-gym train: {cfg['algo']} on {cfg['env_id']}, {hp['n_timesteps']} timesteps, "
          f"seed {cfg['seed']}, {hp.get('n_envs', 1)} envs")
    print(f"  env_kwargs: {hp.get('env_kwargs') or {}}")
    print(f"  demonstrations: {entry(hp.get('callback'), BC_CLASS)}")
    print(f"  shaping: {entry(hp.get('env_wrapper'), SHAPING_CLASS)}")
    print(f"  training penalties: {entry(hp.get('env_wrapper'), PENALTY_CLASS)}")
    if behind_shield(hp):
        print("  behind the chi^2 shield (ShieldedEnv): evaluated, selected and deployed there")
    over = ", over the action masks" if cfg.get("masks") else ""
    print(f"  evaluations: {cfg['eval_episodes']} episodes every {cfg['eval_freq']} timesteps"
          f"{over}, best_model.zip selected on {cfg.get('select', 'success')}")
    print(f"  run folder: {record['run_dir']} (hyperparams.yml there holds the rest)",
          flush=True)


def final_line(run_dir: Any) -> str:
    """The run's last evaluation and where its model and card are."""
    import json
    import math
    from pathlib import Path

    summary = json.loads((Path(run_dir) / "summary.json").read_text())
    row = summary.get("evaluations") or {}

    def num(key: str, pct: bool = False) -> str:
        try:
            x = float(row[key])
        except (KeyError, TypeError, ValueError):
            return "-"
        if not math.isfinite(x):
            return "-"
        return f"{x:.0%}" if pct else f"{x:.2f}"

    return (f"final evaluation at {summary['timesteps']} timesteps ({row.get('episodes', '-')} "
            f"episodes): success {num('success_rate', True)}, arrival "
            f"{num('arrival_rate', True)}, collision {num('collision_rate', True)}, cost of "
            f"successes {num('success_cost')}; model {Path(run_dir) / 'model.zip'} "
            f"(card: model.yml)")


def run(args: argparse.Namespace) -> int:
    """Train (or resume) and print the run folder."""
    import torch

    from ri_gym.training.train import resume, train

    torch.set_num_threads(1)
    try:
        if args.resume is not None:
            run_dir = resume(args.resume)
        else:
            env_id = env_id_from(args)
            run_dir = train(
                env_id,
                args.algo,
                env_kwargs=env_kwargs_from(args) or None,
                on_start=announce,
                timesteps=args.timesteps,
                seed=args.seed,
                n_envs=args.n_envs,
                shaping=args.shaping,
                shaping_scale=args.shaping_scale,
                bc_episodes=args.bc_episodes,
                hyperparams=args.hyperparams,
                out=args.out,
                eval_freq=args.eval_freq,
                eval_episodes=args.eval_episodes,
                checkpoint_freq=args.checkpoint_freq,
                select=args.select,
                masks=args.masks,
                progress=not args.no_progress,
            )
    except KeyboardInterrupt:
        where = args.resume or args.out or "the run folder"
        print(f"ri-gym: interrupted; continue with: ri-gym train --resume {where}",
              file=sys.stderr)
        return 130
    print(final_line(run_dir))
    print(run_dir)
    return 0
