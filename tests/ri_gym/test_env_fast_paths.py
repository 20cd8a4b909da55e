"""The env's hot-path shortcuts compute exactly what their general versions compute."""

from __future__ import annotations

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


@pytest.mark.parametrize("name", ["multi_obstacle", "diagonal_wall", "corridor_1d"])
@pytest.mark.parametrize("radius", [0.0, 0.2])
def test_moves_and_rays_match_the_public_pymunk_path(name: str, radius: float) -> None:
    m = load_map(name)
    b = np.asarray(m.bounds, dtype=np.float64)
    fast = Physics(b, m.obstacles, radius, substeps=4, backend="cffi")
    slow = Physics(b, m.obstacles, radius, substeps=4, backend="public")
    assert (fast.backend, slow.backend) == ("cffi", "public")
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


def test_value_direction_is_exact_on_grid_lines_and_next_to_obstacles() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0").unwrapped
    field = env.geodesic_field()
    rng = np.random.default_rng(6)
    nx, ny = field.shape
    # grid points and grid lines (zero bilinear weights), every cell incl. blocked corners
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    pts = [np.stack([i, j], -1).reshape(-1, 2).astype(float)]
    pts.append(np.stack([i + rng.uniform(0, 1, i.shape), j], -1).reshape(-1, 2))
    pts.append(np.stack([i, j + rng.uniform(0, 1, j.shape)], -1).reshape(-1, 2))
    pts.append(np.stack([i + 0.5, j + 0.5], -1).reshape(-1, 2))
    # exact ties of the nearest-point rounding (fx = i + 0.5, also fy): ties go to even
    ties = []
    for i0 in range(nx - 1):
        x = field.lo + (np.array([i0, (i0 * 7) % (ny - 1)]) + 0.5) * field.h
        for ax in (0, 1):
            target = np.floor((x[ax] - field.lo[ax]) / field.h[ax]) + 0.5
            for _ in range(64):
                f = (x[ax] - field.lo[ax]) / field.h[ax]
                if f == target:
                    break
                x[ax] = np.nextafter(x[ax], np.inf if f < target else -np.inf)
        if np.all((x - field.lo) / field.h % 1.0 == 0.5):
            ties.append(x)
    assert len(ties) > nx // 2
    pts.append((np.array(ties) - field.lo) / field.h)
    for x in np.concatenate(pts) * field.h + field.lo:
        value, direction = field.value_direction(x)
        assert value == field.value(x)
        assert direction == field.direction(x)
    for x in ties:  # the exact points, not rescaled
        assert field.value_direction(x) == (field.value(x), field.direction(x))
    assert not np.all(field.free)  # blocked corners were exercised


def _random_beliefs(rng: np.random.Generator, bounds: np.ndarray, n: int):
    for k in range(n):
        mean = rng.uniform(bounds[:, 0] - 0.3, bounds[:, 1] + 0.3)
        scale = 10.0 ** rng.uniform(-5, 0)
        A = rng.normal(size=(2, 2))
        cov = scale * (A @ A.T + rng.uniform(1e-3, 1.0) * np.eye(2))
        if k % 5 == 0:  # exactly isotropic, and exactly diagonal
            cov = scale * np.eye(2)
        elif k % 5 == 1:
            cov = np.diag(np.diag(cov))
        yield mean, cov


@pytest.mark.parametrize(
    "env_id,kwargs",
    [
        ("ri_gym/MultiObstacle-v0", {}),
        ("ri_gym/DiagonalWall-v0", {"obs_rays": 5, "obs_cost_to_go": False}),
        ("ri_gym/RandomObstacles-v0", {"random_map": {"robot_radius": 0.15, "pool": 2}}),
    ],
)
def test_fast_observation_equals_the_reference_bit_for_bit(env_id: str, kwargs) -> None:
    env = gym.make(env_id, **kwargs).unwrapped
    env.reset(seed=1)
    obs = env._obs
    assert obs.fast_2d
    b = np.asarray(env.map.bounds, dtype=np.float64)
    for mean, cov in _random_beliefs(np.random.default_rng(8), b, 3000):
        fast, ref = obs(mean, cov), obs.reference(mean, cov)
        assert fast[0].tobytes() == ref[0].tobytes()
        assert fast[1] == ref[1]
        assert fast[0].dtype == np.float32


