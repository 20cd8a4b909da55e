"""Subcommands of the ``ri-gym`` CLI, one module each (see :mod:`ri_gym.cli.main`).

Each module exposes ``add_parser(subparsers) -> None`` and ``run(args) -> int`` and is
listed in :data:`ri_gym.cli.main.COMMANDS`.
"""
