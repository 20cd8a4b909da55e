"""Acceptance tests of the ri_gym environments (issue 4), parametrised over every id."""

from __future__ import annotations

import json
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import ri_gym  # noqa: F401  (registers the ids)
from ri_gym.envs import ENV_IDS, ENV_SPECS, EnvConfigError
from ri_gym.maps import MapError, random_obstacles


@pytest.fixture(scope="module")
def unseen_map_file(tmp_path_factory: pytest.TempPathFactory) -> str:
    """A map file no test or scenario has used: a random map with an unusual seed."""
    path = tmp_path_factory.mktemp("maps") / "unseen.json"
    d = random_obstacles(90210, n_obstacles=4).to_dict()
    d["name"] = "unseen"
    path.write_text(json.dumps(d))
    return str(path)


def make(env_id: str, unseen: str, **kwargs):
    if env_id == "ri_gym/Map-v0" and "map" not in kwargs:
        kwargs["map"] = unseen
    return gym.make(env_id, **kwargs)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_env_checkers_pass_with_warnings_as_errors(env_id: str, unseen_map_file: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = make(env_id, unseen_map_file, render_mode="rgb_array")
        gym_check_env(env.unwrapped, skip_render_check=False)
        sb3_check_env(make(env_id, unseen_map_file).unwrapped, warn=True)


@pytest.mark.parametrize("action_type", ["continuous", "waypoint"])
def test_gymnasium_checker_passes_for_other_action_types(action_type: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        if action_type == "waypoint":  # positions in metres: deliberately not normalised
            warnings.filterwarnings("ignore", message=".*symmetric and normalized space")
        env = gym.make("ri_gym/MultiObstacle-v0", action_type=action_type)
        gym_check_env(env.unwrapped)
    if action_type == "continuous":
        sb3_check_env(gym.make("ri_gym/MultiObstacle-v0", action_type=action_type).unwrapped)


def _rollout_trace(env: gym.Env, seed: int, steps: int) -> list:
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    trace = [("reset", obs, info)]
    n = env.action_space.n  # type: ignore[attr-defined]
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(int(rng.integers(n)))
        trace.append((obs, r, term, trunc, info))
        if term or trunc:
            obs, info = env.reset()
            trace.append(("reset", obs, info))
    return trace


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and bool(np.array_equal(a, b))
    return a == b


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_gives_identical_rollouts(env_id: str, unseen_map_file: str) -> None:
    a = _rollout_trace(make(env_id, unseen_map_file), 7, 1000)
    b = _rollout_trace(make(env_id, unseen_map_file), 7, 1000)
    assert _same(a, b)
    c = _rollout_trace(make(env_id, unseen_map_file), 8, 50)
    assert not _same(a[: len(c)], c)  # and the seed matters


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickle_round_trip_continues_identically(env_id: str, unseen_map_file: str) -> None:
    env = make(env_id, unseen_map_file, render_mode="rgb_array")
    env.reset(seed=3)
    for a in (0, 5, 9, 1):
        env.step(a)
    env.render()  # the figure must not be pickled
    clone = pickle.loads(pickle.dumps(env))
    for a in (2, 3, 11, 4, 7, 0):
        out1, out2 = env.step(a), clone.step(a)
        assert _same(list(out1), list(out2))
        if out1[2]:
            break


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_rewards_add_up_from_info(env_id: str, unseen_map_file: str) -> None:
    env = make(env_id, unseen_map_file)
    rng = np.random.default_rng(1)
    for episode in range(3):
        env.reset(seed=episode)
        alpha = env.unwrapped.alpha  # RandomTasks draws it at every reset
        total = dist = bits = pen = 0.0
        done = False
        while not done:
            _, r, term, trunc, info = env.step(int(rng.integers(env.action_space.n)))
            total += r
            dist += info["distance"]
            bits += info["bits"]
            pen += info["penalty"]
            assert info["cost"] == pytest.approx(info["distance"] + alpha * info["bits"])
            assert info["bits"] >= 0.0
            done = term or trunc
        assert total == pytest.approx(-(dist + alpha * bits) - pen, rel=1e-12, abs=1e-9)


def test_map_v0_runs_an_unseen_map_file(unseen_map_file: str) -> None:
    env = gym.make("ri_gym/Map-v0", map=unseen_map_file)
    obs, _ = env.reset(seed=0)
    assert env.unwrapped.map.name == "unseen"
    assert env.observation_space.contains(obs)
    for _ in range(20):
        obs, *_ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"map": "no_such_scenario"}, MapError, "no_such_scenario"),
        ({"map": {"name": "x"}}, MapError, None),
        ({}, EnvConfigError, "needs map="),
        ({"map": "diagonal_wall", "alpah": 1.0}, EnvConfigError, "did you mean 'alpha'"),
        ({"map": "diagonal_wall", "alpha": -1.0}, EnvConfigError, "alpha"),
        ({"map": "diagonal_wall", "step_length": 0.0}, EnvConfigError, "step_length"),
        ({"map": "diagonal_wall", "sense_levels": ()}, EnvConfigError, "sense_levels"),
        ({"map": "diagonal_wall", "sense_levels": (1.5,)}, EnvConfigError, "sense_levels"),
        ({"map": "diagonal_wall", "action_type": "joystick"}, EnvConfigError, "action_type"),
        ({"map": "diagonal_wall", "W": [[1.0, 2.0], [2.0, 1.0]]}, EnvConfigError, "W"),
        ({"map": "diagonal_wall", "W": [[1.0]]}, EnvConfigError, "shape"),
        ({"map": "diagonal_wall", "noise": "yes"}, EnvConfigError, "noise"),
        ({"map": "diagonal_wall", "render_mode": "ascii"}, EnvConfigError, "render_mode"),
    ],
)
def test_bad_map_or_kwarg_fails_at_make_with_one_clear_error(kwargs, error, match) -> None:
    with pytest.raises(error, match=match) as excinfo, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium warns about a bad render_mode first
        gym.make("ri_gym/Map-v0", **kwargs)
    assert isinstance(excinfo.value, ValueError)
    assert "\n" not in str(excinfo.value).split(" was raised from the environment creator")[0]


