"""The env's hot-path shortcuts compute exactly what their general versions compute."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.envs.physics import Physics
from ri_gym.information import info_cost, propagate
from ri_gym.maps import load_map


def _random_spd(rng: np.random.Generator, d: int, n: int) -> np.ndarray:
    A = rng.normal(size=(n, d, d)) * rng.uniform(0.01, 3.0, size=(n, 1, 1))
    return A @ np.swapaxes(A, -1, -2) + rng.uniform(1e-6, 1e-2, size=(n, 1, 1)) * np.eye(d)


@pytest.mark.parametrize("d", [1, 2])
def test_scalar_info_cost_equals_the_batched_path_on_random_pairs(d: int) -> None:
    rng = np.random.default_rng(7)
    priors, posts = _random_spd(rng, d, 3000), _random_spd(rng, d, 3000)
    posts[::3] = priors[::3] * rng.uniform(0.05, 0.99, size=(1000, 1, 1))  # strictly tighter
    posts[1::7] = priors[1::7]  # equal: 0 bits
    batched = info_cost(priors, posts, validate=False)  # (n, d, d): the numpy path
    for validate in (False, True):
        pairs = zip(priors, posts, strict=True)
        scalar = np.array([info_cost(p, q, validate=validate) for p, q in pairs])
        assert scalar.dtype == np.float64
        np.testing.assert_allclose(scalar, batched, rtol=1e-12, atol=1e-12)
    assert np.all(np.abs(batched[1::7]) < 1e-12)


def test_scalar_info_cost_keeps_the_errors_and_the_degenerate_inputs() -> None:
    with pytest.raises(ValueError, match="positive definite"):
        info_cost(np.array([[1.0, 2.0], [2.0, 1.0]]), np.eye(2))
    with np.errstate(all="ignore"):  # not PD, unvalidated: the batched path's answer
        bad = np.array([[1.0, 2.0], [2.0, 1.0]])
        assert np.isnan(info_cost(bad, np.eye(2), validate=False))


def test_propagate_fast_path_equals_the_batched_path() -> None:
    rng = np.random.default_rng(1)
    P, W = _random_spd(rng, 2, 50), _random_spd(rng, 2, 1)[0]
    dists = rng.uniform(0, 2, 50)
    batched = propagate(P, dists, W)
    for k in range(50):
        one = propagate(P[k], float(dists[k]), W)
        assert one.shape == (2, 2)
        assert np.array_equal(one, batched[k])


def _reference(physics: Physics) -> Physics:
    """The same physics on pymunk's public API (no cffi fast path, no shortcut)."""
    ref = copy.deepcopy(physics)
    ref._info = ref._pinfo = None
    return ref


@pytest.mark.parametrize("name", ["multi_obstacle", "diagonal_wall", "corridor_1d"])
@pytest.mark.parametrize("radius", [0.0, 0.2])
def test_moves_and_rays_match_the_public_pymunk_path(name: str, radius: float) -> None:
    m = load_map(name)
    b = np.asarray(m.bounds, dtype=np.float64)
    fast = Physics(b, m.obstacles, radius, substeps=4)
    slow = _reference(fast)
    rng = np.random.default_rng(3)
    d = m.dim
    dirs = (
        [(1.0, 0.0), (-1.0, 0.0)]
        if d == 1
        else [
            (float(np.cos(a)), float(np.sin(a)))
            for a in np.linspace(0, 2 * np.pi, 8, endpoint=False)
        ]
    )
    diag = float(np.linalg.norm(b[:, 1] - b[:, 0]))
    hits = 0
    for _ in range(600):
        x = rng.uniform(b[:, 0] - 0.2, b[:, 1] + 0.2)
        fast.set_position(x)
        slow.set_position(x)
        u = rng.normal(size=d) * rng.choice([0.05, 0.5, 3.0])
        noise = rng.normal(size=(4, d)) * 0.05 if rng.random() < 0.5 else None
        hit_fast, hit_slow = fast.move(u, noise), slow.move(u, noise)
        hits += hit_fast
        assert hit_fast == hit_slow
        assert np.array_equal(fast.position, slow.position)
        y = rng.uniform(b[:, 0] - 0.2, b[:, 1] + 0.2)
        assert fast.ray_distances(y, dirs, diag) == slow.ray_distances(y, dirs, diag)
    assert 50 < hits < 550  # both outcomes were exercised


def test_value_direction_equals_value_and_direction() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0").unwrapped
    field = env.geodesic_field()
    b = np.asarray(env.map.bounds, dtype=np.float64)
    rng = np.random.default_rng(5)
    for x in rng.uniform(b[:, 0] - 0.5, b[:, 1] + 0.5, size=(3000, 2)):
        value, direction = field.value_direction(x)
        assert value == field.value(x)
        assert direction == field.direction(x)
