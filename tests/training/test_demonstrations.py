"""Demonstrations, DAgger's data and behaviour cloning."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import DQN, PPO

import ri_gym  # noqa: F401
from ri_gym.baselines.heuristics import ClearanceTriggered
from ri_gym.evaluation import AgentView, agent_info
from ri_gym.training.demonstrations import (
    BehaviourCloning,
    behaviour_cloning,
    collect_dagger,
    collect_demonstrations,
    make_expert,
)
from ri_gym.training.train import train

FAST = {"eval_freq": 0, "eval_episodes": 2, "progress": False, "tensorboard": False}


@pytest.mark.slow
def test_dagger_labels_every_visited_state_with_the_experts_action() -> None:
    env = gym.make("ri_gym/MultiObstacle-v0", n_headings=16)
    model = PPO("MlpPolicy", env, seed=0, device="cpu")
    data = collect_dagger(model, env, episodes=3, gamma=0.99, beta=0.0, expert="clearance")
    assert len(data) > 0 and data.value_mask is not None
    # the heuristic is a function of the belief: relabel each state independently
    oracle = ClearanceTriggered()
    oracle.reset(AgentView(env))
    policy_actions, _ = model.predict(data.obs, deterministic=True)
    assert np.array_equal(data.value_mask, np.asarray(policy_actions) == data.actions)
    # beta = 1 executes the expert: its labels are the actions taken
    expert_run = collect_dagger(model, env, episodes=2, gamma=0.99, beta=1.0, expert="clearance")
    assert expert_run.value_mask.all() and expert_run.successes == 2
    obs, info = env.reset(seed=6_000_000)
    assert int(oracle(obs, agent_info(info))) == int(expert_run.actions[0])


def test_dagger_rounds_add_labelled_states_and_are_reported(tmp_path) -> None:
    hp = tmp_path / "ppo.yml"
    hp.write_text(
        "ri_gym/MultiObstacle-v0:\n  n_envs: 1\n  n_timesteps: 64\n  policy: MlpPolicy\n"
        "  n_steps: 64\n  batch_size: 64\n  env_kwargs: {n_headings: 16}\n"
        "  callback:\n    - ri_gym.training.demonstrations.BehaviourCloning:\n"
        "        {episodes: 3, epochs: 5, expert: clearance, dagger_rounds: 2,"
        " dagger_episodes: 2}\n"
    )
    run = train("ri_gym/MultiObstacle-v0", "ppo", hyperparams=str(hp), out=str(tmp_path / "r"),
                **FAST)
    bc = json.loads((run / "summary.json").read_text())["behaviour_cloning"]
    assert {"dagger_1_success", "dagger_2_success"} <= set(bc)
    assert bc["labelled_states"] > bc["demo_transitions"] > 0


def test_the_q_regression_skips_states_where_the_expert_did_not_act() -> None:
    env = gym.make("ri_gym/Corridor1D-v0")
    demos = collect_demonstrations(env, 2, 0.99, expert="never")
    model = DQN("MlpPolicy", env, seed=0, device="cpu", learning_starts=0)
    demos.value_mask = np.zeros(len(demos), bool)
    assert behaviour_cloning(model, demos, epochs=1)["value_loss"] == 0.0
    demos.value_mask = None
    assert behaviour_cloning(model, demos, epochs=1)["value_loss"] > 0.0


def test_unknown_experts_and_bad_dagger_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="unknown expert 'oracle'"):
        make_expert("oracle")
    with pytest.raises(ValueError, match="unknown expert"):
        BehaviourCloning(expert="oracle")
    with pytest.raises(ValueError, match="dagger_rounds"):
        BehaviourCloning(dagger_rounds=-1)
    with pytest.raises(ValueError, match="beta"):
        BehaviourCloning(beta=1.5)


def _greedy_probability(model: PPO, obs: np.ndarray) -> np.ndarray:
    import torch as th

    with th.no_grad():
        probs = model.policy.get_distribution(th.as_tensor(obs)).distribution.probs
    return probs.max(dim=1).values.numpy()


def test_label_smoothing_keeps_the_experts_action_and_leaves_room_to_explore() -> None:
    env = gym.make("ri_gym/Corridor1D-v0")
    demos = collect_demonstrations(env, 3, 0.99, expert="clearance")
    k = env.action_space.n
    eps = 0.2
    clones = {}
    for smoothing in (0.0, eps):
        model = PPO("MlpPolicy", env, seed=0, device="cpu")
        stats = behaviour_cloning(model, demos, epochs=500, learning_rate=3e-3,
                                  label_smoothing=smoothing)
        assert stats["accuracy"] >= 0.9  # both clones take the expert's action
        clones[smoothing] = model
    greedy = [np.asarray(m.predict(demos.obs, deterministic=True)[0]) for m in clones.values()]
    fitted = (greedy[0] == demos.actions) & (greedy[1] == demos.actions)
    assert fitted.mean() >= 0.9
    # the plain clone is (almost) deterministic where it fits; the smoothed one sits at
    # the smoothed cross-entropy's optimum, pi(a_E) = 1 - eps + eps / K
    assert np.median(_greedy_probability(clones[0.0], demos.obs[fitted])) > 0.99
    p = _greedy_probability(clones[eps], demos.obs[fitted])
    assert abs(np.median(p) - (1.0 - eps + eps / k)) < 0.03, np.median(p)
    assert p.max() < 0.9


def test_label_smoothing_is_refused_where_there_is_no_discrete_actor() -> None:
    env = gym.make("ri_gym/Corridor1D-v0")
    demos = collect_demonstrations(env, 1, 0.99, expert="never")
    with pytest.raises(ValueError, match="discrete actor"):
        behaviour_cloning(DQN("MlpPolicy", env, device="cpu"), demos, epochs=1,
                          label_smoothing=0.1)
    with pytest.raises(ValueError, match=r"label_smoothing must be in \[0, 1\)"):
        BehaviourCloning(label_smoothing=1.0)


class _SometimesUnplannable:
    """The clearance heuristic, except that every ``period``-th map has no plan (as a
    random map the planner's budget cannot solve)."""

    def __init__(self, period: int = 2) -> None:
        from ri_gym.baselines.heuristics import ClearanceTriggered

        self._inner = ClearanceTriggered()
        self.period = period
        self.resets = 0

    def reset(self, view: AgentView) -> None:
        from ri_gym.baselines.rrt import NoPlanFound

        self.resets += 1
        if self.resets % self.period == 0:
            raise NoPlanFound("no plan reached the goal region of map 'm'")
        self._inner.reset(view)

    def __call__(self, obs, info):
        return self._inner(obs, info)


def test_episodes_the_expert_cannot_plan_are_skipped_and_counted(monkeypatch) -> None:
    import ri_gym.training.demonstrations as demonstrations

    env = gym.make("ri_gym/Corridor1D-v0")
    monkeypatch.setattr(demonstrations, "make_expert", lambda name, nodes=2000:
                        _SometimesUnplannable())
    demos = demonstrations.collect_demonstrations(env, 4, 0.99, expert="clearance")
    assert demos.episodes == 4 and demos.unplanned == 2 and demos.successes == 2
    # only the planned episodes' steps are kept: two successful clearance episodes
    reference = collect_demonstrations(env, 1, 0.99, expert="clearance")
    assert len(demos) > len(reference) > 0
    model = PPO("MlpPolicy", env, seed=0, device="cpu")
    dagger = demonstrations.collect_dagger(model, env, 4, 0.99, beta=1.0, expert="clearance")
    assert dagger.unplanned == 2 and dagger.successes == 2
    assert len(dagger.value_mask) == len(dagger) > 0
    assert (demos + dagger).unplanned == 4


def test_a_run_whose_expert_plans_nothing_says_so(monkeypatch) -> None:
    import ri_gym.training.demonstrations as demonstrations

    monkeypatch.setattr(demonstrations, "make_expert", lambda name, nodes=2000:
                        _SometimesUnplannable(period=1))
    env = gym.make("ri_gym/Corridor1D-v0")
    with pytest.raises(ValueError, match=r"none of 2 demonstration episodes \(2 without a plan\)"):
        demonstrations.collect_demonstrations(env, 2, 0.99, expert="clearance")


def test_a_heuristic_is_cloned_behind_the_shield_the_learner_trains_behind() -> None:
    from stable_baselines3.common.monitor import Monitor

    from ri_gym.evaluation.shield import ShieldedEnv
    from ri_gym.training.demonstrations import _rebuild_env
    from ri_gym.training.shaping import TrainingPenalty

    def make() -> gym.Env:
        return Monitor(gym.make("ri_gym/DiagonalWall-v0", n_headings=16, goal_confidence=0.9))

    shielded = TrainingPenalty(ShieldedEnv(make()), collision=20.0)
    fresh = _rebuild_env(shielded)
    assert isinstance(fresh, TrainingPenalty) and isinstance(fresh.env, ShieldedEnv)
    behind = collect_demonstrations(shielded, episodes=4, gamma=0.99, expert="never")
    plain = collect_demonstrations(TrainingPenalty(make(), collision=20.0), episodes=4,
                                   gamma=0.99, expert="never")
    # the route follower cuts the wall's corner; behind the shield it senses there instead
    assert behind.successes == 4 > plain.successes
    # the labels are the heuristic's own actions (it never senses before the goal), not
    # the shield's senses in place that were executed
    oracle = make_expert("never")
    obs, info = shielded.reset(seed=5_000_000)
    oracle.reset(AgentView(shielded))
    assert int(oracle(obs, agent_info(info))) == int(behind.actions[0])
    moves = [shielded.unwrapped.command(int(a))[0] for a in behind.actions]
    assert all(np.linalg.norm(u) > 0 for u in moves)  # no sense in place among them
