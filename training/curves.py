"""Learning curves: ``curves.png`` beside a run's ``evaluations.csv``, and bands over seeds.

:func:`plot_run` draws one run's evaluations (success, arrival, SPC and the cost of the
successful episodes against timesteps); :func:`plot_seeds` draws several runs as the mean
and a 95 % percentile-bootstrap band over seeds at each evaluation (rliable's style of
interval estimates), with optional reference levels (the expert's) as dashed lines.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["PANELS", "plot_run", "plot_seed_rows", "plot_seeds", "read_evaluations"]

#: The panels: (column of evaluations.csv, title).
PANELS: tuple[tuple[str, str], ...] = (
    ("success_rate", "success (belief)"),
    ("arrival_rate", "arrival"),
    ("spc", "SPC"),
    ("success_cost", "cost of successes"),
)


def read_evaluations(path: str | Path) -> dict[str, np.ndarray]:
    """``evaluations.csv`` as float columns (missing or empty cells are ``nan``)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))

    def num(v: Any) -> float:
        try:
            return float(v)
        except (TypeError, ValueError):
            return math.nan

    keys = rows[0].keys() if rows else ["timesteps"]
    return {k: np.array([num(r.get(k)) for r in rows]) for k in keys}


def _timestep_axis(ax: Any) -> None:
    """Timesteps in thousands (``50k``), so that the tick labels do not run together."""
    from matplotlib.ticker import FuncFormatter

    ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x / 1000:g}k" if x else "0"))
    ax.set_xlabel("timesteps")
    ax.grid(alpha=0.3)


def _figure(rows: int = 1) -> tuple[Any, Any]:
    """A figure with ``rows`` rows of the panels; its axes as a ``rows x panels`` grid."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(rows, len(PANELS), squeeze=False,
                             figsize=(4.0 * len(PANELS), 3.2 * rows))
    return fig, axes


def _save(fig: Any, out: Path) -> Path:
    from ri_gym.fileio import atomic_write

    fig.tight_layout()
    atomic_write(out, lambda p: fig.savefig(p, format="png", dpi=110))
    import matplotlib.pyplot as plt

    plt.close(fig)
    return out


def plot_run(run_dir: str | Path, out: str | Path | None = None) -> Path:
    """Draw ``<run>/evaluations.csv`` into ``<run>/curves.png`` (or ``out``)."""
    run = Path(run_dir)
    data = read_evaluations(run / "evaluations.csv")
    fig, (axes,) = _figure()
    for ax, (key, title) in zip(axes, PANELS, strict=True):
        if key in data:
            ax.plot(data["timesteps"], data[key], marker="o", ms=3)
        ax.set_title(title)
        _timestep_axis(ax)
    return _save(fig, Path(out) if out else run / "curves.png")


def _draw_seeds(axes: Sequence[Any], groups: Mapping[str, Sequence[str | Path]],
                references: Mapping[str, float] | None) -> None:
    import warnings

    rng_seed = 20211206
    warnings.filterwarnings("ignore", message="Mean of empty slice", category=RuntimeWarning)
    warnings.filterwarnings("ignore", message="All-NaN slice", category=RuntimeWarning)
    for label, runs in groups.items():
        curves = [read_evaluations(Path(r) / "evaluations.csv") for r in runs]
        n = min(len(c["timesteps"]) for c in curves)
        steps = curves[0]["timesteps"][:n]
        for ax, (key, _) in zip(axes, PANELS, strict=True):
            stack = np.array([c.get(key, np.full(n, np.nan))[:n] for c in curves])
            mean = np.nanmean(stack, axis=0)
            rng = np.random.default_rng(rng_seed)
            idx = rng.integers(0, len(stack), size=(2000, len(stack)))
            boot = np.nanmean(stack[idx], axis=1)
            lo, hi = np.nanpercentile(boot, [2.5, 97.5], axis=0)
            ax.plot(steps, mean, label=f"{label} ({len(runs)} seeds)")
            ax.fill_between(steps, lo, hi, alpha=0.25)
    for ax, (key, panel) in zip(axes, PANELS, strict=True):
        if references and key in references:
            ax.axhline(references[key], ls="--", color="k", lw=1, label="expert")
        ax.set_title(panel)
        _timestep_axis(ax)
    axes[0].legend(fontsize=7)


def plot_seeds(groups: Mapping[str, Sequence[str | Path]], out: str | Path,
               references: Mapping[str, float] | None = None, title: str = "") -> Path:
    """Mean and a 95 % bootstrap band over the seeds of each group, per panel.

    Args:
        groups: Label -> run folders (one per seed), all evaluated at the same timesteps.
        out: The PNG to write.
        references: Panel column -> a level to draw as a dashed line (the expert's).
        title: The figure's title.
    """
    fig, (axes,) = _figure()
    _draw_seeds(axes, groups, references)
    if title:
        fig.suptitle(title)
    return _save(fig, Path(out))


def plot_seed_rows(rows: Sequence[tuple[str, Mapping[str, Sequence[str | Path]],
                                        Mapping[str, float] | None]],
                   out: str | Path) -> Path:
    """:func:`plot_seeds` for several envs in one figure: a row of panels per env.

    Args:
        rows: ``(title, groups, references)`` per row, as :func:`plot_seeds` takes them.
        out: The PNG to write.

    Raises:
        ValueError: If ``rows`` is empty.
    """
    if not rows:
        raise ValueError("plot_seed_rows needs at least one row")
    fig, grid = _figure(len(rows))
    for axes, (title, groups, references) in zip(grid, rows, strict=True):
        _draw_seeds(axes, groups, references)
        axes[0].set_ylabel(title, fontsize=9)
    return _save(fig, Path(out))
