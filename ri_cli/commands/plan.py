"""``ri-gym plan``: plan one path with RI-RRT* and print, save and draw it.

Exit codes: 0 a plan was found; 1 no plan within the budget (one plain line on
stderr); 2 bad input (raised as ``ValueError``, printed by the CLI as one line).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ri_gym.maps import Map, MapError, load_map, scenario_names

if TYPE_CHECKING:  # pragma: no cover - the planner is imported in run()
    from ri_gym.baselines.rrt import Plan, Progress, RIRRTStar

__all__ = ["add_parser", "format_plan", "load_map_arg", "run"]

EXIT_NO_PLAN = 1


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``plan`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        "plan",
        help="plan a path with RI-RRT*",
        description="Plan a move-and-sense path with RI-RRT* on a built-in scenario or a "
        "map file; print its cost, distance, bits, nodes, iterations and seconds.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--scenario", metavar="NAME", help="built-in scenario (ri-gym maps list)")
    p.add_argument("--map", metavar="FILE.json", help="map file in the ri-gym map schema")
    p.add_argument("--alpha", type=float, default=0.1, help="weight of one bit [m/bit]")
    p.add_argument("--nodes", type=int, default=4000, help="tree vertices to add")
    p.add_argument("--seed", type=int, default=0, help="seed of the planner's generator")
    p.add_argument("--smooth", action=argparse.BooleanOptionalAction, default=None,
                   help="return the best smoothed solution (default, except with --preset "
                        "paper); --no-smooth: the raw tree path")
    p.add_argument("--preset", choices=("default", "paper"), default="default",
                   help="planner preset: 'default' (every documented addition on) or "
                        "'paper' (Algorithm 1 only: uniform sampling, Scale, ObsCheck, parent "
                        "choice, rewire, UpdateDes, branch-and-bound deletion; no smoothing "
                        "unless --smooth is given)")
    p.add_argument("--route-seeds", type=int, default=None, metavar="K",
                   help="geometric routes through distinct bottlenecks, with their optimal "
                        "sensing, that compete with the tree's solutions when smoothing "
                        "(default 3; 0 in the paper preset)")
    p.add_argument("--time-limit", type=float, default=None, metavar="T",
                   help="stop after T seconds even if the node budget is not spent")
    p.add_argument("--out", metavar="plan.json", help="write the plan as JSON")
    p.add_argument("--plot", metavar="tree.png", help="draw the tree and plan to a PNG")
    return p


def load_map_arg(scenario: str | None, map_file: str | None) -> Map:
    """The map named by exactly one of ``--scenario`` / ``--map``.

    Raises:
        ValueError: If both or neither is given, the scenario is unknown, or the file
            is not a valid map.
    """
    if (scenario is None) == (map_file is None):
        raise ValueError("give exactly one of --scenario NAME or --map FILE.json")
    if scenario is not None:
        if scenario not in scenario_names():
            raise MapError(
                f"unknown scenario {scenario!r} (built-in: {', '.join(scenario_names())})"
            )
        return load_map(scenario)
    return load_map(Path(str(map_file)))


def format_plan(plan: Plan) -> str:
    """The plan's summary as aligned ``key value`` lines."""
    rows = [
        ("map", plan.map_name),
        ("alpha", f"{plan.alpha:g}"),
        ("seed", str(plan.seed)),
        ("smoothed", "yes" if plan.smoothed else "no"),
        ("cost", f"{plan.cost:.6f}"),
        ("distance", f"{plan.distance:.6f}"),
        ("bits", f"{plan.bits:.6f}"),
        ("waypoints", str(len(plan.waypoints))),
        ("nodes", str(plan.nodes)),
        ("iterations", str(plan.iterations)),
        ("seconds", f"{plan.seconds:.3f}"),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def _progress_bar(total: int) -> tuple[Any, Any]:
    from tqdm import tqdm

    # disable=None: no bar when stderr is not a terminal (logs, pipes, CI)
    bar = tqdm(total=total, unit="node", file=sys.stderr, dynamic_ncols=True, leave=False,
               disable=None)

    def callback(p: Progress) -> None:
        cost = "none" if math.isinf(p.best_cost) else f"{p.best_cost:.4f}"
        bar.set_postfix_str(f"it {p.iteration}, best {cost}", refresh=False)
        bar.update(max(min(p.nodes, total) - bar.n, 0))

    return bar, callback


def run(args: argparse.Namespace) -> int:
    """Run ``ri-gym plan`` (see the module docstring for the exit codes)."""
    import numpy as np

    from ri_gym.baselines.rrt import NoPlanFound, PlannerConfig, RIRRTStar, save_plan

    map_ = load_map_arg(args.scenario, args.map)
    if args.nodes < 1:
        raise ValueError(f"--nodes must be >= 1, got {args.nodes}")
    preset = getattr(args, "preset", "default")
    overrides: dict[str, object] = {} if args.smooth is None else {"smooth": bool(args.smooth)}
    if getattr(args, "route_seeds", None) is not None:
        overrides["route_seeds"] = args.route_seeds
    config = PlannerConfig.preset(preset, alpha=args.alpha, max_nodes=args.nodes,
                                  time_limit=args.time_limit, **overrides)
    planner = RIRRTStar(map_, config, np.random.default_rng(args.seed))
    bar, callback = _progress_bar(args.nodes)
    try:
        plan = planner.solve(callback)
    except NoPlanFound as exc:
        bar.close()
        print(f"ri-gym plan: no plan found: {exc}", file=sys.stderr)
        if args.plot:
            _plot(map_, planner, None, args.plot)
        return EXIT_NO_PLAN
    finally:
        bar.close()
    plan = replace(plan, seed=args.seed)
    print(format_plan(plan))
    if args.out:
        path = save_plan(plan, args.out)
        print(f"{'plan':<10}  {path}")
    if args.plot:
        path = _plot(map_, planner, plan, args.plot)
        print(f"{'figure':<10}  {path}")
    return 0


def _plot(map_: Map, planner: RIRRTStar, plan: Plan | None, path: str) -> Path:
    from ri_gym.baselines.rrt.figures import tree_figure

    optimum = None
    if map_.dim == 1 and not map_.obstacles:
        from ri_gym.reproduction.report import single_wedge_polyline

        optimum = single_wedge_polyline(map_)
    title = f"{map_.name}, alpha = {planner.alpha:g}, {planner.nodes} nodes"
    tree_figure(map_, planner.tree, plan, path, optimum=optimum, title=title)
    return Path(path)
