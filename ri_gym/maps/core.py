"""The map types: :class:`Map`, :class:`GoalRegion` and :class:`MapError`.

A :class:`Map` validates itself on construction (bounds, obstacles, start, goal, noise,
safety level, and feasibility: the start is free and chi^2-safe, the goal box has a free
point), so ``dataclasses.replace(map, start=...)`` is checked too. Every way a map can
be wrong raises :class:`MapError` with one line naming the problem.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ri_gym.information import check_covariance
from ri_gym.shapes import (
    Box,
    Circle,
    Obstacle,
    Polygon,
    orientation,
    segments_intersect,
    signed_area2,
)
from ri_gym.types import Belief, FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from ri_gym.geometry import CollisionChecker

__all__ = ["GOAL_GRID", "GoalRegion", "Map", "MapError"]

_LOEWNER_RTOL = 1e-12
#: Points per axis of the grid that looks for a free point in the goal box.
GOAL_GRID = 17

class MapError(ValueError):
    """A map is malformed or infeasible; the message is one line naming the problem."""


# ----------------------------------------------------------------- array helpers
def _frozen(a: ArrayLike) -> FloatArray:
    arr = np.array(a, dtype=np.float64)
    arr.setflags(write=False)
    return arr


def _finite_array(value: Any, field: str, shape: tuple[int, ...]) -> FloatArray:
    """``value`` as a float array of exactly ``shape`` with finite entries."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise MapError(f"{field} must be numeric with shape {list(shape)}") from None
    if arr.shape != shape:
        raise MapError(f"{field} must have shape {list(shape)}, got {list(arr.shape)}")
    if not np.all(np.isfinite(arr)):
        raise MapError(f"{field} contains NaN or infinite values")
    return arr


def _spd(value: Any, field: str, d: int) -> FloatArray:
    arr = _finite_array(value, field, (d, d))
    try:
        check_covariance(arr, field)
    except ValueError as exc:
        raise MapError(str(exc)) from None
    return arr


def _box_ok(lo: FloatArray, hi: FloatArray, field: str) -> None:
    if np.any(hi <= lo):
        raise MapError(
            f"{field} is empty or inverted: min {lo.tolist()} must be < max {hi.tolist()}"
        )


def _fmt(a: FloatArray) -> str:
    return "[" + ", ".join(f"{v:g}" for v in np.ravel(a)) + "]"



# ------------------------------------------------------------------- polygons
def _check_polygon(v: FloatArray, field: str) -> None:
    n = len(v)
    if n < 3:
        raise MapError(f"{field} needs at least 3 vertices, got {n}")
    nxt = np.roll(v, -1, axis=0)
    lengths = np.linalg.norm(nxt - v, axis=1)
    scale = max(float(np.ptp(v, axis=0).max()), 1e-300)
    if np.any(lengths <= 1e-12 * scale):
        k = int(np.argmin(lengths))
        raise MapError(f"{field} repeats vertex {k} (zero-length edge {k})")
    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue  # adjacent through the closing edge
            if segments_intersect(v[i], nxt[i], v[j], nxt[j]):
                raise MapError(f"{field} is self-intersecting (edges {i} and {j} cross)")
    for k in range(n):
        a, b, c = v[k - 1], v[k], v[(k + 1) % n]
        if orientation(a, b, c) == 0 and float(np.dot(b - a, c - b)) < 0:
            raise MapError(f"{field} has zero area (it folds back on itself at vertex {k})")
    area = 0.5 * signed_area2(v)
    if abs(area) <= 1e-12 * scale * scale:
        raise MapError(f"{field} has zero area")



