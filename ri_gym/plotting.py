"""Matplotlib drawing of maps, beliefs and plans (shared by the CLI, figures, rendering).

Everything draws on an ``Axes`` passed in, or on a ``matplotlib.figure.Figure`` made
here and rendered with the Agg canvas: no pyplot, so no global state and no window.

2-D maps are drawn in the plane (walls, obstacles, chi^2 ellipses, goal box). 1-D maps
are drawn as the paper's 1-D figure: position on x, variance ``P`` on y. There the
hatched region above the curve ``P = clearance(x)^2 / chi2`` is where a belief touches a
wall or obstacle, the goal is the rectangle ``[min, max] x (0, P_max]``, and a
move-and-sense plan is the saw-tooth of :func:`draw_plan` (the paper's "wedge").

>>> import tempfile, os
>>> from ri_gym.maps import load_map
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = plot_map(load_map("diagonal_wall"), os.path.join(tmp, "m.png"))
...     path.stat().st_size > 0
True
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import patches
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from ri_gym.fileio import atomic_write
from ri_gym.maps import Map
from ri_gym.shapes import Box, Circle, Polygon

__all__ = ["draw_ellipse", "draw_map", "draw_plan", "new_figure", "plot_map", "save_figure"]

OBSTACLE_STYLE: dict[str, Any] = {"facecolor": "0.35", "edgecolor": "black", "linewidth": 0.8}
START_COLOR = "tab:red"
GOAL_COLOR = "tab:blue"
PLAN_COLOR = "black"
SWEEP_COLOR = "tab:cyan"


def new_figure(size: tuple[float, float] = (6.0, 6.0), dpi: int = 100) -> tuple[Figure, Axes]:
    """A figure with one axes, attached to an Agg canvas (headless, not in pyplot)."""
    fig = Figure(figsize=size, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot(1, 1, 1)


def save_figure(fig: Figure, out_path: str | os.PathLike[str], *, dpi: int | None = None) -> Path:
    """Save ``fig`` as PNG atomically (temporary file in the same folder, then replace).

    Returns:
        The path written.
    """
    return atomic_write(
        out_path, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi, bbox_inches="tight")
    )


def draw_ellipse(ax: Axes, mean: ArrayLike, cov: ArrayLike, chi2: float, **style: Any) -> Any:
    """Draw the chi^2 ellipse ``{y : (y - mean)^T cov^-1 (y - mean) <= chi2}``.

    In 2-D this is an ellipse patch. In 1-D (the ``(x, P)`` plane) it is the interval
    ``mean +- sqrt(chi2 * P)`` drawn at height ``P``, with a dot at ``(mean, P)``.

    Args:
        ax: Axes to draw on.
        mean: Position, shape ``(d,)``.
        cov: Covariance, shape ``(d, d)``.
        chi2: The chi^2 threshold (``map.chi2``).
        **style: Matplotlib style (``color``, ``alpha``, ``linewidth``, ...).

    Returns:
        The artist added.
    """
    m = np.asarray(mean, dtype=np.float64).reshape(-1)
    P = np.asarray(cov, dtype=np.float64).reshape(m.size, m.size)
    if m.size == 1:
        half = float(np.sqrt(chi2 * P[0, 0]))
        color = style.pop("color", PLAN_COLOR)
        (line,) = ax.plot([m[0] - half, m[0] + half], [P[0, 0]] * 2, color=color, **style)
        ax.plot([m[0]], [P[0, 0]], "o", color=color, markersize=3)
        return line
    vals, vecs = np.linalg.eigh(P)
    angle = float(np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1])))
    width, height = 2.0 * np.sqrt(chi2 * vals[::-1])
    style.setdefault("fill", False)
    if "color" in style and not style["fill"]:
        style.setdefault("edgecolor", style.pop("color"))
    patch = patches.Ellipse((m[0], m[1]), float(width), float(height), angle=angle, **style)
    ax.add_patch(patch)
    return patch


def _draw_obstacles_2d(ax: Axes, m: Map, show_inflated: bool) -> None:
    for obs in m.obstacles:
        if isinstance(obs, Box):
            (x0, y0), (x1, y1) = obs.min, obs.max
            patch: patches.Patch = patches.Rectangle((x0, y0), x1 - x0, y1 - y0, **OBSTACLE_STYLE)
        elif isinstance(obs, Circle):
            cx, cy = obs.center
            patch = patches.Circle((cx, cy), obs.radius, **OBSTACLE_STYLE)
        elif isinstance(obs, Polygon):
            patch = patches.Polygon(obs.vertices, closed=True, **OBSTACLE_STYLE)
        else:  # pragma: no cover - Map validates the obstacle types
            continue
        ax.add_patch(patch)
        if show_inflated and m.robot_radius > 0:
            for poly in obs.inflated_polygons(m.robot_radius):
                ax.add_patch(
                    patches.Polygon(poly, closed=True, fill=False, linestyle="--",
                                    edgecolor="0.5", linewidth=0.6)
                )


def _draw_map_2d(ax: Axes, m: Map, show_start: bool, show_goal: bool, inflated: bool) -> None:
    (x0, x1), (y0, y1) = m.bounds
    ax.add_patch(patches.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor="black",
                                   linewidth=2.5))
    _draw_obstacles_2d(ax, m, inflated)
    if show_goal:
        (gx0, gy0), (gx1, gy1) = m.goal.min, m.goal.max
        ax.add_patch(patches.Rectangle((gx0, gy0), gx1 - gx0, gy1 - gy0, fill=False,
                                       edgecolor=GOAL_COLOR, linewidth=1.5, label="goal"))
        draw_ellipse(ax, m.goal.center, m.goal.P_max, m.chi2, edgecolor=GOAL_COLOR,
                     linestyle=":", linewidth=1.0)
    if show_start:
        ax.plot(*m.start.mean, "o", color=START_COLOR, markersize=4, label="start")
        draw_ellipse(ax, m.start.mean, m.start.cov, m.chi2, edgecolor=START_COLOR, linewidth=1.0)
    pad = 0.02 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _draw_map_1d(ax: Axes, m: Map, show_start: bool, show_goal: bool, p_top: float) -> None:
    x0, x1 = m.bounds[0]
    xs = np.linspace(x0, x1, 801)
    clearance = m.checker.euclidean_clearance(xs[:, None])
    p_safe = clearance**2 / m.chi2
    ax.fill_between(xs, np.minimum(p_safe, p_top), p_top, color="0.85", hatch="//",
                    edgecolor="0.6", linewidth=0.0, label="unsafe")
    ax.plot(xs, np.minimum(p_safe, p_top), color="0.4", linewidth=0.8)
    for obs in m.obstacles:
        if isinstance(obs, Box):  # 1-D maps hold only boxes
            ax.axvspan(obs.min[0], obs.max[0], **OBSTACLE_STYLE)
    for wall in (x0, x1):
        ax.axvline(wall, color="black", linewidth=2.5)
    if show_goal:
        lo, hi = m.goal.min[0], m.goal.max[0]
        ax.add_patch(patches.Rectangle((lo, 0.0), hi - lo, m.goal.P_max[0, 0], fill=False,
                                       edgecolor=GOAL_COLOR, linewidth=1.5, label="goal"))
    if show_start:
        ax.plot([m.start.mean[0]], [m.start.cov[0, 0]], "o", color=START_COLOR, markersize=5,
                label="start")
    pad = 0.02 * (x1 - x0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(0.0, p_top)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("P [m^2]")


def draw_map(
    ax: Axes,
    m: Map,
    *,
    show_start: bool = True,
    show_goal: bool = True,
    show_inflated: bool = False,
    p_top: float | None = None,
) -> None:
    """Draw a map: walls, obstacles, the start's chi^2 ellipse and the goal region.

    Args:
        ax: Axes to draw on.
        m: The map.
        show_start: Draw the start belief.
        show_goal: Draw the goal box (and, in 2-D, the ``P_max`` ellipse at its centre).
        show_inflated: In 2-D, outline the obstacles grown by the robot radius.
        p_top: 1-D only: upper limit of the variance axis (default: a little above the
            variance reached by crossing the whole map without sensing).
    """
    if m.dim == 1:
        if p_top is None:
            span = float(m.bounds[0, 1] - m.bounds[0, 0])
            p_top = 1.1 * float(m.start.cov[0, 0] + span * m.W[0, 0])
        _draw_map_1d(ax, m, show_start, show_goal, p_top)
    else:
        _draw_map_2d(ax, m, show_start, show_goal, show_inflated)
    ax.set_title(m.name)


def draw_plan(
    ax: Axes,
    m: Map,
    means: ArrayLike,
    covs: ArrayLike,
    *,
    color: str = PLAN_COLOR,
    sweep: bool = True,
    label: str | None = None,
) -> None:
    """Draw a move-and-sense plan: node ``k`` is the belief *after* sensing at ``means[k]``.

    In 2-D: the path, the posterior ellipse at every node and (``sweep``) the
    propagated prior ``P_k + L W`` at the next node before its measurement. In 1-D:
    the saw-tooth in the ``(x, P)`` plane -- the covariance grows along each edge, then
    drops at the measurement.

    Args:
        ax: Axes to draw on (already showing ``m``).
        m: The map (for ``W`` and ``chi2``).
        means: Node positions, ``(n, d)``.
        covs: Node covariances after sensing, ``(n, d, d)``.
        color: Colour of the path and the posterior ellipses.
        sweep: Also draw the propagated covariances.
        label: Legend label of the path.
    """
    xs = np.asarray(means, dtype=np.float64).reshape(-1, m.dim)
    Ps = np.asarray(covs, dtype=np.float64).reshape(-1, m.dim, m.dim)
    lengths = np.linalg.norm(np.diff(xs, axis=0), axis=1)
    priors = Ps[:-1] + lengths[:, None, None] * m.W
    if m.dim == 1:
        px: list[float] = [float(xs[0, 0])]
        py: list[float] = [float(Ps[0, 0, 0])]
        for k in range(len(lengths)):
            px += [float(xs[k + 1, 0])] * 2
            py += [float(priors[k, 0, 0]), float(Ps[k + 1, 0, 0])]
        ax.plot(px, py, color=color, linewidth=1.5, label=label)
        return
    ax.plot(xs[:, 0], xs[:, 1], color=color, linewidth=1.5, label=label)
    for x, P in zip(xs, Ps, strict=True):
        draw_ellipse(ax, x, P, m.chi2, edgecolor=color, linewidth=0.8)
    if sweep:
        for x, P in zip(xs[1:], priors, strict=True):
            draw_ellipse(ax, x, P, m.chi2, edgecolor=SWEEP_COLOR, linewidth=0.6)


def plot_map(
    m: Map,
    out_path: str | os.PathLike[str],
    *,
    plans: Sequence[tuple[ArrayLike, ArrayLike]] = (),
    dpi: int = 120,
) -> Path:
    """Render ``m`` (and optional plans ``(means, covs)``) to a PNG, written atomically.

    Returns:
        The path written.
    """
    fig, ax = new_figure((7.0, 4.0) if m.dim == 1 else (6.0, 6.0), dpi=dpi)
    draw_map(ax, m, show_inflated=True)
    for means, covs in plans:
        draw_plan(ax, m, means, covs)
    ax.legend(loc="best", fontsize=7)
    return save_figure(fig, out_path, dpi=dpi)
