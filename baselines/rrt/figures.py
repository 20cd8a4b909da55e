"""Figures of RI-RRT* trees and plans, in the style of the paper's figures.

* :func:`draw_tree_2d`: obstacles, the tree's edges, the plan, the chi^2 ellipses of
  the plan's waypoints and their propagation along each edge, start and goal
  (the paper's Figs. 4 and 5).
* :func:`draw_tree_1d`: position against covariance (the paper's Fig. 3a): each
  move-and-sense edge is a ramp ``P -> P + L W`` followed by a vertical drop to the
  posterior; the optimal single wedge in red.
* :func:`draw_cost_curves`: best cost against iteration for many runs (Fig. 3b):
  each run grey, the mean red, the optimum dashed.
* :func:`tree_figure`: one of the first two on a new figure, written to a PNG.

Matplotlib objects are created without ``pyplot`` (no global state); the map, the
ellipses and the 1-D plan saw-tooth are drawn by :mod:`ri_gym.plotting`, the one
implementation; figures are written with its atomic ``save_figure``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from ri_gym.baselines.rrt.plan import Plan
from ri_gym.baselines.rrt.tree import TreeView
from ri_gym.plotting import draw_ellipse, draw_map, draw_plan, new_figure, save_figure

__all__ = [
    "draw_cost_curves",
    "draw_tree_1d",
    "draw_tree_2d",
    "propagation_covs",
    "tree_figure",
    "wedge_polyline",
]

TREE_COLOR = "0.7"
PATH_COLOR = "black"
PROPAGATION_COLOR = "tab:blue"


def propagation_covs(
    x: np.ndarray, P: np.ndarray, x_next: np.ndarray, W: np.ndarray, count: int
) -> tuple[np.ndarray, np.ndarray]:
    """Centres and covariances of the sweep of the edge ``x -> x_next``.

    Returns ``count`` beliefs at ``s = 1/count, ..., 1`` along the edge: centre
    ``x + s (x_next - x)``, covariance ``P + s L W`` (before the measurement).
    """
    s = np.arange(1, count + 1) / count
    length = float(np.linalg.norm(np.asarray(x_next) - np.asarray(x)))
    centers = np.asarray(x)[None, :] + s[:, None] * (np.asarray(x_next) - np.asarray(x))
    covs = np.asarray(P)[None] + (s * length)[:, None, None] * np.asarray(W)[None]
    return centers, covs


def wedge_polyline(x: float, P: float, x_next: float, P_next: float, w: float) -> np.ndarray:
    """The 1-D move-and-sense edge in the (x, P) plane: ramp, then vertical drop.

    Returns:
        ``(3, 2)`` points ``(x, P)``, ``(x_next, P + |x_next - x| w)``, ``(x_next, P_next)``.
    """
    prior = P + abs(x_next - x) * w
    return np.array([[x, P], [x_next, prior], [x_next, P_next]])


def _tree_edges(tree: TreeView) -> tuple[np.ndarray, np.ndarray]:
    children = np.flatnonzero(np.asarray(tree.parents) >= 0)
    return np.asarray(tree.parents)[children], children


def draw_tree_2d(
    ax: Axes,
    map_: Any,
    tree: TreeView | None,
    plan: Plan | None,
    *,
    propagation: int = 3,
    title: str | None = None,
) -> None:
    """Draw a 2-D map, tree and plan on ``ax``.

    Args:
        ax: The axes.
        map_: The :class:`ri_gym.maps.Map`.
        tree: The planner's tree (``None``: no tree edges).
        plan: The plan (``None``: no path).
        propagation: Propagation ellipses drawn along each plan edge.
        title: Axes title.
    """
    draw_map(ax, map_)
    chi2 = float(map_.chi2)
    if tree is not None and len(tree.positions) > 1:
        parents, children = _tree_edges(tree)
        segs = np.stack([tree.positions[parents], tree.positions[children]], axis=1)
        ax.add_collection(LineCollection(list(segs), colors=TREE_COLOR, linewidths=0.4, zorder=1))
    if plan is not None:
        xs = np.array([w.mean for w in plan.waypoints])
        W = np.asarray(map_.W, np.float64)
        for a, b in plan.edges():
            centers, covs = propagation_covs(a.mean, a.cov, b.mean, W, propagation)
            for c, P in zip(centers, covs, strict=True):
                draw_ellipse(ax, c, P, chi2, edgecolor=PROPAGATION_COLOR, linewidth=0.6,
                             zorder=3)
        for w in plan.waypoints:
            draw_ellipse(ax, w.mean, w.cov, chi2, edgecolor=PATH_COLOR, linewidth=0.9,
                         zorder=4)
        ax.plot(xs[:, 0], xs[:, 1], color=PATH_COLOR, linewidth=1.4, zorder=5)
        ax.plot(xs[:, 0], xs[:, 1], "o", color=PATH_COLOR, markersize=2.0, zorder=5)
    if title:
        ax.set_title(title)


def draw_tree_1d(
    ax: Axes,
    map_: Any,
    tree: TreeView | None,
    plan: Plan | None,
    *,
    optimum: Sequence[tuple[float, float]] | None = None,
    title: str | None = None,
) -> None:
    """Draw a 1-D tree and plan as position against covariance (the paper's Fig. 3a).

    Args:
        ax: The axes.
        map_: The 1-D map.
        tree: The planner's tree (``None``: no tree edges).
        plan: The plan, in blue (``None``: none).
        optimum: Optional ``(x, P)`` polyline of the optimal plan, in red.
        title: Axes title.
    """
    w = float(np.asarray(map_.W)[0, 0])
    top = [float(map_.goal.P_max[0, 0]), float(map_.start.cov[0, 0])]
    if optimum is not None:
        top.append(float(np.max(np.asarray(optimum, np.float64)[:, 1])))
    if plan is not None and len(plan.waypoints) > 1:
        xs = np.array([float(p.mean[0]) for p in plan.waypoints])
        Ps = np.array([float(p.cov[0, 0]) for p in plan.waypoints])
        top.append(float(np.max(Ps[:-1] + np.abs(np.diff(xs)) * w)))
    draw_map(ax, map_, p_top=1.15 * max(top))
    if tree is not None and len(tree.positions) > 1:
        parents, children = _tree_edges(tree)
        x, P = tree.positions[:, 0], tree.covs[:, 0, 0]
        segs = [wedge_polyline(x[p], P[p], x[c], P[c], w)
                for p, c in zip(parents, children, strict=True)]
        ax.add_collection(LineCollection(list(segs), colors=TREE_COLOR, linewidths=0.4, zorder=1))
    if optimum is not None:
        opt = np.asarray(optimum, np.float64)
        ax.plot(opt[:, 0], opt[:, 1], color="red", linewidth=1.6, zorder=3, label="optimum")
    if plan is not None:
        draw_plan(ax, map_, [w_.mean for w_ in plan.waypoints], [w_.cov for w_ in plan.waypoints],
                  color="tab:blue", label=f"plan (cost {plan.cost:.3f})")
    ax.legend(loc="upper left", fontsize="small")
    if title:
        ax.set_title(title)


def draw_cost_curves(
    ax: Axes,
    histories: Sequence[np.ndarray],
    optimum: float | None = None,
    *,
    title: str | None = None,
) -> np.ndarray:
    """Best cost against iteration: each run grey, the mean red, the optimum dashed.

    Runs that stop earlier are held at their final cost (the best cost of a stopped
    run does not change); the mean is drawn from the first iteration at which every
    run has a solution.

    Returns:
        The mean curve (``inf`` where some run had no solution yet).
    """
    if not histories:
        raise ValueError("draw_cost_curves needs at least one history")
    n = max(len(h) for h in histories)
    padded = np.full((len(histories), n), np.inf)
    for i, h in enumerate(histories):
        h = np.asarray(h, np.float64)
        if h.size:
            padded[i, : h.size] = h
            padded[i, h.size:] = h[-1]
    its = np.arange(1, n + 1)
    for row in padded:
        ax.plot(its, np.where(np.isfinite(row), row, np.nan), color="0.6", linewidth=0.5)
    finite = np.all(np.isfinite(padded), axis=0)
    mean = np.where(finite, np.mean(np.where(finite, padded, 0.0), axis=0), np.inf)
    ax.plot(its, np.where(finite, mean, np.nan), color="red", linewidth=1.6, label="mean")
    if optimum is not None:
        ax.axhline(optimum, color="tab:blue", linestyle="--", linewidth=1.2,
                   label=f"optimum {optimum:.3f}")
    finite_vals = padded[np.isfinite(padded)]
    if finite_vals.size:
        lo = min(float(finite_vals.min()), optimum if optimum is not None else np.inf)
        hi = float(np.quantile(finite_vals, 0.98))
        ax.set_ylim(lo - 0.05 * (hi - lo + 1e-9), hi + 0.05 * (hi - lo + 1e-9))
    ax.set_xlabel("iteration")
    ax.set_ylabel("best path cost")
    ax.legend(loc="upper right", fontsize="small")
    if title:
        ax.set_title(title)
    return mean


def tree_figure(
    map_: Any,
    tree: TreeView | None,
    plan: Plan | None,
    path: str | os.PathLike[str] | None = None,
    *,
    optimum: Sequence[tuple[float, float]] | None = None,
    title: str | None = None,
) -> Figure:
    """A new figure of the tree and plan (2-D map view or 1-D x-vs-P), saved if ``path``."""
    fig, ax = new_figure((6.0, 6.0) if map_.dim == 2 else (7.0, 4.0), dpi=130)
    if map_.dim == 2:
        draw_tree_2d(ax, map_, tree, plan, title=title)
    else:
        draw_tree_1d(ax, map_, tree, plan, optimum=optimum, title=title)
    if path is not None:
        save_figure(fig, path)
    return fig
