"""The ``ri-gym`` command line: one argparse front door, one module per subcommand.

Each subcommand lives in ``ri_cli/commands/<name>.py`` and exposes two functions:

* ``add_parser(subparsers) -> None``: add its parser(s) to the ``subparsers`` action;
* ``run(args) -> int``: do the work and return the exit status.

**Adding a subcommand is a one-line change**: write the module, then append its name to
:data:`COMMANDS` below. Command modules are imported when the parser is built (also
for ``--help``), so keep their top level cheap: import the planner, torch, matplotlib
and the like inside ``run``.

Errors: a ``ValueError`` (every user-input error of ri-gym is one, e.g. ``MapError``) or
an ``OSError`` prints exactly one line ``ri-gym: error: <message>`` on stderr and exits
with 2; Ctrl-C exits with 130; any other exception is reported as one line too (exit 1)
unless ``RI_GYM_DEBUG=1`` is set, which re-raises it with its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from ri_gym import __version__

__all__ = ["COMMANDS", "build_parser", "main"]

#: Subcommand modules in ``ri_gym.cli.commands``, in the order ``--help`` lists them.
COMMANDS: list[str] = [
    "maps",
    "plan",
    "reproduce",
    "train",
    "evaluate",
    "benchmark",
    "sweep",
]

PROG = "ri-gym"


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def build_parser() -> argparse.ArgumentParser:
    """The ``ri-gym`` parser with every subcommand of :data:`COMMANDS` attached."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description=(
            "ri-gym: a Gymnasium benchmark for learned sensing policies, with RI-RRT* "
            "(rationally inattentive path planning) as the expert."
        ),
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        module = importlib.import_module(f"ri_gym.cli.commands.{name}")
        before = set(subparsers.choices)
        module.add_parser(subparsers)
        for added in set(subparsers.choices) - before:
            subparsers.choices[added].set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ri-gym`` with ``argv`` (default: ``sys.argv[1:]``) and return the exit status."""
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help, --version, usage errors
            return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
        args._argv = list(sys.argv[1:] if argv is None else argv)  # recorded in results
        return int(args._run(args))
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError) as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:
        if os.environ.get("RI_GYM_DEBUG"):
            raise
        print(
            f"{PROG}: internal error: {type(exc).__name__}: {_one_line(exc)} "
            "(set RI_GYM_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