# ---------------------------------------------------------------- goal region
@dataclass(frozen=True, eq=False)
class GoalRegion:
    """Target set: position in the closed box ``[min, max]`` and covariance ``P <= P_max``.

    With ``confidence`` the goal means arrival: a belief counts only when its chi^2 ellipse
    at that probability mass also lies inside the box (``m_i +- r sqrt(P_ii)`` within
    ``[min_i, max_i]``, ``r^2`` the chi^2 quantile), so the true robot is inside with at
    least that probability. Without it (the paper's goal), only the mean must be inside.

    Attributes:
        min: Lower corner of the goal box, shape ``(d,)`` [m].
        max: Upper corner, shape ``(d,)`` [m], ``> min`` in every coordinate.
        P_max: Largest acceptable covariance (Loewner order), ``(d, d)`` SPD [m^2].
        confidence: Probability mass of the ellipse that must lie in the box, in ``(0, 1)``
            (``None``: the mean alone).
    """

    min: FloatArray
    max: FloatArray
    P_max: FloatArray
    confidence: float | None = None

    def __post_init__(self) -> None:
        lo = np.asarray(self.min, dtype=np.float64)
        d = lo.shape[0] if lo.ndim == 1 else -1
        if d not in (1, 2):
            raise MapError(f"goal.min must have shape [1] or [2], got {list(lo.shape)}")
        lo = _finite_array(lo, "goal.min", (d,))
        hi = _finite_array(self.max, "goal.max", (d,))
        _box_ok(lo, hi, "goal box")
        object.__setattr__(self, "min", _frozen(lo))
        object.__setattr__(self, "max", _frozen(hi))
        object.__setattr__(self, "P_max", _frozen(_spd(self.P_max, "goal.P_max", d)))
        if self.confidence is not None:
            c = self.confidence
            if isinstance(c, bool) or not isinstance(c, (int, float)) or not 0.0 < c < 1.0:
                raise MapError(f"goal confidence must be a number in (0, 1), got {c!r}")
            object.__setattr__(self, "confidence", float(c))

    @cached_property
    def ellipse_radius(self) -> float:
        """The radius [standard deviations] of the ellipse that must lie in the box.

        ``sqrt`` of the chi^2 quantile of ``confidence`` (0 for the paper's goal).
        """
        if self.confidence is None:
            return 0.0
        from ri_gym.geometry import chi2_threshold

        return float(np.sqrt(chi2_threshold(self.confidence, self.dim)))

    @property
    def dim(self) -> int:
        """Dimension ``d``."""
        return int(self.min.shape[0])

    @property
    def center(self) -> FloatArray:
        """Centre of the goal box, shape ``(d,)``."""
        return 0.5 * (self.min + self.max)

    @cached_property
    def target_cov(self) -> FloatArray:
        """The covariance that planners and heuristics aim to end with.

        ``P_max`` without ``confidence`` (the cheapest posterior of the goal). With it,
        ``P_max`` scaled down, where needed, until the ellipse reaches at most half of the
        goal box's half-width on each axis: a box too small for the ellipse of ``P_max``
        itself (``Corridor1D``'s at 90 %) is then met with a tighter measurement.
        """
        if self.confidence is None:
            return self.P_max
        half = 0.5 * (self.max - self.min)
        reach = self.ellipse_radius * np.sqrt(np.diag(self.P_max))
        scale = min(1.0, float(np.min((0.5 * half / reach) ** 2)))
        return _frozen(scale * self.P_max)

    @cached_property
    def target_box(self) -> tuple[FloatArray, FloatArray]:
        """The means at which a belief with ``P <= target_cov`` meets the goal: ``(lo, hi)``.

        The box itself without ``confidence``; with it, the box shrunk on each side by the
        ellipse's reach at :attr:`target_cov`, ``r sqrt(T_ii)`` (at most half the
        half-width). Planners and heuristics aim here.
        """
        inset = self.ellipse_radius * np.sqrt(np.diag(self.target_cov))
        return _frozen(self.min + inset), _frozen(self.max - inset)

    def contains_many(self, mean: ArrayLike, cov: ArrayLike) -> np.ndarray:
        """Batched :meth:`contains`: ``mean (..., d)``, ``cov (..., d, d)`` -> ``bool (...)``."""
        m = np.asarray(mean, dtype=np.float64)
        P = np.asarray(cov, dtype=np.float64)
        if self.confidence is None:
            in_box = np.all((m >= self.min) & (m <= self.max), axis=-1)
        else:
            var = np.maximum(np.diagonal(P, axis1=-2, axis2=-1), 0.0)
            reach = self.ellipse_radius * np.sqrt(var)
            in_box = np.all((m - reach >= self.min) & (m + reach <= self.max), axis=-1)
        gap = np.linalg.eigvalsh(self.P_max - P)[..., 0]
        tight = gap >= -_LOEWNER_RTOL * float(np.abs(self.P_max).max())
        return in_box & tight

    def contains(self, mean: ArrayLike, cov: ArrayLike) -> bool:
        """Whether a belief reached the goal: mean in the box and ``cov <= P_max``.

        ``P_max - cov`` must have minimum eigenvalue ``>= -1e-12 * max|P_max|``. With
        ``confidence``, the belief's ellipse must lie in the box too.

        >>> g = GoalRegion([0.0], [1.0], [[0.5]])
        >>> g.contains([0.5], [[0.4]]), g.contains([0.5], [[0.6]]), g.contains([2.0], [[0.1]])
        (True, False, False)
        >>> sure = GoalRegion([0.0], [1.0], [[0.01]], confidence=0.9)  # r = 1.645
        >>> sure.contains([0.5], [[0.01]]), sure.contains([0.9], [[0.01]])
        (True, False)
        """
        return bool(self.contains_many(mean, cov))

    def with_confidence(self, confidence: float | None) -> GoalRegion:
        """The same goal with another ``confidence`` (``None``: the paper's goal)."""
        return GoalRegion(self.min, self.max, self.P_max, confidence)

    def to_dict(self) -> dict[str, Any]:
        """The schema form of the goal (``confidence`` only when set)."""
        d: dict[str, Any] = {"min": self.min.tolist(), "max": self.max.tolist(),
                             "P_max": self.P_max.tolist()}
        if self.confidence is not None:
            d["confidence"] = self.confidence
        return d


