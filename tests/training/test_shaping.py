"""Potential-based shaping: the gamma = 1 telescoping identity, exactly, for both potentials."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.evaluation import AgentView
from ri_gym.information import info_cost, ri_cost
from ri_gym.training.shaping import PotentialShaping


@pytest.mark.parametrize("potential", ["geodesic", "rrt"])
@pytest.mark.parametrize("env_id", ["ri_gym/Corridor1D-v0", "ri_gym/MultiObstacle-v0"])
def test_with_gamma_one_the_shaped_return_is_the_return_plus_the_potential_difference(
    env_id, potential
) -> None:
    env = PotentialShaping(gym.make(env_id), potential=potential, gamma=1.0, scale=2.5,
                           nodes=300)
    rng = np.random.default_rng(0)
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        phi0 = env.phi(info)
        shaped = unshaped = 0.0
        terminated = truncated = False
        while not (terminated or truncated):
            obs, r, terminated, truncated, info = env.step(int(rng.integers(env.action_space.n)))
            shaped += r
            unshaped += info["unshaped_reward"]
        phi_T = 0.0 if terminated else env.phi(info)
        assert math.isclose(shaped, unshaped + phi_T - phi0, rel_tol=1e-12, abs_tol=1e-9)


def test_a_discount_below_one_gives_gamma_phi_next_minus_phi() -> None:
    env = PotentialShaping(gym.make("ri_gym/Corridor1D-v0"), gamma=0.9)
    _, info = env.reset(seed=1)
    before = env.phi(info)
    _, _, terminated, _, info = env.step(0)
    assert not terminated
    assert math.isclose(info["shaping"], 0.9 * env.phi(info) - before, rel_tol=1e-12)


def test_the_geodesic_potential_is_minus_cost_to_go_and_bits_to_the_goal() -> None:
    env = PotentialShaping(gym.make("ri_gym/MultiObstacle-v0"), gamma=0.99)
    _, info = env.reset(seed=0)
    u = env.unwrapped
    field = u.geodesic_field()
    expected = -(field.value(info["belief_mean"])
                 + u.alpha * float(info_cost(info["belief_cov"], u.map.goal.P_max)))
    assert math.isclose(env.phi(info), expected, rel_tol=1e-12)


def test_the_plan_route_potential_is_minus_the_plans_cost_at_its_start() -> None:
    """At the start belief the nearest plan point is the start: Phi = -(plan cost)."""
    env = PotentialShaping(gym.make("ri_gym/MultiObstacle-v0", noise=False), potential="rrt",
                           gamma=0.99, nodes=500, route="plan")
    _, info = env.reset(seed=0)
    plan = env._potential._expert.plan_for(env.unwrapped.map, env.unwrapped.alpha)
    assert math.isclose(env.phi(info), -plan.cost, rel_tol=1e-9)


def test_the_rrt_potential_is_the_geodesic_distance_plus_the_plans_bits() -> None:
    """At the start: Phi = -(g(x0) + alpha * the plan's bits). A tighter belief needs a
    smaller sense where the plan senses next, but the sense that made it tighter costs more
    than it saves (the drift until then is paid either way); a looser one needs more."""
    env = PotentialShaping(gym.make("ri_gym/MultiObstacle-v0", noise=False), potential="rrt",
                           gamma=1.0, nodes=500)
    _, info = env.reset(seed=0)
    u = env.unwrapped
    plan = env._potential._expert.plan_for(u.map, u.alpha)
    g0 = u.geodesic_field().value(info["belief_mean"])
    expected = -(g0 + (plan.cost - plan.distance))  # alpha * bits = cost - distance
    assert math.isclose(env.phi(info), expected, rel_tol=1e-9)
    P = np.asarray(info["belief_cov"])
    tighter = dict(info, belief_cov=0.5 * P)
    looser = dict(info, belief_cov=4.0 * P)
    gain = env.phi(tighter) - env.phi(info)
    assert 0.0 < gain < u.alpha * float(info_cost(P, 0.5 * P))
    assert env.phi(looser) < env.phi(info)
    with pytest.raises(ValueError, match="route must be one of"):
        PotentialShaping(gym.make("ri_gym/MultiObstacle-v0"), potential="rrt", route="euclid")


def test_along_the_plan_the_rrt_potential_owes_the_bits_the_plan_still_senses() -> None:
    """At every vertex of MultiObstacle's plan, before and after its sense: Phi = -(g +
    alpha * the bits of the plan's senses still ahead), those bits from the planner's own
    edge costs (ri_cost - length); so Phi is continuous across each vertex and a sense
    where the plan senses raises it by exactly its price."""
    env = PotentialShaping(gym.make("ri_gym/MultiObstacle-v0", noise=False), potential="rrt",
                           gamma=1.0, nodes=500)
    _, info = env.reset(seed=0)
    u = env.unwrapped
    plan = env._potential._expert.plan_for(u.map, u.alpha)
    W, alpha = np.asarray(u.W), u.alpha
    edges = plan.edges()
    assert len(edges) >= 3  # the route through the gap senses at several vertices
    priced = [float(ri_cost(a.mean, b.mean, a.cov, b.cov, W, alpha))
              - float(np.linalg.norm(np.asarray(b.mean) - np.asarray(a.mean)))
              for a, b in edges]  # alpha * bits of each edge's sense
    field = u.geodesic_field()
    for j, (a, b) in enumerate(edges):
        length = float(np.linalg.norm(np.asarray(b.mean) - np.asarray(a.mean)))
        before = np.asarray(a.cov) + length * W  # arriving at vertex j + 1, before its sense
        g = field.value(np.asarray(b.mean))
        phi_before = env.phi(dict(info, belief_mean=np.asarray(b.mean), belief_cov=before))
        phi_after = env.phi(dict(info, belief_mean=np.asarray(b.mean),
                                 belief_cov=np.asarray(b.cov)))
        assert math.isclose(phi_before, -(g + sum(priced[j:])), rel_tol=1e-9, abs_tol=1e-9)
        assert math.isclose(phi_after, -(g + sum(priced[j + 1:])), rel_tol=1e-9, abs_tol=1e-9)


def test_the_rrt_potential_in_one_dimension_is_the_drift_to_the_plans_sense() -> None:
    """Corridor1D's plan is one edge with one sense at its end: Phi(x, P) = -(g(x) + alpha *
    1/2 log2((P + (x_end - x) W) / P_end)), the bits of that sense from the belief (none
    when the drifted belief is under it), checked against the 1-D formula by hand."""
    env = PotentialShaping(gym.make("ri_gym/Corridor1D-v0", noise=False), potential="rrt",
                           gamma=1.0, nodes=300)
    _, info = env.reset(seed=0)
    u = env.unwrapped
    plan = env._potential._expert.plan_for(u.map, u.alpha)
    assert len(plan.waypoints) == 2
    x_end = float(np.asarray(plan.waypoints[-1].mean)[0])
    P_end = float(np.asarray(plan.waypoints[-1].cov)[0, 0])
    W = float(np.asarray(u.W)[0, 0])
    field = u.geodesic_field()
    for x, P in ((1.0, 0.1), (3.0, 0.1), (3.0, 2.0), (5.5, 0.05), (5.9, 3.0)):
        drifted = P + (x_end - x) * W
        bits = max(0.0, 0.5 * math.log2(drifted / P_end))
        expected = -(field.value(np.array([x])) + u.alpha * bits)
        belief = dict(info, belief_mean=np.array([x]), belief_cov=np.array([[P]]))
        assert math.isclose(env.phi(belief), expected, rel_tol=1e-9, abs_tol=1e-12)


@pytest.mark.parametrize("potential", ["geodesic", "rrt"])
def test_a_bit_price_weighs_the_potentials_bits_in_place_of_alpha(potential) -> None:
    """The bits term scales with the price and the distance term does not; the rrt plan
    is still planned at the env's alpha; the price is in the config only when set."""
    def make(**kw):
        env = PotentialShaping(gym.make("ri_gym/MultiObstacle-v0", noise=False),
                               potential=potential, gamma=1.0, nodes=500, **kw)
        _, info = env.reset(seed=0)
        return env, info

    (plain, info), (priced, _), (free, _) = make(), make(bit_price=1.0), make(bit_price=0.0)
    alpha = plain.unwrapped.alpha
    P = np.asarray(info["belief_cov"])  # 1e-4 I: under the goal's P_max, 1e-2 I
    looser, loosest = (dict(info, belief_cov=k * P) for k in (200.0, 400.0))
    for b in (looser, loosest):
        bits_at_alpha = (free.phi(b) - plain.phi(b)) / alpha
        bits_at_one = free.phi(b) - priced.phi(b)
        assert bits_at_alpha > 0
        assert math.isclose(bits_at_one, bits_at_alpha, rel_tol=1e-9)
    assert free.phi(loosest) == pytest.approx(free.phi(info), rel=1e-12)  # distance alone
    if potential == "rrt":
        m = plain.unwrapped.map
        assert priced._potential._expert.plan_for(m, alpha).cost == \
            plain._potential._expert.plan_for(m, alpha).cost
    assert "bit_price" not in plain.config and priced.config["bit_price"] == 1.0
    with pytest.raises(ValueError, match="bit_price"):
        PotentialShaping(gym.make("ri_gym/Corridor1D-v0"), bit_price=-1.0)


