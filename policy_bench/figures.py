"""The benchmark's figures (headless matplotlib through :mod:`ri_gym.plotting`).

* ``bars_<Env>[_a<alpha>].png``: one panel per metric (success, collision, cost,
  distance, bits, senses, compute), a bar per policy with its 95 % bootstrap CI;
* ``trajectories_<Env>.png``: every policy's belief path on the same seed (the first),
  its chi^2 ellipses at the sense events (1-D: the ``(x, P)`` plane, sense events as
  dots), the true path dotted;
* ``tradeoff_<Env>.png``: mean distance against mean bits across alpha for RI-RRT* and
  the learned policies, with CIs;
* ``suite_<suite>.png`` (``--suite``): per map, every policy's arrival rate with its CI,
  and its cost of successes over the map's ``rrt``'s.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ri_gym.plotting import draw_ellipse, draw_map, new_figure, save_figure
from ri_gym.policy_bench.harness import alpha_text
from ri_gym.policy_bench.specs import role_of

__all__ = ["bar_figure", "benchmark_figures", "suite_figure", "tradeoff_figure",
           "trajectories_png", "trajectory_figure"]

BAR_METRICS: tuple[tuple[str, str, str, str], ...] = (
    ("success rate", "success_rate", "success_rate_low", "success_rate_high"),
    ("collision rate", "collision_rate", "collision_rate_low", "collision_rate_high"),
    ("cost", "cost_mean", "cost_mean_low", "cost_mean_high"),
    ("distance [m]", "distance_mean", "distance_mean_low", "distance_mean_high"),
    ("bits", "bits_mean", "bits_mean_low", "bits_mean_high"),
    ("senses", "senses_mean", "senses_mean_low", "senses_mean_high"),
    ("compute [s/episode]", "policy_seconds_mean", "policy_seconds_mean_low",
     "policy_seconds_mean_high"),
    ("P(improve) vs rrt", "prob_improvement", "prob_improvement_low", "prob_improvement_high"),
)


def _colors(names: list[str]) -> dict[str, Any]:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return {n: cmap(i % 10) for i, n in enumerate(names)}


def _num(x: Any) -> float:
    return float(x) if isinstance(x, (int, float)) and x is not None and math.isfinite(x) \
        else float("nan")


def bar_figure(path: Path, rows: list[dict[str, Any]], title: str) -> Path:
    """Bars with CIs, one panel per metric, one bar per policy."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13.0, 6.0), dpi=100)
    FigureCanvasAgg(fig)
    names = [r["policy"] for r in rows]
    colors = _colors(names)
    axes = fig.subplots(2, 4)
    for ax, (label, key, low, high) in zip(axes.flat, BAR_METRICS, strict=True):
        vals = np.array([_num(r.get(key)) for r in rows])
        lo = np.array([_num(r.get(low)) for r in rows])
        hi = np.array([_num(r.get(high)) for r in rows])
        err = np.vstack([np.nan_to_num(vals - lo), np.nan_to_num(hi - vals)])
        err = np.clip(err, 0.0, None)
        x = np.arange(len(rows))
        ax.bar(x, np.nan_to_num(vals), yerr=err, capsize=3,
               color=[colors[n] for n in names])
        ax.set_xticks(x, names, rotation=45, ha="right", fontsize=7)
        ax.set_title(label, fontsize=9)
        ax.tick_params(axis="y", labelsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path, dpi=100)


def trajectory_figure(path: Path, trajectories: dict[str, dict[str, Any]], title: str) -> Path:
    """Every policy's belief path on the same seed, sense events marked."""
    from ri_gym.maps import load_map

    first = next(iter(trajectories.values()))
    m = load_map(first["map"])
    fig, ax = new_figure((7.0, 6.0))
    draw_map(ax, m)
    colors = _colors(list(trajectories))
    for name, tr in trajectories.items():
        c = colors[name]
        means = np.asarray(tr["mean"], dtype=np.float64)
        covs = np.asarray(tr["cov"], dtype=np.float64)
        sensed = np.asarray(tr["sensed"], dtype=bool)
        end = "ok" if tr.get("success") else ("crash" if tr.get("collision") else "timeout")
        label = f"{name} ({end}, {int(sensed.sum())} senses)"
        if m.dim == 1:
            ax.plot(means[:, 0], covs[:, 0, 0], "-", color=c, lw=1.2, label=label)
            ax.plot(means[sensed, 0], covs[sensed, 0, 0], "o", color=c, ms=4)
        else:
            ax.plot(means[:, 0], means[:, 1], "-", color=c, lw=1.2, label=label)
            truth = [t for t in tr["true"] if t is not None]
            if truth:
                t = np.asarray(truth, dtype=np.float64)
                ax.plot(t[:, 0], t[:, 1], ":", color=c, lw=0.8)
            for k in np.flatnonzero(sensed):
                draw_ellipse(ax, means[k], covs[k], float(tr["chi2"]), color=c, linewidth=0.8)
                ax.plot([means[k, 0]], [means[k, 1]], "o", color=c, ms=3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title, fontsize=9)
    return save_figure(fig, path, dpi=100)