# ------------------------------------------------------------------------ map
@dataclass(frozen=True, eq=False)
class Map:
    """A validated map: bounds (walls), obstacles, start belief, goal, noise, safety level.

    Attributes:
        name: Short identifier.
        bounds: ``(d, 2)`` rows ``[min, max]`` per axis [m], ``d`` in {1, 2}.
        obstacles: Obstacle primitives (boxes only in 1-D), not grown by the radius.
        start: Start belief ``(x0, P0)``.
        goal: Goal region.
        W: Process-noise intensity per unit distance, ``(d, d)`` SPD [m^2/m].
        confidence: Probability mass of the chi^2 safety ellipse, in ``(0, 1)``.
        robot_radius: Physical radius of the robot [m] (obstacles grow by it).

    Maps compare and hash by :meth:`fingerprint` and pickle without their cached
    collision checker.
    """

    name: str
    bounds: FloatArray
    obstacles: tuple[Obstacle, ...]
    start: Belief
    goal: GoalRegion
    W: FloatArray
    confidence: float
    robot_radius: float

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise MapError("name must be a non-empty string")
        b = np.asarray(self.bounds, dtype=np.float64)
        if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] not in (1, 2):
            raise MapError(
                "bounds must be [[xmin, xmax]] (1-D) or [[xmin, xmax], [ymin, ymax]] (2-D), "
                f"got shape {list(b.shape)}"
            )
        d = b.shape[0]
        b = _finite_array(b, "bounds", (d, 2))
        _box_ok(b[:, 0], b[:, 1], "bounds")
        object.__setattr__(self, "bounds", _frozen(b))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        for i, obs in enumerate(self.obstacles):
            self._check_obstacle(obs, f"obstacles[{i}]", d)
        x0 = _finite_array(self.start.mean, "start.x", (d,))
        P0 = _spd(self.start.cov, "start.P", d)
        object.__setattr__(self, "start", Belief(_frozen(x0), _frozen(P0)))
        if not isinstance(self.goal, GoalRegion):
            raise MapError("goal must be a GoalRegion")
        if self.goal.dim != d:
            raise MapError(f"goal.min must have shape [{d}], got [{self.goal.dim}]")
        object.__setattr__(self, "W", _frozen(_spd(self.W, "W", d)))
        conf = self.confidence
        if isinstance(conf, bool) or not isinstance(conf, (int, float, np.floating)):
            raise MapError(f"confidence must be a number, got {type(conf).__name__}")
        if not 0.0 < float(conf) < 1.0:
            raise MapError(f"confidence must be in (0, 1), got {conf!r}")
        object.__setattr__(self, "confidence", float(conf))
        rad = self.robot_radius
        if isinstance(rad, bool) or not isinstance(rad, (int, float, np.floating)):
            raise MapError(f"robot_radius must be a number, got {type(rad).__name__}")
        if not np.isfinite(rad) or rad < 0:
            raise MapError(f"robot_radius must be a finite number >= 0, got {rad!r}")
        object.__setattr__(self, "robot_radius", float(rad))
        self._check_feasible()

    @staticmethod
    def _check_obstacle(obs: Obstacle, field: str, d: int) -> None:
        if isinstance(obs, Box):
            lo = _finite_array(obs.min, f"{field}.min", (d,))
            hi = _finite_array(obs.max, f"{field}.max", (d,))
            _box_ok(lo, hi, f"{field} (box)")
        elif isinstance(obs, (Circle, Polygon)):
            kind = "circle" if isinstance(obs, Circle) else "polygon"
            if d != 2:
                raise MapError(f"{field}: {kind} obstacles are 2-D only (this map is {d}-D)")
            if isinstance(obs, Circle):
                _finite_array(obs.center, f"{field}.center", (2,))
                if not np.isfinite(obs.radius) or obs.radius <= 0:
                    raise MapError(f"{field}.radius must be > 0, got {obs.radius!r}")
            else:
                v = np.asarray(obs.vertices, dtype=np.float64)
                if v.ndim != 2 or v.shape[1] != 2:
                    raise MapError(f"{field}.vertices must be a list of [x, y] pairs")
                _finite_array(v, f"{field}.vertices", v.shape)
                _check_polygon(v, f"{field} (polygon)")
        else:
            raise MapError(f"{field} must be a Box, Circle or Polygon, got {type(obs).__name__}")

    def _check_feasible(self) -> None:
        lo, hi = self.bounds[:, 0], self.bounds[:, 1]
        x0 = self.start.mean
        if np.any(x0 < lo) or np.any(x0 > hi):
            raise MapError(f"start.x {_fmt(x0)} is outside the bounds {self.bounds.tolist()}")
        if np.any(self.goal.min < lo) or np.any(self.goal.max > hi):
            raise MapError(
                f"goal box {_fmt(self.goal.min)}-{_fmt(self.goal.max)} is outside the bounds "
                f"{self.bounds.tolist()}"
            )
        for i, obs in enumerate(self.obstacles):
            if bool(obs.contains(x0)):
                raise MapError(f"start.x {_fmt(x0)} is inside obstacles[{i}]")
        checker = self.checker
        if not bool(checker.points_free(x0)):
            raise MapError(
                f"start.x {_fmt(x0)} is within robot_radius {self.robot_radius:g} of an "
                "obstacle or wall"
            )
        if not bool(checker.beliefs_safe(x0, self.start.cov)):
            raise MapError(
                f"start chi^2 ellipse ({self.confidence:g} confidence) touches an obstacle or "
                "wall: shrink start.P or move start.x"
            )
        g = self.goal
        axes = [np.linspace(a, b, GOAL_GRID) for a, b in zip(g.min, g.max, strict=True)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, self.dim)
        if not np.any(checker.points_free(grid)):
            raise MapError("goal box lies entirely inside obstacles (no free point found)")

    # --------------------------------------------------------------- views
    @property
    def dim(self) -> int:
        """Dimension ``d`` of the configuration space (1 or 2)."""
        return int(self.bounds.shape[0])

    @cached_property
    def chi2(self) -> float:
        """The chi^2 threshold of the safety ellipse (``chi2.ppf(confidence, d)``)."""
        from ri_gym.geometry import chi2_threshold

        return chi2_threshold(self.confidence, self.dim)

    @cached_property
    def checker(self) -> CollisionChecker:
        """The map's collision checker (built once, not pickled)."""
        from ri_gym.geometry import CollisionChecker

        return CollisionChecker(
            self.bounds,
            self.obstacles,
            robot_radius=self.robot_radius,
            confidence=self.confidence,
        )

    def to_dict(self) -> dict[str, Any]:
        """The schema form of the map (round-trips through :func:`map_from_dict`)."""
        return {
            "name": self.name,
            "bounds": self.bounds.tolist(),
            "obstacles": [obs.to_dict() for obs in self.obstacles],
            "start": {"x": self.start.mean.tolist(), "P": self.start.cov.tolist()},
            "goal": self.goal.to_dict(),
            "W": self.W.tolist(),
            "confidence": self.confidence,
            "robot_radius": self.robot_radius,
        }

    def fingerprint(self) -> str:
        """SHA-256 hex digest of the canonical JSON of :meth:`to_dict` (a cache key)."""
        cached = self.__dict__.get("_fingerprint")
        if cached is None:
            text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
            cached = hashlib.sha256(text.encode("utf-8")).hexdigest()
            self.__dict__["_fingerprint"] = cached
        return cached

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Map):
            return NotImplemented
        return self.fingerprint() == other.fingerprint()

    def __hash__(self) -> int:
        return hash(self.fingerprint())

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state.pop("checker", None)
        state.pop("_fingerprint", None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