@pytest.mark.parametrize("d", [1, 2])
def test_brownian_increments_equal_the_matrix_product(d: int) -> None:
    from ri_gym.envs.physics import BrownianIncrements

    rng = np.random.default_rng(9)
    for k in range(500):
        if k % 3 == 0:
            W = rng.uniform(1e-5, 1.0) * np.eye(d)
        elif k % 3 == 1:
            W = np.diag(rng.uniform(1e-5, 1.0, size=d))
        else:
            W = _random_spd(rng, d, 1)[0]
        chol_T = np.linalg.cholesky(W).T
        xi = rng.standard_normal((int(rng.integers(1, 9)), d))
        scale = float(np.sqrt(rng.uniform(0.0, 1.0)))
        assert BrownianIncrements(chol_T)(xi, scale) == (scale * (xi @ chol_T)).tolist()


def test_moves_take_noise_as_arrays_or_lists_and_a_shared_space() -> None:
    m = load_map("multi_obstacle")
    b = np.asarray(m.bounds, dtype=np.float64)
    own = Physics(b, m.obstacles, 0.1, substeps=4)
    shared = Physics(b, m.obstacles, 0.1, substeps=4, space=own.space)
    assert shared.space is own.space
    rng = np.random.default_rng(4)
    for _ in range(500):
        x = rng.uniform(b[:, 0], b[:, 1])
        u = rng.normal(size=2) * 0.5
        noise = rng.normal(size=(4, 2)) * 0.05
        own.set_position(x)
        shared.set_position(x)
        assert own.move(u, noise) == shared.move(u, noise.tolist())
        assert np.array_equal(own.position, shared.position)
        assert tuple(own.body.position) == tuple(own.position)


def test_map_pool_draws_seeded_new_maps_and_shares_their_fields() -> None:
    from ri_gym.maps import random_obstacles
    from ri_gym.maps.generator import MapPool

    pool = MapPool(size=4, start=100)
    assert pool.map(pool.seed(2)).fingerprint() == random_obstacles(102).fingerprint()
    rng = np.random.default_rng(0)
    seeds = [pool.draw(rng)]
    for _ in range(200):
        seeds.append(pool.draw(rng, avoid=seeds[-1]))
    assert set(seeds) == {100, 101, 102, 103}
    assert all(a != b for a, b in zip(seeds[:-1], seeds[1:], strict=True))  # a new map every draw
    # an unbounded pool is the old draw: a fresh seed from integers(2**31 - 1)
    unbounded = MapPool(size=None)
    assert unbounded.draw(np.random.default_rng(3)) == int(
        np.random.default_rng(3).integers(2**31 - 1)
    )
    assert unbounded.derived(5) is None
    # two envs on one pool share each map's field, equal to one built from scratch
    a = gym.make("ri_gym/RandomObstacles-v0", random_map={"pool": 3}).unwrapped
    b = gym.make("ri_gym/RandomObstacles-v0", random_map={"pool": 3}).unwrapped
    a.reset(seed=5)
    b.reset(seed=5)
    assert a.map is b.map and a.geodesic_field() is b.geodesic_field()
    assert a._physics.space is b._physics.space
    fresh = gym.make("ri_gym/Map-v0", map=a.map).unwrapped.geodesic_field()
    assert fresh.values.tobytes() == a.geodesic_field().values.tobytes()
    assert fresh.directions.tobytes() == a.geodesic_field().directions.tobytes()