def test_bad_shaping_arguments_are_refused() -> None:
    base = gym.make("ri_gym/Corridor1D-v0")
    with pytest.raises(ValueError, match="unknown potential"):
        PotentialShaping(base, potential="euclid")
    with pytest.raises(ValueError, match="gamma"):
        PotentialShaping(base, gamma=1.5)
    with pytest.raises(ValueError, match="scale"):
        PotentialShaping(base, scale=0.0)


def test_keeping_the_potential_at_termination_does_not_pay_a_crash() -> None:
    # MultiObstacle's start is 1 m from the west wall: heading west crashes within 3 steps
    kept = PotentialShaping(gym.make("ri_gym/MultiObstacle-v0", noise=False), gamma=1.0,
                            scale=2.0, zero_at_termination=False)
    zero = PotentialShaping(gym.make("ri_gym/MultiObstacle-v0", noise=False), gamma=1.0,
                            scale=2.0)
    results = {}
    for name, env in (("kept", kept), ("zero", zero)):
        _, info = env.reset(seed=0)
        west = env.unwrapped.discrete_action(4, 0)  # moves()[4] = (-0.354, 0)
        phi0, total, terminated, truncated = env.phi(info), 0.0, False, False
        while not (terminated or truncated):
            _, r, terminated, truncated, info = env.step(west)
            total += info["shaping"]
        assert info["collision"]
        results[name] = (total, phi0, env.phi(info))
    total, phi0, phi_T = results["kept"]
    assert math.isclose(total, phi_T - phi0, abs_tol=1e-9)  # progress only: a few metres
    # with Phi = 0 at the crash, the shaping pays the whole remaining cost-to-go, twice over
    assert math.isclose(results["zero"][0], -phi0, abs_tol=1e-9) and -phi0 > 10.0
    assert results["zero"][0] > total + 5.0


