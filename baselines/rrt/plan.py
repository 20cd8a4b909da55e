"""Plans: the planner's answer, and their JSON files.

A :class:`Plan` is a list of waypoints ``(x_k, P_k)`` from the start to the goal region;
each consecutive pair is a move-and-sense edge (travel straight without sensing, then
one measurement at ``x_{k+1}`` brings the covariance to ``P_{k+1}``). Its ``cost``,
``distance`` and ``bits`` are computed from the waypoints with
:func:`ri_gym.information.ri_cost` / :func:`~ri_gym.information.edge_terms` and summed
with :func:`math.fsum` (correctly rounded, so independent of summation order).

The file format (JSON, written atomically)::

    {"format": "ri-gym-plan", "version": 1, "map": "multi_obstacle",
     "map_fingerprint": "...", "alpha": 0.1, "cost": 12.3, "distance": 11.9,
     "bits": 4.1, "nodes": 4000, "iterations": 5210, "seed": 0, "seconds": 1.2,
     "smoothed": false, "W": [[0.001, 0.0], [0.0, 0.001]],
     "waypoints": [{"x": [1.0, 1.0], "P": [[0.01, 0.0], [0.0, 0.01]]}, ...]}
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ri_gym.fileio import atomic_write_text
from ri_gym.information import check_covariance, edge_terms, ri_cost
from ri_gym.types import Belief, FloatArray

__all__ = ["Plan", "PlanError", "load_plan", "path_totals", "save_plan"]

FORMAT = "ri-gym-plan"
VERSION = 1


class PlanError(ValueError):
    """A plan file or plan dictionary is corrupt or invalid (one-line message)."""


def _stack(waypoints: Sequence[Belief]) -> tuple[FloatArray, FloatArray]:
    xs = np.stack([np.asarray(w.mean, np.float64) for w in waypoints])
    Ps = np.stack([np.asarray(w.cov, np.float64) for w in waypoints])
    return xs, Ps


def path_totals(
    waypoints: Sequence[Belief], W: FloatArray, alpha: float
) -> tuple[float, float, float]:
    """``(cost, distance, bits)`` of a waypoint path, each an ``fsum`` over its edges.

    ``cost`` is the sum of :func:`ri_gym.information.ri_cost` over the edges. A path of
    one waypoint costs nothing.
    """
    if len(waypoints) < 2:
        return 0.0, 0.0, 0.0
    xs, Ps = _stack(waypoints)
    Wm = np.asarray(W, np.float64)
    costs = ri_cost(xs[:-1], xs[1:], Ps[:-1], Ps[1:], Wm, alpha, validate=False)
    dist, bits = edge_terms(xs[:-1], xs[1:], Ps[:-1], Ps[1:], Wm, validate=False)
    return math.fsum(costs.tolist()), math.fsum(dist.tolist()), math.fsum(bits.tolist())


@dataclass(frozen=True, eq=False)
class Plan:
    """A move-and-sense plan from the start to the goal region.

    Attributes:
        map_name: Name of the map it was planned on.
        alpha: Weight of one bit against one metre.
        cost: Sum of ``ri_cost`` over the edges (``fsum``).
        distance: Travelled distance [m].
        bits: Sensed information [bit].
        nodes: Vertices the planner added to its tree (the start included).
        iterations: Samples the planner drew.
        seed: The seed of the planner's generator, if known.
        seconds: Wall time of planning (and smoothing) [s].
        waypoints: The beliefs ``(x_k, P_k)``, start first, last in the goal region.
        smoothed: Whether :func:`~ri_gym.baselines.rrt.smoothing.smooth_path` was applied.
        map_fingerprint: :meth:`Map.fingerprint` of the map ("" if unknown).
        W: Process-noise intensity ``(d, d)`` used for the costs (None if unknown).
    """

    map_name: str
    alpha: float
    cost: float
    distance: float
    bits: float
    nodes: int
    iterations: int
    seed: int | None
    seconds: float
    waypoints: tuple[Belief, ...]
    smoothed: bool = False
    map_fingerprint: str = ""
    W: FloatArray | None = None

    @property
    def dim(self) -> int:
        """Dimension ``d`` of the positions."""
        return int(np.asarray(self.waypoints[0].mean).shape[-1])

    def edges(self) -> tuple[tuple[Belief, Belief], ...]:
        """The move-and-sense edges as ``(from, to)`` belief pairs."""
        return tuple(zip(self.waypoints[:-1], self.waypoints[1:], strict=True))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (the file format of :func:`save_plan`)."""
        return {
            "format": FORMAT,
            "version": VERSION,
            "map": self.map_name,
            "map_fingerprint": self.map_fingerprint,
            "alpha": float(self.alpha),
            "cost": float(self.cost),
            "distance": float(self.distance),
            "bits": float(self.bits),
            "nodes": int(self.nodes),
            "iterations": int(self.iterations),
            "seed": None if self.seed is None else int(self.seed),
            "seconds": float(self.seconds),
            "smoothed": bool(self.smoothed),
            "W": None if self.W is None else np.asarray(self.W, np.float64).tolist(),
            "waypoints": [
                {"x": np.asarray(w.mean, np.float64).tolist(),
                 "P": np.asarray(w.cov, np.float64).tolist()}
                for w in self.waypoints
            ],
        }

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Plan):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Plan:
        """Rebuild a plan from :meth:`to_dict` output, validating it.

        Raises:
            PlanError: On a missing/ill-typed field, a bad waypoint, or a cost that does
                not match the waypoints (when ``W`` is given).
        """
        if not isinstance(data, Mapping):
            raise PlanError(f"a plan must be a JSON object, got {type(data).__name__}")
        if data.get("format", FORMAT) != FORMAT:
            raise PlanError(f"not a plan file (format {data.get('format')!r})")
        if data.get("version", VERSION) != VERSION:
            raise PlanError(f"unsupported plan version {data.get('version')!r}")

        def field(name: str, kind: type | tuple[type, ...]) -> Any:
            if name not in data:
                raise PlanError(f"plan is missing the field {name!r}")
            value = data[name]
            if isinstance(value, bool) and kind is not bool:
                raise PlanError(f"plan field {name!r} has the wrong type")
            if not isinstance(value, kind):
                raise PlanError(f"plan field {name!r} has the wrong type")
            return value

        num = (int, float)
        values = {k: float(field(k, num)) for k in ("alpha", "cost", "distance", "bits",
                                                     "seconds")}
        for name, v in values.items():
            if not math.isfinite(v) or v < 0:
                raise PlanError(f"plan field {name!r} must be finite and >= 0, got {v!r}")
        nodes = field("nodes", int)
        iterations = int(data.get("iterations", nodes))
        seed = data.get("seed")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
            raise PlanError("plan field 'seed' must be an integer or null")
        raw_waypoints = field("waypoints", list)
        if len(raw_waypoints) < 1:
            raise PlanError("plan has no waypoints")
        waypoints = []
        dim = None
        for k, w in enumerate(raw_waypoints):
            try:
                x = np.asarray(w["x"], dtype=np.float64)
                P = check_covariance(w["P"], f"waypoint {k} P")
            except (KeyError, TypeError, ValueError) as exc:
                raise PlanError(f"plan waypoint {k} is invalid: {exc}") from None
            d = x.shape[0] if x.ndim == 1 else -1
            if not np.all(np.isfinite(x)):
                raise PlanError(f"plan waypoint {k} has a NaN or infinite position")
            if x.ndim != 1 or P.shape != (d, d):
                raise PlanError(f"plan waypoint {k} has inconsistent x/P shapes")
            if dim is None:
                dim = d
            elif d != dim:
                raise PlanError(f"plan waypoint {k} has dimension {d}, expected {dim}")
            waypoints.append(Belief(x, P))
        W = data.get("W")
        if W is not None:
            try:
                W = check_covariance(W, "plan W")
            except ValueError as exc:
                raise PlanError(str(exc)) from None
            if W.shape != (dim, dim):
                raise PlanError(f"plan W has shape {W.shape}, expected ({dim}, {dim})")
            cost, _, _ = path_totals(waypoints, W, values["alpha"])
            if not math.isclose(cost, values["cost"], rel_tol=1e-9, abs_tol=1e-12):
                raise PlanError(
                    f"plan cost {values['cost']!r} does not match its waypoints ({cost!r})"
                )
        return cls(
            map_name=str(field("map", str)),
            alpha=values["alpha"],
            cost=values["cost"],
            distance=values["distance"],
            bits=values["bits"],
            nodes=int(nodes),
            iterations=iterations,
            seed=seed,
            seconds=values["seconds"],
            waypoints=tuple(waypoints),
            smoothed=bool(data.get("smoothed", False)),
            map_fingerprint=str(data.get("map_fingerprint", "")),
            W=W,
        )


def save_plan(plan: Plan, path: str | os.PathLike[str]) -> Path:
    """Write ``plan`` as JSON to ``path`` atomically (temporary file + ``os.replace``).

    Returns:
        The path written.
    """
    text = json.dumps(plan.to_dict(), indent=1, allow_nan=False)
    return atomic_write_text(path, text + "\n")


def load_plan(path: str | os.PathLike[str]) -> Plan:
    """Read a plan written by :func:`save_plan`.

    Raises:
        PlanError: If the file cannot be read, is not JSON, or is not a valid plan.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PlanError(f"cannot read plan file {str(path)!r}: {exc}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PlanError(f"plan file {str(path)!r} is not valid JSON: {exc}") from None
    try:
        return Plan.from_dict(data)
    except PlanError as exc:
        raise PlanError(f"plan file {str(path)!r}: {exc}") from None
