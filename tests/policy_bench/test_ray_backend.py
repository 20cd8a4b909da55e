"""The Ray backend gives exactly the local backend's numbers (timing columns aside)."""

from __future__ import annotations

import pytest

from ri_gym.policy_bench.benchmark import BenchmarkConfig, run_benchmark
from ri_gym.policy_bench.ray_backend import RayBackendError, check_address

pytest.importorskip("ray")


def timing_free(rows):
    return [{k: v for k, v in r.items() if "seconds" not in k} for r in rows]


@pytest.mark.slow
@pytest.mark.xdist_group("ray")  # one local Ray per worker: both on the same one
def test_ray_backend_matches_local(local_ray) -> None:
    cfg = BenchmarkConfig(envs=("Corridor1D",),
                          policies=("rrt:400", "never", "rrt-replan:150"),
                          episodes=4, seed=3, alphas=(0.3, 1.0), chunk=2)
    local = run_benchmark(cfg)
    remote = run_benchmark(BenchmarkConfig(**{**cfg.__dict__, "backend": "ray"}))
    assert timing_free(local["rows"]) == timing_free(remote["rows"])
    assert timing_free(local["records"]) == timing_free(remote["records"])
    assert local["trajectories"] == remote["trajectories"]


def test_unreachable_addresses_fail_in_one_line() -> None:
    with pytest.raises(RayBackendError, match="cannot reach the Ray cluster"):
        check_address("127.0.0.1:9")
    with pytest.raises(RayBackendError, match="bad Ray address"):
        check_address("nowhere")