def _merged_labels(alphas: list[float], x: np.ndarray, y: np.ndarray,
                   tol: tuple[float, float]) -> list[tuple[float, float, str]]:
    """One label per group of points that coincide (within ``tol``): ``α=0.3, 1``."""
    out: list[tuple[float, float, list[str]]] = []
    for a, xi, yi in zip(alphas, x, y, strict=True):
        for item in out:
            if abs(item[0] - xi) <= tol[0] and abs(item[1] - yi) <= tol[1]:
                item[2].append(f"{a:g}")
                break
        else:
            out.append((float(xi), float(yi), [f"{a:g}"]))
    return [(xi, yi, "α=" + ", ".join(labels)) for xi, yi, labels in out]


def tradeoff_figure(path: Path, rows: list[dict[str, Any]], title: str,
                    fixed_alpha: float | None = None) -> Path:
    """Mean distance against mean bits across alpha, one line per policy that acts on it.

    A learned policy (kind ``model`` or ``class``) that does not observe alpha (no
    ``obs_task``) has the same distance and bits at every alpha, so it is one point (its row
    at ``fixed_alpha``, the env's registered alpha), marked as fixed; one that observes it
    (the generalist) is a line like the planners'. Points of a line that coincide share one
    label, so no two labels print on top of each other.
    """
    fig, ax = new_figure((6.5, 5.0))
    by_policy: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by_policy.setdefault(r["policy"], []).append(r)
    colors = _colors(list(by_policy))
    xs = [_num(r["bits_mean"]) for r in rows]
    ys = [_num(r["distance_mean"]) for r in rows]
    span = (np.nanmax(xs) - np.nanmin(xs) if rows else 1.0,
            np.nanmax(ys) - np.nanmin(ys) if rows else 1.0)
    tol = (0.03 * max(span[0], 1e-9), 0.03 * max(span[1], 1e-9))
    for k, (name, rs) in enumerate(by_policy.items()):
        rs = sorted(rs, key=lambda r: r["alpha"])
        fixed = role_of(str(rs[0].get("kind"))) == "learned" and not rs[0].get("observes_alpha")
        if fixed:
            at = [r for r in rs if fixed_alpha is None or r["alpha"] == fixed_alpha] or rs[:1]
            rs = at[:1]
        x = np.array([_num(r["bits_mean"]) for r in rs])
        y = np.array([_num(r["distance_mean"]) for r in rs])
        xerr = np.clip(np.vstack([x - [_num(r["bits_mean_low"]) for r in rs],
                                  [_num(r["bits_mean_high"]) for r in rs] - x]), 0, None)
        yerr = np.clip(np.vstack([y - [_num(r["distance_mean_low"]) for r in rs],
                                  [_num(r["distance_mean_high"]) for r in rs] - y]), 0, None)
        label = f"{name} (fixed: trained at α={rs[0]['alpha']:g})" if fixed else name
        ax.errorbar(x, y, xerr=np.nan_to_num(xerr), yerr=np.nan_to_num(yerr),
                    fmt="s" if fixed else "o-", color=colors[name], capsize=3, label=label,
                    lw=1.2, ms=5 if fixed else 4)
        if not fixed:
            # each line's labels on its own side, so two lines' labels do not meet
            offset = ((4, 4), (4, -11), (-40, 4), (-40, -11))[k % 4]
            for xi, yi, text in _merged_labels([r["alpha"] for r in rs], x, y, tol):
                ax.annotate(text, (xi, yi), fontsize=7, xytext=offset,
                            textcoords="offset points", color=colors[name])
    ax.set_xlabel("bits per episode")
    ax.set_ylabel("distance per episode [m]")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return save_figure(fig, path, dpi=100)


def trajectories_png(folder: Path, short: str, trajectories: dict[str, Any] | None,
                     label: str) -> list[str]:
    """``figures/trajectories_<short>.png`` of ``trajectories`` (none without them)."""
    if not trajectories:
        return []
    name = f"figures/trajectories_{short}.png"
    trajectory_figure(folder / name, trajectories,
                      f"{label}: belief paths, chi^2 ellipses at the sense events")
    return [name]