def test_the_training_penalty_replaces_the_envs_in_the_reward_only() -> None:
    from ri_gym.training.shaping import TrainingPenalty

    env = TrainingPenalty(gym.make("ri_gym/MultiObstacle-v0", noise=False), collision=20.0,
                          timeout=5.0)
    _, _ = env.reset(seed=0)
    west = env.unwrapped.discrete_action(4, 0)
    terminated = truncated = False
    while not (terminated or truncated):
        _, r, terminated, truncated, info = env.step(west)
    assert info["collision"] and info["penalty"] > 100.0  # the env's own, ~520
    assert info["training_penalty"] == 20.0
    assert math.isclose(r, -info["cost"] - 20.0, abs_tol=1e-9)
    capped = TrainingPenalty(gym.make("ri_gym/MultiObstacle-v0", max_episode_steps=3),
                             collision=20.0, timeout=5.0)
    capped.reset(seed=0)
    stay = capped.unwrapped.discrete_action(int(np.argmin(np.linalg.norm(
        np.asarray(capped.unwrapped.moves()), axis=-1))), 0)
    for _ in range(3):
        _, r, terminated, truncated, info = capped.step(stay)
    assert truncated and info["timeout"] and math.isclose(r, -info["cost"] - 5.0, abs_tol=1e-9)
    with pytest.raises(ValueError, match="collision"):
        TrainingPenalty(gym.make("ri_gym/MultiObstacle-v0"), collision=-1.0)
    # a time cost: every step, standing still included, and on top of the penalty
    timed = TrainingPenalty(gym.make("ri_gym/MultiObstacle-v0", max_episode_steps=3),
                            collision=20.0, timeout=5.0, step_cost=0.25)
    timed.reset(seed=0)
    rewards = [timed.step(stay)[1] for _ in range(3)]
    assert rewards[0] == pytest.approx(-0.25) and rewards[1] == pytest.approx(-0.25)
    assert rewards[2] == pytest.approx(-0.25 - 5.0)
    assert timed.config == {"collision": 20.0, "timeout": 5.0, "step_cost": 0.25}
    with pytest.raises(ValueError, match="step_cost"):
        TrainingPenalty(gym.make("ri_gym/MultiObstacle-v0"), step_cost=float("nan"))


