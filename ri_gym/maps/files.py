"""Map files and the built-in scenario registry: load by name, path or dict; save atomically.

The built-in scenarios are the JSON files shipped in ``ri_gym/scenarios``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from ri_gym.fileio import atomic_write_text
from ri_gym.maps.core import Map, MapError
from ri_gym.maps.schema import map_from_dict, map_to_json

__all__ = ["load_map", "save_map", "scenario_names", "scenario_path"]


def _scenario_dir() -> Path:
    return Path(str(resources.files("ri_gym") / "scenarios"))


def scenario_names() -> list[str]:
    """Names of the built-in scenarios (the JSON files shipped in ``ri_gym/scenarios``)."""
    return sorted(p.stem for p in _scenario_dir().glob("*.json"))


def scenario_path(name: str) -> Path:
    """Path of the built-in scenario ``name``.

    Raises:
        MapError: If there is no such scenario.
    """
    if name not in scenario_names():
        raise MapError(
            f"unknown scenario {name!r} (built-in: {', '.join(scenario_names())})"
        )
    return _scenario_dir() / f"{name}.json"


def _read_map_file(path: Path) -> Map:
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise MapError(f"{path}: not a UTF-8 text file") from None
    except IsADirectoryError:
        raise MapError(f"{path}: is a directory, not a map file") from None
    except OSError as exc:
        raise MapError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MapError(
            f"{path}: invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    return map_from_dict(data, source=str(path))


def load_map(source: str | os.PathLike[str] | Mapping[str, Any] | Map) -> Map:
    """Load a map from a built-in scenario name, a JSON file, a schema dict or a Map.

    Names of built-in scenarios win over files of the same name in the current
    directory; a :class:`Map` is returned as is.

    Raises:
        MapError: If the source is unknown, unreadable or not a valid map.
    """
    if isinstance(source, Map):
        return source
    if isinstance(source, Mapping):
        return map_from_dict(source)
    if isinstance(source, (str, os.PathLike)):
        text = os.fspath(source)
        if isinstance(source, str) and text in scenario_names():
            return _read_map_file(scenario_path(text))
        path = Path(text)
        if not path.exists() and (path.suffix or os.sep in text or "/" in text):
            raise MapError(f"{text}: no such map file")
        if not path.exists():
            raise MapError(
                f"unknown map {text!r}: not a built-in scenario "
                f"({', '.join(scenario_names())}) nor an existing file"
            )
        return _read_map_file(path)
    raise MapError(f"cannot load a map from {type(source).__name__}")


def save_map(m: Map, path: str | os.PathLike[str]) -> Path:
    """Write ``m`` as JSON to ``path`` atomically (temporary file, then ``os.replace``).

    Returns:
        The path written.
    """
    return atomic_write_text(path, map_to_json(m))

