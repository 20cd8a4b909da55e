"""A chi^2 safety shield for policies: sense first when a move is not safe.

RI-RRT* only plans edges whose chi^2 sweep clears every obstacle (the paper's safety
check, :meth:`ri_gym.geometry.CollisionChecker.edges_safe`); a learned policy has no such
guarantee, and on a map unlike its training maps it drives into gaps its belief is too
loose for (the generalist crashes in 36 % of the episodes on the ``heldout/cluttered``
map). :class:`ChiSquareShield` wraps any policy over the env's discrete actions and keeps
each of its moves chi^2-safe, from what an agent may know (the known map, ``W``, the
belief in ``info``), in the spirit of shielded reinforcement learning (Alshiekh et al.
2018, *Safe reinforcement learning via shielding*):

1. The policy's action passes unchanged when it stays, or when its move's sweep from the
   current belief, ``(x, P) -> (x + u, P + |u| W)``, is chi^2-safe. (A sense the action
   adds happens at the end of the move and cannot make the move itself safer.)
2. Otherwise the shield senses in place first, at the cheapest level (fewest bits) whose
   posterior makes that same move safe: the plan follower's sense-then-move, and the
   move-and-sense edge of the paper read the other way round. At the next step the policy
   chooses again, from the tighter belief.
3. When no level makes the move safe (it runs into a wall however well the robot knows
   where it is), the policy's likeliest action among the safe moves and the senses that
   measure (:meth:`ri_gym.envs.RIEnv.action_masks`), when the policy exposes
   ``action_probabilities(obs, masks)`` (:class:`~ri_gym.evaluation.SB3Policy` does);
   else the safe move whose heading is nearest the policy's, with the policy's sense level,
   and when no move is safe, the sense in place with the tightest posterior.
4. When no move is safe and no sense measures (the belief is as tight as a sense makes
   it, and the chi^2 ellipse already touches a wall), the policy's own action.

With continuous actions (``action_type="continuous"``: a move vector and a sense amount)
the same rules read:

1. The action passes when it does not move, or when its move is chi^2-safe.
2. Otherwise the shield senses in place first, with the smallest sense amount (of
   ``CONTINUOUS_SENSES``, evenly spaced in ``(0, 1]``) whose posterior makes that move
   safe and that measures.
3. When no amount does, the full move turned by the smallest safe multiple of 5.625
   degrees up to 45 (2-D), else the longest safe part of the move in the policy's own
   direction (``SHORTEN`` of its length), else the full move turned by the smallest safe
   multiple of 22.5 degrees (``TURNS``), the action's sense kept; else the tightest sense
   in place that still measures.
4. When nothing is safe and no sense measures, the policy's own action.

It costs one batched sweep check a step (17 edges at 16 headings, one with continuous
actions) and a few more on the steps it steps in; :attr:`ChiSquareShield.interventions`
counts those per episode.

>>> import gymnasium as gym
>>> import ri_gym
>>> from ri_gym.evaluation import AgentView, RandomPolicy, agent_info
>>> env = gym.make("ri_gym/MultiObstacle-v0")
>>> shield = ChiSquareShield(RandomPolicy(seed=0))
>>> obs, info = env.reset(seed=0)
>>> shield.reset(AgentView(env))
>>> env.action_space.contains(shield(obs, agent_info(info)))
True
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from ri_gym.types import FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from ri_gym.evaluation.policy import AgentView, Policy

__all__ = ["CONTINUOUS_SENSES", "NEAR_TURN", "SHORTEN", "TURNS", "ChiSquareShield", "ShieldedEnv"]

#: Sense amounts the shield tries, loosest first, on a continuous action's unsafe move.
CONTINUOUS_SENSES = tuple(k / 16 for k in range(1, 17))
#: Fractions of a continuous move the shield tries, longest first, when no sense helps.
SHORTEN = (0.75, 0.5, 0.25)
#: Turns [rad] of a continuous move the shield tries, nearest first: multiples of 5.625
#: degrees up to ``NEAR_TURN`` (before the shorter moves), then of 22.5 degrees.
NEAR_TURN = np.pi / 4
TURNS = np.array([k * np.pi / 32 for n in range(1, 9) for k in (n, -n)] +
                 [k * np.pi / 8 for n in range(3, 9) for k in ((n, -n) if n < 8 else (n,))])
#: A sense of fewer bits than this measures nothing (its posterior is the prior).
_MEASURES = 1e-9


class ChiSquareShield:
    """Wraps a policy so that every move it makes is chi^2-safe.

    Args:
        policy: Any :class:`~ri_gym.evaluation.Policy` over the env's discrete actions
            or its continuous ones (``action_type="continuous"``).

    Attributes:
        interventions: Steps of the current episode on which the shield replaced the
            policy's action (a sense first, or another move).
    """

    def __init__(self, policy: Policy) -> None:
        if not callable(getattr(policy, "reset", None)) or not callable(policy):
            raise ValueError(f"{type(policy).__name__} is not a policy "
                             "(it needs reset(view) and __call__(obs, info))")
        self.policy = policy
        self.name = f"{getattr(policy, 'name', type(policy).__name__)}@shield"
        self.interventions = 0
        self._view: AgentView | None = None
        self._decode: list[tuple[int, int]] = []
        self._continuous = False

    @property
    def continuous(self) -> bool:
        """Whether this episode's actions are continuous (set by :meth:`reset`)."""
        return self._continuous

    def reset(self, view: AgentView) -> None:
        """Reset the policy; read the action encoding and the map of this episode."""
        kind = view.config.action_type
        self._continuous = kind == "continuous" and isinstance(view.action_space, gym.spaces.Box)
        if not self._continuous and (kind != "discrete" or
                                     not isinstance(view.action_space, gym.spaces.Discrete)):
            raise ValueError("the chi^2 shield needs discrete or continuous actions, not "
                             f"action_type={kind!r}")
        self.policy.reset(view)
        self._view = view
        self._W = view.W
        self._checker = view.map.checker
        self.interventions = 0
        if self._continuous:
            self._dim = view.dim
            self._step = view.step_length
            # absolute targets (a fraction of P_max): the same from every belief
            self._sense_targets: list[tuple[float, FloatArray]] = []
            for amount in CONTINUOUS_SENSES:
                target = view.command(self._sense_action(amount))[1]
                assert target is not None
                self._sense_targets.append((amount, target))
            return
        self._moves = np.asarray(view.moves(), dtype=np.float64)
        self._lengths = np.linalg.norm(self._moves, axis=-1)
        self._stay = int(np.argmin(self._lengths)) if self._lengths.min() == 0 else None
        assert isinstance(view.action_space, gym.spaces.Discrete)
        n = int(view.action_space.n)
        self._decode = [(-1, -1)] * n
        for h in range(view.n_headings):
            for level in range(view.n_levels):
                try:
                    self._decode[view.discrete_action(h, level)] = (h, level)
                except ValueError:  # "stay" without a sense, when allow_noop=False
                    continue
        self._probabilities = getattr(self.policy, "action_probabilities", None)

    # ---------------------------------------------------------------- checks
    def _stay_senses(self, cov: FloatArray,
                     masks: np.ndarray) -> list[tuple[float, int, FloatArray]]:
        """``(bits, stay-and-sense action, posterior)`` of each level that measures."""
        assert self._view is not None
        if self._stay is None:
            return []
        options = []
        for bits, level, Q in self._view.sense_options(cov):
            action = self._view.discrete_action(self._stay, level)
            if masks[action]:  # else it would measure nothing
                options.append((bits, action, Q))
        return options

    def _sense_first(self, mean: FloatArray, cov: FloatArray, heading: int,
                     masks: np.ndarray) -> int | None:
        """The stay-and-sense action of fewest bits after which ``heading`` is safe."""
        assert self._view is not None
        options = sorted(self._stay_senses(cov, masks), key=lambda o: o[0])
        if not options:
            return None
        # one batched check of the move from every posterior, the cheapest safe one taken
        safe = self._view.moves_safe(mean, np.stack([Q for _, _, Q in options]), [heading])
        return next((action for (_, action, _), ok in zip(options, safe, strict=True) if ok),
                    None)

    def _move_safe(self, mean: FloatArray, cov: FloatArray, heading: int) -> bool:
        """``view.moves_safe(mean, cov, [heading])[0]`` with this episode's moves at hand."""
        L = self._lengths[heading]
        return bool(L == 0 or self._checker.edge_safe(
            mean, cov, mean + self._moves[heading], cov + L * self._W, self._W))

    def _tightest_sense(self, cov: FloatArray, masks: np.ndarray) -> int | None:
        """The stay-and-sense that measures with the smallest posterior, or ``None``."""
        options = self._stay_senses(cov, masks)
        if not options:
            return None
        return min(options, key=lambda o: float(np.linalg.eigvalsh(o[2])[-1]))[1]

    def _fallback(self, obs: Any, mean: FloatArray, cov: FloatArray, heading: int,
                  level: int, masks: np.ndarray) -> int | None:
        """The policy's likeliest safe action, or the safe move nearest its heading."""
        assert self._view is not None
        safe = self._view.moves_safe(mean, cov)
        if self._probabilities is not None:
            allowed = masks & np.array([h >= 0 and bool(safe[h]) and
                                        (self._lengths[h] > 0 or lv > 0)
                                        for h, lv in self._decode])
            if not allowed.any():
                return None
            try:
                p = np.asarray(self._probabilities(obs, allowed), dtype=np.float64)
            except ValueError:  # e.g. SB3Policy around a DQN: no categorical actor
                self._probabilities = None
            else:
                return int(np.argmax(np.where(allowed, p, -1.0)))
        moving = np.flatnonzero(safe & (self._lengths > 0))
        if not len(moving):  # no move is safe: the tightest sense that still measures
            return self._tightest_sense(cov, masks)
        u = self._moves[heading] / self._lengths[heading]
        cosines = self._moves[moving] @ u / self._lengths[moving]
        best = int(moving[int(np.argmax(cosines))])  # the first of equals: deterministic
        return int(self._view.discrete_action(best, level))

    # ---------------------------------------------------------- continuous
    def _continuous_senses(self, cov: FloatArray) -> list[tuple[float, FloatArray]]:
        """``(amount, posterior)`` of each of ``CONTINUOUS_SENSES`` that measures from ``cov``."""
        from ri_gym.envs.belief import realisable_posterior
        from ri_gym.information import info_cost

        options = []
        for amount, target in self._sense_targets:
            Q = realisable_posterior(cov, target)
            if info_cost(cov, Q) > _MEASURES:
                options.append((amount, Q))
        return options

    def _sense_action(self, amount: float) -> np.ndarray:
        """The continuous action that stays and senses ``amount``."""
        action = np.zeros(self._dim + 1, dtype=np.float32)
        action[-1] = amount
        return action

    def _move_action(self, u: FloatArray, amount: float) -> np.ndarray:
        """The continuous action that moves ``u`` [m] (``|u| <= step``) and senses ``amount``."""
        return np.append(u / self._step, amount).astype(np.float32)

    def _continuous_replacement(self, mean: FloatArray, cov: FloatArray, u: FloatArray,
                                amount: float) -> np.ndarray | None:
        """The shield's action for the unsafe continuous move ``u`` (rules 2-3), or ``None``."""
        assert self._view is not None
        safe = self._view.displacements_safe
        senses = self._continuous_senses(cov)
        if senses:  # the loosest sense after which the same move is safe
            ok = safe(mean, np.stack([Q for _, Q in senses]),
                      np.broadcast_to(u, (len(senses), self._dim)))
            first = next((a for (a, _), good in zip(senses, ok, strict=True) if good), None)
            if first is not None:
                return self._sense_action(first)
        shorter = np.array([f * u for f in SHORTEN])
        if self._dim == 2:  # near turns, then the shorter moves, then the far turns
            c, s = np.cos(TURNS), np.sin(TURNS)
            turned = np.stack([c * u[0] - s * u[1], s * u[0] + c * u[1]], axis=-1)
            near = int(np.sum(np.abs(TURNS) <= NEAR_TURN + 1e-9))
            candidates = np.concatenate([turned[:near], shorter, turned[near:]])
        else:
            candidates = np.concatenate([shorter, -u[None]])
        ok = safe(mean, cov, candidates)
        if ok.any():
            return self._move_action(candidates[int(np.argmax(ok))], amount)
        if senses:  # nothing moves safely: the tightest sense that measures
            return self._sense_action(senses[-1][0])
        return None

    def _continuous_action(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        """:meth:`__call__` for continuous actions (the module's rules, continuous)."""
        assert self._view is not None
        action = np.asarray(self.policy(obs, info), dtype=np.float32).reshape(-1)
        u, _ = self._view.command(action)
        if not float(np.linalg.norm(u)) > 0:
            return action
        mean = np.asarray(info["belief_mean"], dtype=np.float64)
        cov = np.asarray(info["belief_cov"], dtype=np.float64)
        if self._view.displacements_safe(mean, cov, u[None])[0]:
            return action
        replaced = self._continuous_replacement(mean, cov, u, float(action[-1]))
        if replaced is None:
            return action
        self.interventions += 1
        return replaced

    # ---------------------------------------------------------------- acting
    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """The policy's action, or the shield's when the policy's move is not safe."""
        if self._view is None:
            raise RuntimeError("call reset(view) before the first action")
        if self._continuous:
            return self._continuous_action(obs, info)
        action = int(np.asarray(self.policy(obs, info)).reshape(-1)[0])
        heading, level = self._decode[action]
        if heading < 0 or self._lengths[heading] == 0:
            return action
        mean = np.asarray(info["belief_mean"], dtype=np.float64)
        cov = np.asarray(info["belief_cov"], dtype=np.float64)
        if self._move_safe(mean, cov, heading):
            return action
        masks = self._view.action_masks()
        replaced = self._sense_first(mean, cov, heading, masks)
        if replaced is None:
            replaced = self._fallback(obs, mean, cov, heading, level, masks)
        if replaced is None:
            return action
        self.interventions += 1
        return replaced


class _GivenAction:
    """The "policy" inside :class:`ShieldedEnv`'s shield: the action the learner chose."""

    name = "learner"

    def __init__(self) -> None:
        self.action: Any = 0

    def reset(self, view: AgentView) -> None:
        """Nothing to reset: the action arrives with each step."""

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        return self.action


class ShieldedEnv(gym.Wrapper):
    """The env with :class:`ChiSquareShield` between the agent and its actions.

    A training wrapper (an ``env_wrapper`` entry, first in the list so that penalties and
    shaping see what was executed): every action the learner takes passes through the
    shield, so an unsafe move becomes a sense in place first, and the learner learns on
    the shielded env what it will meet behind ``@shield`` at evaluation. The learner's
    action has no distribution here, so where no sense makes the move safe the shield
    takes the safe move nearest its heading (rule 3 of :class:`ChiSquareShield` without
    ``action_probabilities``; with continuous actions, rule 3 as it reads for them).
    ``info["shield_action"]`` is the action executed and
    ``info["shielded"]`` whether it differs from the learner's.
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self._given = _GivenAction()
        self.shield = ChiSquareShield(self._given)
        self._obs: Any = None
        self._info: dict[str, Any] = {}

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Reset the env and the shield (this episode's map and step length)."""
        from ri_gym.evaluation.policy import AgentView

        obs, info = self.env.reset(**kwargs)
        self.shield.reset(AgentView(self.env))
        self._obs, self._info = obs, info
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Step the env with the shield's action for the learner's ``action``."""
        from ri_gym.evaluation.policy import agent_info

        if self.shield.continuous:
            chosen: Any = np.asarray(action, dtype=np.float32).reshape(-1)
        else:
            chosen = int(np.asarray(action).reshape(-1)[0])
        self._given.action = chosen
        executed = self.shield(self._obs, agent_info(self._info))
        obs, reward, terminated, truncated, info = self.env.step(executed)
        info["shield_action"] = executed
        info["shielded"] = not np.array_equal(executed, chosen)
        self._obs, self._info = obs, info
        return obs, float(reward), terminated, truncated, info
