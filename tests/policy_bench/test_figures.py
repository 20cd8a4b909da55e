"""The trade-off figure: fixed policies are one point, coinciding points share a label."""

from __future__ import annotations

import numpy as np

from ri_gym.policy_bench.figures import _merged_labels, tradeoff_figure


def test_points_that_coincide_share_one_label() -> None:
    labels = _merged_labels([0.0, 0.3, 1.0], np.array([4.0, 0.0, 0.0]),
                            np.array([7.0, 7.9, 7.9]), (0.1, 0.1))
    assert [t for _, _, t in labels] == ["α=0", "α=0.3, 1"]


def test_the_tradeoff_figure_draws_a_fixed_model_once(tmp_path) -> None:
    def row(policy, kind, alpha, bits, dist):
        return {"policy": policy, "kind": kind, "alpha": alpha, "bits_mean": bits,
                "bits_mean_low": bits, "bits_mean_high": bits, "distance_mean": dist,
                "distance_mean_low": dist, "distance_mean_high": dist}

    rows = [row("rrt", "rrt", a, b, d) for a, b, d in ((0.0, 4.0, 7.0), (0.1, 0.8, 7.3),
                                                       (0.3, 0.0, 7.8))]
    rows += [row("ppo", "model", a, 0.0, 8.1) for a in (0.0, 0.1, 0.3)]
    path = tradeoff_figure(tmp_path / "t.png", rows, "test", fixed_alpha=0.1)
    assert path.is_file() and path.stat().st_size > 1000


def test_a_model_that_observes_alpha_is_a_line_and_one_that_does_not_a_point(
        tmp_path, monkeypatch) -> None:
    import ri_gym.policy_bench.figures as figures

    def row(policy, alpha, bits, dist, observes):
        return {"policy": policy, "kind": "model", "alpha": alpha, "bits_mean": bits,
                "bits_mean_low": bits, "bits_mean_high": bits, "distance_mean": dist,
                "distance_mean_low": dist, "distance_mean_high": dist,
                "observes_alpha": observes}

    alphas = (0.0, 0.1, 0.3)
    rows = [row("generalist", a, 4.0 - 10 * a, 7.0 + a, True) for a in alphas]
    rows += [row("ppo", a, 1.0, 8.0, False) for a in alphas]
    drawn = {}
    monkeypatch.setattr(figures, "save_figure",
                        lambda fig, path, **kw: drawn.setdefault("fig", fig) and path)
    tradeoff_figure(tmp_path / "t.png", rows, "test", fixed_alpha=0.1)
    (ax,) = drawn["fig"].axes
    points = {c.get_label(): len(c.lines[0].get_xdata()) for c in ax.containers}
    assert points.get("generalist") == 3
    assert sum(n for label, n in points.items() if label.startswith("ppo (fixed")) == 1
