"""Writing the reproduction's results: figures, Markdown tables, atomic JSON.

Used by :func:`ri_gym.reproduction.reproduce.reproduce`; kept apart so that the experiments
module stays about the experiments.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ri_gym.fileio import atomic_write_text
from ri_gym.maps import Map

#: A :class:`ri_gym.reproduction.reproduce.RunResult` (typed loosely: this module sits below it).
RunResult = Any

__all__ = ["figures_1d", "figures_multi", "figures_wall", "results_markdown",
           "single_wedge_polyline", "write_json_atomic"]


# ----------------------------------------------------------------- figures
def single_wedge_polyline(map_: Map) -> list[tuple[float, float]]:
    """The single-wedge plan in the ``(x, P)`` plane: ramp to the goal box, drop to ``P_max``."""
    x0 = float(map_.start.mean[0])
    target = float(np.clip(x0, map_.goal.min[0], map_.goal.max[0]))
    P0, w = float(map_.start.cov[0, 0]), float(map_.W[0, 0])
    return [(x0, P0), (target, P0 + abs(target - x0) * w), (target, float(map_.goal.P_max[0, 0]))]


def figures_1d(out: Path, map_: Map, optimum: float, runs: list[RunResult]) -> list[str]:
    """``fig_1d.png``: (a) a tree and plan in the (x, P) plane, (b) the cost curves."""
    from matplotlib.figure import Figure

    from ri_gym.baselines.rrt.figures import draw_cost_curves, draw_tree_1d
    from ri_gym.plotting import save_figure

    wedge = single_wedge_polyline(map_)
    fig = Figure(figsize=(12.0, 4.2))
    ax_a, ax_b = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    first = runs[0]
    draw_tree_1d(ax_a, map_, first.tree, first.plan, optimum=wedge,
                 title=f"(a) a plan with {first.nodes} nodes (seed {first.seed})")
    histories = [r.history for r in runs if r.history is not None]
    draw_cost_curves(ax_b, histories, optimum, title=f"(b) best cost, {len(histories)} runs")
    save_figure(fig, out / "fig_1d.png")
    return ["fig_1d.png"]


def figures_wall(
    out: Path,
    maps: dict[str, Map],
    by_dir: dict[str, list[RunResult]],
    labels: dict[str, dict[str, str]] | None = None,
) -> list[str]:
    """``fig_wall.png``: seed 0's tree and raw plan, forward and swapped."""
    from matplotlib.figure import Figure

    from ri_gym.baselines.rrt.figures import draw_tree_2d
    from ri_gym.plotting import save_figure

    fig = Figure(figsize=(12.0, 6.0))
    for i, (direction, runs) in enumerate(by_dir.items()):
        ax = fig.add_subplot(1, 2, i + 1)
        r = runs[0]
        side = r.extra.get("side")
        label = {1: "ccw", -1: "cw"}.get(side, "none") if side is not None else "no plan"
        if labels and label in labels.get(direction, {}):
            label += f" ({labels[direction][label]})"
        draw_tree_2d(ax, maps[direction], r.tree, r.plan,
                     title=f"{direction}: seed {r.seed}, corridor {label}")
    save_figure(fig, out / "fig_wall.png")
    return ["fig_wall.png"]


def figures_multi(out: Path, map_: Map, by_alpha: dict[float, list[RunResult]]) -> list[str]:
    """``fig_multi.png``: seed 0's tree and returned (smoothed) plan per alpha, side by side."""
    from matplotlib.figure import Figure

    from ri_gym.baselines.rrt.figures import draw_tree_2d
    from ri_gym.plotting import save_figure

    fig = Figure(figsize=(6.0 * len(by_alpha), 6.0))
    for i, (alpha, runs) in enumerate(by_alpha.items()):
        ax = fig.add_subplot(1, len(by_alpha), i + 1)
        r = runs[0]
        plan = r.smoothed_plan if r.smoothed_plan is not None else r.plan
        sub = f"distance {plan.distance:.2f}, bits {plan.bits:.1f}" if r.found else "no plan"
        draw_tree_2d(ax, map_, r.tree, plan,
                     title=f"({'abc'[i % 3]}) alpha = {alpha:g}: {sub}")
    save_figure(fig, out / "fig_multi.png")
    return ["fig_multi.png"]


