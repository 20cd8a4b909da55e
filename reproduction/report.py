"""Writing the reproduction's results: figures, Markdown tables, atomic JSON.

Used by :func:`reproduction.reproduce.reproduce`; kept apart so that the experiments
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

#: A :class:`reproduction.reproduce.RunResult` (typed loosely: this module sits below it).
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

    from baselines.rrt.figures import draw_cost_curves, draw_tree_1d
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

    from baselines.rrt.figures import draw_tree_2d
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

    from baselines.rrt.figures import draw_tree_2d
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
    r1 = results.get("1d")
    if r1:
        lines += [
            f"## 1-D ({r1['map']}, alpha = {r1['alpha']:g}, W = {r1['W']:g})", "",
            "| runs | nodes | found | optimum | mean final cost | mean gap | worst gap "
            "| mean gap smoothed | worst gap smoothed |",
            "|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
            f"| {r1['runs']} | {r1['nodes']} | {r1['found']} | {_f(r1['optimum'], 4)} "
            f"| {_f(r1['final_cost']['mean'], 4)} | {_pct(r1['gap_mean'])} "
            f"| {_pct(r1['gap_worst'])} | {_pct(r1['smoothed_gap_mean'])} "
            f"| {_pct(r1['smoothed_gap_worst'])} |", "",
        ]
    rw = results.get("wall")
    if rw:
        lab = rw["labels"]
        lines += [
            f"## Diagonal wall ({rw['maps'][0]} / {rw['maps'][1]}, alpha = {rw['alpha']:g}, "
            f"{rw['seeds']} seeds x {rw['nodes']} nodes)", "",
            "Corridor B widens toward the goal (out of the funnel), A narrows toward it; the "
            "paper's RI cost prefers B in both directions. *Planned*: the corridor of the plan "
            "RI-RRT* returns (the best smoothed solution of its run). *Forced*: per seed, one "
            "plan through each corridor (the other blocked), "
            "both smoothed; the cheaper corridor wins.", "",
            "| direction | B is | planned: found | planned: B | raw mean bits | forced: pairs "
            "| forced: B cheaper | smoothed cost via ccw | smoothed cost via cw |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for direction in ("forward", "swapped"):
            d = rw[direction]
            b_side = "ccw" if lab[direction]["ccw"] == "B" else "cw"
            lines.append(
                f"| {direction} | {b_side} | {d['planned']['found']} "
                f"| {_pct(d['planned']['fraction_B'])} "
                f"| {_ms(d['planned']['bits'], 1)} | {d['forced']['pairs']} "
                f"| {_pct(d['forced']['fraction_B'])} | {_ms(d['forced']['smoothed_cost_ccw'])} "
                f"| {_ms(d['forced']['smoothed_cost_cw'])} |"
            )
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
            "| alpha | found | distance | bits | cost | distance (smoothed) | bits (smoothed) |",
            "|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for row in rm["rows"]:
            lines.append(
                f"| {row['alpha']:g} | {row['found']} | {_ms(row['distance'])} "
                f"| {_ms(row['bits'], 1)} | {_ms(row['cost'])} "
                f"| {_ms(row['smoothed_distance'])} | {_ms(row['smoothed_bits'], 1)} |"
            )
        mono = rm["monotone"]
        lines += [
            "",
            "Trade-off monotone (mean distance non-decreasing in alpha, mean bits "
            "non-increasing over alpha > 0): raw plans "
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


