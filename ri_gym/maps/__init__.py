"""Maps: the :class:`Map` type, its JSON schema, the built-in scenarios, a generator.

| module | its job |
|---|---|
| :mod:`ri_gym.maps.core` | :class:`Map`, :class:`GoalRegion`, :class:`MapError` (validated types) |
| :mod:`ri_gym.maps.schema` | :func:`map_from_dict` (the validating parser), :func:`map_to_json` |
| :mod:`ri_gym.maps.files` | :func:`load_map`, :func:`save_map`, the scenarios and suites |
| :mod:`ri_gym.maps.generator` | :func:`random_obstacles`, seeded maps feasible by construction |

>>> m = load_map("corridor_1d")
>>> m.dim, len(m.obstacles)
(1, 0)
>>> map_from_dict(m.to_dict()).fingerprint() == m.fingerprint()
True
"""

from ri_gym.maps.core import GOAL_GRID, GoalRegion, Map, MapError
from ri_gym.maps.files import (
    load_map,
    save_map,
    scenario_names,
    scenario_path,
    suite_names,
    suite_paths,
    suites,
)
from ri_gym.maps.generator import MapPool, random_obstacles, random_obstacles_with_path
from ri_gym.maps.schema import MAP_KEYS, map_from_dict, map_to_json

__all__ = [
    "GOAL_GRID",
    "MAP_KEYS",
    "GoalRegion",
    "Map",
    "MapError",
    "MapPool",
    "load_map",
    "map_from_dict",
    "map_to_json",
    "random_obstacles",
    "random_obstacles_with_path",
    "save_map",
    "scenario_names",
    "scenario_path",
    "suite_names",
    "suite_paths",
    "suites",
]
