"""The env's step equals its numpy oracle bit for bit, and each hot-path shortcut its reference.

The step's equivalence test drives episodes of every action type, both dimensions and the
render modes to the goal, into crashes, through the degenerate-bits fallback and with
non-``int`` actions, and compares every output with ``dynamics_oracle.OracleEnv``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.envs.belief import belief_floats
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


def test_propagate_of_one_covariance_equals_the_batched_path() -> None:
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
def test_moves_and_rays_match_the_public_pymunk_path(
    name: str, radius: float, dynamics_oracle
) -> None:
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
    offsets = [(dx * diag, dy * diag) for dx, dy in dirs]
    move = dynamics_oracle.move
    hits = touching = 0
    for _ in range(600):
        x = rng.uniform(b[:, 0] - 0.2, b[:, 1] + 0.2)
        fast.set_position(x)
        slow.set_position(x)
        u = rng.normal(size=d) * rng.choice([0.05, 0.5, 3.0])
        noise = rng.normal(size=(4, d)) * 0.05 if rng.random() < 0.5 else None
        hit_fast, hit_slow = move(fast, u, noise), move(slow, u, noise)
        hits += hit_fast
        assert hit_fast == hit_slow
        assert np.array_equal(fast.position, slow.position)
        y = rng.uniform(b[:, 0] - 0.2, b[:, 1] + 0.2)
        rays = fast.ray_distances(y, dirs, diag)
        assert rays == slow.ray_distances(y, dirs, diag)
        y0, y1 = (*y.tolist(), 0.0)[:2]
        assert fast.cast_rays(y0, y1, offsets, diag) == slow.cast_rays(y0, y1, offsets, diag)
        assert fast.cast_rays(y0, y1, offsets, diag) == rays
        touching += rays == [0.0] * len(dirs)
    assert 50 < hits < 550  # both outcomes were exercised
    assert 0 < touching < 600  # and rays from inside an obstacle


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
    d = len(bounds)
    for k in range(n):
        mean = rng.uniform(bounds[:, 0] - 0.3, bounds[:, 1] + 0.3)
        scale = 10.0 ** rng.uniform(-5, 0)
        A = rng.normal(size=(d, d))
        cov = scale * (A @ A.T + rng.uniform(1e-3, 1.0) * np.eye(d))
        if k % 5 == 0:  # exactly isotropic, and exactly diagonal
            cov = scale * np.eye(d)
        elif k % 5 == 1:
            cov = np.diag(np.diag(cov))
        elif k % 5 == 2 and d == 2:  # not exactly symmetric (as a W within 1e-8 makes it)
            cov[1, 0] *= 1.0 + 1e-12
        yield mean, cov


@pytest.mark.parametrize(
    "env_id,kwargs,backend",
    [
        ("ri_gym/MultiObstacle-v0", {}, "cffi"),
        ("ri_gym/MultiObstacle-v0", {}, "public"),
        ("ri_gym/DiagonalWall-v0", {"obs_rays": 5, "obs_cost_to_go": False}, "cffi"),
        ("ri_gym/RandomObstacles-v0", {"random_map": {"robot_radius": 0.15, "pool": 2}}, "cffi"),
        ("ri_gym/MultiObstacle-v0", {"obs_rays": 0, "obs_clearance": "exact"}, "cffi"),
        ("ri_gym/MultiObstacle-v0", {"obs_clearance": "exact"}, "public"),
        ("ri_gym/Corridor1D-v0", {}, "cffi"),
        ("ri_gym/Corridor1D-v0", {"obs_rays": 1, "obs_cost_to_go": False}, "public"),
        ("ri_gym/Corridor1D-v0", {"obs_clearance": "exact"}, "cffi"),
    ],
)
def test_the_observation_equals_the_oracle_bit_for_bit(
    env_id: str, kwargs, backend: str, dynamics_oracle
) -> None:
    env = gym.make(env_id, **kwargs).unwrapped
    env.reset(seed=1)
    m = env.map
    physics = Physics(np.asarray(m.bounds, float), m.obstacles, float(m.robot_radius),
                      backend=backend)
    builder = env._setup.obs
    b = np.asarray(m.bounds, dtype=np.float64)
    n = 300 if kwargs.get("obs_clearance") == "exact" else 3000
    clipped = 0
    for mean, cov in _random_beliefs(np.random.default_rng(8), b, n):
        ours = builder(physics, mean, cov)
        ref = dynamics_oracle.observation(builder, physics, mean, cov)
        assert ours[0].tobytes() == ref[0].tobytes()
        assert ours[1] == ref[1]
        assert ours[0].dtype == np.float32
        clipped += bool(np.any(np.abs(ours[0]) == 1.0))
    assert clipped  # beliefs outside the map and very loose ones: the clipping ran


@pytest.mark.parametrize("d", [1, 2])
def test_brownian_sub_steps_equal_the_matrix_product(d: int, dynamics_oracle) -> None:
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
        ux, uy = rng.normal(), (rng.normal() if d == 2 else 0.0)
        noise = dynamics_oracle.brownian(chol_T, xi, scale).tolist()
        want = [(ux + n[0], uy + n[1] if d == 2 else 0.0) for n in noise]
        assert BrownianIncrements(chol_T).steps(xi.tolist(), scale, ux, uy) == want


def test_moves_on_a_shared_space_equal_moves_on_an_own_space(dynamics_oracle) -> None:
    m = load_map("multi_obstacle")
    b = np.asarray(m.bounds, dtype=np.float64)
    own = Physics(b, m.obstacles, 0.1, substeps=4)
    shared = Physics(b, m.obstacles, 0.1, substeps=4, space=own.space)
    assert shared.space is own.space
    rng = np.random.default_rng(4)
    hits = 0
    for _ in range(500):
        x = rng.uniform(b[:, 0], b[:, 1])
        u = rng.normal(size=2) * 0.5
        noise = rng.normal(size=(4, 2)) * 0.05
        own.set_position(x)
        shared.set_position(x)
        hit = dynamics_oracle.move(own, u, noise)
        hits += hit
        assert hit == dynamics_oracle.move(shared, u, noise)
        assert np.array_equal(own.position, shared.position)
        assert tuple(own.body.position) == tuple(own.position)
    assert 0 < hits < 500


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
    start = belief_floats(plain.map.start.mean, plain.map.start.cov)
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
            pooled._belief = plain._belief = start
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


def _same_info(a: dict, b: dict, show: bool = False) -> bool:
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


def _route_action(env, info: dict, rng: np.random.Generator, eps: float):
    """A goal-seeking action from the env's public model (geodesic route, senses near walls
    and at the goal), or with probability ``eps`` a random one (crashes, odd senses)."""
    kind = env.config.action_type
    if rng.random() < eps:
        if kind == "discrete":
            return int(rng.integers(env.action_space.n))
        low, high = env.action_space.low, env.action_space.high
        if kind == "continuous":
            return rng.uniform(low, high).astype(np.float32)
        act = np.concatenate([rng.uniform(low[: env.dim], high[: env.dim]), [rng.random()]])
        if env.dim == 2 and rng.random() < 0.5:  # a thin target (a nearly rank-1 L, by rows)
            chol = _thin_factor(rng, 10.0 ** rng.uniform(-3, 1), 10.0 ** rng.uniform(-7, -4))
        else:
            chol = rng.uniform(-1, 1, size=env.dim * (env.dim + 1) // 2)
        act[: env.dim] = info["belief_mean"] + env.step_length * rng.uniform(-1, 1, env.dim)
        return np.concatenate([act, chol])
    mean, cov = info["belief_mean"], info["belief_cov"]
    field, goal = env.geodesic_field(), env.map.goal
    lo, hi = np.asarray(goal.min), np.asarray(goal.max)
    careful = info["clearance"] < 1.3
    if kind == "discrete":
        ends = [mean + u for u in env.moves()]
        h = int(np.argmin([field.value(x) for x in ends]))
        if np.all(ends[h] >= lo) and np.all(ends[h] <= hi):
            level = int(np.argmin(env.config.sense_levels)) + 1
        else:
            level = int(rng.integers(1, env.n_levels)) if careful else 0
        return env.discrete_action(h, level)
    direction = np.asarray(field.direction(mean), dtype=np.float64)
    if kind == "continuous":
        end = mean + env.step_length * direction
        inside = np.all(end >= lo) and np.all(end <= hi)
        s = 1.0 if inside else (0.6 if careful else -0.5)
        return np.concatenate([direction * rng.uniform(0.5, 1.5), [s]]).astype(np.float32)
    target = mean + env.step_length * rng.uniform(0.3, 1.6) * direction
    if np.all(target >= lo) and np.all(target <= hi):
        return env.waypoint_action(0.5 * (lo + hi), 0.01 * np.asarray(goal.P_max))
    return env.waypoint_action(target, 0.3 * np.asarray(cov) if careful else None)


def _thin_factor(rng: np.random.Generator, size: float, thin: float) -> np.ndarray:
    """A waypoint's Cholesky factor (row by row) of a target ``size`` long and ``thin`` wide."""
    angle = rng.uniform(0, np.pi)
    return size * np.array([np.cos(angle), np.sin(angle), thin])


