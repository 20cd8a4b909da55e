"""The map JSON schema: its validating parser and its canonical JSON text.

A map is a plain JSON object with exactly these keys (1-D maps have one row in
``bounds`` and only box obstacles)::

    {"name": "str",
     "bounds": [[xmin, xmax], [ymin, ymax]],
     "obstacles": [{"type": "box", "min": [..], "max": [..]},
                   {"type": "circle", "center": [..], "radius": r},
                   {"type": "polygon", "vertices": [[x, y], ...]}],
     "start": {"x": [..], "P": [[..]]},
     "goal": {"min": [..], "max": [..], "P_max": [[..]]},  # optional "confidence"
     "W": [[..]],
     "confidence": 0.9,
     "robot_radius": 0.0}

The bounds are walls. Every way a dict can be wrong raises
:class:`ri_gym.maps.MapError` with one line naming the problem.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ri_gym.maps.core import GoalRegion, Map, MapError, _finite_array
from ri_gym.shapes import Box, Circle, Obstacle, Polygon
from ri_gym.types import Belief, FloatArray

__all__ = ["MAP_KEYS", "map_from_dict", "map_to_json"]

MAP_KEYS = ("name", "bounds", "obstacles", "start", "goal", "W", "confidence", "robot_radius")
_OBSTACLE_KEYS = {"box": ("min", "max"), "circle": ("center", "radius"), "polygon": ("vertices",)}


# -------------------------------------------------------------- dict parsing
def _keys(d: Any, field: str, expected: Sequence[str],
          optional: Sequence[str] = ()) -> Mapping[str, Any]:
    if not isinstance(d, Mapping):
        raise MapError(f"{field} must be a JSON object, got {_json_type(d)}")
    missing = [k for k in expected if k not in d]
    if missing:
        raise MapError(f"{field} is missing key(s) {', '.join(map(repr, missing))}")
    unknown = [str(k) for k in d if k not in expected and k not in optional]
    if unknown:
        allowed = [*expected, *(f"{k} (optional)" for k in optional)]
        raise MapError(
            f"{field} has unknown key(s) {', '.join(map(repr, unknown))} "
            f"(expected {', '.join(map(repr, allowed))})"
        )
    return d


def _json_type(v: Any) -> str:
    if isinstance(v, bool):
        return "a boolean"
    if v is None:
        return "null"
    if isinstance(v, (int, float)):
        return "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, Mapping):
        return "an object"
    if isinstance(v, (list, tuple)):
        return "a list"
    return type(v).__name__


def _numbers(v: Any, field: str) -> Any:
    """Check ``v`` is a (nested) list of numbers -- no strings, booleans or nulls."""
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, (list, tuple)):
        return [_numbers(e, field) for e in v]
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise MapError(f"{field} must contain only numbers, found {_json_type(v)}")
    if not np.isfinite(v):
        raise MapError(f"{field} contains NaN or infinite values")
    return float(v)


def _number(v: Any, field: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise MapError(f"{field} must be a number, got {_json_type(v)}")
    return _numbers(v, field)


def _vector(v: Any, field: str, d: int) -> FloatArray:
    return _finite_array(_numbers(v, field), field, (d,))


def _matrix(v: Any, field: str, d: int) -> FloatArray:
    return _finite_array(_numbers(v, field), field, (d, d))


def _obstacle(spec: Any, field: str, d: int) -> Obstacle:
    if not isinstance(spec, Mapping):
        raise MapError(f"{field} must be a JSON object, got {_json_type(spec)}")
    kind = spec.get("type")
    if kind not in _OBSTACLE_KEYS:
        raise MapError(
            f"{field} has unknown obstacle type {kind!r} (expected 'box', 'circle' or 'polygon')"
        )
    _keys(spec, field, ("type", *_OBSTACLE_KEYS[kind]))
    if kind == "box":
        return Box(_vector(spec["min"], f"{field}.min", d), _vector(spec["max"], f"{field}.max", d))
    if d != 2:
        raise MapError(f"{field}: {kind} obstacles are 2-D only (this map is {d}-D)")
    if kind == "circle":
        center = _vector(spec["center"], f"{field}.center", 2)
        return Circle(center, _number(spec["radius"], f"{field}.radius"))
    verts = spec["vertices"]
    if not isinstance(verts, (list, tuple)) or not all(
        isinstance(p, (list, tuple)) and len(p) == 2 for p in verts
    ):
        raise MapError(f"{field}.vertices must be a list of [x, y] pairs")
    return Polygon(np.array(_numbers(verts, f"{field}.vertices"), dtype=np.float64).reshape(-1, 2))


def map_from_dict(d: Any, source: str | os.PathLike[str] | None = None) -> Map:
    """Validate a schema dict and build the :class:`Map`.

    Args:
        d: The parsed JSON object.
        source: Where it came from (a file name); prefixed to error messages.

    Returns:
        The validated map.

    Raises:
        MapError: One line naming the first problem found (and ``source``).
    """
    try:
        spec = _keys(d, "map", MAP_KEYS)
        name = spec["name"]
        if not isinstance(name, str) or not name:
            raise MapError(f"name must be a non-empty string, got {_json_type(name)}")
        rows = _numbers(spec["bounds"], "bounds")
        if not isinstance(rows, list) or len(rows) not in (1, 2):
            raise MapError(
                "bounds must be [[xmin, xmax]] (1-D) or [[xmin, xmax], [ymin, ymax]] (2-D)"
            )
        dim = len(rows)
        bounds = _finite_array(rows, "bounds", (dim, 2))
        obstacles = spec["obstacles"]
        if not isinstance(obstacles, (list, tuple)):
            raise MapError(f"obstacles must be a list, got {_json_type(obstacles)}")
        shapes = tuple(_obstacle(o, f"obstacles[{i}]", dim) for i, o in enumerate(obstacles))
        start = _keys(spec["start"], "start", ("x", "P"))
        goal = _keys(spec["goal"], "goal", ("min", "max", "P_max"), ("confidence",))
        return Map(
            name=name,
            bounds=bounds,
            obstacles=shapes,
            start=Belief(_vector(start["x"], "start.x", dim), _matrix(start["P"], "start.P", dim)),
            goal=GoalRegion(
                _vector(goal["min"], "goal.min", dim),
                _vector(goal["max"], "goal.max", dim),
                _matrix(goal["P_max"], "goal.P_max", dim),
                None if goal.get("confidence") is None
                else _number(goal["confidence"], "goal.confidence"),
            ),
            W=_matrix(spec["W"], "W", dim),
            confidence=_number(spec["confidence"], "confidence"),
            robot_radius=_number(spec["robot_radius"], "robot_radius"),
        )
    except MapError as exc:
        if source is None:
            raise
        raise MapError(f"{source}: {exc}") from None



def map_to_json(m: Map) -> str:
    """The map as JSON text: one top-level key per line, one obstacle per line."""
    d = m.to_dict()
    lines = []
    for key in MAP_KEYS:
        if key == "obstacles" and d[key]:
            inner = ",\n".join("    " + json.dumps(o) for o in d[key])
            lines.append(f'  "obstacles": [\n{inner}\n  ]')
        else:
            lines.append(f"  {json.dumps(key)}: {json.dumps(d[key])}")
    return "{\n" + ",\n".join(lines) + "\n}\n"
