"""``ri-gym maps``: list, show, validate and plot maps.

* ``ri-gym maps list``: the built-in scenarios, one line each (``--suite heldout``: the
  maps of a suite, by the names ``load_map`` and ``--map`` take);
* ``ri-gym maps show NAME_OR_FILE``: the validated map as JSON;
* ``ri-gym maps validate FILE [FILE ...]``: ``ok: <name>`` per valid map, one error line
  per invalid one on stderr; exit status 2 (bad input, as everywhere) if any is invalid;
* ``ri-gym maps plot NAME_OR_FILE --out map.png``: obstacles, bounds, start ellipse, goal.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ri_gym.maps import Map, MapError, load_map, map_to_json, scenario_names, suite_names, suites

__all__ = ["add_parser", "describe", "run"]


def describe(m: Map) -> str:
    """One line about a map: dimension, extent, obstacle count."""
    extent = " x ".join(f"{hi - lo:g}" for lo, hi in m.bounds)
    n = len(m.obstacles)
    return f"{m.dim}-D, {extent} m, {n} obstacle{'' if n == 1 else 's'}"


def add_parser(subparsers: Any) -> None:
    """Add ``maps`` and its actions to the ``ri-gym`` subparsers."""
    parser = subparsers.add_parser(
        "maps", help="list, show, validate and plot maps",
        description="List, show, validate and plot maps (built-in scenarios or JSON files).",
    )
    actions = parser.add_subparsers(dest="maps_action", metavar="ACTION", required=True)
    listing = actions.add_parser("list", help="list the built-in scenarios (or a suite's maps)")
    listing.add_argument("--suite", default=None, metavar="NAME",
                         help=f"list the maps of this suite instead ({', '.join(suites())})")
    show = actions.add_parser("show", help="print a map as JSON")
    show.add_argument("map", metavar="NAME_OR_FILE", help="built-in scenario name or JSON file")
    validate = actions.add_parser("validate", help="validate map files")
    validate.add_argument("files", metavar="FILE", nargs="+", help="map JSON files (or names)")
    plot = actions.add_parser("plot", help="draw a map to a PNG file")
    plot.add_argument("map", metavar="NAME_OR_FILE", help="built-in scenario name or JSON file")
    plot.add_argument("--out", default="map.png", metavar="PNG",
                      help="output image (default: %(default)s)")


def _print_maps(names: list[str]) -> int:
    width = max((len(n) for n in names), default=0)
    for name in names:
        print(f"{name:<{width}}  {describe(load_map(name))}")
    return 0


def _list() -> int:
    return _print_maps(scenario_names())


def _list_suite(suite: str) -> int:
    return _print_maps(suite_names(suite))


def _validate(files: list[str]) -> int:
    failed = 0
    for source in files:
        try:
            m = load_map(source)
        except MapError as exc:
            failed += 1
            print(f"ri-gym: error: {' '.join(str(exc).split())}", file=sys.stderr)
        else:
            print(f"ok: {m.name}")
    return 2 if failed else 0


def _plot(source: str, out: str) -> int:
    from ri_gym.plotting import plot_map  # matplotlib: import only when plotting

    path = plot_map(load_map(source), out)
    print(f"wrote {path}")
    return 0


def run(args: argparse.Namespace) -> int:
    """Run the ``maps`` action chosen in ``args``."""
    if args.maps_action == "list":
        return _list() if args.suite is None else _list_suite(args.suite)
    if args.maps_action == "show":
        sys.stdout.write(map_to_json(load_map(args.map)))
        return 0
    if args.maps_action == "validate":
        return _validate(args.files)
    return _plot(args.map, args.out)