def _as_other_int(a: int, k: int):
    """``a`` as another kind of integer action (every 3rd step; the env accepts all)."""
    return [a, np.int64(a), np.array(a), np.int32(a), float(a)][k % 5] if k % 3 == 0 else a


#: (id, make kwargs, episodes, what the episodes must include): every action type, both
#: dimensions and the render modes; every case reaches the goal and senses.
ORACLE_CASES = [
    ("ri_gym/MultiObstacle-v0", {}, 24, "collision"),
    ("ri_gym/DiagonalWall-v0", {"relative_sense_levels": (0.5, 0.1, 0.01)}, 16, "collision"),
    ("ri_gym/RandomObstacles-v0", {"random_map": {"pool": 3, "robot_radius": 0.15}}, 16,
     "collision"),
    ("ri_gym/MultiObstacle-v0", {"noise": False, "max_episode_steps": 30}, 16, "timeout"),
    ("ri_gym/MultiObstacle-v0", {"noise": False}, 16, "collision"),
    # a non-diagonal W, off symmetric by 1e-12 (check_covariance allows 1e-8)
    ("ri_gym/MultiObstacle-v0", {"W": [[0.02, 0.005], [0.00500000001, 0.01]], "n_headings": 6},
     16, "collision"),
    ("ri_gym/DiagonalWall-v0", {"render_mode": "rgb_array"}, 8, "collision"),  # make_vec_env's
    ("ri_gym/MultiObstacle-v0", {"render_mode": "human", "obs_rays": 5, "obs_cost_to_go": False,
                                 "max_episode_steps": 40}, 2, ""),
    ("ri_gym/MultiObstacle-v0", {"obs_rays": 0, "obs_clearance": "exact",
                                 "goal_confidence": 0.9}, 6, "collision"),
    ("ri_gym/MultiObstacle-v0", {"action_type": "continuous"}, 16, "collision"),
    ("ri_gym/MultiObstacle-v0", {"allow_stay": False, "substeps": 7, "n_headings": 12}, 12,
     "collision"),
    ("ri_gym/DiagonalWall-v0", {"action_type": "continuous", "noise": False}, 12, "collision"),
    ("ri_gym/MultiObstacle-v0", {"action_type": "waypoint"}, 24, "collision"),
    ("ri_gym/Corridor1D-v0", {"relative_sense_levels": (0.5, 0.1)}, 24, "collision timeout"),
    ("ri_gym/Corridor1D-v0", {"action_type": "continuous"}, 16, "collision"),
    ("ri_gym/Corridor1D-v0", {"action_type": "waypoint", "render_mode": "rgb_array"}, 16,
     "collision"),
    ("ri_gym/Corridor1D-v0", {"noise": False, "obs_cost_to_go": False}, 8, "timeout"),
]


