"""Potential-based reward shaping for the ri_gym envs: geodesic and RI-RRT* potentials.

:class:`PotentialShaping` adds ``F = gamma * Phi(s') - Phi(s)`` to every reward (Ng,
Harada and Russell, 1999), with ``Phi = 0`` at termination, so that an optimal policy of
the shaped task is optimal for the original one. ``gamma`` must be the learner's
discount; :func:`ri_gym.training.train.train` sets it from the hyperparameters. With
``gamma = 1`` the shaped return of any episode is exactly the unshaped return plus
``Phi(s_T) - Phi(s_0)`` (``Phi(s_T) = 0`` when the episode terminated).

A potential sees only what an agent may know (the belief and the known map, through
:class:`ri_gym.evaluation.AgentView`); ``scale`` multiplies it (``Phi`` is in cost units,
metres plus ``alpha`` times bits):

* ``"geodesic"``: ``Phi(b) = -scale * (g(x_hat) + alpha * info_cost(P, P_max))``, the
  geodesic cost-to-go of the belief mean on the known map plus the bits it would take to
  bring ``P`` under the goal's ``P_max`` in one sense;
* ``"rrt"``: the RI-RRT* plan's sensing on the geodesic route:
  ``Phi(b) = -scale * (g(x_hat) + alpha * (info_cost(P + d W, P_next) + bits_after))``,
  with ``c`` the point of the plan nearest to ``x_hat``, ``d`` the plan's distance from
  ``c`` to the end of its edge, ``P_next`` the covariance the plan senses to there and
  ``bits_after`` the bits it senses after that: the distance is the geodesic one
  (obstacle-aware from any belief), the information is the bits of the plan's next sense
  from this belief, drifted to where the plan senses, plus the plan's later senses. A
  sense where the plan senses breaks even; one before it costs more than it saves (the
  drift until there is paid either way), so the learner is not paid now for a sense
  that the drift takes back later, as under ``"geodesic"``'s bits to ``P_max``; a
  belief looser than the plan's pays its extra bits at the plan's next sense. It depends
  on the belief alone: a sense skipped at a vertex the belief has passed is no longer
  owed, and the risk of skipping it is the crash's.
  ``route="plan"`` takes the distance from the plan too:
  ``Phi(b) = -scale * (reach(b, c) + remaining(c))``, ``remaining(c)`` the plan's RI cost
  from ``c``, ``reach(b, c) = |x_hat - c| + alpha * info_cost(P + |x_hat - c| W, P_c)`` and
  ``P_c`` the plan's covariance at ``c``
  (measured: PPO from scratch stands still under it, docs/training.md).
  ``route="field"`` takes it from the plan, obstacle-aware: ``g`` is replaced by the
  cost-to-go of "reach the plan by the shortest free path on the geodesic grid, then
  follow it" (:class:`ri_gym.envs.features.GeodesicField` seeded along the plan at its
  remaining length), and ``c`` is the plan point that path reaches (measured: it learns
  no faster than ``"geodesic"``, docs/training.md).

>>> import gymnasium as gym
>>> import ri_gym
>>> env = PotentialShaping(gym.make("ri_gym/Corridor1D-v0"), potential="geodesic", gamma=1.0)
>>> obs, info = env.reset(seed=0)
>>> obs, reward, terminated, truncated, info = env.step(0)
>>> bool(np.isclose(reward, info["unshaped_reward"] + info["shaping"]))
True
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from ri_gym.evaluation import AgentView
from ri_gym.evaluation.metrics import arrival
from ri_gym.information import info_cost
from ri_gym.types import FloatArray

__all__ = ["POTENTIALS", "GeodesicPotential", "PlanPotential", "PotentialShaping",
           "TrainingPenalty"]

#: The potentials :class:`PotentialShaping` knows, by name.
POTENTIALS = ("geodesic", "rrt")
#: Where the ``"rrt"`` potential takes its distance from.
ROUTES = ("geodesic", "plan", "field")


class Potential(Protocol):
    """A potential over beliefs, re-derived for each episode's map."""

    def reset(self, view: AgentView) -> None:
        """Prepare for the episode whose map ``view`` shows."""
        ...

    def __call__(self, mean: FloatArray, cov: FloatArray) -> float:
        """``Phi`` of the belief ``(mean, cov)``."""
        ...


