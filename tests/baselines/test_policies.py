"""Heuristics, the RI-RRT* expert and the SB3 adapter, driven through rollout/evaluate."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import ri_gym  # noqa: F401
from ri_gym.baselines.expert import RIRRTExpert
from ri_gym.baselines.heuristics import (
    AlwaysSense,
    ClearanceTriggered,
    NeverSense,
    SenseEveryK,
    heuristic_suite,
)
from ri_gym.evaluation.policy import AgentView, Policy, RandomPolicy, SB3Policy
from ri_gym.evaluation.rollout import evaluate, rollout
from ri_gym.information import edge_terms, ri_cost

BUILT_IN = [
    "ri_gym/Corridor1D-v0",
    "ri_gym/DiagonalWall-v0",
    "ri_gym/MultiObstacle-v0",
    "ri_gym/RandomObstacles-v0",
]


def test_every_policy_satisfies_the_protocol() -> None:
    for policy in [*heuristic_suite().values(), RIRRTExpert(), RandomPolicy()]:
        assert isinstance(policy, Policy)


@pytest.mark.parametrize("env_id", BUILT_IN)
def test_a_scripted_heuristic_succeeds_on_every_built_in_map(env_id: str) -> None:
    summary = evaluate(env_id, ClearanceTriggered(), episodes=10, seed=0)
    # 1-D: W = 0.75 makes the true robot wander far (a drift std of 1.9 m over the 5 m);
    # crashes into the wall behind the start are part of that map.
    floor = 0.7 if "Corridor" in env_id else 0.9
    assert summary.success_rate >= floor
    noiseless = evaluate(
        env_id, ClearanceTriggered(), episodes=3, seed=0, env_kwargs={"noise": False}
    )
    assert noiseless.success_rate == 1.0 and noiseless.collision_rate == 0.0


def test_heuristics_share_the_route_and_differ_only_in_sensing() -> None:
    """Without noise a sense does not move the mean, so every heuristic walks the same path."""
    env = gym.make("ri_gym/MultiObstacle-v0", noise=False)
    results = {name: rollout(env, p, seed=0) for name, p in heuristic_suite().items()}
    distances = {r.distance for r in results.values()}
    assert len(distances) == 1
    assert all(r.success for r in results.values())
    bits = {name: r.bits for name, r in results.items()}
    assert bits["never"] <= bits["clearance"] <= bits["always"]
    assert bits["every_5"] < bits["always"]
    assert results["always"].senses >= results["always"].steps - 1  # not the last: P <= P_max


def test_sense_every_k_senses_on_every_kth_step() -> None:
    env = gym.make("ri_gym/DiagonalWall-v0", noise=False)
    policy = SenseEveryK(4, level=2)
    obs, info = env.reset(seed=0)
    policy.reset(AgentView(env))
    sensed = []
    for _ in range(12):
        obs, _, term, _, info = env.step(policy(obs, info))
        sensed.append(info["sensed"])
        if term:
            break
    assert sensed[:12] == [k % 4 == 3 for k in range(12)]


def test_never_sense_senses_only_at_the_goal() -> None:
    env = gym.make("ri_gym/DiagonalWall-v0", noise=False)
    result = rollout(env, NeverSense(), seed=0)
    assert result.success and result.senses == 1


def test_heuristics_and_expert_reject_the_wrong_action_type() -> None:
    with pytest.raises(ValueError, match="discrete"):
        AlwaysSense().reset(AgentView(gym.make("ri_gym/DiagonalWall-v0", action_type="waypoint")))
    with pytest.raises(ValueError, match="waypoint"):
        RIRRTExpert().reset(AgentView(gym.make("ri_gym/DiagonalWall-v0")))
    with pytest.raises(ValueError, match="margin"):
        ClearanceTriggered(margin=0.0)
    with pytest.raises(ValueError, match="k must"):
        SenseEveryK(0)


def test_a_hand_built_move_and_sense_plan_executes_at_its_planned_cost() -> None:
    """Independent of the planner: two edges around the wall, sensing at each corner."""
    env = gym.make("ri_gym/MultiObstacle-v0", action_type="waypoint", noise=False)
    obs, info = env.reset(seed=0)
    u = env.unwrapped
    W, alpha = u.W, u.alpha
    x0, P0 = info["belief_mean"], info["belief_cov"]
    plan = [
        (x0, P0),
        (np.array([3.0, 3.05]), 2e-3 * np.eye(2)),
        (np.array([7.0, 3.05]), 2e-3 * np.eye(2)),
        # no measurement on the last edge: it ends where it first touches the goal box, and
        # the propagated covariance is within P_max there, so the episode ends on arrival
        (np.array([8.5, 4.5]), 2e-3 * np.eye(2) + np.hypot(1.5, 1.45) * W),
    ]
    planned = sum(
        float(ri_cost(a[0], b[0], a[1], b[1], W, alpha))
        for a, b in zip(plan[:-1], plan[1:], strict=True)
    )
    assert all(
        u.map.checker.edges_safe(a[0], a[1], b[0], b[1], W)
        for a, b in zip(plan[:-1], plan[1:], strict=True)
    )
    realised = 0.0
    for x, P in plan[1:]:
        while True:
            obs, _, term, _, info = env.step(u.waypoint_action(x, P))
            realised += info["cost"]
            if np.array_equal(info["belief_mean"], x) or term:
                break
    assert info["success"] and not info["collision"]
    assert realised <= planned + 1e-9
    assert realised == pytest.approx(planned, rel=1e-12)


@pytest.mark.parametrize(
    ("env_id", "nodes"),
    [
        ("ri_gym/Corridor1D-v0", 300),
        ("ri_gym/MultiObstacle-v0", 800),
        ("ri_gym/DiagonalWall-v0", 6000),
        ("ri_gym/RandomObstacles-v0", 1200),
    ],
)
@pytest.mark.slow
def test_the_expert_executes_its_plan_at_no_more_than_the_planned_cost(env_id, nodes) -> None:
    expert = RIRRTExpert(nodes=nodes)
    env = gym.make(env_id, action_type="waypoint", noise=False)
    result = rollout(env, expert, seed=0)
    assert result.success and not result.collision
    assert result.cost <= expert.plan.cost + 1e-9
    # oracle for the planned totals: the plan's own edges through ri_gym.information
    wps = expert.plan.waypoints
    d, b = zip(
        *(
            edge_terms(a.mean, c.mean, a.cov, c.cov, env.unwrapped.W)
            for a, c in zip(wps[:-1], wps[1:], strict=True)
        ),
        strict=True,
    )
    assert result.distance == pytest.approx(float(np.sum(d)), rel=1e-12)
    assert result.bits <= float(np.sum(b)) + 1e-9


def test_the_expert_plans_once_per_map() -> None:
    expert = RIRRTExpert(nodes=300)
    env = gym.make("ri_gym/Corridor1D-v0", action_type="waypoint")
    rollout(env, expert, seed=0)
    first = expert.plan
    rollout(env, expert, seed=1)
    assert expert.plan is first and len(expert.cache) == 1
    other = gym.make("ri_gym/Corridor1D-v0", action_type="waypoint", alpha=0.5)
    rollout(other, expert, seed=0)
    assert len(expert.cache) == 2


def test_sb3_models_go_through_the_same_rollout() -> None:
    from stable_baselines3 import PPO

    env = gym.make("ri_gym/DiagonalWall-v0")
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=64)
    summary = evaluate("ri_gym/DiagonalWall-v0", SB3Policy(model), episodes=2, seed=0)
    assert summary.episodes == 2 and np.isfinite(summary.mean_return)
    with pytest.raises(ValueError, match="predict"):
        SB3Policy(object())


@pytest.mark.parametrize("action_type", ["discrete", "continuous"])
def test_sb3_draws_are_seeded_by_the_episode_and_stay_in_the_action_space(action_type) -> None:
    from stable_baselines3 import DQN, PPO

    env = gym.make("ri_gym/DiagonalWall-v0", action_type=action_type)
    model = PPO("MlpPolicy", env, seed=0, device="cpu")  # untrained: a wide distribution
    drawn = SB3Policy(model, deterministic=False)

    def actions(policy: SB3Policy, seed: int) -> list:
        obs, info = env.reset(seed=seed)
        policy.reset(AgentView(env, seed=seed))
        out = []
        for _ in range(8):
            a = policy(obs, info)
            assert env.action_space.contains(a)
            out.append(np.asarray(a).tolist())
            obs, _, terminated, truncated, info = env.step(a)
            if terminated or truncated:
                break
        return out

    first, again, other = actions(drawn, 3), actions(drawn, 3), actions(drawn, 4)
    assert first == again and first != other
    assert first != actions(SB3Policy(model), 3)  # the draws are not the mode
    assert rollout(env, drawn, seed=5) == rollout(env, drawn, seed=5)
    if action_type == "discrete":
        with pytest.raises(ValueError, match="distribution"):
            SB3Policy(DQN("MlpPolicy", env, device="cpu", buffer_size=100),
                      deterministic=False)


@pytest.mark.parametrize("deterministic", [True, False])
@pytest.mark.parametrize("algo", ["MaskablePPO", "PPO"])
def test_a_masked_policy_gets_the_envs_masks_and_never_stands_still(deterministic, algo):
    import torch
    from sb3_contrib import MaskablePPO
    from stable_baselines3 import PPO

    env = gym.make("ri_gym/DiagonalWall-v0")
    u = env.unwrapped
    noop = u.discrete_action(u.n_headings - 1, 0)
    model = (MaskablePPO if algo == "MaskablePPO" else PPO)("MlpPolicy", env, seed=0,
                                                            device="cpu")
    with torch.no_grad():  # make the no-op the policy's mode by far
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()
        model.policy.action_net.bias[noop] = 10.0
    obs, info = env.reset(seed=0)
    unmasked, _ = model.predict(obs, deterministic=True)
    assert int(unmasked) == noop
    policy = SB3Policy(model, deterministic=deterministic,
                       masks=None if algo == "MaskablePPO" else True)
    policy.reset(AgentView(env, seed=0))
    for _ in range(10):
        mask = u.action_masks()
        a = policy(obs, info)
        assert mask[a] and a != noop
        if deterministic:  # the likeliest allowed action
            with torch.no_grad():
                tensor, _ = model.policy.obs_to_tensor(obs)
                p = model.policy.get_distribution(tensor).distribution.probs[0].numpy()
            assert p[a] == max(p[mask])
        obs, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            break
    if algo == "MaskablePPO":
        with pytest.raises(ValueError, match="reset"):
            SB3Policy(model)(obs, info)
    else:  # unmasked, the plain model stands still
        policy = SB3Policy(model)
        policy.reset(AgentView(env, seed=0))
        assert policy(obs, info) == noop


@pytest.mark.parametrize("algo", ["PPO", "A2C", "MaskablePPO"])
def test_the_fast_mode_is_predicts_deterministic_action_on_rollout_states(algo) -> None:
    from sb3_contrib import MaskablePPO
    from stable_baselines3 import A2C, PPO

    cls = {"PPO": PPO, "A2C": A2C, "MaskablePPO": MaskablePPO}[algo]
    env = gym.make("ri_gym/RandomObstacles-v0")
    model = cls("MlpPolicy", env, seed=1, device="cpu", policy_kwargs={"net_arch": [64, 64]})
    policy = SB3Policy(model)
    assert policy._probs is not None  # the fast path is the one under test
    rng = np.random.default_rng(0)
    checked = 0
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        policy.reset(AgentView(env, seed=seed))
        for _ in range(30):
            a = policy(obs, info)
            if algo == "MaskablePPO":
                expected, _ = model.predict(obs, deterministic=True,
                                            action_masks=env.unwrapped.action_masks())
            else:
                expected, _ = model.predict(obs, deterministic=True)
            assert a == int(expected)
            checked += 1
            obs, _, terminated, truncated, info = env.step(int(rng.integers(env.action_space.n)))
            if terminated or truncated:
                break
    assert checked >= 30


@pytest.mark.parametrize("activation", ["Tanh", "ReLU", "ELU"])
def test_the_actors_logits_are_the_modules_bit_for_bit(activation) -> None:
    import torch
    from stable_baselines3 import PPO

    env = gym.make("ri_gym/RandomObstacles-v0")
    model = PPO("MlpPolicy", env, seed=2, device="cpu", policy_kwargs={
        "net_arch": [32, 32], "activation_fn": getattr(torch.nn, activation)})
    policy = SB3Policy(model)
    actor = policy._probs
    assert actor is not None
    # the plain MLP runs on torch's functions; any other layer keeps the modules
    assert (actor._layers is not None) == (activation != "ELU")
    rng = np.random.default_rng(3)
    obs, info = env.reset(seed=4)
    policy.reset(AgentView(env, seed=4))
    for _ in range(20):
        np.testing.assert_array_equal(actor.logits(obs), actor._modules(obs))
        expected, _ = model.predict(obs, deterministic=True)
        assert policy(obs, info) == int(expected)
        obs, _, terminated, truncated, info = env.step(int(rng.integers(env.action_space.n)))
        if terminated or truncated:
            break


def test_the_mode_of_a_near_tie_is_the_normalised_probabilities_argmax(monkeypatch) -> None:
    from stable_baselines3 import PPO

    env = gym.make("ri_gym/RandomObstacles-v0")
    actor = SB3Policy(PPO("MlpPolicy", env, seed=0, device="cpu"))._probs
    assert actor is not None
    n = env.action_space.n
    tie = np.full(n, -5.0, dtype=np.float32)
    tie[[0, 1]] = [0.0, 1e-9]  # apart in float32, equal after the normalisation
    monkeypatch.setattr(actor, "logits", lambda obs: tie)
    p = actor.probabilities(None, None)
    assert p[0] == p[1] and np.argmax(tie) == 1
    assert actor.mode(None, None) == 0  # predict's: the first of the equal probabilities
    masks = np.ones(n, dtype=bool)
    masks[0] = False
    assert actor.mode(None, masks) == 1
    apart = tie.copy()
    apart[1] = 0.5
    monkeypatch.setattr(actor, "logits", lambda obs: apart)
    assert actor.mode(None, None) == 1 == int(np.argmax(actor.probabilities(None, None)))