#: The cases of the default tier (one per action type and dimension); the others run in the
#: slow tier, which CI runs too.
DEFAULT_ORACLE_CASES = (0, 1, 9, 12, 13)


@pytest.mark.parametrize("env_id,kwargs,episodes,needs", [
    case if i in DEFAULT_ORACLE_CASES else pytest.param(*case, marks=pytest.mark.slow)
    for i, case in enumerate(ORACLE_CASES)
])
def test_the_step_equals_the_numpy_oracle_bit_for_bit(
    env_id: str, kwargs, episodes: int, needs: str, dynamics_oracle, monkeypatch
) -> None:
    """The library's float stages and the numpy oracle: the same draws, floats and info."""
    from ri_gym.envs import dynamics

    degenerate = []  # the 2x2 bits that took info_cost's batched path (see dynamics.sense)
    batched = dynamics.info_cost

    def counted(prior, post, validate=True):
        if not validate:  # a step's bits (the penalties' sizing validates)
            degenerate.append(prior.shape)
        return batched(prior, post, validate=validate)

    monkeypatch.setattr(dynamics, "info_cost", counted)
    # both made by gym.make (the time limit sizes the penalties), stepped unwrapped
    env, twin = gym.make(env_id, **kwargs).unwrapped, gym.make(env_id, **kwargs).unwrapped
    oracle = dynamics_oracle.OracleEnv(twin)
    rng = np.random.default_rng(12)
    seen = dict.fromkeys(("collision", "success", "sensed", "timeout"), 0)
    for episode in range(episodes):
        (o1, i1), (o2, i2) = env.reset(seed=episode), oracle.reset(seed=episode)
        assert o1.tobytes() == o2.tobytes() and _same_info(i1, i2)
        info = i1
        for k in range(400):
            action = _route_action(env, info, rng, eps=(0.05, 0.3, 0.9)[episode % 3])
            wrapped = _as_other_int(action, k) if env.config.action_type == "discrete" else action
            with np.errstate(divide="ignore", invalid="ignore"):  # degenerate bits
                r1, r2 = env.step(wrapped), oracle.step(action)
            assert r1[0].tobytes() == r2[0].tobytes()
            assert r1[1:4] == r2[1:4] and type(r1[1]) is type(r2[1]) is float
            assert _same_info(r1[4], r2[4])
            truncated = env.horizon == k + 1
            info = r1[4]
            for key in seen:
                seen[key] += bool(info[key])
            if r1[2] or truncated:
                break
        b = env.belief
        assert b.mean.tobytes() == oracle.mean.tobytes() and b.cov.tobytes() == oracle.cov.tobytes()
        assert len(env._trail) == len(oracle.trail) and len(env._senses) == len(oracle.senses)
        for (a, c), (x, y) in zip(env._trail + env._senses, oracle.trail + oracle.senses,
                                  strict=True):  # what render() draws
            assert a.tobytes() == x.tobytes() and c.tobytes() == y.tobytes()
    assert env.np_random.bit_generator.state == twin.np_random.bit_generator.state
    seen["degenerate"] = degenerate.count((2, 2))  # 2x2 bits by info_cost's batched path
    assert all(seen[key] for key in ("success", "sensed", *needs.split())), seen