class GeodesicPotential:
    """``-(geodesic cost-to-go of the mean + alpha * bits to bring P under P_max)``.

    Args:
        bits: Count the bits to the goal's ``P_max`` (``False``: the distance alone).
        bit_price: The price of a bit in place of ``alpha`` (``None``: ``alpha``).
    """

    def __init__(self, bits: bool = True, bit_price: float | None = None) -> None:
        self.bits = bool(bits)
        self.bit_price = bit_price

    def reset(self, view: AgentView) -> None:
        """Read the map's cost-to-go field, ``alpha`` and ``P_max``."""
        self._field = view.geodesic_field()
        self._price = view.alpha if self.bit_price is None else float(self.bit_price)
        self._P_max = np.asarray(view.map.goal.P_max, np.float64)

    def __call__(self, mean: FloatArray, cov: FloatArray) -> float:
        """The potential of one belief."""
        bits = float(info_cost(cov, self._P_max, validate=False)) if self.bits else 0.0
        return -(float(self._field.value(mean)) + self._price * bits)


class PlanPotential:
    """The RI-RRT* plan's cost-to-go of a belief (see the module docstring).

    Args:
        nodes: Planner vertices for the RI-RRT* plan of each map.
        seed: Planner seed.
        cache: Plans shared between potentials (by map fingerprint and parameters).
        route: ``"geodesic"``: the geodesic distance plus the plan's bits; ``"plan"``: the
            plan's own distance too (reach its nearest point, then follow it);
            ``"field"``: the plan's distance, obstacle-aware (reach the plan by the
            shortest free path on the geodesic grid, then follow it), plus the bits of the
            plan's next sense from the point that path reaches.
        bit_price: The price of the plan's bits in place of ``alpha`` (``None``:
            ``alpha``); the plan itself is planned at ``alpha``.
    """

    def __init__(self, nodes: int = 2000, seed: int = 0, cache: dict[Any, Any] | None = None,
                 route: str = "geodesic", bit_price: float | None = None):
        from ri_gym.baselines.expert import RIRRTExpert

        if route not in ROUTES:
            raise ValueError(f"route must be one of {', '.join(ROUTES)}, got {route!r}")
        self.route = route
        self.bit_price = bit_price
        self._expert = RIRRTExpert(nodes=nodes, seed=seed, cache=cache)
        self._fields: dict[int, tuple[Any, Any, FloatArray]] = {}

    def reset(self, view: AgentView) -> None:
        """Plan (or fetch the cached plan) for this map; precompute the remaining costs."""
        self._price = view.alpha if self.bit_price is None else float(self.bit_price)
        self._W = view.W
        plan = self._expert.plan_for(view.map, view.alpha)
        xs = np.array([np.asarray(w.mean, np.float64) for w in plan.waypoints])
        Ps = np.array([np.asarray(w.cov, np.float64) for w in plan.waypoints])
        n = len(xs)
        self._a, self._b = xs[:-1], xs[1:]
        self._Pa, self._Pb = Ps[:-1], Ps[1:]
        self._len = np.linalg.norm(self._b - self._a, axis=-1)
        # bits of each edge's sense: from P_k + L_k W to P_k+1
        prior = self._Pa + self._len[:, None, None] * self._W
        self._edge_bits = np.asarray(info_cost(prior, self._Pb, validate=False), np.float64)
        # cost of the edges after edge k
        edge_cost = self._len + self._price * self._edge_bits
        self._after = np.concatenate([np.cumsum(edge_cost[::-1])[::-1][1:], [0.0]])
        # the bits the plan senses after edge k: those from edge k on, less edge k's own
        bits_from = np.cumsum(self._edge_bits[::-1])[::-1]
        self._bits_after = bits_from - self._edge_bits
        self._end = xs[-1]
        self._single = n == 1
        self._field = (view.geodesic_field() if self.route == "geodesic"
                       or (self.route == "field" and n == 1) else None)
        self._route: Any = None
        if self.route == "field" and n > 1:
            self._route, self._seed_kt = self._route_field(view, plan, xs)

    def _route_field(self, view: AgentView, plan: Any, xs: FloatArray) -> tuple[Any, FloatArray]:
        """The field toward the plan and along it, and each seed's ``(edge, t)`` (cached)."""
        hit = self._fields.get(id(plan))
        if hit is not None and hit[0] is plan:
            return hit[1], hit[2]
        step = 0.5 * float(np.min(view.geodesic_field().h))
        after_len = np.concatenate([np.cumsum(self._len[::-1])[::-1][1:], [0.0]])
        pts, offs, kts = [], [], []
        for k in range(len(xs) - 1):
            m = max(2, int(math.ceil(self._len[k] / step)) + 1)
            t = np.linspace(0.0, 1.0, m)
            pts.append(self._a[k] + t[:, None] * (self._b[k] - self._a[k]))
            offs.append((1.0 - t) * self._len[k] + after_len[k])
            kts.append(np.stack([np.full(m, k), t], axis=-1))
        field = view.route_field(np.concatenate(pts), np.concatenate(offs))
        kt = np.concatenate(kts)
        if len(self._fields) >= 64:
            self._fields.clear()
        self._fields[id(plan)] = (plan, field, kt)
        return field, kt

    def _bits_to_go(self, cov: FloatArray, k: int, t: float) -> float:
        """The bits the plan still senses from the point ``t`` of edge ``k``, at the price of a bit.

        The plan's sense at the end of edge ``k``, from the belief ``cov`` drifted there,
        plus the plan's senses after it.
        """
        ahead = (1.0 - t) * self._len[k]
        bits = float(info_cost(cov + ahead * self._W, self._Pb[k], validate=False))
        return self._price * (bits + float(self._bits_after[k]))

    def __call__(self, mean: FloatArray, cov: FloatArray) -> float:
        """The potential of one belief."""
        if self._single:
            d = (float(self._field.value(mean)) if self._field is not None
                 else float(np.linalg.norm(mean - self._end)))
            return -d
        if self._route is not None:
            j = self._route.seed_at(mean)
            if j < 0:  # no route from here: the distance alone
                return -float(self._route.value(mean))
            k, t_k = int(self._seed_kt[j, 0]), float(self._seed_kt[j, 1])
            return -(float(self._route.value(mean)) + self._bits_to_go(cov, k, t_k))
        ab = self._b - self._a
        denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
        t = np.clip(np.einsum("ij,ij->i", mean - self._a, ab) / denom, 0.0, 1.0)
        points = self._a + t[:, None] * ab
        gap = np.linalg.norm(points - mean, axis=-1)
        k = int(np.argmin(gap))
        if self._field is not None:
            return -(float(self._field.value(mean)) + self._bits_to_go(cov, k, float(t[k])))
        reach_len = float(gap[k])
        P_c = self._Pa[k] + (t[k] * self._len[k]) * self._W
        reach = reach_len + self._price * float(
            info_cost(cov + reach_len * self._W, P_c, validate=False)
        )
        remaining = (1.0 - t[k]) * self._len[k] + self._price * self._edge_bits[k]
        return -(reach + float(remaining) + float(self._after[k]))