def test_a_crash_pays_the_time_cost_of_the_steps_it_skips() -> None:
    from ri_gym.training.shaping import TrainingPenalty

    def crash(rest: bool, horizon: int = 300) -> tuple[int, float, float]:
        env = TrainingPenalty(gym.make("ri_gym/MultiObstacle-v0", noise=False,
                                       max_episode_steps=horizon),
                              collision=20.0, step_cost=0.1, crash_pays_rest=rest)
        env.reset(seed=0)
        west = env.unwrapped.discrete_action(4, 0)
        total, steps, terminated = 0.0, 0, False
        while not terminated:
            _, r, terminated, _, info = env.step(west)
            total, steps = total + r, steps + 1
        assert info["collision"]
        return steps, total, -info["episode_cost"]

    steps, plain, cost = crash(False)
    assert 1 < steps < 100  # west of the start lies the map's border
    _, paying, _ = crash(True)
    assert plain == pytest.approx(cost - 0.1 * steps - 20.0)
    # every step of the 300 is paid for: the same time cost as a timeout's
    assert paying == pytest.approx(cost - 0.1 * 300 - 20.0)
    _, short, _ = crash(True, horizon=150)
    assert short == pytest.approx(cost - 0.1 * 150 - 20.0)
    env = TrainingPenalty(gym.make("ri_gym/MultiObstacle-v0"), step_cost=0.1,
                          crash_pays_rest=True)
    assert env.config["crash_pays_rest"] is True
    from ri_gym.envs import RIEnv

    assert RIEnv(map="multi_obstacle").horizon is None
    with pytest.raises(ValueError, match="time limit"):
        TrainingPenalty(RIEnv(map="multi_obstacle"), crash_pays_rest=True)


def test_the_unsafe_price_charges_the_steps_whose_ellipse_reaches_an_obstacle() -> None:
    from ri_gym.training.shaping import TrainingPenalty

    plain = gym.make("ri_gym/DiagonalWall-v0", noise=False)
    priced = TrainingPenalty(gym.make("ri_gym/DiagonalWall-v0", noise=False), unsafe=2.0)
    plain.reset(seed=0)
    priced.reset(seed=0)
    u = priced.unwrapped
    north = u.discrete_action(2, 0)  # toward the top wall, never sensing: the ellipse grows
    charged = free = 0
    for _ in range(60):
        _, r0, *_ = plain.step(north)
        _, r, terminated, truncated, info = priced.step(north)
        if terminated or truncated:
            break
        c = info["clearance"]
        assert r == pytest.approx(r0 - 2.0 * max(0.0, 1.0 - c), abs=1e-12)
        charged += c < 1.0
        free += c >= 1.0
    assert charged >= 1 and free >= 1
    assert priced.config == {"collision": 20.0, "timeout": 20.0, "unsafe": 2.0}
    with pytest.raises(ValueError, match="unsafe"):
        TrainingPenalty(gym.make("ri_gym/DiagonalWall-v0"), unsafe=-1.0)


