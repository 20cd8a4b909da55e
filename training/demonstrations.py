"""Demonstrations from the RI-RRT* expert, in the learner's action space, and behaviour cloning.

The expert that a ``Discrete`` or ``Box`` learner can imitate is
:class:`ri_gym.baselines.expert.RIRRTFollower` (the RI-RRT* plan followed with discrete or
continuous actions; ``expert="follower"``) or, for discrete actions, one of the scripted
heuristics of :mod:`ri_gym.baselines.heuristics` by name (``"clearance"``, ``"never"``, ...: they
need no plan, so they label any state of any map cheaply). :func:`collect_demonstrations`
rolls the expert out through the same wrappers the learner trains with (so rewards are
shaped as the learner's are) and keeps observations, actions, rewards and discounted
returns. Behind :class:`~ri_gym.evaluation.shield.ShieldedEnv` the labels are the
expert's own actions and the shield's replacements are what is executed, as for the
learner: a route heuristic cloned there is the heuristic behind the shield.

:func:`collect_dagger` is DAgger's data step: it rolls out a mixture of the learner and
the expert (the expert's action with probability ``beta``) and labels every state the
mixture visits with the expert's action (the follower first re-enters its plan from the
learner's belief, :meth:`~ri_gym.baselines.expert.RIRRTFollower.sync`), so the cloned policy
learns what to do in the states its own mistakes lead to.

:func:`behaviour_cloning` then fits the SB3 model to them, by algorithm:

* PPO, A2C: maximise ``log pi(a_E | s)`` and regress ``V(s)`` on the demonstrations'
  discounted returns (so the critic does not wreck the cloned actor in the first
  updates);
* DQN: regress ``Q(s, a_E)`` on the returns plus a large-margin loss
  ``max_a [Q(s, a) + m 1(a != a_E)] - Q(s, a_E)`` (DQfD), copied to the target network;
* SAC: maximise the actor's ``log pi(a_E | s)`` and regress both critics'
  ``Q(s, a_E)``; DQN and SAC also get the transitions in their replay buffer.

On DAgger states the value (Q) regression keeps only the steps where the executed action
was the expert's for DQN and SAC (their target is ``Q(s, a_E)``); PPO and A2C regress
``V(s)`` on every step's return.

:class:`BehaviourCloning` is an SB3 callback that does all of it before the first update
(cloning, then ``dagger_rounds`` rounds of DAgger), so
a hyperparameter file can ask for it (``callback:`` key, rl-zoo3 format) and rl-zoo3's own
``train.py`` runs it too. It does nothing when training continues (``num_timesteps > 0``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from ri_gym.evaluation import AgentView, agent_info

__all__ = [
    "EXPERTS",
    "BehaviourCloning",
    "Demonstrations",
    "behaviour_cloning",
    "collect_dagger",
    "collect_demonstrations",
    "make_expert",
]

#: Offset of the demonstration episodes' reset seeds (far from evaluation seeds).
DEMO_SEED_OFFSET = 5_000_000
#: Offset of the DAgger episodes' reset seeds (round ``r`` adds ``100_000 * r``).
DAGGER_SEED_OFFSET = 6_000_000
#: Experts a learner can clone: the plan follower and the scripted heuristics.
EXPERTS = ("follower", "never", "always", "every_5", "clearance")


def make_expert(name: str, nodes: int = 2000) -> Any:
    """The expert policy called ``name`` (one of :data:`EXPERTS`).

    Raises:
        ValueError: For an unknown name.
    """
    if name == "follower":
        from ri_gym.baselines.expert import RIRRTFollower

        return RIRRTFollower(nodes=nodes)
    from ri_gym.baselines.heuristics import heuristic_suite

    suite = heuristic_suite()
    if name not in suite:
        raise ValueError(f"unknown expert {name!r}; choose from {', '.join(EXPERTS)}")
    return suite[name]


@dataclass
class Demonstrations:
    """Expert transitions, flattened over episodes.

    Attributes:
        obs: Observations ``(N, ...)``.
        next_obs: Observations after each action ``(N, ...)``.
        actions: Expert actions ``(N,)`` (discrete) or ``(N, k)`` (continuous).
        rewards: Rewards as the learner sees them ``(N,)``.
        dones: Whether the step terminated the episode ``(N,)``.
        returns: Discounted return from each step to its episode's end ``(N,)``.
        episodes: Episodes rolled out; ``successes`` of them reached the goal (only those
            are kept by :func:`collect_demonstrations`).
        unplanned: Episodes skipped because the expert found no plan for their map
            within its budget (counted in ``episodes``; no step of them is kept).
        value_mask: Whether a step's return is a target for the value (Q) regression
            ``(N,)``; ``None``: every step.
    """

    obs: np.ndarray
    next_obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray
    returns: np.ndarray
    episodes: int
    successes: int
    value_mask: np.ndarray | None = None
    unplanned: int = 0

    def __len__(self) -> int:
        return int(self.obs.shape[0])

    @classmethod
    def from_lists(
        cls, keep: dict[str, list[Any]], episodes: int, successes: int, unplanned: int = 0
    ) -> Demonstrations:
        """From per-step lists ``obs, next, act, rew, done, ret`` (and ``mask``, optional)."""
        mask = keep.get("mask")
        return cls(
            obs=np.asarray(keep["obs"], np.float32),
            next_obs=np.asarray(keep["next"], np.float32),
            actions=np.asarray(keep["act"]),
            rewards=np.asarray(keep["rew"], np.float32),
            dones=np.asarray(keep["done"], bool),
            returns=np.asarray(keep["ret"], np.float32),
            episodes=episodes,
            successes=successes,
            value_mask=None if mask is None else np.asarray(mask, bool),
            unplanned=unplanned,
        )

    def mask(self) -> np.ndarray:
        """:attr:`value_mask`, all true when unset."""
        if self.value_mask is None:
            return np.ones(len(self), bool)
        return np.asarray(self.value_mask, bool)

    def __add__(self, other: Demonstrations) -> Demonstrations:
        """Both data sets, concatenated (DAgger's aggregation)."""
        return Demonstrations(
            obs=np.concatenate([self.obs, other.obs]),
            next_obs=np.concatenate([self.next_obs, other.next_obs]),
            actions=np.concatenate([self.actions, other.actions]),
            rewards=np.concatenate([self.rewards, other.rewards]),
            dones=np.concatenate([self.dones, other.dones]),
            returns=np.concatenate([self.returns, other.returns]),
            episodes=self.episodes + other.episodes,
            successes=self.successes + other.successes,
            value_mask=np.concatenate([self.mask(), other.mask()]),
            unplanned=self.unplanned + other.unplanned,
        )


def _discounted(rewards: list[float], gamma: float) -> list[float]:
    ret, out = 0.0, []
    for r in reversed(rewards):
        ret = r + gamma * ret
        out.append(ret)
    return out[::-1]


_STEP_KEYS = ("obs", "next", "act", "rew", "done", "mask")


def _episode(
    env: gym.Env,
    expert: Any,
    seed: int,
    max_steps: int,
    choose: Any = None,
) -> tuple[dict[str, list[Any]] | None, bool]:
    """One episode labelled by ``expert``: per-step lists and whether it reached the goal.

    ``(None, False)`` when the expert finds no plan for the episode's map within its
    budget (a random map the planner's budget cannot solve): there is nothing to label.

    ``act`` holds the expert's action (the label) at every step. The executed action is
    the label, or ``choose(obs, label)`` when given (DAgger's mixture; the expert then
    re-enters its plan from each belief first, if it can); ``mask`` says whether the
    executed action was the label.
    """
    from ri_gym.baselines.rrt import NoPlanFound

    obs, info = env.reset(seed=seed)
    try:
        expert.reset(AgentView(env))
    except NoPlanFound:
        return None, False
    ep: dict[str, list[Any]] = {key: [] for key in _STEP_KEYS}
    terminated = truncated = False
    while not (terminated or truncated) and len(ep["act"]) < max_steps:
        if choose is not None and hasattr(expert, "sync"):
            expert.sync(np.asarray(info["belief_mean"], np.float64))
        label = expert(obs, agent_info(info))
        action = label if choose is None else choose(obs, label)
        next_obs, reward, terminated, truncated, info = env.step(action)
        ep["obs"].append(obs)
        ep["next"].append(next_obs)
        ep["act"].append(label)
        ep["rew"].append(float(reward))
        ep["done"].append(bool(terminated))
        ep["mask"].append(bool(np.all(np.asarray(action) == np.asarray(label))))
        obs = next_obs
    return ep, bool(terminated and info.get("success", False))


def collect_demonstrations(
    env: gym.Env,
    episodes: int,
    gamma: float,
    seed: int = 0,
    nodes: int = 2000,
    max_steps: int = 2000,
    expert: str = "follower",
) -> Demonstrations:
    """Roll out the expert for ``episodes`` episodes; keep the successes.

    An episode whose map the expert cannot plan within ``nodes`` is skipped and counted
    (:attr:`Demonstrations.unplanned`).

    Args:
        env: The learner's env, wrappers included (its spaces are the learner's).
        episodes: Episodes to roll out, ``>= 1``.
        gamma: Discount of the returns.
        seed: Reset seeds are ``DEMO_SEED_OFFSET + 1000 * seed + k``.
        nodes: Planner vertices of the expert.
        max_steps: Steps after which an episode is cut (and dropped) even when the env
            has no time limit.
        expert: One of :data:`EXPERTS`.

    Raises:
        ValueError: If no episode succeeded, the expert is unknown, or the env's actions
            are waypoints.
    """
    if episodes < 1:
        raise ValueError(f"demonstration episodes must be >= 1, got {episodes!r}")
    policy = make_expert(expert, nodes)
    keep: dict[str, list[Any]] = {k: [] for k in ("obs", "next", "act", "rew", "done", "ret")}
    successes = unplanned = 0
    for k in range(episodes):
        ep, success = _episode(env, policy, DEMO_SEED_OFFSET + 1000 * seed + k, max_steps)
        unplanned += int(ep is None)
        if ep is None or not success:
            continue
        successes += 1
        keep["ret"].extend(_discounted(ep["rew"], gamma))
        for key in ("obs", "next", "act", "rew", "done"):  # the expert acted: no mask
            keep[key].extend(ep[key])
    if successes == 0:
        unplanned_note = f" ({unplanned} without a plan)" if unplanned else ""
        raise ValueError(
            f"the expert reached the goal in none of {episodes} demonstration episodes"
            + unplanned_note
        )
    return Demonstrations.from_lists(keep, episodes, successes, unplanned)


def collect_dagger(
    model: Any,
    env: gym.Env,
    episodes: int,
    gamma: float,
    beta: float,
    seed: int = 0,
    nodes: int = 2000,
    max_steps: int = 2000,
    expert: str = "follower",
) -> Demonstrations:
    """DAgger's data: states a learner/expert mixture visits, labelled by the expert.

    Each step executes the expert's action with probability ``beta`` (drawn from a
    generator seeded by ``seed``) and the model's deterministic action otherwise; every
    step is kept, successful or not, with the expert's action as its label. An episode
    whose map the expert cannot plan has no labels: it is skipped and counted
    (:attr:`Demonstrations.unplanned`).

    Args:
        model: The SB3 model whose policy is rolled out.
        env: The learner's env, wrappers included.
        episodes: Episodes to roll out, ``>= 1``.
        gamma: Discount of the returns.
        beta: Probability of executing the expert's action, in ``[0, 1]``.
        seed: Reset seeds are ``DAGGER_SEED_OFFSET + 1000 * seed + k``.
        nodes: Planner vertices of the follower.
        max_steps: Steps after which an episode is cut.
        expert: One of :data:`EXPERTS`.
    """
    if episodes < 1:
        raise ValueError(f"DAgger episodes must be >= 1, got {episodes!r}")
    if not 0.0 <= beta <= 1.0:
        raise ValueError(f"beta must be in [0, 1], got {beta!r}")
    policy = make_expert(expert, nodes)
    rng = np.random.default_rng(seed)

    def choose(obs: Any, label: Any) -> Any:
        if rng.random() < beta:
            return label
        action, _ = model.predict(obs, deterministic=True)
        return action

    keep: dict[str, list[Any]] = {k: [] for k in (*_STEP_KEYS, "ret")}
    successes = unplanned = 0
    for k in range(episodes):
        ep, success = _episode(env, policy, DAGGER_SEED_OFFSET + 1000 * seed + k, max_steps,
                               choose)
        if ep is None:  # no plan, no labels
            unplanned += 1
            continue
        successes += int(success)
        keep["ret"].extend(_discounted(ep["rew"], gamma))
        for key in _STEP_KEYS:
            keep[key].extend(ep[key])
    return Demonstrations.from_lists(keep, episodes, successes, unplanned)


def _batches(n: int, batch_size: int, rng: np.random.Generator) -> list[np.ndarray]:
    order = rng.permutation(n)
    return [order[i : i + batch_size] for i in range(0, n, batch_size)]


def _smoothing(label_smoothing: float) -> float:
    """``label_smoothing`` as a float in ``[0, 1)``, or a one-line error."""
    eps = float(label_smoothing)
    if not 0.0 <= eps < 1.0:
        raise ValueError(f"label_smoothing must be in [0, 1), got {label_smoothing!r}")
    return eps


def behaviour_cloning(
    model: Any,
    demos: Demonstrations,
    epochs: int = 30,
    batch_size: int = 256,
    learning_rate: float = 1e-3,
    value_coef: float = 0.5,
    margin: float = 0.8,
    label_smoothing: float = 0.0,
    seed: int = 0,
    progress: Any = None,
) -> dict[str, float]:
    """Fit an SB3 model (PPO, A2C, DQN or SAC) to the demonstrations.

    Args:
        model: The SB3 model (its policy is trained in place).
        demos: From :func:`collect_demonstrations`.
        epochs: Passes over the data.
        batch_size: Minibatch size.
        learning_rate: Adam step size (a fresh optimiser; the model's own is untouched).
        value_coef: Weight of the value/Q regression.
        margin: DQN's large-margin constant.
        label_smoothing: ``eps`` of a discrete actor's smoothed targets (PPO, A2C): the
            loss is ``-(1 - eps) log pi(a_E|s) - eps mean_a log pi(a|s)``, so the clone
            keeps the expert's greedy action with ``pi(a_E|s)`` near ``1 - eps + eps/K``
            instead of 1, and a fine-tuning that starts from it still explores.
        seed: Seed of the minibatch order.
        progress: Optional callable ``progress(epoch, epochs)``.

    Returns:
        The last epoch's mean losses, and the action accuracy (discrete) on the data.
    """
    algo = type(model).__name__.lower()
    policy = model.policy
    device = policy.device
    eps = _smoothing(label_smoothing)
    discrete = isinstance(model.action_space, gym.spaces.Discrete)
    if eps > 0.0 and (algo in ("dqn", "sac") or not discrete):
        raise ValueError("label_smoothing needs a discrete actor (PPO or A2C), "
                         f"not {type(model).__name__} on {model.action_space}")
    obs = th.as_tensor(demos.obs, device=device)
    returns = th.as_tensor(demos.returns, device=device)
    # DQN and SAC regress Q(s, a_E): only where a_E was the action taken
    mask = demos.mask() if algo in ("dqn", "sac") else np.ones(len(demos), bool)
    weights = th.as_tensor(mask.astype(np.float32), device=device)
    if discrete:
        actions = th.as_tensor(demos.actions.astype(np.int64), device=device)
    else:
        act = np.clip(demos.actions.astype(np.float32), -1.0 + 1e-4, 1.0 - 1e-4)
        actions = th.as_tensor(act, device=device)
    if algo == "dqn":
        params = list(model.q_net.parameters())
    elif algo == "sac":
        params = list(policy.actor.parameters()) + list(policy.critic.parameters())
    else:
        params = list(policy.parameters())
    optimizer = th.optim.Adam(params, lr=learning_rate)
    # gradients are clipped per part: a value loss in the thousands (returns with
    # penalties) must not shrink the imitation step of the actor
    groups = _clip_groups(model, params)
    rng = np.random.default_rng(seed)
    policy.set_training_mode(True)
    stats: dict[str, float] = {}
    for epoch in range(epochs):
        sums = {"actor": 0.0, "value": 0.0}
        count = 0
        for idx in _batches(len(demos), batch_size, rng):
            o, a, g, w = obs[idx], actions[idx], returns[idx], weights[idx]
            w_sum = th.clamp(w.sum(), min=1.0)
            if algo == "dqn":
                q = model.q_net(o)
                q_e = q.gather(1, a[:, None]).squeeze(1)
                bonus = margin * (1.0 - th.nn.functional.one_hot(a, q.shape[1]).float())
                actor_loss = ((q + bonus).max(dim=1).values - q_e).mean()
                value_loss = (w * (q_e - g) ** 2).sum() / w_sum
            elif algo == "sac":
                mean, log_std, kwargs = policy.actor.get_action_dist_params(o)
                dist = policy.actor.action_dist.proba_distribution(mean, log_std, **kwargs)
                actor_loss = -dist.log_prob(a).mean()
                q1, q2 = policy.critic(o, a)
                value_loss = (w * (q1.squeeze(1) - g) ** 2).sum() / w_sum
                value_loss = value_loss + (w * (q2.squeeze(1) - g) ** 2).sum() / w_sum
            else:
                values, log_prob, _ = policy.evaluate_actions(o, a)
                actor_loss = -log_prob.mean()
                if eps > 0.0:
                    log_probs = policy.get_distribution(o).distribution.logits
                    actor_loss = (1.0 - eps) * actor_loss - eps * log_probs.mean(dim=1).mean()
                value_loss = th.nn.functional.mse_loss(values.flatten(), g)
            loss = actor_loss + value_coef * value_loss
            optimizer.zero_grad()
            loss.backward()
            for group in groups:
                th.nn.utils.clip_grad_norm_(group, 1.0)
            optimizer.step()
            sums["actor"] += float(actor_loss.detach()) * len(idx)
            sums["value"] += float(value_loss.detach()) * len(idx)
            count += len(idx)
        stats = {"actor_loss": sums["actor"] / count, "value_loss": sums["value"] / count}
        if progress is not None:
            progress(epoch + 1, epochs)
    policy.set_training_mode(False)
    if algo == "dqn":
        model.q_net_target.load_state_dict(model.q_net.state_dict())
    elif algo == "sac":
        model.critic_target.load_state_dict(model.critic.state_dict())
    if discrete:
        with th.no_grad():
            predicted, _ = model.predict(demos.obs, deterministic=True)
        stats["accuracy"] = float(np.mean(np.asarray(predicted) == demos.actions))
    return stats


def _clip_groups(model: Any, params: list[th.nn.Parameter]) -> list[list[th.nn.Parameter]]:
    """``params`` split into the value (critic) part and the rest."""
    critic_ids: set[int] = set()
    for name, module in model.policy.named_modules():
        if name.split(".")[-1] in ("value_net", "critic", "critic_target"):
            critic_ids |= {id(p) for p in module.parameters()}
    critic = [p for p in params if id(p) in critic_ids]
    actor = [p for p in params if id(p) not in critic_ids]
    return [g for g in (actor, critic) if g]


def _fill_replay_buffer(model: Any, demos: Demonstrations) -> int:
    """Add the demonstrations to an off-policy model's replay buffer (one env at a time)."""
    buffer = getattr(model, "replay_buffer", None)
    if buffer is None:
        return 0
    n_envs = buffer.n_envs
    added = 0
    for start in range(0, len(demos) - n_envs + 1, n_envs):
        sl = slice(start, start + n_envs)
        acts = demos.actions[sl]
        if isinstance(model.action_space, gym.spaces.Discrete):
            acts = acts.reshape(n_envs, 1)
        buffer.add(
            demos.obs[sl],
            demos.next_obs[sl],
            acts,
            demos.rewards[sl],
            demos.dones[sl],
            [{} for _ in range(n_envs)],
        )
        added += n_envs
        if added >= buffer.buffer_size:
            break
    return added


def _rebuild_env(env: gym.Env) -> gym.Env:
    """A fresh copy of a training env: the registered spec, then our wrappers on top."""
    from stable_baselines3.common.monitor import Monitor

    from ri_gym.evaluation.shield import ShieldedEnv
    from ri_gym.training.shaping import PotentialShaping, TrainingPenalty

    outer: list[gym.Wrapper] = []
    cur = env
    while isinstance(cur, gym.Wrapper) and not isinstance(cur, Monitor):
        if not isinstance(cur, (PotentialShaping, TrainingPenalty, ShieldedEnv)):
            raise ValueError(
                "demonstrations support the ShieldedEnv, PotentialShaping and "
                f"TrainingPenalty wrappers only, got {type(cur).__name__}"
            )
        outer.append(cur)
        cur = cur.env
    # the spec of the env gymnasium.make returned (under Monitor): it keeps the time limit
    made = cur.env if isinstance(cur, Monitor) else cur
    spec = made.spec
    if spec is None:
        raise ValueError("demonstrations need an env made with gymnasium.make")
    fresh: gym.Env = gym.make(spec)
    for wrapper in reversed(outer):
        if isinstance(wrapper, ShieldedEnv):
            fresh = ShieldedEnv(fresh)
        else:
            assert isinstance(wrapper, (PotentialShaping, TrainingPenalty))
            fresh = type(wrapper)(fresh, **wrapper.config)
    return fresh


class BehaviourCloning(BaseCallback):
    """Before the first update: collect expert demonstrations, clone them, then DAgger.

    Args:
        episodes: Demonstration episodes (``0``: do nothing).
        epochs: Behaviour-cloning epochs (after the demonstrations and after each DAgger
            round, on everything gathered so far).
        learning_rate: Adam step size of the cloning.
        nodes: Planner vertices of the follower.
        value_coef: Weight of the value (Q) regression against the imitation loss.
        expert: One of :data:`EXPERTS` (``"follower"``: the RI-RRT* plan follower).
        dagger_rounds: DAgger rounds after the first cloning (``0``: plain cloning).
        dagger_episodes: Episodes per DAgger round (``None``: ``episodes``).
        beta: Round ``r`` (from 1) executes the expert's action with probability
            ``beta ** r``.
        label_smoothing: Smoothed targets of a discrete actor (:func:`behaviour_cloning`;
            ``0``: plain cross-entropy).
        verbose: SB3 verbosity.

    Usable from a hyperparameter file (rl-zoo3 format)::

        callback:
          - ri_gym.training.demonstrations.BehaviourCloning:
              episodes: 50
              dagger_rounds: 4
    """

    def __init__(
        self,
        episodes: int = 50,
        epochs: int = 30,
        learning_rate: float = 1e-3,
        nodes: int = 2000,
        value_coef: float = 0.5,
        expert: str = "follower",
        dagger_rounds: int = 0,
        dagger_episodes: int | None = None,
        beta: float = 0.5,
        label_smoothing: float = 0.0,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        if expert not in EXPERTS:
            raise ValueError(f"unknown expert {expert!r}; choose from {', '.join(EXPERTS)}")
        if int(dagger_rounds) < 0:
            raise ValueError(f"dagger_rounds must be >= 0, got {dagger_rounds!r}")
        if not 0.0 <= float(beta) <= 1.0:
            raise ValueError(f"beta must be in [0, 1], got {beta!r}")
        self.episodes = int(episodes)
        self.epochs = int(epochs)
        self.learning_rate = float(learning_rate)
        self.value_coef = float(value_coef)
        self.nodes = int(nodes)
        self.expert = expert
        self.dagger_rounds = int(dagger_rounds)
        self.dagger_episodes = int(dagger_episodes or episodes)
        self.beta = float(beta)
        self.label_smoothing = _smoothing(label_smoothing)  # checked before any planning
        self.stats: dict[str, float] = {}

    def _clone(self, demos: Demonstrations) -> dict[str, float]:
        return behaviour_cloning(
            self.model, demos, epochs=self.epochs, learning_rate=self.learning_rate,
            value_coef=self.value_coef, label_smoothing=self.label_smoothing,
            seed=int(self.model.seed or 0),
        )

    def _on_training_start(self) -> None:
        if self.episodes <= 0 or self.model.num_timesteps > 0:
            return
        venv = self.model.get_env()
        base = venv.envs[0] if venv is not None and hasattr(venv, "envs") else None
        if base is None:
            raise ValueError("behaviour cloning needs a DummyVecEnv (vec_env_type: dummy)")
        from tqdm.auto import tqdm

        env = _rebuild_env(base)
        gamma = float(getattr(self.model, "gamma", 0.99))
        seed = int(self.model.seed or 0)
        # a bar over the episodes to label (disabled where stderr is no terminal)
        bar = tqdm(total=self.episodes + self.dagger_rounds * self.dagger_episodes,
                   desc="cloning the expert", unit="episode", dynamic_ncols=True,
                   disable=None, leave=False)
        demos = collect_demonstrations(
            env, self.episodes, gamma, seed=seed, nodes=self.nodes, expert=self.expert
        )
        bar.update(self.episodes)
        expert_demos = demos
        self.stats = self._clone(demos)
        self.stats["demo_transitions"] = float(len(demos))
        self.stats["demo_successes"] = float(demos.successes)
        self.stats["demo_unplanned"] = float(demos.unplanned)
        for r in range(1, self.dagger_rounds + 1):
            fresh = collect_dagger(
                self.model, env, self.dagger_episodes, gamma, self.beta**r,
                seed=1000 * seed + r, nodes=self.nodes, expert=self.expert,
            )
            planned = fresh.episodes - fresh.unplanned
            self.stats[f"dagger_{r}_success"] = fresh.successes / max(planned, 1)
            self.stats[f"dagger_{r}_unplanned"] = float(fresh.unplanned)
            if len(fresh):
                demos = demos + fresh
            self.stats.update(self._clone(demos))
            bar.update(self.dagger_episodes)
            if self.verbose:
                print(f"DAgger round {r}: mixture success {fresh.successes}/{fresh.episodes}, "
                      f"{len(demos)} labelled states")
        bar.close()
        env.close()
        self.stats["labelled_states"] = float(len(demos))
        self.stats["replay_added"] = float(_fill_replay_buffer(self.model, expert_demos))
        for key, value in self.stats.items():
            self.logger.record(f"bc/{key}", value)

    def _on_step(self) -> bool:
        return True