class TrainingPenalty(gym.Wrapper):
    """Replaces the env's crash and timeout penalties in the reward, for training only.

    The env's penalties (about 520 on the 2-D ids) are sized so that a crash scores worse
    than any safe arrival, which is right for evaluation; for a learner they make every
    step's reward (about 0.35) noise, and a timeout 200 steps away, discounted, weighs a
    tenth of a crash now, so standing still is what PPO learns (docs/training.md). This
    wrapper gives the learner ``collision`` and ``timeout`` instead; the env, its
    ``info`` and every evaluation keep the real penalties (``info["penalty"]`` is the
    env's, ``info["training_penalty"]`` this wrapper's).

    Args:
        env: An ri_gym env (any wrappers below).
        collision: Penalty of a crash in training, ``>= 0``.
        timeout: Penalty of a timeout in training, ``>= 0``.
        step_cost: A time cost charged every step in training, ``>= 0`` (0: none): it
            makes standing still in front of an obstacle cost something now, where a
            timeout far ahead, discounted, costs almost nothing.
        sensing: The learner pays ``sensing * alpha`` a bit instead of ``alpha``, ``>= 1``
            (1: the env's price). A bit costs 0.1 on the 2-D ids, under a third of a
            step (0.354 m); under PPO's normalised advantages that difference is lost beside a
            crash's 20, and PPO learns to sense a bit at every step (docs/training.md).
        success: A bonus the learner gets on the step that arrives, ``>= 0`` (0: none).
            Arriving ends the costs and nothing else: a policy that stands still near
            the goal pays nothing a step and a timeout that, 200 steps away and
            discounted, weighs a seventh of itself; the bonus pays for arriving now.
        unsafe: The learner pays ``unsafe * (1 - c)`` on every step that ends with the
            belief's clearance ``c < 1`` (``info["clearance"]``, in chi^2 radii: the
            belief's safety ellipse reaches an obstacle, which the paper's chance
            constraint forbids and RI-RRT*'s plans never do), ``>= 0`` (0: none). A crash
            is rare and late; the ellipse touching a wall is seen on every step before it.
        miss: The learner pays ``miss`` on the step the episode succeeds (the belief in the
            goal region, ``info["success"]``) with the robot itself outside the goal box
            (``info["true_in_goal"]`` false), ``>= 0`` (0: none). The benchmark scores such
            an episode 0, as it scores a crash (:func:`ri_gym.evaluation.metrics.arrival`);
            with the paper's goal a learner is otherwise paid for parking the belief on the
            box's edge.
        crash_pays_rest: A crash on step ``t`` also pays ``step_cost`` for each of the
            ``N - t`` steps left to the time limit ``N`` (the env's :attr:`horizon`), so
            every episode that does not arrive pays the same time cost ``N * step_cost``,
            and only arriving sooner saves any. Without it, a crash ends the time cost:
            with ``step_cost * N`` above ``collision`` (0.1 a step over 300 steps against
            20), crashing early pays.

    Raises:
        ValueError: On a negative or non-finite penalty or cost, ``sensing < 1``, or
            ``crash_pays_rest`` on an env without a time limit.
    """

    def __init__(self, env: gym.Env, collision: float = 20.0, timeout: float = 20.0,
                 step_cost: float = 0.0, sensing: float = 1.0, unsafe: float = 0.0,
                 success: float = 0.0, miss: float = 0.0,
                 crash_pays_rest: bool = False) -> None:
        super().__init__(env)
        for name, v in (("collision", collision), ("timeout", timeout),
                        ("step_cost", step_cost), ("unsafe", unsafe), ("success", success),
                        ("miss", miss)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if not (isinstance(sensing, (int, float)) and math.isfinite(sensing) and sensing >= 1):
            raise ValueError(f"sensing must be a finite number >= 1, got {sensing!r}")
        self.collision = float(collision)
        self.timeout = float(timeout)
        self.step_cost = float(step_cost)
        self.sensing = float(sensing)
        self.unsafe = float(unsafe)
        self.success = float(success)
        self.miss = float(miss)
        self.crash_pays_rest = bool(crash_pays_rest)
        if self.crash_pays_rest and getattr(env.unwrapped, "horizon", None) is None:
            raise ValueError("crash_pays_rest needs an env with a time limit (its horizon)")
        self._t = 0

    @property
    def config(self) -> dict[str, Any]:
        """The keyword arguments that rebuild this wrapper."""
        out = {"collision": self.collision, "timeout": self.timeout}
        if self.step_cost:
            out["step_cost"] = self.step_cost
        if self.sensing != 1.0:
            out["sensing"] = self.sensing
        if self.unsafe:
            out["unsafe"] = self.unsafe
        if self.success:
            out["success"] = self.success
        if self.miss:
            out["miss"] = self.miss
        if self.crash_pays_rest:
            out["crash_pays_rest"] = True
        return out

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Reset, and the step count with it."""
        self._t = 0
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Step; swap the env's penalty for the training one, charge time and sensing."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._t += 1
        reward = float(reward) - self.step_cost
        if self.sensing != 1.0:  # this episode's alpha (an env may draw it per reset)
            alpha = float(getattr(self.env.unwrapped, "alpha", 0.0))
            reward -= (self.sensing - 1.0) * alpha * float(info.get("bits", 0.0))
        if self.unsafe:
            clearance = float(info.get("clearance", math.inf))
            if clearance < 1.0:
                reward -= self.unsafe * (1.0 - max(clearance, 0.0))
        if self.success and info.get("success"):
            reward += self.success
        if self.miss and info.get("success") and not arrival(
                bool(info["true_in_goal"]), bool(info.get("collision"))):
            reward -= self.miss
        penalty = float(info.get("penalty", 0.0))
        if penalty > 0.0:
            new = self.collision if info.get("collision") else self.timeout
            if self.crash_pays_rest and info.get("collision"):
                horizon = int(self.env.unwrapped.horizon)  # type: ignore[attr-defined]
                new += self.step_cost * max(horizon - self._t, 0)
            info = dict(info)
            info["training_penalty"] = new
            reward = float(reward) + penalty - new
        return obs, float(reward), terminated, truncated, info


class PotentialShaping(gym.Wrapper):
    """Adds ``gamma * Phi(s') - Phi(s)`` to the reward (``Phi = 0`` at termination).

    Args:
        env: An ri_gym env (any wrappers below).
        potential: ``"geodesic"`` or ``"rrt"`` (see the module docstring).
        gamma: The shaping's discount, in ``(0, 1]``: the learner's (Ng et al.'s
            policy-invariant form), or ``1``: ``F = Phi(s') - Phi(s)``, which pays progress
            and nothing for standing still (with ``gamma < 1`` a negative ``Phi`` pays
            ``(1 - gamma) |Phi|`` a step to stand still).
        scale: Multiplies the potential (``> 0``).
        nodes: Planner vertices of the ``"rrt"`` potential.
        seed: Planner seed of the ``"rrt"`` potential.
        zero_at_termination: ``Phi = 0`` at termination (Ng et al.: with ``gamma < 1`` the
            optimal policies are unchanged). ``False`` keeps the potential of the state the
            episode ended in: with a negative ``Phi``, zero would pay a crash far from the
            goal ``scale`` times its remaining cost-to-go, a bonus for crashing early;
            with ``gamma = 1`` the shaped return is then the unshaped one plus
            ``Phi(s_T) - Phi(s_0)``, which only asks to end nearer the goal.
        bits: The ``"geodesic"`` potential counts the bits to ``P_max`` (``False``: the
            distance alone; a learner with ``gamma < 1`` under progress shaping is paid now
            for a sense that lowers them and repays the drift later, discounted).
        route: The ``"rrt"`` potential's distance: ``"geodesic"``, ``"plan"`` or ``"field"``.
        bit_price: The price of a bit inside the potential, in place of the env's ``alpha``
            (``None``: ``alpha``). The ``"rrt"`` plan is still planned at ``alpha``; only
            the potential weighs its bits (and the geodesic one's bits to ``P_max``) at
            this price, which leaves the optimal policies unchanged as any potential does
            (measured: no faster, docs/training.md).

    ``info`` gets ``"shaping"`` (the term ``F``) and ``"unshaped_reward"``.
    """

    def __init__(
        self,
        env: gym.Env,
        potential: str = "geodesic",
        gamma: float = 0.99,
        scale: float = 1.0,
        nodes: int = 2000,
        seed: int = 0,
        zero_at_termination: bool = True,
        bits: bool = True,
        route: str = "geodesic",
        bit_price: float | None = None,
    ) -> None:
        super().__init__(env)
        if potential not in POTENTIALS:
            raise ValueError(f"unknown potential {potential!r} (choose from {POTENTIALS})")
        if not (isinstance(gamma, (int, float)) and 0.0 < float(gamma) <= 1.0):
            raise ValueError(f"gamma must be in (0, 1], got {gamma!r}")
        if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
            raise ValueError(f"scale must be a finite number > 0, got {scale!r}")
        self.potential_name = potential
        self.gamma = float(gamma)
        self.scale = float(scale)
        self.nodes = int(nodes)
        self.seed = int(seed)
        self.zero_at_termination = bool(zero_at_termination)
        self.bits = bool(bits)
        self.route = route
        if bit_price is not None and not (isinstance(bit_price, (int, float))
                                          and math.isfinite(bit_price) and bit_price >= 0):
            raise ValueError(f"bit_price must be a finite number >= 0, got {bit_price!r}")
        self.bit_price = None if bit_price is None else float(bit_price)
        self._potential: Potential = (
            GeodesicPotential(bits, self.bit_price) if potential == "geodesic"
            else PlanPotential(nodes, seed, route=route, bit_price=self.bit_price)
        )
        self._phi = 0.0

    @property
    def config(self) -> dict[str, Any]:
        """The keyword arguments that rebuild this wrapper."""
        return {
            "potential": self.potential_name,
            "gamma": self.gamma,
            "scale": self.scale,
            "nodes": self.nodes,
            "seed": self.seed,
            "zero_at_termination": self.zero_at_termination,
            "bits": self.bits,
            "route": self.route,
            **({} if self.bit_price is None else {"bit_price": self.bit_price}),
        }

    def phi(self, info: dict[str, Any]) -> float:
        """``Phi`` of the belief an ``info`` dict reports (scaled)."""
        mean = np.asarray(info["belief_mean"], np.float64)
        cov = np.asarray(info["belief_cov"], np.float64)
        return self.scale * self._potential(mean, cov)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Reset the env and the potential (a new map may mean a new plan)."""
        obs, info = self.env.reset(**kwargs)
        self._potential.reset(AgentView(self.env))
        self._phi = self.phi(info)
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Step and add the shaping term."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        phi_next = 0.0 if terminated and self.zero_at_termination else self.phi(info)
        shaping = self.gamma * phi_next - self._phi
        self._phi = phi_next
        info = dict(info)
        info["shaping"] = shaping
        info["unshaped_reward"] = float(reward)
        return obs, float(reward) + shaping, terminated, truncated, info