def _outcome(step, action):
    """``step(action)``, or the type of the error it raised."""
    try:
        with np.errstate(divide="ignore", invalid="ignore"):
            return step(action)
    except (ValueError, ZeroDivisionError) as exc:  # a singular posterior's observation
        return type(exc)


def test_degenerate_bits_take_the_batched_path_alike_in_the_step_and_the_oracle(
    dynamics_oracle, monkeypatch
) -> None:
    """A sense to a nearly rank-1 target from a wide prior: ``info_cost_2x2`` gives up on
    some (rounding makes the posterior look singular against the prior) and the step takes
    ``info_cost``'s batched path, as the oracle's ``info_cost`` does."""
    from ri_gym.envs import dynamics

    fallbacks = []
    batched = dynamics.info_cost

    def counted(prior, post, validate=True):
        fallbacks.append(validate)
        return batched(prior, post, validate=validate)

    monkeypatch.setattr(dynamics, "info_cost", counted)
    kwargs = {"action_type": "waypoint"}
    env = gym.make("ri_gym/MultiObstacle-v0", **kwargs).unwrapped
    oracle = dynamics_oracle.OracleEnv(gym.make("ri_gym/MultiObstacle-v0", **kwargs).unwrapped)
    rng = np.random.default_rng(1)
    compared = 0
    for trial in range(300):
        env.reset(seed=trial % 7)
        oracle.reset(seed=trial % 7)
        A = rng.normal(size=(2, 2))
        P = 10.0 ** rng.uniform(-3, -1) * (A @ A.T + 0.1 * np.eye(2))
        mean = oracle.mean.copy()
        env._belief, oracle.cov = belief_floats(mean, P), P  # a wide prior, here
        chol = _thin_factor(rng, 10.0 ** rng.uniform(0, 2), 10.0 ** rng.uniform(-12, -6))
        action = np.concatenate([mean, [1.0], chol])  # sense where the mean is
        del fallbacks[:]
        r1, r2 = _outcome(env.step, action), _outcome(oracle.step, action)
        if isinstance(r1, type):
            assert r1 is r2
            continue
        assert r1[0].tobytes() == r2[0].tobytes() and r1[1:4] == r2[1:4]
        assert _same_info(r1[4], r2[4])
        compared += bool(False in fallbacks)  # a step's bits took the batched path
    assert compared >= 3