def benchmark_figures(folder: Path, results: dict[str, Any]) -> list[str]:
    """Draw every figure of a benchmark into ``folder``; return their relative paths."""
    cfg = results["config"]
    names: list[str] = []
    main = [r for r in results["rows"] if r["group"] == "main"]
    for env_id in cfg["envs"]:
        short = env_id.split("/")[-1].removesuffix("-v0")
        alphas = cfg["per_env"][env_id]["alphas"]
        for alpha in alphas:
            rows = [r for r in main if r["env"] == env_id and r["alpha"] == alpha]
            if not rows:
                continue
            suffix = "" if len(alphas) == 1 else f"_a{alpha_text(alpha)}"
            name = f"figures/bars_{short}{suffix}.png"
            bar_figure(folder / name, rows, f"{env_id}, alpha = {alpha_text(alpha)}, "
                       f"{rows[0]['episodes']} episodes (95 % bootstrap CIs)")
            names.append(name)
        names += trajectories_png(folder, short,
                                  results["trajectories"].get(f"{env_id}|{alpha_text(alphas[0])}"),
                                  f"{env_id}, alpha = {alpha_text(alphas[0])}, seed {cfg['seed']}")
        trade = [r for r in main if r["env"] == env_id and (
            role_of(r["kind"]) in ("planner", "learned"))]
        if len({r["alpha"] for r in trade}) > 1:
            name = f"figures/tradeoff_{short}.png"
            tradeoff_figure(folder / name, trade, f"{env_id}: distance against bits across "
                            "alpha", fixed_alpha=alphas[0])
            names.append(name)
    return names


def suite_figure(path: Path, rows: list[dict[str, Any]], title: str,
                 cost_target: float = 1.15) -> Path:
    """Per map of a suite: each policy's arrival (with CI) and its cost ratio to ``rrt``.

    ``rows`` are a suite's rows (keys ``map``, ``policy``, ``baseline``,
    ``success_cost_ratio``); the map's ``rrt`` (its best variant) is drawn as ``rrt``, its
    other variant is left out.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    maps = list(dict.fromkeys(r["map"] for r in rows))
    variants = {r["policy"] for r in rows if str(r["policy"]).startswith("rrt@")}
    names = ["rrt"] + list(dict.fromkeys(r["policy"] for r in rows
                                         if r["policy"] not in variants))
    shown = {(r["map"], "rrt" if r["baseline"] else r["policy"]): r for r in rows
             if r["baseline"] or r["policy"] not in variants}
    colors = _colors(names)
    fig = Figure(figsize=(max(8.0, 1.3 * len(maps) + 3), 7.0), dpi=100)
    FigureCanvasAgg(fig)
    ax_arr, ax_cost = fig.subplots(2, 1, sharex=True)
    width = 0.8 / len(names)
    x = np.arange(len(maps))
    for k, name in enumerate(names):
        got = [shown.get((m, name), {}) for m in maps]
        vals = np.array([_num(r.get("arrival_rate")) for r in got])
        err = np.clip(np.vstack([vals - [_num(r.get("arrival_rate_low")) for r in got],
                                 [_num(r.get("arrival_rate_high")) for r in got] - vals]),
                      0.0, None)
        pos = x - 0.4 + (k + 0.5) * width
        ax_arr.bar(pos, np.nan_to_num(vals), width, yerr=np.nan_to_num(err), capsize=2,
                   color=colors[name], label=name)
        if name != "rrt":
            ratio = np.array([_num(r.get("success_cost_ratio")) for r in got])
            ax_cost.bar(pos, np.nan_to_num(ratio), width, color=colors[name])
    ax_cost.axhline(1.0, color="black", lw=0.8)
    ax_cost.axhline(cost_target, color="tab:red", lw=0.8, ls="--",
                    label=f"target {cost_target:g}x")
    ax_arr.set_ylabel("arrival rate")
    ax_arr.set_ylim(0.0, 1.3)
    ax_arr.set_yticks([0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
    ax_arr.legend(fontsize=7, ncol=min(7, len(names)), loc="upper center")
    ax_cost.set_ylabel("cost of successes / rrt's")
    ax_cost.legend(fontsize=7, loc="upper left")
    ax_cost.set_xticks(x, [m.split("/", 1)[-1] for m in maps], rotation=30, ha="right")
    for ax in (ax_arr, ax_cost):
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path, dpi=100)
