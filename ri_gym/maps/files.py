"""Map files, the built-in scenarios and the map suites: load by name, path or dict; save.

The built-in scenarios are the JSON files shipped in ``ri_gym/scenarios`` (the maps of the
registered ids; :func:`scenario_names`). A *suite* is a subfolder of it, a named set of
maps for evaluation only: ``heldout``, hand-built maps unlike the random generator that no
training uses (``ri_gym/scenarios/heldout/README.md``). Suite maps are named
``"<suite>/<map>"`` (``"heldout/zigzag"``): :func:`suite_names` lists them,
:func:`load_map` loads them by that name, and :func:`scenario_names` does not list them.

>>> suites()
['heldout']
>>> "heldout/zigzag" in suite_names("heldout") and "zigzag" not in scenario_names()
True
>>> load_map("heldout/zigzag").name
'zigzag'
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

__all__ = ["load_map", "save_map", "scenario_names", "scenario_path", "suite_names",
           "suite_paths", "suites"]


def _scenario_dir() -> Path:
    return Path(str(resources.files("ri_gym") / "scenarios"))


def scenario_names() -> list[str]:
    """Names of the built-in scenarios (the JSON files shipped in ``ri_gym/scenarios``).

    The maps of the suites (its subfolders) are not among them: see :func:`suite_names`.
    """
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


def suites() -> list[str]:
    """Names of the map suites (the subfolders of ``ri_gym/scenarios`` that hold maps)."""
    return sorted(d.name for d in _scenario_dir().iterdir()
                  if d.is_dir() and any(d.glob("*.json")))


def _suite_dir(suite: str) -> Path:
    if suite not in suites():
        raise MapError(f"unknown map suite {suite!r} (known suites: {', '.join(suites())})")
    return _scenario_dir() / suite


def suite_names(suite: str) -> list[str]:
    """The maps of ``suite`` as ``"<suite>/<map>"`` names, sorted (:func:`load_map` takes them).

    Raises:
        MapError: If there is no such suite (naming the known ones).
    """
    return [f"{suite}/{p.stem}" for p in suite_paths(suite)]


def suite_paths(suite: str) -> list[Path]:
    """The map files of ``suite``, sorted by name.

    Raises:
        MapError: If there is no such suite (naming the known ones).
    """
    return sorted(_suite_dir(suite).glob("*.json"))


def _suite_map_path(text: str) -> Path | None:
    """The file of the suite map ``"<suite>/<map>"`` (``None``: ``text`` names none)."""
    suite, sep, name = text.partition("/")
    if not sep or "/" in name or suite not in suites():
        return None
    path = _scenario_dir() / suite / f"{name}.json"
    return path if path.is_file() else None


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

    A name is a built-in scenario (``"multi_obstacle"``) or a suite map
    (``"heldout/zigzag"``, see :func:`suite_names`); names win over files of the same name
    in the current directory. A :class:`Map` is returned as is.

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
        suite_path = _suite_map_path(text) if isinstance(source, str) else None
        if suite_path is not None:
            return _read_map_file(suite_path)
        path = Path(text)
        suite = text.partition("/")[0]
        if not path.exists() and not path.suffix and "/" in text and suite in suites():
            raise MapError(f"unknown map {text!r} in suite {suite!r} "
                           f"(its maps: {', '.join(suite_names(suite))})")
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