def test_a_pooled_map_rolls_out_as_the_same_map_built_from_scratch() -> None:
    from ri_gym.maps import random_obstacles

    pooled = gym.make("ri_gym/RandomObstacles-v0", random_map={"pool": 2}).unwrapped
    for _ in range(3):  # later resets use the cached map, field and pymunk space
        pooled.reset(seed=0)
    plain = gym.make("ri_gym/Map-v0", map=random_obstacles(pooled._map_seed), horizon=200)
    plain = plain.unwrapped
    plain.reset(seed=0)
    assert pooled.map.fingerprint() == plain.map.fingerprint()
    x0 = pooled.true_position
    plain._physics.set_position(x0)
    pooled.np_random = np.random.default_rng(11)
    plain.np_random = np.random.default_rng(11)
    rng = np.random.default_rng(2)
    steps = 0
    for _ in range(2000):
        a = int(rng.integers(pooled.action_space.n))
        r1, r2 = pooled.step(a), plain.step(a)
        assert r1[0].tobytes() == r2[0].tobytes() and r1[1:4] == r2[1:4]
        steps += 1
        if r1[2]:
            pooled._physics.set_position(x0)
            plain._physics.set_position(x0)
            for env in (pooled, plain):
                env._mean, env._cov = env.map.start.mean.copy(), env.map.start.cov.copy()
    assert steps == 2000


@pytest.mark.parametrize("pool", [1, -3, "many", 2.5])
def test_bad_pool_sizes_fail_at_make(pool) -> None:
    from ri_gym.envs import EnvConfigError

    with pytest.raises(EnvConfigError, match="pool"):
        gym.make("ri_gym/RandomObstacles-v0", random_map={"pool": pool})


@pytest.mark.parametrize("backend", ["cffi", "public"])
def test_both_physics_backends_clear_and_pickle_alike(backend: str) -> None:
    import pickle

    m = load_map("multi_obstacle")
    b = np.asarray(m.bounds, dtype=np.float64)
    ph = Physics(b, m.obstacles, 0.1, substeps=4, backend=backend)
    ref = Physics(b, m.obstacles, 0.1, substeps=4, backend="public")
    pts = np.random.default_rng(0).uniform(b[:, 0], b[:, 1], size=(200, 2))
    assert np.array_equal(ph.clearances(pts, 2.0), ref.clearances(pts, 2.0))
    again = pickle.loads(pickle.dumps(ph))
    assert again.backend == backend
    assert np.array_equal(again.clearances(pts, 2.0), ref.clearances(pts, 2.0))


def test_an_unknown_physics_backend_is_refused() -> None:
    m = load_map("corridor_1d")
    with pytest.raises(ValueError, match="unknown physics backend"):
        Physics(np.asarray(m.bounds, float), m.obstacles, 0.0, backend="box2d")


def _same_info(a: dict, b: dict) -> bool:
    if a.keys() != b.keys():
        return False
    for key, value in a.items():
        other = b[key]
        if isinstance(value, np.ndarray):
            if value.dtype != other.dtype or value.tobytes() != other.tobytes():
                return False
        elif type(value) is not type(other) or value != other:
            return False
    return True


