"""Subcommands of the ``ri-gym`` CLI, one module each (see :mod:`training.cli`).

Each module exposes ``add_parser(subparsers) -> None`` and ``run(args) -> int`` and is
listed in :data:`training.cli.COMMANDS`.
"""