def test_the_success_bonus_is_paid_once_on_the_arriving_step() -> None:
    from ri_gym.baselines.heuristics import NeverSense
    from ri_gym.training.shaping import TrainingPenalty

    def run(bonus: float) -> list[tuple[float, bool]]:
        env = TrainingPenalty(gym.make("ri_gym/Corridor1D-v0", noise=False), success=bonus)
        policy = NeverSense()
        obs, info = env.reset(seed=0)
        policy.reset(AgentView(env))
        out = []
        while True:
            obs, r, terminated, truncated, info = env.step(policy(obs, info))
            out.append((r, bool(info["success"])))
            if terminated or truncated:
                return out

    plain, paid = run(0.0), run(7.5)
    assert len(plain) == len(paid) > 1 and paid[-1][1]  # arrives, noise-free
    assert [r for r, _ in paid[:-1]] == pytest.approx([r for r, _ in plain[:-1]])
    assert paid[-1][0] == pytest.approx(plain[-1][0] + 7.5)
    with pytest.raises(ValueError, match="success"):
        TrainingPenalty(gym.make("ri_gym/Corridor1D-v0"), success=-1.0)


def test_the_sensing_price_charges_the_learner_only_for_the_bits_sensed() -> None:
    from ri_gym.training.shaping import TrainingPenalty

    plain = gym.make("ri_gym/MultiObstacle-v0")
    priced = TrainingPenalty(gym.make("ri_gym/MultiObstacle-v0"), sensing=4.0)
    alpha = priced.unwrapped.alpha
    plain.reset(seed=3)
    priced.reset(seed=3)
    u = priced.unwrapped
    sensed = moved = 0
    for k in range(12):  # east, sensing to the tightest level every third step
        a = u.discrete_action(0, u.n_levels - 1 if k % 3 == 0 else 0)
        _, r0, *_, i0 = plain.step(a)
        _, r, terminated, truncated, info = priced.step(a)
        assert info["bits"] == i0["bits"]  # the env's own step is untouched
        if terminated or truncated:
            break
        assert info["cost"] == pytest.approx(info["distance"] + alpha * info["bits"])
        assert r == pytest.approx(r0 - 3.0 * alpha * info["bits"], abs=1e-12)
        sensed += info["bits"] > 0
        moved += info["bits"] == 0 and r == r0
    assert sensed >= 3 and moved >= 6
    assert priced.config == {"collision": 20.0, "timeout": 20.0, "sensing": 4.0}
    with pytest.raises(ValueError, match="sensing"):
        TrainingPenalty(gym.make("ri_gym/MultiObstacle-v0"), sensing=0.5)


def test_the_geodesic_potential_without_bits_ignores_the_covariance() -> None:
    env = PotentialShaping(gym.make("ri_gym/MultiObstacle-v0"), gamma=1.0, bits=False)
    with_bits = PotentialShaping(gym.make("ri_gym/MultiObstacle-v0"), gamma=1.0)
    _, info = env.reset(seed=0)
    with_bits.reset(seed=0)
    loose = dict(info, belief_cov=1000 * np.asarray(info["belief_cov"]))  # 10x P_max
    assert env.phi(info) == env.phi(loose)  # the distance alone
    assert with_bits.phi(loose) < with_bits.phi(info)  # the bits to P_max count
    assert env.config["bits"] is False


def test_the_miss_penalty_charges_a_success_with_the_robot_outside_the_box() -> None:
    from ri_gym.baselines.heuristics import NeverSense
    from ri_gym.training.shaping import TrainingPenalty

    plain = TrainingPenalty(gym.make("ri_gym/Corridor1D-v0"))
    priced = TrainingPenalty(gym.make("ri_gym/Corridor1D-v0"), miss=6.0)
    outcomes = {"missed": 0, "arrived": 0}
    for seed in range(12):
        policy = NeverSense()
        obs, info = plain.reset(seed=seed)
        priced.reset(seed=seed)
        policy.reset(AgentView(plain))
        while True:
            a = policy(obs, info)
            obs, r0, terminated, truncated, info = plain.step(a)
            _, r, *_, i = priced.step(a)
            assert i["true_in_goal"] == info["true_in_goal"]  # the same episode
            missed = bool(info["success"]) and not info["true_in_goal"]
            assert r == pytest.approx(r0 - (6.0 if missed else 0.0), abs=1e-12)
            if terminated or truncated:
                if info["success"]:
                    outcomes["missed" if missed else "arrived"] += 1
                break
    assert outcomes["missed"] >= 1 and outcomes["arrived"] >= 1
    assert priced.config == {"collision": 20.0, "timeout": 20.0, "miss": 6.0}
    with pytest.raises(ValueError, match="miss"):
        TrainingPenalty(gym.make("ri_gym/Corridor1D-v0"), miss=-1.0)


