"""Test-wide settings: one thread per process (2-core machines), headless plotting, and
xdist's ``loadgroup`` scheduling whenever ``-n`` is on (so ``-p no:xdist`` still works)."""

import os

import pytest

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

try:
    import torch

    torch.set_num_threads(1)
except ImportError:  # pragma: no cover - torch is a runtime dependency
    pass


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config: pytest.Config) -> None:
    """With ``-n``, schedule by ``xdist_group`` (the Ray tests share one worker's Ray).

    Called before xdist's own hook, which would make the default ``--dist no`` into
    ``load``. Not an ``addopts`` entry: ``--dist`` is unknown without xdist.
    """
    if getattr(config.option, "numprocesses", None) and config.option.dist == "no":
        config.option.dist = "loadgroup"


@pytest.fixture
def bare_generalist(tmp_path_factory: pytest.TempPathFactory):
    """The zoo's generalist as a bare network: a copy of its zip with its card minus the
    ``shield`` and ``masks`` it runs behind (trained behind the shield, its mode alone can
    stand still at the goal's edge); the copy's path."""
    from pathlib import Path

    zoo = Path(__file__).resolve().parents[1] / "training" / "zoo" / "RandomTasks"
    folder = tmp_path_factory.mktemp("bare_generalist")
    (folder / "ppo.zip").write_bytes((zoo / "ppo.zip").read_bytes())
    card = [line for line in (zoo / "ppo.yml").read_text().splitlines()
            if line not in ("shield: true", "masks: true")]
    (folder / "ppo.yml").write_text("\n".join(card) + "\n")
    return folder / "ppo.zip"
