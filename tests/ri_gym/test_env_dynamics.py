"""Belief, sensing, physics and observation invariants of the ri_gym env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.envs.belief import realisable_posterior, sense_update, waypoint_move
from ri_gym.envs.physics import Physics, triangulate
from ri_gym.evaluation.policy import AgentView
from ri_gym.information import info_cost
from ri_gym.shapes import Box, Polygon


def _spd(rng: np.random.Generator, d: int, scale: float = 1.0) -> np.ndarray:
    A = rng.normal(size=(d, d))
    return scale * (A @ A.T + 0.05 * np.eye(d))


def _wall_map(radius: float = 0.0, thickness: float = 1.0) -> dict:
    return {
        "name": "wall",
        "bounds": [[0.0, 10.0], [0.0, 10.0]],
        "obstacles": [{"type": "box", "min": [3.0, 2.0], "max": [3.0 + thickness, 8.0]}],
        "start": {"x": [1.0, 5.0], "P": [[1e-4, 0.0], [0.0, 1e-4]]},
        "goal": {"min": [8.0, 4.0], "max": [9.0, 6.0], "P_max": [[4e-3, 0.0], [0.0, 4e-3]]},
        "W": [[1e-3, 0.0], [0.0, 1e-3]],
        "confidence": 0.9,
        "robot_radius": radius,
    }


# ------------------------------------------------------------------------ sensing
@pytest.mark.parametrize("d", [1, 2])
def test_the_float_sense_update_matches_the_eigendecomposition(d: int, dynamics_oracle) -> None:
    rng = np.random.default_rng(d)
    reference = dynamics_oracle.sense_update_reference
    for _ in range(300):
        P, T = _spd(rng, d), _spd(rng, d)
        m, x, xi = rng.normal(size=d), rng.normal(size=d), rng.normal(size=d)
        fast, ref = sense_update(m, P, T, x, None), reference(m, P, T, x, None)
        np.testing.assert_allclose(fast.cov, ref.cov, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(fast.mean, ref.mean, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(fast.cov, realisable_posterior(P, T), rtol=1e-9, atol=1e-12)
        assert sense_update(m, P, T, x, xi).cov.shape == (d, d)
    with pytest.raises(ValueError, match="1-D or 2-D"):
        sense_update(np.zeros(3), np.eye(3), 0.5 * np.eye(3), np.zeros(3), None)


def test_realisable_posterior_is_below_prior_and_target_and_costs_the_same_bits() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        P, T = _spd(rng, 2), _spd(rng, 2)
        Q = realisable_posterior(P, T)
        assert np.linalg.eigvalsh(P - Q).min() > -1e-10
        assert np.linalg.eigvalsh(T - Q).min() > -1e-10
        assert float(info_cost(P, Q)) == pytest.approx(float(info_cost(P, T)), abs=1e-7)
    # a looser target: no measurement at all
    P = _spd(rng, 2)
    upd = sense_update(np.zeros(2), P, 2 * P, np.ones(2), None)
    assert not upd.informative and np.array_equal(upd.cov, P)


def test_sense_update_is_the_kalman_update_of_y_equal_x_plus_v() -> None:
    """Oracle: textbook Kalman filter with R = (Q^-1 - P^-1)^-1 and y ~ N(x, R)."""
    rng = np.random.default_rng(5)
    P = np.array([[0.5, 0.1], [0.1, 0.3]])
    T = np.array([[0.05, -0.01], [-0.01, 0.08]])  # tighter than P in every direction
    Q = realisable_posterior(P, T)
    R = np.linalg.inv(np.linalg.inv(Q) - np.linalg.inv(P))
    K = P @ np.linalg.inv(P + R)
    np.testing.assert_allclose(Q, (np.eye(2) - K) @ P, rtol=1e-9)
    m, x = np.array([1.0, 2.0]), np.array([1.3, 1.6])
    # noiseless measurement y = x
    np.testing.assert_allclose(sense_update(m, P, T, x, None).mean, m + K @ (x - m), rtol=1e-9)
    # measurement noise: the spread of the posterior mean is K R K^T
    means = np.array([sense_update(m, P, T, x, rng.normal(size=2)).mean for _ in range(20000)])
    np.testing.assert_allclose(np.cov(means.T), K @ R @ K.T, rtol=0.03, atol=1.5e-3)  # ~4 sigma


def test_waypoint_move_caps_at_one_step_and_lands_exactly() -> None:
    u, arrives = waypoint_move(np.zeros(2), np.array([3.0, 4.0]), 1.0)
    assert not arrives and np.linalg.norm(u) == pytest.approx(1.0)
    u, arrives = waypoint_move(np.zeros(2), np.array([0.3, 0.4]), 1.0)
    assert arrives and np.allclose(u, [0.3, 0.4])


# ------------------------------------------------------------------------ physics
def test_triangulation_covers_a_non_convex_polygon() -> None:
    v = np.array([[0, 0], [4, 0], [4, 4], [2, 1], [0, 4]], dtype=float)
    tris = triangulate(v)

    def tri_area(t: np.ndarray) -> float:
        (ax, ay), (bx, by) = t[1] - t[0], t[2] - t[0]
        return 0.5 * abs(ax * by - ay * bx)

    area = sum(tri_area(t) for t in tris)
    x, y = v[:, 0], v[:, 1]
    shoelace = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    assert area == pytest.approx(shoelace)
    ph = Physics(np.array([[-1.0, 5.0], [-1.0, 5.0]]), [Polygon(v)], 0.0)
    assert not ph.is_free(np.array([0.5, 2.0]))  # inside the polygon
    assert ph.is_free(np.array([2.0, 2.5]))  # in the notch, outside the polygon


@pytest.mark.parametrize(("radius", "contact_x"), [(0.0, 3.0), (0.2, 2.8)])
def test_collision_stops_the_robot_at_contact(radius: float, contact_x: float) -> None:
    env = gym.make("ri_gym/Map-v0", map=_wall_map(radius), noise=False, step_length=0.3)
    _, info = env.reset(seed=0)
    for _ in range(20):
        before = info
        _, reward, terminated, truncated, info = env.step(0)  # heading +x, no sense
        if terminated:
            break
    assert info["collision"] and not info["success"] and not truncated
    assert info["true_position"][0] == pytest.approx(contact_x, abs=1e-9)
    # the crash charges the part of the move executed before the contact
    executed = contact_x - before["true_position"][0]
    assert 0.0 <= executed <= 0.3
    assert info["distance"] == pytest.approx(executed, abs=1e-9)
    assert reward == pytest.approx(-executed - env.unwrapped.collision_penalty)


def test_thin_walls_are_not_tunnelled_through() -> None:
    env = gym.make(
        "ri_gym/Map-v0", map=_wall_map(thickness=0.001), noise=False, step_length=1.5, substeps=1
    )
    env.reset(seed=0)
    _, _, term, _, info = env.step(0)
    assert not term
    _, _, term, _, info = env.step(0)  # 2.5 -> 4: crosses the 1 mm wall within one sub-step
    assert term and info["collision"] and info["true_position"][0] == pytest.approx(3.0)


def test_the_1d_robot_hits_the_wall_of_its_line() -> None:
    env = gym.make("ri_gym/Corridor1D-v0", noise=False)
    env.reset(seed=0)
    for _ in range(10):
        _, _, term, _, info = env.step(env.unwrapped.discrete_action(1, 0))  # -x
        if term:
            break
    assert info["collision"] and info["true_position"] == pytest.approx([0.0])


def test_box_obstacles_block_in_1d() -> None:
    ph = Physics(np.array([[0.0, 10.0]]), [Box([4.0], [5.0])], 0.0)
    ph.set_position(np.array([3.5]))
    assert ph.move_steps([(0.25, 0.0)] * 4)  # 1 m in 4 sub-steps, on the line y = 0
    assert ph.position == pytest.approx([4.0])


# -------------------------------------------------------------------------- belief
def test_a_move_propagates_the_belief_and_costs_no_bits() -> None:
    env = gym.make("ri_gym/DiagonalWall-v0", noise=False)
    _, info0 = env.reset(seed=0)
    u = env.unwrapped
    _, _, _, _, info = env.step(u.discrete_action(0, 0))
    L = u.step_length
    np.testing.assert_allclose(info["belief_mean"], info0["belief_mean"] + [L, 0.0])
    np.testing.assert_allclose(info["belief_cov"], info0["belief_cov"] + L * u.W)
    assert info["bits"] == 0.0 and info["distance"] == pytest.approx(L)
    np.testing.assert_array_equal(info["true_position"], info["belief_mean"])  # noise off


def test_the_tightest_level_reaches_p_max_from_any_prior() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0")
    u = env.unwrapped
    rng = np.random.default_rng(3)
    tight = 1 + int(np.argmin(u.config.sense_levels))
    for _ in range(100):
        P = _spd(rng, 2, scale=float(rng.uniform(1e-4, 10.0)))
        Q = realisable_posterior(P, u.level_target(tight, P))
        assert np.linalg.eigvalsh(u.P_max - Q).min() >= 0


def test_the_belief_is_consistent_with_the_true_position() -> None:
    """NEES: (x - m)^T P^-1 (x - m) is chi^2 with d dofs if the filter is consistent."""
    from ri_gym.baselines.heuristics import SenseEveryK

    env = gym.make("ri_gym/MultiObstacle-v0")
    policy = SenseEveryK(3, level=2)
    nees = []
    for seed in range(25):
        obs, info = env.reset(seed=seed)
        policy.reset(AgentView(env))
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(policy(obs, info))
            done = term or trunc
            if not info["collision"]:
                e = info["true_position"] - info["belief_mean"]
                nees.append(float(e @ np.linalg.solve(info["belief_cov"], e)))
    nees_arr = np.array(nees)
    assert len(nees_arr) > 300
    assert nees_arr.mean() == pytest.approx(2.0, rel=0.15)
    assert np.mean(nees_arr <= env.unwrapped.chi2) == pytest.approx(0.9, abs=0.04)


# ------------------------------------------------------------------------- actions
def test_waypoint_actions_take_a_partial_last_step_and_sense_on_arrival() -> None:
    env = gym.make("ri_gym/DiagonalWall-v0", action_type="waypoint", noise=False)
    _, info = env.reset(seed=0)
    u = env.unwrapped
    L = u.step_length
    target = info["belief_mean"] + np.array([1.3 * L, 0.0])
    P_target = 0.5 * info["belief_cov"]
    act = u.waypoint_action(target, P_target)
    _, _, _, _, i1 = env.step(act)
    assert i1["distance"] == pytest.approx(L) and not i1["sensed"]
    _, _, _, _, i2 = env.step(act)
    assert i2["distance"] == pytest.approx(0.3 * L) and i2["sensed"]
    np.testing.assert_array_equal(i2["belief_mean"], target)
    prior = info["belief_cov"] + 1.3 * L * u.W
    assert i2["bits"] == pytest.approx(float(info_cost(prior, P_target)), rel=1e-12)
    np.testing.assert_allclose(i2["belief_cov"], P_target, rtol=1e-12)


def test_continuous_actions_move_at_most_one_step_and_sense_by_amount() -> None:
    env = gym.make("ri_gym/DiagonalWall-v0", action_type="continuous", noise=False)
    env.reset(seed=0)
    u = env.unwrapped
    _, _, _, _, info = env.step(np.array([1.0, 1.0, -0.5], dtype=np.float32))
    assert info["distance"] == pytest.approx(u.step_length) and info["bits"] == 0.0
    _, _, _, _, info = env.step(np.array([0.0, 0.5, 1.0], dtype=np.float32))
    assert info["distance"] == pytest.approx(0.5 * u.step_length) and info["bits"] > 0
    Q_bound = min(u.config.sense_levels) * u.P_max
    assert np.linalg.eigvalsh(Q_bound - info["belief_cov"]).min() >= -1e-15


def test_bad_actions_raise_value_errors() -> None:
    env = gym.make("ri_gym/DiagonalWall-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="outside"):
        env.step(10_000)
    cont = gym.make("ri_gym/DiagonalWall-v0", action_type="continuous").unwrapped
    cont.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        cont.step(np.zeros(7))


# ------------------------------------------------------------------- reward bound
def test_penalty_exceeds_any_path_and_bounds_every_step_cost() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0")
    u = env.unwrapped
    horizon = env.spec.max_episode_steps
    assert u.collision_penalty > horizon * u.max_step_cost
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(3000):
        _, r, term, trunc, info = env.step(int(rng.integers(env.action_space.n)))
        assert info["cost"] <= u.max_step_cost + 1e-12
        if term or trunc:
            env.reset()


def test_timeout_is_penalised_once_and_truncation_left_to_time_limit() -> None:
    env = gym.make("ri_gym/DiagonalWall-v0", horizon=5, max_episode_steps=5)
    env.reset(seed=0)
    stay = env.unwrapped.discrete_action(env.unwrapped.n_headings - 1, 0)
    penalties = []
    for _ in range(5):
        _, r, term, trunc, info = env.step(stay)
        penalties.append(info["penalty"])
        assert not term
    assert trunc and info["timeout"]
    assert penalties == [0.0] * 4 + [env.unwrapped.timeout_penalty]
    assert env.unwrapped.step(stay)[3] is False  # the env itself never truncates


# ------------------------------------------------------------------- observation
def test_observation_features_have_their_documented_meaning() -> None:
    env = gym.make("ri_gym/Map-v0", map=_wall_map(), obs_clearance="exact")
    env.reset(seed=0)
    u = env.unwrapped
    names = u.observation_names()
    obs = dict(zip(names, u.observe(np.array([1.0, 5.0]), u.P_max), strict=True))
    assert obs["mean_x"] == pytest.approx(-0.8) and obs["mean_y"] == pytest.approx(0.0)
    for key in ("log_cov_xx", "log_cov_yy", "log_cov_xy"):  # P = P_max
        assert obs[key] == pytest.approx(0.0, abs=1e-6)
    # ray 0 points along +x: 2 m to the wall at x = 3, over the 14.14 m diagonal
    assert obs["ray_m_0"] == pytest.approx(2.0 / np.hypot(10, 10), rel=1e-6)
    r_chi = np.sqrt(u.chi2 * u.P_max[0, 0])
    assert obs["ray_chi_4"] == pytest.approx(min(1.0 / r_chi, 4.0) / 4.0, rel=1e-5)
    exact = float(u.map.checker.mahalanobis_clearance([2.9, 5.0], u.P_max))
    near = dict(zip(names, u.observe(np.array([2.9, 5.0]), u.P_max), strict=True))
    assert near["clearance"] == pytest.approx(min(exact, 4.0) / 4.0, rel=1e-5)
    # the cost-to-go decreases towards the goal
    far, close = u.observe(np.array([1.0, 9.0]), u.P_max), u.observe(np.array([7.5, 5.0]), u.P_max)
    k = names.index("cost_to_go")
    assert close[k] < far[k]
    rays = gym.make("ri_gym/Map-v0", map=_wall_map()).unwrapped
    rays.reset(seed=0)
    ray_obs = dict(zip(names, rays.observe(np.array([2.9, 5.0]), u.P_max), strict=True))
    assert ray_obs["clearance"] >= near["clearance"] - 1e-6  # rays: an upper bound


def _scaled_wall_map(scale: float, W: float, x0: float) -> dict:
    """:func:`_wall_map` with a 0.2 m robot, every length times ``scale``, noise ``W``."""
    m = _wall_map(radius=0.2 * scale)
    m["bounds"] = [[0.0, 10.0 * scale], [0.0, 10.0 * scale]]
    m["obstacles"][0].update(min=[3.0 * scale, 2.0 * scale], max=[4.0 * scale, 8.0 * scale])
    m["start"]["x"] = [x0 * scale, 5.0 * scale]
    m["goal"].update(min=[8.0 * scale, 4.0 * scale], max=[9.0 * scale, 6.0 * scale])
    m["W"] = [[W, 0.0], [0.0, W]]
    return m


@pytest.mark.parametrize("x0", [2.3, 2.55, 2.7])
def test_ray_steps_tell_whether_the_next_move_is_free_whatever_the_size_and_noise(
    x0: float,
) -> None:
    def first(scale: float, W: float) -> tuple[dict, bool]:
        env = gym.make("ri_gym/Map-v0", map=_scaled_wall_map(scale, W, x0), obs_ray_steps=True,
                       noise=False)
        obs, _ = env.reset(seed=0)
        u = env.unwrapped
        named = dict(zip(u.observation_names(), obs, strict=True))
        _, _, _, _, info = env.step(u.discrete_action(0, 0))  # one move along ray 0 (+x)
        return named, bool(info["collision"])

    base, crashed = first(1.0, 1e-3)
    # ray 0 runs along +x: the 0.2 m disc travels 3 - 0.2 - x0 m before it touches the wall
    step = min(np.hypot(10, 10) / 40, 0.5)
    assert base["ray_step_0"] == pytest.approx(min((2.8 - x0) / step / 2.0, 1.0), rel=1e-5)
    assert crashed == (base["ray_step_0"] < 0.5)  # 0.5: one full move is free
    for scale, W in ((3.0, 1e-3), (1.0, 1e-5)):  # a larger map; far less noise
        other, crashed_too = first(scale, W)
        for k in range(8):
            assert other[f"ray_step_{k}"] == pytest.approx(base[f"ray_step_{k}"], abs=1e-6)
        assert crashed_too == crashed


def test_ray_steps_need_rays_and_leave_the_default_layout_alone() -> None:
    names = gym.make("ri_gym/Map-v0", map=_wall_map()).unwrapped.observation_names()
    assert not any(n.startswith("ray_step") for n in names) and len(names) == 29
    with_steps = gym.make("ri_gym/Map-v0", map=_wall_map(), obs_ray_steps=True, obs_rays=16)
    steps = [n for n in with_steps.unwrapped.observation_names() if n.startswith("ray_step")]
    assert steps == [f"ray_step_{k}" for k in range(16)]
    assert with_steps.observation_space.shape == (29 - 2 * 8 + 3 * 16,)
    with pytest.raises(ValueError, match="obs_ray_steps=True needs obs_rays >= 1"):
        gym.make("ri_gym/Map-v0", map=_wall_map(), obs_ray_steps=True, obs_rays=0,
                 obs_clearance="exact")
