"""One local Ray for the tests that need it (started once, ~10 s; ``test_sweep.py``, the
last of them, stops it so that the rest of the suite runs without it)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def local_ray():
    ray = pytest.importorskip("ray")
    pytest.importorskip("ray.tune")
    from ri_gym.policy_bench.ray_backend import init_ray

    started = not ray.is_initialized()
    init_ray(None, num_cpus=2)
    yield ray
    if started:
        ray.shutdown()
