"""Benchmark RI-RRT* against OMPL's RRTstar on the same maps, in the same run.

For each map: wall time to grow the tree to ``--nodes`` vertices (median over
``--seeds`` seeds), vertices per second, and the best cost at 1 s, 5 s and at the end;
then the same for OMPL's ``RRTstar`` with the RI objective (see ``ompl_anchor.py``),
with the same node budget, steering step, covariance range and goal bias. Prints a
Markdown table and the ratio ours/OMPL of vertices per second.

Usage::

    OMP_NUM_THREADS=1 python benchmarks/bench_planner.py             # 5 seeds, 10,000 nodes
    python benchmarks/bench_planner.py --seeds 2 --nodes 2000 --ompl-seeds 1   # a smoke run

A best cost "at 1 s" of a run that finished sooner is its final cost (marked ``*``).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ri_gym.baselines.rrt import NoPlanFound, PlannerConfig, Progress, RIRRTStar
from ri_gym.maps import load_map

try:  # run as a script (python benchmarks/bench_planner.py): the folder is on sys.path
    from ompl_anchor import run_in_subprocess
except ImportError:  # imported as benchmarks.bench_planner
    from benchmarks.ompl_anchor import run_in_subprocess

CASES = (("multi_obstacle", 0.1), ("corridor_1d", 1.0))
CHECKPOINTS = (1.0, 5.0)


def cost_at(trace: Sequence[tuple[float, float]], t: float, final: float, seconds: float) -> float:
    """Best cost at time ``t`` from a ``(seconds, best_cost)`` trace of improvements."""
    if seconds <= t:
        return final
    best = math.inf
    for s, c in trace:
        if s <= t:
            best = min(best, c)
    return best


class CountingChecker:
    """Wraps a ``CollisionChecker`` and counts the edges ``edges_safe`` is asked about."""

    def __init__(self, checker: Any) -> None:
        self._checker = checker
        self.edges = 0

    def edges_safe(self, *args: Any) -> Any:
        """Delegate, counting the batch."""
        out = self._checker.edges_safe(*args)
        self.edges += int(np.size(out))
        return out

    def __getattr__(self, name: str) -> Any:
        return getattr(self._checker, name)


def _planner(map_name: str, alpha: float, nodes: int, seed: int) -> RIRRTStar:
    """The benchmarked RI-RRT*: the default preset, raw tree paths (no smoothing)."""
    return RIRRTStar(load_map(map_name),
                     PlannerConfig(alpha=alpha, max_nodes=nodes, smooth=False),
                     np.random.default_rng(seed))


def plain_run(map_name: str, alpha: float, nodes: int, seed: int) -> tuple[float, float]:
    """One RI-RRT* run as users run it (no edge counting, no callback): seconds, final cost."""
    planner = _planner(map_name, alpha, nodes, seed)
    t0 = time.perf_counter()
    try:
        final = planner.solve().cost
    except NoPlanFound:
        final = math.inf
    return time.perf_counter() - t0, final


def run_ours(map_name: str, alpha: float, nodes: int, seed: int) -> dict[str, Any]:
    """One RI-RRT* run: seconds, nodes, best costs at the checkpoints, edges checked.

    Edges are counted through a wrapper of the checker (as the OMPL side counts its
    motion checks); :func:`plain_run` times the same run without it.
    """
    planner = _planner(map_name, alpha, nodes, seed)
    counting = CountingChecker(planner.checker)
    planner.checker = counting
    trace: list[tuple[float, float]] = []

    def callback(p: Progress) -> None:
        if math.isfinite(p.best_cost) and (not trace or p.best_cost < trace[-1][1]):
            trace.append((p.seconds, p.best_cost))

    t0 = time.perf_counter()
    try:
        plan = planner.solve(callback)
        final = plan.cost
    except NoPlanFound:
        final = math.inf
    seconds = time.perf_counter() - t0
    return {
        "nodes": planner.nodes,
        "iterations": planner.iterations,
        "seconds": seconds,
        "final": final,
        "cost_at": {str(t): cost_at(trace, t, final, seconds) for t in CHECKPOINTS},
        "step": planner.step,
        "cov_range": list(planner.cov_range),
        "goal_bias": planner.config.goal_bias,
        "neighbor_radius": planner.neighbor_radius,
        "edge_checks": counting.edges,
    }


def run_ompl(map_name: str, alpha: float, nodes: int, seed: int, ref: dict[str, Any],
             time_limit: float) -> dict[str, Any]:
    """One OMPL run (in a fresh process) with our step, covariance range and goal bias."""
    res = run_in_subprocess(
        map_name, alpha=alpha, nodes=nodes, step=ref["step"], cov_range=tuple(ref["cov_range"]),
        seed=seed, goal_bias=ref["goal_bias"], time_limit=time_limit, checkpoints=CHECKPOINTS,
    )
    inf = math.inf
    final = res["best_cost"] if res["best_cost"] is not None else inf
    at = {}
    for t in CHECKPOINTS:
        v = res["cost_at"].get(str(t))
        at[str(t)] = final if res["seconds"] <= t else (v if v is not None else inf)
    return {
        "nodes": res["nodes"],
        "iterations": res["iterations"],
        "seconds": res["seconds"],
        "final": final,
        "cost_at": at,
        "vertices_checked": res["vertices_checked"],
        "recomputed_cost": res["recomputed_cost"],
        "edge_checks": res["motion_checks"],
    }


def summarize(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Medians over runs (costs over the runs that found a plan)."""
    def med(values: list[float]) -> float:
        v = [x for x in values if math.isfinite(x)]
        return statistics.median(v) if v else math.inf

    return {
        "runs": len(runs),
        "solved": sum(math.isfinite(r["final"]) for r in runs),
        "nodes": statistics.median(r["nodes"] for r in runs),
        "seconds": statistics.median(r["seconds"] for r in runs),
        "vps": statistics.median(r["nodes"] / r["seconds"] for r in runs),
        "final": med([r["final"] for r in runs]),
        "cost_at": {str(t): med([r["cost_at"][str(t)] for r in runs]) for t in CHECKPOINTS},
        "edge_checks_per_vertex": statistics.median(r["edge_checks"] / r["nodes"] for r in runs),
        "finished_before": {str(t): all(r["seconds"] <= t for r in runs) for t in CHECKPOINTS},
    }


