"""The Ray backend: benchmark cells as Ray tasks, one CPU and one torch thread each.

``pip install "ri-gym[ray]"`` installs Ray; nothing else of ri-gym imports it. With no
address a local Ray starts (and stops at exit); ``address`` joins a running cluster
(``host:port``, ``ray://host:port`` or ``auto``), whose workers need ri-gym installed.
An address that cannot be reached gives one :class:`RayBackendError` line, found by a
plain TCP probe before Ray is asked (Ray itself would retry for a long time).

Each task is :func:`ri_gym.policy_bench.harness.run_cell` on one
:class:`~ri_gym.policy_bench.harness.Cell`;
results come back in the order of the cells, so the benchmark assembles exactly the
records of the local backend.
"""

from __future__ import annotations

import contextlib
import os
import socket
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from ri_gym.policy_bench.harness import Cell, CellResult

__all__ = ["RayBackendError", "check_address", "init_ray", "run_cells_ray"]

#: Seconds to wait for a TCP connection to a Ray address.
PROBE_TIMEOUT = 5.0
#: Seconds Ray may spend joining a cluster (its own default is about 20).
JOIN_WAIT = 5


class RayBackendError(ValueError):
    """Ray is missing, or the cluster cannot be reached (one line)."""


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise RayBackendError(
            "the ray backend needs Ray: pip install \"ri-gym[ray]\""
        ) from None
    return ray


def check_address(address: str) -> None:
    """Probe ``host:port`` (or ``ray://host:port``) with a TCP connection.

    Raises:
        RayBackendError: If the address is malformed or nothing listens there.
    """
    if address == "auto":
        return
    hostport = address.split("://", 1)[1] if "://" in address else address
    host, sep, port = hostport.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise RayBackendError(f"bad Ray address {address!r} (expected host:port, "
                              "ray://host:port or auto)")
    try:
        with socket.create_connection((host, int(port)), timeout=PROBE_TIMEOUT):
            pass
    except OSError as exc:
        raise RayBackendError(f"cannot reach the Ray cluster at {address!r}: "
                              f"{exc.strerror or exc}") from None


def init_ray(address: str | None = None, num_cpus: int | None = None) -> Any:
    """Start or join Ray once (a no-op when this process is already connected).

    Args:
        address: A cluster to join; ``None`` starts a local Ray.
        num_cpus: CPUs of a local Ray (``None``: all of this machine's).

    Returns:
        The ``ray`` module.

    Raises:
        RayBackendError: If Ray is not installed or the cluster cannot be reached.
    """
    ray = _import_ray()
    if ray.is_initialized():
        return ray
    env_vars = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    # workers import what the driver imports (module:Class specs from the working folder)
    paths = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    env_vars["PYTHONPATH"] = os.pathsep.join([*paths, os.getcwd()])
    kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                              "logging_level": "ERROR",
                              "runtime_env": {"env_vars": env_vars}}
    wait: dict[str, str] = {}
    if address is not None:
        check_address(address)
        kwargs["address"] = address
        # Ray's documented operator knob for how long a joining driver waits for the GCS
        wait = {"RAY_gcs_server_port_wait_time_s": str(JOIN_WAIT)}
    else:
        kwargs["num_cpus"] = num_cpus or os.cpu_count() or 1
    try:
        with _environ(wait), _quiet_stderr(address is not None):
            ray.init(**kwargs)
    except (ConnectionError, RuntimeError, TimeoutError) as exc:
        raise RayBackendError(f"cannot start or join Ray ({address or 'local'}): "
                              f"{' '.join(str(exc).split())}") from None
    return ray


@contextlib.contextmanager
def _environ(values: dict[str, str]) -> Iterator[None]:
    """Set environment variables the user has not set, for the duration."""
    added = {k: v for k, v in values.items() if k not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


@contextlib.contextmanager
def _quiet_stderr(enabled: bool) -> Iterator[None]:
    """Silence file descriptor 2 (Ray's C++ core logs each failed connection try)."""
    if not enabled:
        yield
        return
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # pytest capture, no real stderr
        yield
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), fd)
        try:
            yield
        finally:
            os.dup2(saved, fd)
            os.close(saved)


def _run_cell_task(cell: Cell) -> CellResult:
    """The body of one Ray task: one torch thread, then the cell."""
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover - torch is a dependency
        pass
    from ri_gym.policy_bench.harness import run_cell

    return run_cell(cell)


def run_cells_ray(
    cells: Sequence[Cell], address: str | None = None
) -> Callable[[Callable[[], None] | None], list[CellResult]]:
    """Connect to Ray now; return a function that runs the cells as tasks.

    Connecting first lets the caller fail on a bad address before anything runs.
    The returned function takes an ``on_episode`` callback (called once per finished
    episode, as tasks complete) and returns the results in the order of ``cells``.
    """
    ray = init_ray(address)

    def run(on_episode: Callable[[], None] | None = None) -> list[CellResult]:
        task = ray.remote(num_cpus=1)(_run_cell_task)
        pending = {task.remote(c): i for i, c in enumerate(cells)}
        results: list[CellResult | None] = [None] * len(cells)
        waiting = list(pending)
        while waiting:
            done, waiting = ray.wait(waiting, num_returns=1)
            for ref in done:
                i = pending[ref]
                results[i] = ray.get(ref)
                if on_episode is not None:
                    for _ in cells[i].seeds:
                        on_episode()
        return [r for r in results if r is not None]

    return run
