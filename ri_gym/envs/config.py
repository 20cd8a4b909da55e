"""The typed, validated configuration of :class:`ri_gym.envs.RIEnv`.

Every keyword argument of ``gymnasium.make("ri_gym/...", **kwargs)`` (except
``render_mode``) is a field of :class:`EnvConfig`. The config is validated once, when
the env is built: a bad value raises :class:`EnvConfigError` (a ``ValueError``) with one
line naming the problem, never an error in the middle of an episode.

>>> cfg = EnvConfig.from_kwargs({"map": "diagonal_wall", "alpha": 0.3})
>>> cfg.alpha, cfg.action_type
(0.3, 'discrete')
>>> EnvConfig.from_kwargs({"alpah": 0.3})  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ri_gym.envs.config.EnvConfigError: unknown keyword argument 'alpah' ... (did you mean 'alpha'?)
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ri_gym.information import check_alpha

__all__ = ["ACTION_TYPES", "EnvConfig", "EnvConfigError", "evaluation_kwargs"]

#: The action encodings an env can use (see the env docstring, "Action Space").
ACTION_TYPES = ("discrete", "continuous", "waypoint")


def evaluation_kwargs(train_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    """The env kwargs a trained model is evaluated with: its training ones but the map source.

    A generalist trains on one set of random maps (``random_map``, e.g. a pool from seed
    100,000) and is evaluated on its env's own, which it never saw: the zoo's cards, and
    every model spec read from a training run's card (``ri-gym evaluate``, ``benchmark``).

    >>> evaluation_kwargs({"n_headings": 16, "random_map": {"pool": 4096, "pool_start": 100000}})
    {'n_headings': 16}
    """
    return {k: v for k, v in dict(train_kwargs or {}).items() if k != "random_map"}


class EnvConfigError(ValueError):
    """A bad keyword argument of an ri_gym env (one line naming the problem)."""


def _positive(name: str, value: Any, *, allow_none: bool = False) -> None:
    if value is None and allow_none:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise EnvConfigError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(float(value)) or float(value) <= 0:
        raise EnvConfigError(f"{name} must be a finite number > 0, got {value!r}")


def _count(name: str, value: Any, minimum: int, *, allow_none: bool = False) -> None:
    if value is None and allow_none:
        return
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise EnvConfigError(f"{name} must be an integer >= {minimum}, got {value!r}")


def _levels(name: str, value: Any, upper: float, inclusive: bool) -> tuple[float, ...]:
    try:
        levels = tuple(float(v) for v in value)
    except (TypeError, ValueError) as exc:
        raise EnvConfigError(f"{name} must be a sequence of numbers, got {value!r}") from exc
    for v in levels:
        ok = 0.0 < v <= upper if inclusive else 0.0 < v < upper
        if not (math.isfinite(v) and ok):
            bound = f"(0, {upper}]" if inclusive else f"(0, {upper})"
            raise EnvConfigError(f"every entry of {name} must lie in {bound}, got {v!r}")
    return levels


@dataclass(frozen=True)
class EnvConfig:
    """All parameters of an ri_gym env, with units; see the env docstring for their effect."""

    map: Any = None
    """The map: a scenario name, a path to a map JSON file, a dict of the map schema, or a
    :class:`ri_gym.maps.Map`. Ignored when ``random_map`` is given."""

    random_map: Mapping[str, Any] | None = None
    """If not ``None``, a new map from :func:`ri_gym.maps.random_obstacles` at every reset;
    the dict holds its keyword arguments plus ``pool`` (number of seeded maps to draw from,
    default 512; ``None``: a fresh seed every reset) and ``pool_start`` (seed of map 0,
    default 0). Any of its map arguments may be a range ``[lo, hi]``, drawn per map (see
    :func:`ri_gym.maps.random_obstacles`); ``alpha`` here, a range ``[lo, hi]``, draws the
    episode's ``alpha`` at every reset instead of the field below
    (:func:`ri_gym.envs.task.draw_alpha`); ``preset="tasks"`` is ``RandomTasks-v0``'s
    ranges (:meth:`random_map_kwargs`). See :class:`ri_gym.maps.generator.MapPool`."""

    alpha: float = 0.1
    """Weight of one bit of information against one metre of travel [m/bit], ``>= 0``."""

    W: Any = None
    """Process-noise intensity per metre [m^2/m]: ``None`` for the map's, a number
    ``w`` for ``w * I``, or a ``(d, d)`` SPD matrix."""

    step_length: float | None = None
    """Length of one move [m]; ``None``: ``min(diagonal / 40, smallest goal side / 2)``."""

    sense_levels: tuple[float, ...] = (0.5, 0.1, 0.01)
    """Absolute sense levels: a sense to level ``f`` targets the posterior ``f * P_max``
    (``P_max`` the goal's covariance bound), each ``f`` in ``(0, 1]``. Not empty: the
    tightest one makes the goal reachable from any prior in one sense."""

    relative_sense_levels: tuple[float, ...] = (0.5,)
    """Relative sense levels: level ``r`` in ``(0, 1)`` targets ``r * P_hat``, with
    ``P_hat = P + |u| W`` the prior at the moment of sensing (after the step's move), so
    it costs ``d/2 * log2(1/r)`` bits whatever the prior; floored at the tightest
    absolute level."""

    n_headings: int | None = None
    """Number of discrete headings (evenly spaced angles); ``None``: 8 in 2-D, 2 in 1-D."""

    allow_stay: bool = True
    """Add a "stay" heading (no move) to the discrete actions, to sense in place."""

    allow_noop: bool = True
    """Keep "stay" without a sense among the discrete actions. It changes nothing (no
    move, no sense, no cost), so no policy needs it; ``False`` drops it (one action
    fewer), and a deterministic policy whose mass is spread over many moves can no longer
    pick it as the single likeliest action and stand still until the timeout."""

    action_type: Literal["discrete", "continuous", "waypoint"] = "discrete"
    """``"discrete"`` (headings x sense levels), ``"continuous"`` (move vector and sense
    amount in ``[-1, 1]``) or ``"waypoint"`` (target position and target covariance, for
    executing plans exactly)."""

    continuous_loosest: float = 100.0
    """Continuous sensing: amount ``s -> 0`` targets ``continuous_loosest * P_max``,
    ``s = 1`` the tightest absolute level (log-interpolated in between)."""

    collision_penalty: float | None = None
    """Penalty for touching an obstacle or a wall; ``None``: ``2 * N * c_max``, with ``N``
    the time limit and ``c_max`` the largest cost one step can have within it, so that a
    crash scores worse than any safe arrival (see "Rewards")."""

    timeout_penalty: float | None = None
    """Penalty on step ``N`` (the time limit) if the goal is not reached; ``None``: as the
    collision."""

    goal_confidence: float | None = None
    """A goal that means arrival: the belief counts as arrived only when its chi^2 ellipse at
    this probability mass (e.g. 0.9) lies inside the goal box, as well as ``P <= P_max``
    (:class:`ri_gym.maps.GoalRegion`); ``None``: the map's goal as written (the paper's,
    the mean in the box, unless the map file's goal sets ``confidence``)."""

    horizon: int | None = None
    """Time limit [steps] of the env itself: the timeout penalty falls on step ``horizon``
    and the default penalties are sized for it. Made with ``gymnasium.make``, the env's
    time limit ``N`` is the smallest of this, the registered ``max_episode_steps`` and
    ``make``'s ``max_episode_steps=`` (:class:`ri_gym.envs.SyncedTimeLimit` sets it), so
    either keyword shortens the episode. Pass it when you build the env yourself or end
    episodes with your own ``TimeLimit``. ``None``: only those limits; with none at all,
    penalties are sized for 500 steps and no timeout penalty applies."""

    noise: bool = True
    """Process, measurement and initial-position noise; ``False`` makes the true position
    follow the belief mean exactly."""

    substeps: int = 4
    """Pymunk sub-steps per move (the noise is a Brownian path over them)."""

    obs_rays: int | None = None
    """Number of ray casts in the observation; ``None``: 8 in 2-D, 2 in 1-D; 0: none."""

    obs_cost_to_go: bool = True
    """Add the geodesic cost-to-go and the route direction to the observation."""

    obs_ray_steps: bool = False
    """Add each ray's distance in step lengths (``ray_step_k``, after the rays over the
    diagonal; :data:`ri_gym.envs.features.RAY_STEPS_MAX`): whether the next move along a
    ray is free, in a unit that depends on neither the map's size nor the noise. Give
    ``obs_rays`` equal to ``n_headings`` to have one ray along every heading."""

    obs_heading_costs: bool = False
    """Add one entry per heading (:func:`ri_gym.envs.features.heading_costs`): the
    geodesic cost-to-go the heading's move gains, per metre of the move and over the
    field's largest weight of a metre, ``1`` where the move is blocked. The route heading
    is the smallest entry, at any map size, noise and resolution of the geodesic grid."""

    obs_task: bool = False
    """End the observation with the task's entries (:mod:`ri_gym.envs.task`: ``alpha``,
    the noise, the robot radius and the map's extent, all dimensionless), so that one
    policy can act on any map, noise level and ``alpha``."""

    obs_goal_margin: bool = False
    """Add the goal's margin per axis (:func:`ri_gym.envs.task.goal_margin`): how far the
    belief's mean is inside the goal box, in units of the reach the goal asks of it, so
    that a policy sees when one more step into the box would arrive."""

    obs_clearance: Literal["rays", "exact"] = "rays"
    """How the clearance entry is computed: ``"rays"``, the smallest ray distance in
    chi^2 radii (fast; exact along the rays, an upper bound of the Mahalanobis
    clearance), or ``"exact"``,
    :meth:`ri_gym.geometry.CollisionChecker.mahalanobis_clearance` (about 100-200 us
    per step)."""

    geodesic_resolution: int = 48
    """Grid cells along the longest side for the geodesic distance field."""

    render_size: int = 480
    """Width of rendered frames [px]."""

    render_fps: int = 10
    """Frame rate of ``render_mode="human"`` and of recorded videos."""

    def random_map_kwargs(self) -> dict[str, Any] | None:
        """``random_map`` with its ``preset`` expanded (``None`` without ``random_map``).

        ``{"preset": "tasks", ...}`` is :data:`ri_gym.envs.task.TASK_RANGES` with
        ``alpha`` drawn from :data:`ri_gym.envs.task.TASK_ALPHA` (``RandomTasks-v0``'s
        distribution); the dict's other keys override the preset's (e.g. ``pool_start``).

        Raises:
            EnvConfigError: On an unknown preset.
        """
        if self.random_map is None:
            return None
        kwargs = dict(self.random_map)
        preset = kwargs.pop("preset", None)
        if preset is None:
            return kwargs
        from ri_gym.envs.task import RANDOM_MAP_PRESETS

        if preset not in RANDOM_MAP_PRESETS:
            raise EnvConfigError(
                f"unknown random_map preset {preset!r} (presets: {', '.join(RANDOM_MAP_PRESETS)})"
            )
        return {**RANDOM_MAP_PRESETS[preset], **kwargs}

    def alpha_range(self) -> tuple[float, float] | None:
        """``random_map``'s ``alpha`` range ``(lo, hi)``, checked, or ``None``.

        Raises:
            EnvConfigError: If it is not two numbers ``0 <= lo <= hi``.
        """
        kwargs = self.random_map_kwargs()
        if kwargs is None or "alpha" not in kwargs:
            return None
        value = kwargs["alpha"]
        try:
            lo, hi = (float(v) for v in value)
            check_alpha(lo)
            check_alpha(hi)
        except (TypeError, ValueError):
            raise EnvConfigError(
                f"random_map's alpha must be a range [lo, hi] of two numbers >= 0, got {value!r}"
            ) from None
        if lo > hi:
            raise EnvConfigError(f"random_map's alpha range needs lo <= hi, got {value!r}")
        return lo, hi

    @classmethod
    def from_kwargs(cls, kwargs: Mapping[str, Any]) -> EnvConfig:
        """Build and validate a config from ``gymnasium.make`` keyword arguments.

        Raises:
            EnvConfigError: On an unknown keyword (with a suggestion) or a bad value.
        """
        names = [f.name for f in fields(cls)]
        for key in kwargs:
            if key not in names:
                close = difflib.get_close_matches(key, names, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise EnvConfigError(f"unknown keyword argument {key!r} for ri_gym envs{hint}")
        cfg = cls(**dict(kwargs))
        cfg.validate()
        return cfg

    def validate(self) -> None:
        """Check every scalar field (the map and ``W`` are checked when loaded).

        Raises:
            EnvConfigError: Naming the first bad field.
        """
        if self.random_map is None and self.map is None:
            raise EnvConfigError("this env needs map= (a scenario name, a JSON path or a dict)")
        if self.map is not None and not isinstance(self.map, (str, Path, Mapping)):
            from ri_gym.maps import Map

            if not isinstance(self.map, Map):
                raise EnvConfigError(
                    f"map must be a scenario name, a path, a dict or a Map, "
                    f"got {type(self.map).__name__}"
                )
        if self.random_map is not None and not isinstance(self.random_map, Mapping):
            raise EnvConfigError(
                f"random_map must be a dict of keyword arguments, got "
                f"{type(self.random_map).__name__}"
            )
        if self.random_map is not None:
            self.alpha_range()  # the preset and the alpha range
        try:
            check_alpha(self.alpha)
        except ValueError as exc:
            raise EnvConfigError(str(exc)) from None
        _positive("step_length", self.step_length, allow_none=True)
        if not _levels("sense_levels", self.sense_levels, 1.0, True):
            raise EnvConfigError("sense_levels must hold at least one level")
        _levels("relative_sense_levels", self.relative_sense_levels, 1.0, False)
        _count("n_headings", self.n_headings, 2, allow_none=True)
        if self.action_type not in ACTION_TYPES:
            raise EnvConfigError(
                f"action_type must be one of {ACTION_TYPES}, got {self.action_type!r}"
            )
        _positive("continuous_loosest", self.continuous_loosest)
        if float(self.continuous_loosest) < 1.0:
            raise EnvConfigError(
                f"continuous_loosest must be >= 1, got {self.continuous_loosest!r}"
            )
        _positive("collision_penalty", self.collision_penalty, allow_none=True)
        _positive("timeout_penalty", self.timeout_penalty, allow_none=True)
        _count("horizon", self.horizon, 1, allow_none=True)
        c = self.goal_confidence
        if c is not None and (isinstance(c, bool) or not isinstance(c, (int, float))
                              or not 0.0 < float(c) < 1.0):
            raise EnvConfigError(f"goal_confidence must be a number in (0, 1), got {c!r}")
        for name in ("noise", "allow_stay", "allow_noop", "obs_cost_to_go", "obs_ray_steps",
                     "obs_task", "obs_goal_margin", "obs_heading_costs"):
            if not isinstance(getattr(self, name), bool):
                raise EnvConfigError(f"{name} must be True or False, got {getattr(self, name)!r}")
        _count("substeps", self.substeps, 1)
        _count("obs_rays", self.obs_rays, 0, allow_none=True)
        if self.obs_clearance not in ("rays", "exact"):
            raise EnvConfigError(
                f"obs_clearance must be 'rays' or 'exact', got {self.obs_clearance!r}"
            )
        if self.obs_ray_steps and self.obs_rays == 0:
            raise EnvConfigError("obs_ray_steps=True needs obs_rays >= 1")
        if self.obs_clearance == "rays" and self.obs_rays == 0:
            raise EnvConfigError("obs_clearance='rays' needs obs_rays >= 1 (or use 'exact')")
        _count("geodesic_resolution", self.geodesic_resolution, 8)
        _count("render_size", self.render_size, 64)
        _count("render_fps", self.render_fps, 1)