@pytest.mark.parametrize(
    "env_id,kwargs",
    [
        ("ri_gym/MultiObstacle-v0", {}),
        ("ri_gym/DiagonalWall-v0", {"relative_sense_levels": (0.5, 0.1, 0.01)}),
        ("ri_gym/RandomObstacles-v0", {"random_map": {"pool": 3}}),
        ("ri_gym/MultiObstacle-v0", {"noise": False, "max_episode_steps": 30}),
        ("ri_gym/MultiObstacle-v0", {"W": [[0.02, 0.005], [0.005, 0.01]], "n_headings": 6}),
        ("ri_gym/DiagonalWall-v0", {"render_mode": "rgb_array"}),  # SB3's make_vec_env's
    ],
)
def test_the_2d_discrete_step_equals_the_general_step_bit_for_bit(env_id: str, kwargs) -> None:
    """`step`'s 2-D fast path (floats) and `_step_general` (arrays): the same draws,
    floats and info."""
    fast, general = gym.make(env_id, **kwargs), gym.make(env_id, **kwargs)
    assert fast.unwrapped._fast_step
    general.unwrapped._fast_step = False
    rng = np.random.default_rng(12)
    seen = {"collision": 0, "success": 0, "sensed": 0, "timeout": 0}
    for episode in range(40):
        (o1, i1), (o2, i2) = fast.reset(seed=episode), general.reset(seed=episode)
        assert o1.tobytes() == o2.tobytes() and _same_info(i1, i2)
        for _ in range(200):
            a = int(rng.integers(fast.action_space.n))
            r1, r2 = fast.step(a), general.step(a)
            assert r1[0].tobytes() == r2[0].tobytes()
            assert r1[1:4] == r2[1:4] and type(r1[1]) is type(r2[1]) is float
            assert _same_info(r1[4], r2[4])
            for key in seen:
                seen[key] += bool(r1[4][key])
            if r1[2] or r1[3]:
                break
            if rng.random() < 0.01:  # start the same episode over from the middle
                break
        b1, b2 = fast.unwrapped.belief, general.unwrapped.belief
        assert b1.mean.tobytes() == b2.mean.tobytes() and b1.cov.tobytes() == b2.cov.tobytes()
        for kept in ("_trail", "_senses"):  # what render() draws (empty without rendering)
            t1, t2 = getattr(fast.unwrapped, kept), getattr(general.unwrapped, kept)
            assert len(t1) == len(t2)
            assert all(np.array_equal(a, c) and np.array_equal(b, d)
                       for (a, b), (c, d) in zip(t1, t2, strict=True))
    assert seen["collision"] and seen["sensed"]  # both rare branches were exercised


def test_resets_onto_cached_pooled_maps_equal_setting_each_map_up_from_scratch() -> None:
    """A reset restores a pooled map's derived data; one that derives it anew agrees."""
    from ri_gym.envs.ri_env import _MAP_DERIVED

    kwargs = {"random_map": {"pool": 3}, "relative_sense_levels": (0.5, 0.1)}
    cached, scratch = gym.make("ri_gym/RandomObstacles-v0", **kwargs), gym.make(
        "ri_gym/RandomObstacles-v0", **kwargs
    )
    scratch.unwrapped._shared = lambda: None  # no pool cache: every reset derives its map
    rng = np.random.default_rng(4)
    maps = set()
    for episode in range(12):
        seed = episode if episode % 4 == 0 else None  # unseeded: another map of the pool
        (o1, i1), (o2, i2) = cached.reset(seed=seed), scratch.reset(seed=seed)
        assert o1.tobytes() == o2.tobytes() and _same_info(i1, i2)
        a, b = cached.unwrapped, scratch.unwrapped
        maps.add(a._map_seed)
        for name in _MAP_DERIVED:
            if name in ("map", "_obs", "_field", "_brownian"):
                continue
            x, y = getattr(a, name), getattr(b, name)
            assert repr(x) == repr(y), name
        assert a.map.fingerprint() == b.map.fingerprint()
        for _ in range(60):
            act = int(rng.integers(cached.action_space.n))
            r1, r2 = cached.step(act), scratch.step(act)
            assert r1[0].tobytes() == r2[0].tobytes() and r1[1:4] == r2[1:4]
            if r1[2] or r1[3]:
                break
    assert len(maps) == 3  # every map of the pool, most of them from the cache


def test_every_attribute_a_map_derives_is_kept_for_cached_resets() -> None:
    """What `_derive` sets is in `_MAP_DERIVED` (else a cached reset would keep a stale one)."""
    from ri_gym.envs.ri_env import _MAP_DERIVED
    from ri_gym.maps import random_obstacles

    env = gym.make("ri_gym/RandomObstacles-v0", random_map={"pool": 2}).unwrapped
    env.reset(seed=0)
    before = dict(env.__dict__)
    env._derive(random_obstacles(12345))
    changed = {k for k, v in env.__dict__.items() if k not in before or v is not before[k]}
    assert "map" in changed and "_obs" in changed  # the probe is live
    assert changed <= set(_MAP_DERIVED) | {"_physics"}, changed - set(_MAP_DERIVED)


