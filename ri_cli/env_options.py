"""The env options of train, evaluate and benchmark, written once.

``--map FILE`` and ``--env-kwargs KEY=VALUE ...``.

Values are read as YAML scalars or lists (``alpha=0.3``, ``n_headings=16``,
``noise=false``, ``goal_confidence=0.9``); ``--map FILE`` is ``--env-kwargs map=FILE`` and,
without ``--env``, picks ``ri_gym/Map-v0`` (the id that takes any map).
"""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["MAP_ENV", "add_env_options", "env_kwargs_from", "env_id_from"]

MAP_ENV = "ri_gym/Map-v0"


def add_env_options(p: argparse.ArgumentParser) -> None:
    """Add ``--map`` and ``--env-kwargs`` to a subcommand's parser."""
    p.add_argument("--map", default=None, metavar="FILE",
                   help="a map JSON file (see `ri-gym maps validate`); without --env: "
                   f"{MAP_ENV}")
    p.add_argument("--env-kwargs", nargs="+", default=None, metavar="KEY=VALUE",
                   help="gymnasium.make keyword arguments, values as YAML "
                   "(e.g. n_headings=16 goal_confidence=0.9)")


def env_kwargs_from(args: argparse.Namespace) -> dict[str, Any]:
    """The env keyword arguments that ``--env-kwargs`` and ``--map`` give.

    Raises:
        ValueError: On an item without ``=`` or a value that is no YAML.
    """
    import yaml

    out: dict[str, Any] = {}
    for item in getattr(args, "env_kwargs", None) or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip().isidentifier():
            raise ValueError(f"--env-kwargs takes KEY=VALUE items, got {item!r}")
        try:
            out[key.strip()] = yaml.safe_load(value) if value.strip() else ""
        except yaml.YAMLError:
            raise ValueError(f"--env-kwargs {item!r}: the value is not valid YAML") from None
    if getattr(args, "map", None):
        if "map" in out:
            raise ValueError("give the map once: --map FILE or --env-kwargs map=FILE")
        out["map"] = str(args.map)
    return out


def env_id_from(args: argparse.Namespace, option: str = "--env") -> str:
    """``--env``, or :data:`MAP_ENV` when only ``--map`` is given.

    Raises:
        ValueError: When neither is given.
    """
    env = getattr(args, "env", None)
    if env:
        return str(env)
    if getattr(args, "map", None):
        return MAP_ENV
    raise ValueError(f"{option} ID is required (or --map FILE for {MAP_ENV})")