def _c(x: float, mark: bool = False) -> str:
    return "—" if not math.isfinite(x) else f"{x:.3f}{'*' if mark else ''}"


def table(results: dict[str, Any]) -> str:
    """The Markdown table of a benchmark run."""
    head = ("| map (alpha) | planner | nodes (median) | wall s (median) | vertices/s | "
            "edge checks/vertex | cost @ 1 s | cost @ 5 s | final cost | solved |")
    lines = [head, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for case in results["cases"]:
        for who in ("ours", "ompl"):
            s = case.get(who)
            if s is None:
                continue
            fb = s["finished_before"]
            label = "RI-RRT*" if who == "ours" else "OMPL RRTstar"
            lines.append(
                f"| {case['map']} ({case['alpha']:g}) | {label} | {s['nodes']:.0f} "
                f"| {s['seconds']:.2f} | {s['vps']:.0f} | {s['edge_checks_per_vertex']:.1f} "
                f"| {_c(s['cost_at']['1.0'], fb['1.0'])} | {_c(s['cost_at']['5.0'], fb['5.0'])} "
                f"| {_c(s['final'])} | {s['solved']}/{s['runs']} |"
            )
    lines.append("")
    for case in results["cases"]:
        if "plain_seconds" in case:
            lines.append(f"- {case['map']}: RI-RRT* without edge counting, "
                         f"{results['nodes']} nodes: **{case['plain_seconds']:.2f} s** median")
        if case.get("ompl"):
            ratio = case["ours"]["vps"] / case["ompl"]["vps"]
            lines.append(f"- {case['map']}: vertices/s ours/OMPL = **{ratio:.1f}x**")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark; print the table; optionally write JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, default=10_000)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--ompl-seeds", type=int, default=None,
                    help="OMPL runs per map (default: --seeds); 0 skips OMPL")
    ap.add_argument("--ompl-time-limit", type=float, default=300.0,
                    help="stop an OMPL run after this many seconds [s]")
    ap.add_argument("--maps", default=",".join(f"{m}:{a:g}" for m, a in CASES),
                    help="comma-separated MAP:ALPHA cases")
    ap.add_argument("--json", default=None, help="also write the results here")
    args = ap.parse_args(argv)
    ompl_seeds = args.seeds if args.ompl_seeds is None else args.ompl_seeds
    cases = []
    for item in args.maps.split(","):
        name, _, alpha = item.partition(":")
        cases.append((name, float(alpha or 0.1)))
    results: dict[str, Any] = {"nodes": args.nodes, "seeds": args.seeds,
                               "ompl_seeds": ompl_seeds, "cases": []}
    for name, alpha in cases:
        ours = [run_ours(name, alpha, args.nodes, s) for s in range(args.seeds)]
        plain = [plain_run(name, alpha, args.nodes, s) for s in range(args.seeds)]
        case: dict[str, Any] = {"map": name, "alpha": alpha, "ours": summarize(ours),
                                "ours_runs": ours,
                                "plain_seconds": statistics.median(t for t, _ in plain),
                                "plain_finals": [c for _, c in plain]}
        print(f"{name}: ours {case['ours']['seconds']:.2f} s median", file=sys.stderr)
        if ompl_seeds > 0:
            ompl = [run_ompl(name, alpha, args.nodes, s, ours[0], args.ompl_time_limit)
                    for s in range(ompl_seeds)]
            case["ompl"] = summarize(ompl)
            case["ompl_runs"] = ompl
            print(f"{name}: OMPL {case['ompl']['seconds']:.2f} s median", file=sys.stderr)
        results["cases"].append(case)
    print(table(results))
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2, default=str) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