def test_a_seeded_field_is_the_nearest_seed_by_offset_plus_distance() -> None:
    """The oracle: one unseeded field per seed, its goal the seed's own cell; the seeded
    field's value is the smallest offset + distance over the seeds, and its seed_index
    names a seed that attains it."""
    from ri_gym.envs.features import GeodesicField

    bounds = np.array([[0.0, 6.0], [0.0, 4.0]])

    def clearance(p):  # a wall at x in [2.8, 3.2] with a door at y in [2.6, 3.4]
        p = np.asarray(p)
        wall = (np.abs(p[:, 0] - 3.0) < 0.2) & ((p[:, 1] < 2.6) | (p[:, 1] > 3.4))
        return np.where(wall, 0.0, 1.0)

    points = np.array([[0.5, 0.5], [5.0, 1.0], [5.5, 3.5]])
    offsets = np.array([4.0, 0.0, 1.5])
    kw = {"resolution": 24, "clearance_ref": 0.0}
    seeded = GeodesicField(bounds, clearance, bounds[:, 0], bounds[:, 0], seeds=(points, offsets),
                           **kw)
    per_seed = []
    for p in points:
        f = GeodesicField(bounds, clearance, p - 1e-6, p + 1e-6, **kw)
        per_seed.append(np.where(f.reachable, f.values, np.inf))
    per_seed = np.stack(per_seed)
    expected = np.min(offsets[:, None] + per_seed, axis=0)
    ok = seeded.reachable
    assert ok.sum() > 0.8 * ok.size and np.array_equal(ok, np.isfinite(expected))
    np.testing.assert_allclose(seeded.values[ok], expected[ok], rtol=1e-12, atol=1e-9)
    idx = seeded.seed_index[ok]
    attained = offsets[idx] + per_seed[idx, np.flatnonzero(ok)]
    np.testing.assert_allclose(attained, expected[ok], rtol=1e-12, atol=1e-9)
    assert set(idx.tolist()) == {0, 1, 2}  # each seed is some cell's nearest
    with pytest.raises(ValueError, match="offset"):
        GeodesicField(bounds, clearance, bounds[:, 0], bounds[:, 0],
                      seeds=(points, -offsets), **kw)


def test_the_field_route_potential_follows_the_plan_around_its_obstacles() -> None:
    """On MultiObstacle's plan (route through the gap): at each vertex the potential is
    minus the plan's remaining length plus the bits it still senses, within a grid cell;
    it rises along the plan; a metre below its start (the plan heads east-north-east, so the
    shortest free path joins it further on) it is lower, by less than the metre."""
    env = PotentialShaping(gym.make("ri_gym/MultiObstacle-v0", noise=False), potential="rrt",
                           gamma=1.0, nodes=500, route="field")
    _, info = env.reset(seed=0)
    u = env.unwrapped
    plan = env._potential._expert.plan_for(u.map, u.alpha)
    W, alpha = np.asarray(u.W), u.alpha
    edges = plan.edges()
    lengths = [float(np.linalg.norm(np.asarray(b.mean) - np.asarray(a.mean))) for a, b in edges]
    priced = [float(ri_cost(a.mean, b.mean, a.cov, b.cov, W, alpha)) - L
              for (a, b), L in zip(edges, lengths, strict=True)]
    cell = float(np.max(u.geodesic_field().h))
    phis = []
    for j, (a, _) in enumerate(edges):
        phi = env.phi(dict(info, belief_mean=np.asarray(a.mean), belief_cov=np.asarray(a.cov)))
        assert abs(phi + sum(lengths[j:]) + sum(priced[j:])) < 2 * cell
        phis.append(phi)
    assert all(np.diff(phis) > 0)
    start = np.asarray(edges[0][0].mean)
    off = start + np.array([0.0, -1.0])  # a metre from the plan's start, in free space
    phi_off = env.phi(dict(info, belief_mean=off, belief_cov=np.asarray(edges[0][0].cov)))
    assert phis[0] - 1.0 - cell < phi_off < phis[0] - 0.1
