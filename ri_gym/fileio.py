"""Atomic file output: the one helper every writer of results, plans, maps and figures uses.

A reader never sees a half-written file: the content goes to a temporary file in the
target's folder, which then replaces the target (``os.replace`` is atomic on POSIX and
Windows). Missing parent folders are created; the file gets the usual ``0o666 & ~umask``
permissions (``tempfile.mkstemp`` alone would leave it private, ``0o600``).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["atomic_write", "atomic_write_text"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike[str], write: Callable[[str], None]) -> Path:
    """Create ``path`` atomically: ``write(tmp_path)`` fills a temporary file first.

    Args:
        path: The file to create or replace.
        write: Called with the temporary file's path; writes the content there.

    Returns:
        The path written.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.",
                               suffix=target.suffix or ".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""

    def write(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)

    return atomic_write(path, write)


def yaml_text(data: Any, *, sort_keys: bool = False) -> str:
    """``data`` as block-style YAML (PyYAML's safe dumper), every repeated object in full.

    ``yaml.safe_dump`` writes an object that occurs twice once, as an anchor (``&id001``),
    and then as an alias (``*id001``): correct YAML, but a card a reader cannot read line by
    line. This dumper never aliases.

    >>> levels = [0.5, 0.6]
    >>> print(yaml_text({"a": levels, "b": levels}), end="")
    a:
    - 0.5
    - 0.6
    b:
    - 0.5
    - 0.6
    """
    import yaml

    class _NoAliases(yaml.SafeDumper):
        def ignore_aliases(self, data: Any) -> bool:
            return True

    return str(yaml.dump(data, Dumper=_NoAliases, sort_keys=sort_keys,
                         default_flow_style=False, allow_unicode=False))