def test_a_convex_polygon_is_one_shape_with_the_triangles_rays_and_moves(monkeypatch) -> None:
    """A strictly convex obstacle is one pymunk Poly; casts and moves equal its triangles'."""
    from ri_gym.envs import physics as ph

    m = load_map("diagonal_wall")
    b = np.asarray(m.bounds, dtype=np.float64)
    one = Physics(b, m.obstacles, float(m.robot_radius), substeps=4)
    convex = ph.strictly_convex
    assert convex(np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float))
    assert not convex(np.array([[0, 0], [2, 0], [2, 2], [1, 1], [0, 2]], float))
    monkeypatch.setattr(ph, "strictly_convex", lambda v: False)
    tris = Physics(b, m.obstacles, float(m.robot_radius), substeps=4)
    assert len(one.space.shapes) < len(tris.space.shapes)
    rng = np.random.default_rng(21)
    diag = float(np.linalg.norm(b[:, 1] - b[:, 0]))
    dirs = [(float(np.cos(a)), float(np.sin(a))) for a in np.linspace(0, 2 * np.pi, 8, False)]
    hits = 0
    for _ in range(2000):
        x = rng.uniform(b[:, 0] - 0.2, b[:, 1] + 0.2)
        assert one.ray_distances(x, dirs, diag) == tris.ray_distances(x, dirs, diag)
        assert one.clearance(x, 2.0) == pytest.approx(tris.clearance(x, 2.0), abs=1e-12)
        u, noise = rng.normal(size=2) * rng.choice([0.05, 0.5, 3.0]), rng.normal(size=(4, 2)) * 0.05
        one.set_position(x)
        tris.set_position(x)
        hit = one.move(u, noise)
        hits += hit
        assert hit == tris.move(u, noise) and np.array_equal(one.position, tris.position)
    assert 100 < hits < 1900


def test_a_step_info_deep_copies_as_copy_deepcopy_does_a_plain_dict() -> None:
    """SB3's DummyVecEnv deep-copies infos every step: same contents, arrays copied."""
    import copy

    from ri_gym.envs.ri_env import StepInfo

    env = gym.make("ri_gym/MultiObstacle-v0")
    env.reset(seed=0)
    for a in (3, 9, 40):
        info = env.step(a)[4]
        info["episode"] = {"r": -1.5, "l": 3, "t": [0.1]}  # what Monitor adds at the end
        assert isinstance(info, StepInfo) and isinstance(info, dict)
        fast, plain = copy.deepcopy(info), copy.deepcopy(dict(info))
        assert type(fast) is StepInfo and fast.keys() == plain.keys()
        for key, value in plain.items():
            got = fast[key]
            if isinstance(value, np.ndarray):
                assert got is not info[key] and np.array_equal(got, value)
                assert got.dtype == value.dtype
            else:
                assert got == value and type(got) is type(value)
        assert fast["episode"] is not info["episode"]
        assert fast["episode"]["t"] is not info["episode"]["t"]