def _same_setup(a, b) -> None:
    """Two map setups hold the same data (the shared objects compared by their content)."""
    import dataclasses

    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "map":
            assert x.fingerprint() == y.fingerprint()
        elif f.name == "field":
            assert (x is None) == (y is None)
            if x is not None:
                assert x.values.tobytes() == y.values.tobytes()
        elif f.name == "space":
            assert len(x.shapes) == len(y.shapes)
        elif f.name == "brownian":
            assert x.W_chol_T.tobytes() == y.W_chol_T.tobytes()
        elif f.name == "obs":  # its data (the map and field as above; the Box built lazily)
            skip = ("map", "field", "checker", "_space")
            assert [(k, repr(v)) for k, v in sorted(vars(x).items()) if k not in skip] == [
                (k, repr(v)) for k, v in sorted(vars(y).items()) if k not in skip
            ]
        else:
            assert repr(x) == repr(y), f.name


def test_resets_onto_cached_pooled_maps_equal_setting_each_map_up_from_scratch() -> None:
    """A reset finds a pooled map's setup cached; one that derives it anew agrees."""
    kwargs = {"random_map": {"pool": 3}, "relative_sense_levels": (0.5, 0.1)}
    cached, scratch = gym.make("ri_gym/RandomObstacles-v0", **kwargs), gym.make(
        "ri_gym/RandomObstacles-v0", **kwargs
    )
    scratch.unwrapped._shared = lambda: None  # no pool cache: every reset derives its map
    rng = np.random.default_rng(4)
    maps, setups = set(), set()
    for episode in range(12):
        seed = episode if episode % 4 == 0 else None  # unseeded: another map of the pool
        (o1, i1), (o2, i2) = cached.reset(seed=seed), scratch.reset(seed=seed)
        assert o1.tobytes() == o2.tobytes() and _same_info(i1, i2)
        a, b = cached.unwrapped, scratch.unwrapped
        maps.add(a._map_seed)
        setups.add(id(a._setup))
        assert a._setup is not b._setup
        _same_setup(a._setup, b._setup)
        for _ in range(60):
            act = int(rng.integers(cached.action_space.n))
            r1, r2 = cached.step(act), scratch.step(act)
            assert r1[0].tobytes() == r2[0].tobytes() and r1[1:4] == r2[1:4]
            if r1[2] or r1[3]:
                break
    assert len(maps) == len(setups) == 3  # every map of the pool, each setup built once


def test_a_map_setup_is_a_frozen_value_of_the_map_config_and_horizon() -> None:
    """derive_setup is pure: the same inputs give equal setups; a setup cannot be changed."""
    import dataclasses

    from ri_gym.envs.config import EnvConfig
    from ri_gym.envs.dynamics import derive_setup, with_horizon
    from ri_gym.maps import random_obstacles

    m = random_obstacles(12345)
    cfg = EnvConfig.from_kwargs({"map": m, "relative_sense_levels": (0.5, 0.1)})
    one, two = derive_setup(m, cfg, 200), derive_setup(m, cfg, 200)
    _same_setup(one, two)
    with pytest.raises(dataclasses.FrozenInstanceError):
        one.step_length = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        one.W[0, 0] = 1.0
    # the horizon sizes the penalties only, and with_horizon is derive_setup of it
    longer = derive_setup(m, cfg, 400)
    assert longer.collision_penalty > one.collision_penalty
    _same_setup(with_horizon(one, cfg, 400), longer)
    # an env's reset onto the map uses such a setup and changes nothing in it
    env = gym.make("ri_gym/Map-v0", map=m, relative_sense_levels=(0.5, 0.1),
                   max_episode_steps=200)
    env.reset(seed=0)
    for a in range(env.action_space.n):
        env.step(a)
    _same_setup(env.unwrapped._setup, one)


def test_a_convex_polygon_is_one_shape_with_the_triangles_rays_and_moves(
    monkeypatch, dynamics_oracle
) -> None:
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
        hit = dynamics_oracle.move(one, u, noise)
        hits += hit
        assert hit == dynamics_oracle.move(tris, u, noise)
        assert np.array_equal(one.position, tris.position)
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
