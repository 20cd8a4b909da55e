"""Learning-curve figures: the seeds' mean per panel, the expert's level, one row per env."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from ri_gym.training import curves


def _run(folder, success, spc):
    folder.mkdir(parents=True)
    with open(folder / "evaluations.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["timesteps", "success_rate", "arrival_rate", "spc", "success_cost"])
        for t, (a, b) in enumerate(zip(success, spc, strict=True)):
            w.writerow([1000 * t, a, a, b, "" if a == 0 else 9.0])
    return folder


def test_the_curves_are_the_seeds_mean_with_the_experts_level(tmp_path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [_run(tmp_path / f"s{k}", [0.0, 0.5, 0.9 + 0.05 * k], [0.0, 0.3, 0.8])
            for k in range(3)]
    fig, axes = plt.subplots(1, len(curves.PANELS))
    curves._draw_seeds(axes, {"PPO": runs}, {"spc": 0.7})
    success = axes[0].lines[0]
    assert list(success.get_xdata()) == [0, 1000, 2000]
    assert success.get_ydata() == pytest.approx([0.0, 0.5, 0.95])  # the mean of 3 seeds
    spc_panel = axes[2]
    assert any(np.allclose(line.get_ydata(), 0.7) for line in spc_panel.lines)  # the expert
    assert not any(np.allclose(line.get_ydata(), 0.7) for line in axes[0].lines)
    plt.close(fig)


def test_one_figure_holds_a_row_per_env(tmp_path) -> None:
    import matplotlib.image as mpimg

    runs = [_run(tmp_path / f"s{k}", [0.0, 1.0], [0.0, 0.9]) for k in range(2)]
    one = curves.plot_seeds({"PPO": runs}, tmp_path / "one.png", {"spc": 0.5})
    rows = curves.plot_seed_rows([("A", {"PPO": runs}, {"spc": 0.5}),
                                  ("B", {"PPO": runs}, None),
                                  ("C", {"PPO": runs}, None)], tmp_path / "rows.png")
    h1, w1 = mpimg.imread(one).shape[:2]
    h3, w3 = mpimg.imread(rows).shape[:2]
    assert w3 == w1 and h3 == pytest.approx(3 * h1, rel=0.05)
    with pytest.raises(ValueError, match="at least one row"):
        curves.plot_seed_rows([], tmp_path / "none.png")