@pytest.mark.parametrize("dim", [1, 2])
def test_normals_drawn_ahead_are_the_draws_one_call_at_a_time(dim: int) -> None:
    from ri_gym.envs.draws import NormalDraws

    sizes = np.random.default_rng(0).integers(0, 12, size=400).tolist() + [40, 7, 40]
    direct, ahead = np.random.default_rng(11), np.random.default_rng(11)
    draws = NormalDraws(dim, block=16)  # small blocks: many refills, requests over a block
    for k, n in enumerate(sizes):
        assert draws.rows(ahead, n) == direct.standard_normal((n, dim)).tolist()
        if k % 97 == 0:  # a read of the generator in between: synced, then ahead again
            draws.sync()
            assert ahead.bit_generator.state == direct.bit_generator.state
            assert ahead.integers(1000) == direct.integers(1000)
    draws.sync()
    assert ahead.bit_generator.state == direct.bit_generator.state
    other = np.random.default_rng(5)  # a replaced generator starts afresh
    assert draws.rows(other, 3) == np.random.default_rng(5).standard_normal((3, dim)).tolist()
    with pytest.raises(ValueError, match="block"):
        NormalDraws(dim, block=0)


@pytest.mark.parametrize("env_id", ["ri_gym/RandomObstacles-v0", "ri_gym/Corridor1D-v0"])
def test_the_env_draws_as_drawing_each_normal_when_needed(env_id: str, monkeypatch) -> None:
    """Episodes, the map draws between them and np_random after them: as unbuffered draws."""
    from ri_gym.envs.draws import NormalDraws

    def run(env: gym.Env, read_every: int) -> tuple[list[bytes], dict]:
        out = [env.reset(seed=3)[0].tobytes()]
        rng = np.random.default_rng(1)
        for t in range(1500):
            obs, _, term, trunc, info = env.step(env.action_space.sample())
            out += [obs.tobytes(), info["true_position"].tobytes()]
            if read_every and t % read_every == 0:  # reading the generator changes nothing
                assert env.unwrapped.np_random is env.unwrapped._np_random
            if term or trunc or rng.random() < 0.02:
                out.append(env.reset()[0].tobytes())  # RandomObstacles: draws a map (integers)
        return out, env.unwrapped.np_random.bit_generator.state

    def make() -> gym.Env:
        env = gym.make(env_id)
        env.action_space.seed(2)
        return env

    ahead = run(make(), read_every=0)
    read = run(make(), read_every=37)

    def one_call_each(self: NormalDraws, rng: np.random.Generator, n: int) -> list[list[float]]:
        return rng.standard_normal((n, self.dim)).tolist()

    # the reference: each row drawn when it is needed, nothing to sync
    monkeypatch.setattr(NormalDraws, "rows", one_call_each)
    monkeypatch.setattr(NormalDraws, "sync", lambda self: None)
    direct = run(make(), read_every=0)
    assert ahead == direct
    assert read == direct


def test_build_pool_builds_every_map_once_and_leaves_the_episode_as_it_was() -> None:
    from ri_gym.maps.generator import MapPool

    MapPool.clear_cache()
    kwargs = {"random_map": {"pool": 5, "pool_start": 70}}
    built, twin = gym.make("ri_gym/RandomObstacles-v0", **kwargs), gym.make(
        "ri_gym/RandomObstacles-v0", **kwargs
    )
    for env in (built, twin):
        env.reset(seed=1)
        env.action_space.seed(4)
        for _ in range(3):
            env.step(env.action_space.sample())
    before = MapPool.cache_size()
    assert built.unwrapped.build_pool() == 5
    assert MapPool.cache_size() == 5 > before
    fields = {s: MapPool(5, 70).derived(s) for s in range(70, 75)}
    assert all(len(d) > 0 for d in fields.values())  # each map's env data too
    assert gym.make("ri_gym/MultiObstacle-v0").unwrapped.build_pool() == 0
    # the episode under way goes on as in an env that built nothing
    for _ in range(60):
        a = built.action_space.sample()
        assert twin.action_space.sample() == a
        obs_b, r_b, term_b, trunc_b, _ = built.step(a)
        obs_t, r_t, term_t, trunc_t, _ = twin.step(a)
        assert obs_b.tobytes() == obs_t.tobytes() and r_b == r_t
        if term_b or trunc_b:
            assert built.reset()[0].tobytes() == twin.reset()[0].tobytes()
    assert MapPool.cache_size() == 5  # the resets built nothing
