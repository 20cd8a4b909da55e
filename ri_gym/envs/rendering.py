"""Frames of the env: the map, the true robot, the belief's chi^2 ellipse, trail, senses.

Drawing goes through matplotlib's Agg canvas (no display needed), reusing the map and
ellipse drawing of :mod:`ri_gym.plotting`. ``render_mode="human"``
opens a pyplot window when matplotlib has an interactive backend; headless (``Agg``) it
draws off-screen and shows nothing, so it never crashes in CI.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ri_gym.types import FloatArray

__all__ = ["Renderer"]


class Renderer:
    """Draws frames of one env.

    Args:
        map_: The map being rendered (:class:`ri_gym.maps.Map`).
        size: Frame width [px].
        human: Whether to show frames in a window (when a display exists).
        fps: Frames per second of the window.
    """

    def __init__(self, map_: Any, size: int, human: bool, fps: int) -> None:
        self.size = size
        self.human = human
        self.fps = fps
        self._fig: Any = None
        self._map: Any = None
        self._dynamic: list[Any] = []
        self.set_map(map_)

    def set_map(self, map_: Any) -> None:
        """Switch to another map (random maps change at every reset)."""
        if self._map is not None and map_ is self._map:
            return
        self._map = map_
        if self._fig is not None:
            self._fig.clf()
            self._setup_axes()

    def _figure(self) -> Any:
        if self._fig is None:
            w_in = self.size / 100.0
            dim = int(self._map.dim)
            b = np.asarray(self._map.bounds, dtype=np.float64)
            aspect = 0.6 if dim == 1 else float((b[1, 1] - b[1, 0]) / (b[0, 1] - b[0, 0]))
            h_in = max(w_in * min(max(aspect, 0.2), 2.0), 1.0)
            if self.human:
                import matplotlib.pyplot as plt

                self._fig = plt.figure(figsize=(w_in, h_in), dpi=100)
            else:
                from matplotlib.backends.backend_agg import FigureCanvasAgg
                from matplotlib.figure import Figure

                self._fig = Figure(figsize=(w_in, h_in), dpi=100)
                FigureCanvasAgg(self._fig)
            self._setup_axes()
        return self._fig

    def _setup_axes(self) -> None:
        from ri_gym import plotting

        fig, m = self._fig, self._map
        ax = fig.add_axes((0.08, 0.08, 0.88, 0.86))
        self._ax = ax
        plotting.draw_map(ax, m)
        self._dynamic = []

    def frame(
        self,
        position: FloatArray,
        mean: FloatArray,
        cov: FloatArray,
        trail: list[tuple[FloatArray, FloatArray]],
        senses: list[tuple[FloatArray, FloatArray]],
        chi2: float,
    ) -> np.ndarray | None:
        """Draw one frame; returns it as ``(H, W, 3) uint8`` (``None`` in human mode).

        In 1-D the picture is the ``(x, P)`` plane of :func:`ri_gym.plotting.draw_map`:
        beliefs are drawn at the height of their variance, the true robot on ``P = 0``.
        """
        from ri_gym import plotting

        fig = self._figure()
        ax = self._ax
        for artist in self._dynamic:
            artist.remove()
        before = set(ax.patches) | set(ax.lines)
        one_d = int(self._map.dim) == 1

        def xy(points: list[tuple[FloatArray, FloatArray]]) -> tuple[np.ndarray, np.ndarray]:
            if one_d:
                return (
                    np.array([float(p[0][0]) for p in points]),
                    np.array([float(p[1][0, 0]) for p in points]),
                )
            a = np.array([p[0] for p in points], dtype=np.float64)
            return a[:, 0], a[:, 1]

        if len(trail) > 1:
            tx, ty = xy(trail)
            ax.plot(tx, ty, "-", color="tab:blue", lw=1.0, alpha=0.7)
        if senses:
            sx, sy = xy(senses)
            ax.plot(sx, sy, "o", mfc="none", mec="tab:orange", ms=6)
        plotting.draw_ellipse(ax, mean, cov, chi2, color="tab:blue")
        if one_d:
            ax.plot([position[0]], [0.0], "o", color="tab:red", ms=5, clip_on=False)
        else:
            ax.plot([position[0]], [position[1]], "o", color="tab:red", ms=4)
        self._dynamic = [a for a in list(ax.patches) + list(ax.lines) if a not in before]
        fig.canvas.draw()
        if self.human:
            import matplotlib

            if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
                import matplotlib.pyplot as plt

                plt.pause(1.0 / self.fps)
            return None
        return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        """Release the figure."""
        if self._fig is not None and self.human:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
        self._fig = None