def test_registration_is_idempotent_and_sets_time_limits() -> None:
    from ri_gym.envs import register_envs

    register_envs()
    for env_id, (steps, _) in ENV_SPECS.items():
        spec = gym.spec(env_id)
        assert spec.max_episode_steps == steps
        assert [w.name for w in spec.additional_wrappers] == ["SyncedTimeLimit"]


def test_random_obstacles_draws_a_new_map_each_reset() -> None:
    env = gym.make("ri_gym/RandomObstacles-v0")
    env.reset(seed=0)
    first = env.unwrapped.map.fingerprint()
    env.reset()
    assert env.unwrapped.map.fingerprint() != first
    env.reset(seed=0)
    assert env.unwrapped.map.fingerprint() == first


def _random_steps(env_id: str, steps: int, unseen: str, seed: int) -> None:
    env = make(env_id, unseen)
    u = env.unwrapped
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    n = env.action_space.n
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(int(rng.integers(n)))
        assert np.all(np.isfinite(obs)) and np.isfinite(r)
        mean, P = u.belief
        assert np.array_equal(P, P.T)
        assert np.all(np.linalg.eigvalsh(P) > 0)
        assert np.all(np.isfinite(mean))
        if term or trunc:
            env.reset()


@pytest.mark.slow
def test_100k_random_steps_over_all_ids_stay_finite_and_spd(unseen_map_file: str) -> None:
    # 100,000 steps in all; RandomObstacles builds a map per reset, so it gets fewer.
    shares = {"ri_gym/RandomObstacles-v0": 8_000}
    rest = (100_000 - sum(shares.values())) // (len(ENV_IDS) - len(shares))
    for k, env_id in enumerate(ENV_IDS):
        _random_steps(env_id, shares.get(env_id, rest), unseen_map_file, seed=k)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"obs_rays": 0, "obs_clearance": "exact", "obs_cost_to_go": False},
        {"obs_rays": 16, "n_headings": 4, "allow_stay": False, "sense_levels": (0.2,)},
        {"W": 2e-3, "step_length": 0.5, "substeps": 1, "relative_sense_levels": ()},
    ],
)
def test_options_change_the_layout_and_keep_the_checkers_happy(kwargs) -> None:
    env = gym.make("ri_gym/MultiObstacle-v0", **kwargs)
    names = env.unwrapped.observation_names()
    assert env.observation_space.shape == (len(names),)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)
    if "n_headings" in kwargs:
        assert env.action_space.n == 4 * 3  # none, one absolute, one relative level
    if "W" in kwargs:
        np.testing.assert_array_equal(env.unwrapped.W, 2e-3 * np.eye(2))
        assert env.unwrapped.map.W[0, 0] == 2e-3  # the planner sees the same W


def test_discrete_actions_must_be_whole_numbers() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0")
    env.reset(seed=0)
    env.step(np.int64(3))  # numpy integers and 0-d arrays are fine
    env.step(np.array(2))
    with pytest.raises(ValueError, match="must be an integer"):
        env.step(1.5)
    with pytest.raises(ValueError, match="outside Discrete"):
        env.step(10_000)


def test_bad_W_and_waypoint_covariance_name_the_problem() -> None:
    with pytest.raises(ValueError, match="W must be a number or a"):
        gym.make("ri_gym/MultiObstacle-v0", W="abc")
    env = gym.make("ri_gym/MultiObstacle-v0", action_type="waypoint").unwrapped
    with pytest.raises(ValueError, match="waypoint cov is not positive definite"):
        env.waypoint_action([1.0, 1.0], -np.eye(2))
    with pytest.raises(ValueError, match="waypoint cov must have shape"):
        env.waypoint_action([1.0, 1.0], np.eye(3))


@pytest.mark.parametrize("env_id", ["ri_gym/Corridor1D-v0", "ri_gym/MultiObstacle-v0"])
def test_without_the_noop_every_other_action_keeps_its_meaning(env_id) -> None:
    full = gym.make(env_id)
    lean = gym.make(env_id, allow_noop=False)
    uf, ul = full.unwrapped, lean.unwrapped
    H, L = uf.n_headings, uf.n_levels
    assert lean.action_space.n == full.action_space.n - 1 == H * L - 1
    with pytest.raises(ValueError, match="allow_noop"):
        ul.discrete_action(H - 1, 0)
    pairs = [(h, lvl) for h in range(H) for lvl in range(L) if (h, lvl) != (H - 1, 0)]
    assert sorted(ul.discrete_action(h, lvl) for h, lvl in pairs) == list(range(H * L - 1))
    full.reset(seed=5)
    lean.reset(seed=5)
    rng = np.random.default_rng(0)
    for k in rng.permutation(len(pairs))[:20]:
        h, lvl = pairs[int(k)]
        a = full.step(uf.discrete_action(h, lvl))
        b = lean.step(ul.discrete_action(h, lvl))
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
        if a[2] or a[3]:
            break