# ------------------------------------------------------------------ output
def write_json_atomic(path: str | os.PathLike[str], data: Any) -> Path:
    """Write ``data`` as JSON to ``path`` via a temporary file and a rename."""
    return atomic_write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def _f(x: Any, digits: int = 3) -> str:
    return "n/a" if x is None else f"{x:.{digits}f}"


def _pct(x: Any) -> str:
    return "n/a" if x is None else f"{100.0 * x:.2f} %"


def _ms(s: dict[str, Any], digits: int = 2) -> str:
    if s["mean"] is None:
        return "n/a"
    return f"{s['mean']:.{digits}f} ± {s['std']:.{digits}f}"


def results_markdown(results: dict[str, Any]) -> str:
    """The results as Markdown tables (one section per experiment)."""
    lines = [f"# RI-RRT* reproduction ({'quick' if results.get('quick') else 'full'} budget)", ""]
    main = (results.get("presets") or ["default"])[0]
    r1 = results.get("1d")
    if r1:
        lines += [
            f"## 1-D ({r1['map']}, alpha = {r1['alpha']:g}, W = {r1['W']:g})", "",
            "*default*: every documented addition on; *paper*: `PlannerConfig.paper()`, "
            "Algorithm 1 alone (its smoothed column: the raw plan smoothed afterwards). "
            "alpha = 1, W = 0.75, 100 runs of 10,000 nodes are the paper's.", "",
            "| preset | runs | nodes | found | optimum | mean final cost | mean gap | worst gap "
            "| mean gap smoothed | worst gap smoothed |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for name, r in ((main, r1), ("paper", r1.get("paper"))):
            if not r:
                continue
            lines.append(
                f"| {name} | {r['runs']} | {r1['nodes']} | {r['found']} | {_f(r1['optimum'], 4)} "
                f"| {_f(r['final_cost']['mean'], 4)} | {_pct(r['gap_mean'])} "
                f"| {_pct(r['gap_worst'])} | {_pct(r['smoothed_gap_mean'])} "
                f"| {_pct(r['smoothed_gap_worst'])} |")
        lines.append("")
    rw = results.get("wall")
    if rw:
        lab = rw["labels"]
        returned = "smoothed" if rw.get("smooth", True) else "raw"
        lines += [
            f"## Diagonal wall ({rw['maps'][0]} / {rw['maps'][1]}, alpha = {rw['alpha']:g}, "
            f"{rw['seeds']} seeds x {rw['nodes']} nodes)", "",
            "Corridor B widens toward the goal (out of the funnel), A narrows toward it; the "
            "paper's RI cost prefers B in both directions. *Planned*: the corridor of the plan "
            f"RI-RRT* returns ({returned}). *Forced*: per seed, one "
            f"plan through each corridor (the other blocked), both {returned}; the cheaper "
            "corridor wins. The paper gives neither alpha nor a seed count for this "
            "experiment (it shows one plan per direction): alpha = 1 and the seeds per "
            "setting are this project's choices.", "",
            "| direction | B is | planned: found (tree's own) | planned: B | raw mean bits "
            f"| mean cost ({returned}) | forced: pairs "
            f"| forced: B cheaper | {returned} cost via ccw | {returned} cost via cw |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for direction in ("forward", "swapped"):
            d = rw[direction]
            b_side = "ccw" if lab[direction]["ccw"] == "B" else "cw"
            pl = d["planned"]
            lines.append(
                f"| {direction} | {b_side} | {pl['found']} ({pl.get('tree_found', pl['found'])}) "
                f"| {_pct(pl['fraction_B'])} "
                f"| {_ms(pl['bits'], 1)} | {_ms(pl.get('returned_cost', pl['cost']))} "
                f"| {d['forced']['pairs']} "
                f"| {_pct(d['forced']['fraction_B'])} | {_ms(d['forced']['smoothed_cost_ccw'])} "
                f"| {_ms(d['forced']['smoothed_cost_cw'])} |"
            )
        if any("paper" in rw[d] for d in ("forward", "swapped")):
            lines += [
                "", "Paper preset (Algorithm 1 alone; planned only):", "",
                "| direction | runs | found | through B | raw mean cost | raw mean bits "
                f"| mean cost ({returned}) |",
                "|---|---:|---:|---:|---:|---:|---:|",
            ]
            for direction in ("forward", "swapped"):
                pp = rw[direction].get("paper")
                if pp:
                    lines.append(
                        f"| {direction} | {pp['runs']} | {pp['found']} "
                        f"| {_pct(pp['fraction_B'])} | {_ms(pp['cost'])} | {_ms(pp['bits'], 1)} "
                        f"| {_ms(pp['returned_cost'])} |")
        yn = {True: "yes", False: "no"}
        lines += [
            "",
            "Preferred corridor flips when start and goal are swapped: planned "
            f"**{yn[rw['asymmetry_shown']['planned']]}**, forced "
            f"**{yn[rw['asymmetry_shown']['forced']]}**; B preferred in both directions "
            f"(the paper's effect): planned **{yn[rw['paper_effect_planned']]}**, forced "
            f"**{yn[rw['paper_effect_forced']]}**.",
            "",
        ]
    rm = results.get("multi")
    if rm:
        lines += [
            f"## Multiple obstacles ({rm['map']}, {rm['seeds']} seeds x {rm['nodes']} nodes)", "",
            "4,000 nodes and alpha in {0, 0.1, 0.3} are the paper's; the seeds per alpha are "
            "this project's choice (the paper shows one plan per alpha). Gap: which gap of the "
            "barrier the returned plan crosses (narrow 12 cm, medium 20 cm, wide 1.5 m).", "",
            "| preset | alpha | found | distance | bits | cost | distance (smoothed) "
            "| bits (smoothed) | cost (smoothed) | gap narrow/medium/wide |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|",
        ]
        for name, rows in ((main, rm["rows"]), ("paper", rm.get("paper_rows") or [])):
            for row in rows:
                routes = row.get("routes", {})
                lines.append(
                    f"| {name} | {row['alpha']:g} | {row['found']} | {_ms(row['distance'])} "
                    f"| {_ms(row['bits'], 1)} | {_ms(row['cost'])} "
                    f"| {_ms(row['smoothed_distance'])} | {_ms(row['smoothed_bits'], 1)} "
                    f"| {_ms(row['smoothed_cost'])} "
                    f"| {routes.get('narrow', 0)}/{routes.get('medium', 0)}/"
                    f"{routes.get('wide', 0)} |"
                )
        mono = rm["monotone"]
        lines += [
            "",
            f"Trade-off monotone ({main} preset; mean distance non-decreasing in alpha, mean "
            "bits non-increasing over alpha > 0): raw plans "
            f"**{'yes' if mono['both'] else 'no'}** (distance "
            f"{'yes' if mono['distance_nondecreasing'] else 'no'}, bits "
            f"{'yes' if mono['bits_nonincreasing'] else 'no'})"
            + (
                f"; smoothed **{'yes' if rm['monotone_smoothed']['both'] else 'no'}**."
                if rm.get("monotone_smoothed") else "."
            ),
            "",
        ]
    if results.get("figures"):
        lines += ["Figures: " + ", ".join(f"`{f}`" for f in results["figures"]), ""]
    return "\n".join(lines)


