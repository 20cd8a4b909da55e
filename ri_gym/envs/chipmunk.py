"""The one adapter over pymunk's private cffi layer (``pymunk>=7,<8``, pinned in pyproject).

pymunk's public wrappers (``Space.segment_query_first``, ``Space.point_query_nearest``)
convert every argument and result; the same Chipmunk calls made through pymunk's cffi
handles are about 4x faster. Everything of pymunk's private API that ri_gym touches is
named here: :data:`ffi`, :data:`lib` and :func:`raw_space` (a space's ``cpSpace *``), and
where two fields lie in Chipmunk's query structs (:data:`SEGMENT_ALPHA`,
:data:`POINT_DISTANCE`, from cffi's ``offsetof``).

:class:`ri_gym.envs.physics.Physics` takes ``backend="cffi"`` (this layer),
``"public"`` (pymunk's public API only: the readable reference) or ``"auto"`` (cffi when
this layer imports, else public). The two give identical results; the tests run both.
"""

from __future__ import annotations

from typing import Any

import pymunk

__all__ = [
    "AVAILABLE",
    "BACKENDS",
    "POINT_DISTANCE",
    "SEGMENT_ALPHA",
    "ffi",
    "lib",
    "raw_space",
    "use_cffi",
]

#: The physics backends :func:`use_cffi` accepts.
BACKENDS = ("auto", "cffi", "public")

try:
    from pymunk._chipmunk import ffi, lib

    AVAILABLE = True
except ImportError:  # pragma: no cover - another pymunk layout: the public API only
    ffi = lib = None
    AVAILABLE = False

#: Where ``alpha`` of a ``cpSegmentQueryInfo`` and ``distance`` of a ``cpPointQueryInfo``
#: lie, counted in doubles (to read them through a memoryview of the struct's memory).
SEGMENT_ALPHA = ffi.offsetof("cpSegmentQueryInfo", "alpha") // 8 if AVAILABLE else -1
POINT_DISTANCE = ffi.offsetof("cpPointQueryInfo", "distance") // 8 if AVAILABLE else -1


def raw_space(space: pymunk.Space) -> Any:
    """The ``cpSpace *`` under a pymunk space (pymunk's private ``Space._space``)."""
    return space._space


def use_cffi(backend: str) -> bool:
    """Whether ``backend`` means the cffi path here.

    Raises:
        ValueError: On an unknown backend, or ``"cffi"`` where the layer is missing.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown physics backend {backend!r} (choose from {BACKENDS})")
    if backend == "cffi" and not AVAILABLE:
        raise ValueError("pymunk's cffi layer (pymunk._chipmunk) is not importable here")
    return AVAILABLE and backend != "public"
