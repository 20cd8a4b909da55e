"""The paper's three experiments (section V), as importable functions.

* **1-D** (``corridor_1d``, alpha = 1, W = 0.75): many runs; the best cost after each
  iteration against the analytic single-wedge optimum
  ``L + alpha/2 log2(max(1, (P0 + L W) / P_goal))``; the mean and worst final gap.
* **Diagonal wall** (``diagonal_wall`` and ``diagonal_wall_swapped``, W = 1e-3 I,
  90 %, alpha = 1): the corridor of each plan, forward and with start and goal swapped,
  and which corridor is cheaper when each is forced and the plans are smoothed.
* **Multiple obstacles** (``multi_obstacle``, alpha in {0, 0.1, 0.3}): distance and bits
  of the plans per alpha, whether the trade-off is monotone, a three-panel figure.

:func:`reproduce` runs the selected experiments and writes ``results.json``
(atomically), ``results.md`` (Markdown tables) and PNG figures into one folder.
``ri-gym reproduce`` is a thin layer on it. Every run is seeded; runs go through one
top-level function so that they can be spread over processes.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ri_gym.baselines.rrt import NoPlanFound, PlannerConfig, RIRRTStar, smooth_plan
from ri_gym.information import ri_cost
from ri_gym.maps import Map, load_map
from ri_gym.reproduction.report import (
    figures_1d,
    figures_multi,
    figures_wall,
    results_markdown,
    write_json_atomic,
)
from ri_gym.reproduction.wall_corridors import (
    corridor_blocker,
    corridor_probe,
    corridor_side,
    funnel_labels,
    wall_center,
    with_obstacle,
)
from ri_gym.types import FloatArray

__all__ = [
    "EXPERIMENTS",
    "FULL",
    "QUICK",
    "Budget",
    "ReproduceConfig",
    "corridor_blocker",
    "corridor_probe",
    "corridor_side",
    "funnel_labels",
    "parse_experiments",
    "reproduce",
    "results_markdown",
    "single_wedge_optimum",
    "wall_center",
    "write_json_atomic",
]

EXPERIMENTS = ("1d", "wall", "multi")
MULTI_ALPHAS = (0.0, 0.1, 0.3)
ONE_D_ALPHA = 1.0
WALL_ALPHA = 1.0
#: Planner runs per forced diagonal-wall plan: a fresh seed after each NoPlanFound. With
#: one corridor blocked, the other one's narrow end (0.24 m across, reached with a grown
#: covariance) stops the tree in most seeds at any budget (1 of 3 seeds at 6,000 and at
#: 10,000 nodes), so each forced plan gets a few independent tries instead.
FORCED_ATTEMPTS = 4


@dataclass(frozen=True)
class Budget:
    """How many runs and nodes each experiment gets.

    Attributes:
        runs_1d: Independent runs of the 1-D experiment.
        nodes_1d: Tree vertices per 1-D run.
        seeds_wall: Seeds per direction of the diagonal-wall experiment.
        nodes_wall: Tree vertices per diagonal-wall run.
        seeds_multi: Seeds per alpha of the multi-obstacle experiment.
        nodes_multi: Tree vertices per multi-obstacle run.
        runs_paper: Runs (1-D) or seeds (per wall direction, per alpha) of the paper
            preset, at most the default preset's count; its plain loop adds one sample
            at a time and is several times slower.
    """

    runs_1d: int
    nodes_1d: int
    seeds_wall: int
    nodes_wall: int
    seeds_multi: int
    nodes_multi: int
    runs_paper: int = 10

    def with_seeds(self, k: int) -> Budget:
        """The same budget with ``k`` runs/seeds in every experiment."""
        if k < 1:
            raise ValueError(f"--seeds must be >= 1, got {k}")
        return replace(self, runs_1d=k, seeds_wall=k, seeds_multi=k,
                       runs_paper=min(self.runs_paper, k))


#: The paper's budget.
FULL = Budget(runs_1d=100, nodes_1d=10_000, seeds_wall=10, nodes_wall=10_000,
              seeds_multi=10, nodes_multi=4_000, runs_paper=5)
#: ``--quick``: must finish in under 5 minutes on 2 cores.
QUICK = Budget(runs_1d=10, nodes_1d=3_000, seeds_wall=5, nodes_wall=6_000,
               seeds_multi=4, nodes_multi=3_000, runs_paper=2)


@dataclass
class ReproduceConfig:
    """What :func:`reproduce` runs and where it writes.

    Attributes:
        out: Output folder (created).
        budget: Runs and nodes per experiment.
        experiments: Subset of :data:`EXPERIMENTS`, in that order.
        workers: Processes to spread runs over (1: sequential, in this process).
        smooth: Also report each plan after shortcut smoothing.
        quick: Whether this is the ``--quick`` budget (recorded in the results).
        scenario_1d: Map of the 1-D experiment.
        scenario_wall: The diagonal-wall maps, forward and with start and goal swapped.
        scenario_multi: Map of the multi-obstacle experiment.
        alphas: The alphas of the multi-obstacle experiment.
        presets: Planner presets (:meth:`PlannerConfig.preset`): the first runs every
            experiment in full; a second ``"paper"`` (Algorithm 1 alone) runs
            ``budget.runs_paper`` seeds of each setting, reported next to it.
    """

    out: Path
    budget: Budget = FULL
    experiments: tuple[str, ...] = EXPERIMENTS
    workers: int = 1
    smooth: bool = True
    quick: bool = False
    scenario_1d: str = "corridor_1d"
    scenario_wall: tuple[str, str] = ("diagonal_wall", "diagonal_wall_swapped")
    scenario_multi: str = "multi_obstacle"
    alphas: tuple[float, ...] = MULTI_ALPHAS
    presets: tuple[str, ...] = ("default", "paper")


def parse_experiments(text: str) -> tuple[str, ...]:
    """Parse ``"1d,wall"`` into a tuple in canonical order.

    Raises:
        ValueError: On an unknown or empty experiment list.
    """
    names = [t.strip() for t in text.split(",") if t.strip()]
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown or not names:
        raise ValueError(
            f"unknown experiment(s) {', '.join(unknown) or '(none)'}; "
            f"choose from {','.join(EXPERIMENTS)}"
        )
    return tuple(e for e in EXPERIMENTS if e in names)


# ----------------------------------------------------------------- analysis
def single_wedge_optimum(map_: Map, alpha: float) -> float:
    """Cost of the 1-D single-wedge plan: travel to the goal box, sense once to ``P_max``.

    Computed with :func:`ri_gym.information.ri_cost` on the edge from the start to the
    nearest point of the goal box, ending at ``P_max``; equals
    ``L + alpha/2 log2(max(1, (P0 + L W) / P_goal))``.
    """
    if map_.dim != 1:
        raise ValueError(f"the single-wedge optimum is for 1-D maps, {map_.name} is {map_.dim}-D")
    x0 = np.asarray(map_.start.mean, np.float64)
    target = np.clip(x0, map_.goal.min, map_.goal.max)
    return float(ri_cost(x0, target, map_.start.cov, map_.goal.P_max, map_.W, alpha))


# -------------------------------------------------------------------- runs
@dataclass(frozen=True)
class RunTask:
    """One planner run (picklable, for a process pool).

    ``attempts`` is how many runs to make at most: after a NoPlanFound the run is
    repeated with a generator seeded from ``(seed, attempt)``.
    """

    map: Map
    alpha: float
    nodes: int
    seed: int
    smooth: bool
    keep_history: bool = False
    keep_tree: bool = False
    label: str = ""
    attempts: int = 1
    preset: str = "default"


@dataclass
class RunResult:
    """The outcome of a :class:`RunTask`."""

    label: str
    seed: int
    alpha: float
    found: bool
    cost: float = math.inf
    distance: float = math.inf
    bits: float = math.inf
    nodes: int = 0
    iterations: int = 0
    seconds: float = 0.0
    smoothed_cost: float = math.inf
    smoothed_distance: float = math.inf
    smoothed_bits: float = math.inf
    history: FloatArray | None = None
    plan: Any = None
    smoothed_plan: Any = None
    tree: Any = None
    extra: dict[str, Any] = field(default_factory=dict)


def run_task(task: RunTask) -> RunResult:
    """Run RI-RRT* once as ``task`` says (top-level so a process pool can call it).

    The ``"default"`` preset smooths inside the planner (the best smoothed solution of
    the run); the ``"paper"`` preset runs Algorithm 1 alone, and its raw plan is smoothed
    afterwards (``smooth``), so that the two columns show what Algorithm 1 gives and
    what smoothing adds to it.
    """
    paper = task.preset == "paper"
    config = PlannerConfig.preset(task.preset, alpha=task.alpha, max_nodes=task.nodes,
                                  smooth=task.smooth and not paper)
    result = RunResult(label=task.label, seed=task.seed, alpha=task.alpha, found=False)
    plan = None
    for attempt in range(max(1, task.attempts)):
        # the first try is the task's seed; retries draw from (seed, attempt)
        rng = np.random.default_rng(task.seed if attempt == 0 else [task.seed, attempt])
        planner = RIRRTStar(task.map, config, rng)
        result.extra["attempts"] = attempt + 1
        try:
            returned = planner.solve()  # with smooth: the best smoothed solution of the run
        except NoPlanFound:
            continue
        if paper and task.smooth:
            returned = smooth_plan(returned, task.map)
        break
    else:
        returned = None
    if task.keep_history:
        result.history = np.asarray(planner.history[1], np.float64)
    if task.keep_tree:
        result.tree = planner.tree
    if returned is None:
        return result
    result.found = True
    # the raw tree path; none when only a route seed reached the goal
    plan = returned if not config.smooth else (
        planner.best_plan(seconds=returned.seconds) if planner.best_node >= 0 else None)
    result.extra["tree_found"] = plan is not None
    result.plan = plan
    if plan is not None:
        result.cost, result.distance, result.bits = plan.cost, plan.distance, plan.bits
    result.nodes, result.iterations = returned.nodes, returned.iterations
    result.seconds = returned.seconds
    if task.smooth:
        sm = returned
        result.smoothed_plan = sm
        result.smoothed_cost, result.smoothed_distance = sm.cost, sm.distance
        result.smoothed_bits = sm.bits
    return result


def run_tasks(
    tasks: Sequence[RunTask], workers: int, on_done: Callable[[], None] | None = None
) -> list[RunResult]:
    """Run ``tasks`` (sequentially, or over ``workers`` processes), in task order."""
    if workers <= 1 or len(tasks) <= 1:
        out = []
        for t in tasks:
            out.append(run_task(t))
            if on_done is not None:
                on_done()
        return out
    results: list[RunResult | None] = [None] * len(tasks)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(run_task, t): i for i, t in enumerate(tasks)}
        from concurrent.futures import as_completed

        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            if on_done is not None:
                on_done()
    return [r for r in results if r is not None]


def _stats(values: Sequence[float]) -> dict[str, float | None]:
    v = np.asarray([x for x in values if math.isfinite(x)], np.float64)
    if v.size == 0:
        return {"mean": None, "std": None, "min": None, "max": None}
    return {"mean": float(v.mean()), "std": float(v.std()), "min": float(v.min()),
            "max": float(v.max())}


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


# -------------------------------------------------------------- experiments
def experiment_1d(
    config: ReproduceConfig, on_done: Callable[[], None] | None = None
) -> tuple[dict[str, Any], list[RunResult]]:
    """The 1-D experiment: best cost per iteration against the single-wedge optimum."""
    map_ = load_map(config.scenario_1d)
    b = config.budget
    optimum = single_wedge_optimum(map_, ONE_D_ALPHA)
    tasks = [
        RunTask(map_, ONE_D_ALPHA, b.nodes_1d, seed, config.smooth, keep_history=True,
                keep_tree=seed == 0, label="1d", preset=config.presets[0])
        for seed in range(b.runs_1d)
    ]
    paper = _paper_runs(config, b.runs_1d)
    tasks += [replace(t, preset="paper", keep_history=False, keep_tree=False, label="paper/1d")
              for t in tasks[:paper]]
    done = run_tasks(tasks, config.workers, on_done)
    runs = [r for r in done if r.label == "1d"]
    summary = {"map": map_.name, "alpha": ONE_D_ALPHA, "W": float(map_.W[0, 0]),
               "runs": b.runs_1d, "nodes": b.nodes_1d, "optimum": optimum,
               **_summary_1d(runs, optimum, config.smooth)}
    if paper:
        summary["paper"] = {"runs": paper, **_summary_1d(
            [r for r in done if r.label == "paper/1d"], optimum, config.smooth)}
    return summary, runs


def _paper_runs(config: ReproduceConfig, count: int) -> int:
    """Runs of the paper preset next to ``count`` default runs (0 if not selected)."""
    return min(config.budget.runs_paper, count) if "paper" in config.presets[1:] else 0


def _summary_1d(runs: list[RunResult], optimum: float, smooth: bool) -> dict[str, Any]:
    gaps = [(r.cost - optimum) / optimum for r in runs if r.found]
    sgaps = [(r.smoothed_cost - optimum) / optimum for r in runs if r.found and smooth]
    return {
        "found": sum(r.found for r in runs),
        "final_cost": _stats([r.cost for r in runs]),
        "gap_mean": _finite(float(np.mean(gaps))) if gaps else None,
        "gap_worst": _finite(float(np.max(gaps))) if gaps else None,
        "smoothed_gap_mean": _finite(float(np.mean(sgaps))) if sgaps else None,
        "smoothed_gap_worst": _finite(float(np.max(sgaps))) if sgaps else None,
        "iterations": _stats([float(r.iterations) for r in runs if r.found]),
        "seconds": _stats([r.seconds for r in runs if r.found]),
    }


def _side_of(result: RunResult, center: FloatArray, reverse: bool) -> int:
    plan = result.smoothed_plan if result.smoothed_plan is not None else result.plan
    pts = np.array([w.mean for w in plan.waypoints])
    return corridor_side(pts[::-1] if reverse else pts, center)


def _final_cost(r: RunResult) -> float:
    """The cost of the plan a run returns: smoothed when it was smoothed, else raw."""
    return r.smoothed_cost if r.smoothed_plan is not None else r.cost


def _planned(runs: list[RunResult], center: FloatArray, reverse: bool,
             lab: dict[int, str]) -> dict[str, Any]:
    """Which corridor the returned plans take, and their costs (raw and returned)."""
    sides = []
    for r in runs:
        if r.found:
            r.extra["side"] = _side_of(r, center, reverse)
            sides.append(r.extra["side"])
    n = len(sides)
    return {
        "found": n,
        "tree_found": sum(bool(r.extra.get("tree_found", r.found)) for r in runs),
        "runs": len(runs),
        "ccw": sum(s > 0 for s in sides),
        "cw": sum(s < 0 for s in sides),
        "fraction_B": (sum(lab.get(s) == "B" for s in sides) / n) if n else None,
        "cost": _stats([r.cost for r in runs]),
        "bits": _stats([r.bits for r in runs]),
        "returned_cost": _stats([_final_cost(r) for r in runs if r.found]),
    }


def experiment_wall(
    config: ReproduceConfig, on_done: Callable[[], None] | None = None
) -> tuple[dict[str, Any], dict[str, list[RunResult]]]:
    """The diagonal-wall experiment: which corridor, forward and with start/goal swapped.

    Two measurements per direction:

    * **planned** (the paper's): the corridor of RI-RRT*'s returned plan, per seed (the
      best smoothed solution of the run, see ``PlannerConfig.smooth``); its raw bits too.
    * **forced**: the same seed planned twice more with one corridor blocked
      (:func:`corridor_blocker`), each plan smoothed (up to :data:`FORCED_ATTEMPTS`
      tries, a fresh seed after each NoPlanFound); the corridor whose smoothed plan is
      cheaper is the one the RI cost prefers. Smoothing brings plans close to the
      move-and-sense optimum, which raw plans at these budgets are not.

    Corridors are named by :func:`corridor_side` in the forward map's frame (swapped
    plans are reversed first) and by :func:`funnel_labels` (A/B as in the paper,
    relative to each direction's own goal).
    """
    fwd_name, swp_name = config.scenario_wall
    fwd, swp = load_map(fwd_name), load_map(swp_name)
    center = wall_center(fwd)
    b = config.budget
    maps = {"forward": fwd, "swapped": swp}
    labels = {"forward": funnel_labels(fwd, center)}
    labels["swapped"] = {s: ("A" if v == "B" else "B") for s, v in labels["forward"].items()}
    blockers = {side: corridor_blocker(fwd, center, side) for side in (1, -1)}
    tasks = []
    for direction, m in maps.items():
        variants = {"raw": m, "only_cw": with_obstacle(m, blockers[1], "only_cw"),
                    "only_ccw": with_obstacle(m, blockers[-1], "only_ccw")}
        for variant, mv in variants.items():
            for seed in range(b.seeds_wall):
                tasks.append(RunTask(mv, WALL_ALPHA, b.nodes_wall, seed, config.smooth,
                                     keep_tree=seed == 0 and variant == "raw",
                                     label=f"{direction}/{variant}",
                                     attempts=1 if variant == "raw" else FORCED_ATTEMPTS,
                                     preset=config.presets[0]))
        tasks += [RunTask(m, WALL_ALPHA, b.nodes_wall, seed, config.smooth, preset="paper",
                          label=f"paper/{direction}")
                  for seed in range(_paper_runs(config, b.seeds_wall))]
    results = run_tasks(tasks, config.workers, on_done)
    by_label: dict[str, list[RunResult]] = {}
    for r in results:
        by_label.setdefault(r.label, []).append(r)
    summary: dict[str, Any] = {
        "maps": [fwd.name, swp.name], "alpha": WALL_ALPHA, "seeds": b.seeds_wall,
        "nodes": b.nodes_wall, "wall_center": center.tolist(), "smooth": config.smooth,
        "labels": {d: {("ccw" if s > 0 else "cw"): v for s, v in lab.items()}
                   for d, lab in labels.items()},
    }
    for direction in maps:
        reverse = direction == "swapped"
        raw = by_label[f"{direction}/raw"]
        lab = labels[direction]
        planned = _planned(raw, center, reverse, lab)
        prefer = []
        costs: dict[str, list[float]] = {"cw": [], "ccw": []}
        for r_cw, r_ccw in zip(by_label[f"{direction}/only_cw"], by_label[f"{direction}/only_ccw"],
                               strict=True):
            c_cw, c_ccw = _final_cost(r_cw), _final_cost(r_ccw)
            if r_cw.found:
                costs["cw"].append(c_cw)
            if r_ccw.found:
                costs["ccw"].append(c_ccw)
            if r_cw.found and r_ccw.found:
                prefer.append(1 if c_ccw < c_cw else -1)
        m_ = len(prefer)
        summary[direction] = {
            "planned": planned,
            "forced": {
                "pairs": m_,
                "attempts": sum(int(r.extra.get("attempts", 1))
                                for v in ("only_cw", "only_ccw")
                                for r in by_label[f"{direction}/{v}"]),
                "ccw_cheaper": sum(p > 0 for p in prefer),
                "fraction_B": (sum(lab.get(p) == "B" for p in prefer) / m_) if m_ else None,
                "smoothed_cost_cw": _stats(costs["cw"]),
                "smoothed_cost_ccw": _stats(costs["ccw"]),
            },
        }
        paper_runs = by_label.get(f"paper/{direction}", [])
        if paper_runs:
            summary[direction]["paper"] = _planned(paper_runs, center, reverse, lab)
    for kind in ("planned", "forced"):
        f, s = summary["forward"][kind]["fraction_B"], summary["swapped"][kind]["fraction_B"]
        summary[f"paper_effect_{kind}"] = f is not None and s is not None and f > 0.5 and s > 0.5
    # the asymmetry: the preferred corridor (in the forward frame) flips with the direction
    def majority(direction: str, kind: str) -> str:
        d = summary[direction][kind]
        ccw = d["ccw"] if kind == "planned" else d["ccw_cheaper"]
        total = d["found"] if kind == "planned" else d["pairs"]
        return "ccw" if 2 * ccw > total else ("cw" if 2 * ccw < total else "tie")

    summary["majority"] = {k: {d: majority(d, k) for d in maps} for k in ("planned", "forced")}
    summary["asymmetry_shown"] = {
        k: "tie" not in v.values() and v["forward"] != v["swapped"]
        for k, v in summary["majority"].items()
    }
    by_dir = {d: by_label[f"{d}/raw"] for d in maps}
    return summary, by_dir


def experiment_multi(
    config: ReproduceConfig, on_done: Callable[[], None] | None = None
) -> tuple[dict[str, Any], dict[float, list[RunResult]]]:
    """The multi-obstacle experiment: distance and bits per alpha, and the trade-off."""
    map_ = load_map(config.scenario_multi)
    b = config.budget
    tasks = [
        RunTask(map_, a, b.nodes_multi, seed, config.smooth, keep_tree=seed == 0, label=str(a),
                preset=config.presets[0])
        for a in config.alphas
        for seed in range(b.seeds_multi)
    ]
    tasks += [RunTask(map_, a, b.nodes_multi, seed, config.smooth, preset="paper",
                      label=f"paper/{a}")
              for a in config.alphas for seed in range(_paper_runs(config, b.seeds_multi))]
    results = run_tasks(tasks, config.workers, on_done)
    by_alpha = {a: [r for r in results if r.label == str(a)] for a in config.alphas}
    rows = _multi_rows(by_alpha)
    summary = {
        "map": map_.name,
        "seeds": b.seeds_multi,
        "nodes": b.nodes_multi,
        "alphas": list(config.alphas),
        "rows": rows,
        "monotone": _monotone(rows, ""),
        "monotone_smoothed": _monotone(rows, "smoothed_") if config.smooth else None,
    }
    paper = {a: [r for r in results if r.label == f"paper/{a}"] for a in config.alphas}
    if any(paper.values()):
        summary["paper_rows"] = _multi_rows(paper)
    return summary, by_alpha


def _gap_route(r: RunResult) -> str:
    """Which gap of ``multi_obstacle``'s barrier (x in [4.5, 5.5]) the returned plan takes."""
    plan = r.smoothed_plan if r.smoothed_plan is not None else r.plan
    pts = np.array([w.mean for w in plan.waypoints])
    # the plan's height where it crosses the barrier's middle, x = 5
    for a, b in zip(pts[:-1], pts[1:], strict=False):
        if (a[0] - 5.0) * (b[0] - 5.0) <= 0 and a[0] != b[0]:
            y = a[1] + (5.0 - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
            return "medium" if y > 5.4 else ("wide" if y < 4.5 else "narrow")
    return "none"


def _multi_rows(by_alpha: dict[float, list[RunResult]]) -> list[dict[str, Any]]:
    rows = []
    for a, runs in by_alpha.items():
        routes = [_gap_route(r) for r in runs if r.found]
        rows.append({
            "alpha": a,
            "found": sum(r.found for r in runs),
            "distance": _stats([r.distance for r in runs]),
            "bits": _stats([r.bits for r in runs]),
            "cost": _stats([r.cost for r in runs]),
            "smoothed_distance": _stats([r.smoothed_distance for r in runs]),
            "smoothed_bits": _stats([r.smoothed_bits for r in runs]),
            "smoothed_cost": _stats([r.smoothed_cost for r in runs]),
            "routes": {k: routes.count(k) for k in ("narrow", "medium", "wide")},
        })
    return rows


def _monotone(rows: list[dict[str, Any]], prefix: str) -> dict[str, bool]:
    """Mean distance non-decreasing and mean bits non-increasing in alpha?

    ``alpha = 0`` prices bits at nothing, so its bits are arbitrary: the bits check
    runs over the alphas > 0 only, the distance check over all.
    """
    def means(key: str, positive_only: bool) -> list[float]:
        return [
            r[prefix + key]["mean"] for r in rows
            if (r["alpha"] > 0 or not positive_only) and r[prefix + key]["mean"] is not None
        ]

    dist = means("distance", False)
    bits = means("bits", True)
    d_ok = len(dist) == len(rows) and all(
        x <= y + 1e-9 for x, y in zip(dist, dist[1:], strict=False)
    )
    b_ok = all(x >= y - 1e-9 for x, y in zip(bits, bits[1:], strict=False))
    return {"distance_nondecreasing": d_ok, "bits_nonincreasing": b_ok,
            "both": d_ok and b_ok}


def task_count(config: ReproduceConfig) -> int:
    """Number of planner runs :func:`reproduce` will make (for a progress bar)."""
    b = config.budget
    per = {"1d": b.runs_1d + _paper_runs(config, b.runs_1d),
           "wall": 6 * b.seeds_wall + 2 * _paper_runs(config, b.seeds_wall),
           "multi": len(config.alphas) * (b.seeds_multi + _paper_runs(config, b.seeds_multi))}
    return sum(per[e] for e in config.experiments)


def reproduce(
    config: ReproduceConfig, on_run_done: Callable[[], None] | None = None
) -> dict[str, Any]:
    """Run the selected experiments and write results.json, results.md and the figures.

    Args:
        config: What to run and where to write.
        on_run_done: Called after every planner run (drives a progress bar).

    Returns:
        The results dictionary (what results.json holds).
    """
    import time

    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    results: dict[str, Any] = {
        "quick": config.quick,
        "budget": asdict(config.budget),
        "experiments": list(config.experiments),
        "workers": config.workers,
        "presets": list(config.presets),
    }
    figures: list[str] = []
    if "1d" in config.experiments:
        summary, runs = experiment_1d(config, on_run_done)
        results["1d"] = summary
        if runs and any(r.history is not None for r in runs):
            figures += figures_1d(out, load_map(config.scenario_1d), summary["optimum"], runs)
    if "wall" in config.experiments:
        summary, by_dir = experiment_wall(config, on_run_done)
        results["wall"] = summary
        maps = {"forward": load_map(config.scenario_wall[0]),
                "swapped": load_map(config.scenario_wall[1])}
        figures += figures_wall(out, maps, by_dir, summary["labels"])
    if "multi" in config.experiments:
        summary, by_alpha = experiment_multi(config, on_run_done)
        results["multi"] = summary
        figures += figures_multi(out, load_map(config.scenario_multi), by_alpha)
    results["figures"] = figures
    results["seconds"] = time.perf_counter() - t0
    write_json_atomic(out / "results.json", results)
    md = results_markdown(results)
    tmp = out / ".results.md.tmp"
    tmp.write_text(md, encoding="utf-8")
    os.replace(tmp, out / "results.md")
    return results
