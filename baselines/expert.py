"""The RI-RRT* expert: plan once per map, then execute the plan in the env exactly.

The expert needs ``action_type="waypoint"``. It plans with
:func:`ri_gym.baselines.rrt.plan_path` on the env's map (with the env's ``W`` and ``alpha``),
caching plans by ``(map.fingerprint(), alpha, nodes, seed, smooth, options)``, and then
drives each move-and-sense edge ``(x_k, P_k) -> (x_k+1, P_k+1)``: waypoint actions towards
``x_k+1`` (at most one ``step_length`` each, exactly onto it on the last, partial step)
with a sense to ``P_k+1`` on arrival. Without noise the realised distance and bits are
the plan's (up to rounding): the env charges ``|u|`` per step, the partial steps add up to
the edge length, and the sense on arrival costs ``info_cost(P_k + L W, P_k+1)``.

With noise the belief mean follows the plan except for the measurement updates; the
expert keeps heading for the plan's absolute waypoints, and after the last one it keeps
re-targeting the last waypoint until the belief is in the goal region.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ri_gym.envs.belief import waypoint_move
from ri_gym.evaluation.policy import AgentView
from ri_gym.types import FloatArray

__all__ = ["DEFAULT_NODES", "EXPERT_NODES", "RIRRTExpert", "RIRRTFollower", "expert_nodes"]

#: Tree vertices of the open-loop expert per env id (the planner reaches the goal on these
#: maps with them; DiagonalWall's corridors need more).
EXPERT_NODES: dict[str, int] = {
    "ri_gym/Corridor1D-v0": 1000,
    "ri_gym/DiagonalWall-v0": 6000,
    "ri_gym/MultiObstacle-v0": 2000,
    "ri_gym/RandomObstacles-v0": 1500,
}
#: Tree vertices of the expert on any other env.
DEFAULT_NODES = 2000


def expert_nodes(env_id: str) -> int:
    """The expert's planner vertices for an env id (:data:`EXPERT_NODES`, else the default)."""
    return EXPERT_NODES.get(env_id, DEFAULT_NODES)


class RIRRTExpert:
    """Follows an RI-RRT* plan with waypoint actions.

    Args:
        nodes: Tree vertices for the planner.
        seed: Planner seed.
        smooth: Shortcut the plan (recommended: raw plans sense needlessly).
        alpha: Weight of a bit; ``None`` uses the env's ``alpha``.
        cache: A dict to share plans between experts (default: one per expert).
        **planner_options: Further :class:`ri_gym.baselines.rrt.PlannerConfig` fields.
    """

    name = "expert"

    def __init__(
        self,
        nodes: int = 2000,
        seed: int = 0,
        smooth: bool = True,
        alpha: float | None = None,
        cache: dict[Any, Any] | None = None,
        **planner_options: Any,
    ) -> None:
        self.nodes = int(nodes)
        self.seed = seed
        self.smooth = smooth
        self.alpha = alpha
        self.cache: dict[Any, Any] = {} if cache is None else cache
        self.planner_options = planner_options
        self.plan: Any = None
        self._env: Any = None
        self._next = 1

    def plan_for(self, map_: Any, alpha: float) -> Any:
        """The (cached) plan for ``map_`` and ``alpha``.

        Raises:
            ri_gym.baselines.rrt.NoPlanFound: If the planner finds no plan within ``nodes``.
        """
        from ri_gym.baselines.rrt import plan_path

        key = (
            map_.fingerprint(),
            float(alpha),
            self.nodes,
            self.seed,
            self.smooth,
            tuple(sorted(self.planner_options.items())),
        )
        if key not in self.cache:
            self.cache[key] = plan_path(
                map_,
                alpha=alpha,
                nodes=self.nodes,
                seed=self.seed,
                smooth=self.smooth,
                **self.planner_options,
            )
        return self.cache[key]

    def reset(self, view: AgentView) -> None:
        """Plan (or fetch the cached plan) for this episode's map."""
        u = view
        if u.config.action_type != "waypoint":
            raise ValueError(
                f"the RI-RRT* expert needs action_type='waypoint', got {u.config.action_type!r}"
            )
        self._env = u
        alpha = u.alpha if self.alpha is None else float(self.alpha)
        self.plan = self.plan_for(u.map, alpha)
        self._next = 1

    def __call__(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        """A waypoint action towards the next waypoint, sensing to its covariance."""
        if self._env is None:
            raise RuntimeError("call reset(view) before the first action")
        wps = self.plan.waypoints
        wp = wps[min(self._next, len(wps) - 1)]
        mean = np.asarray(info["belief_mean"], dtype=np.float64)
        _, arrives = waypoint_move(mean, np.asarray(wp.mean), self._env.step_length)
        if arrives and self._next < len(wps):
            self._next += 1
        return self._env.waypoint_action(wp.mean, wp.cov)


def _loewner_leq(A: FloatArray, B: FloatArray, rtol: float = 1e-9) -> bool:
    """Whether ``A <= B`` in the Loewner order (up to ``rtol`` of ``|B|``)."""
    gap = float(np.linalg.eigvalsh(B - A)[0])
    return gap >= -rtol * float(np.abs(B).max())


class RIRRTFollower(RIRRTExpert):
    """Follows the RI-RRT* plan with the learner's actions: discrete or continuous.

    The plan is the :class:`RIRRTExpert`'s (same planner, same cache); only the actions
    differ, so a learner that cannot emit waypoint actions can imitate it.

    * ``action_type="discrete"``: each step takes the heading whose end point is nearest
      to the next waypoint ("stay" included). A step *arrives* when its end point is
      within half a step of the waypoint; it then senses, if the plan senses there, to the
      cheapest sense level whose realised posterior is at most the planned covariance
      (the tightest level when none is), and moves on to the next waypoint.
    * ``action_type="continuous"``: moves straight towards the next waypoint (exactly onto
      it on the last, partial step) and, on arrival where the plan senses, senses with
      the amount whose target ``f(s) P_max`` is the loosest one under the planned
      covariance.

    After the last waypoint it keeps re-targeting it until the belief is in the goal
    region, sensing to the loosest level under ``P_max`` when the covariance is not.
    """

    name = "expert-follow"

    def reset(self, view: AgentView) -> None:
        """Plan (or fetch the cached plan) for this episode's map."""
        kind = view.config.action_type
        if kind not in ("discrete", "continuous"):
            raise ValueError(
                f"RIRRTFollower drives discrete or continuous actions, got {kind!r} "
                "(use RIRRTExpert for waypoint actions)"
            )
        self._kind = kind
        alpha = view.alpha if self.alpha is None else float(self.alpha)
        self.plan = self.plan_for(view.map, alpha)
        self._env = view
        self._next = 1
        self._moves = np.array(view.moves())
        self._lengths = np.linalg.norm(self._moves, axis=-1)
        self._W = view.W
        self._goal = view.map.goal
        cfg = view.config
        if kind == "continuous":
            self._loosest = float(cfg.continuous_loosest)
            self._tightest = float(min(cfg.sense_levels))

    def sync(self, mean: FloatArray) -> None:
        """Re-enter the plan from a belief mean the follower did not steer to (DAgger).

        The next waypoint becomes the end of the plan segment nearest to ``mean``
        (earlier segments win ties, so a robot on a waypoint still senses there);
        progress never goes back, so a plan that doubles back is not re-entered behind
        the robot.
        """
        wps = self.plan.waypoints
        if self._next >= len(wps):
            return
        x = np.asarray(mean, np.float64)
        best, best_d = self._next, np.inf
        for i in range(max(self._next, 1), len(wps)):
            a = np.asarray(wps[i - 1].mean, np.float64)
            b = np.asarray(wps[i].mean, np.float64)
            ab = b - a
            denom = float(ab @ ab)
            t = 0.0 if denom == 0.0 else min(max(float((x - a) @ ab) / denom, 0.0), 1.0)
            d = float(np.linalg.norm(x - (a + t * ab)))
            if d < best_d - 1e-12:
                best, best_d = i, d
        self._next = best

    # ------------------------------------------------------------- sensing
    def _needs_sense(self, P_prior: FloatArray, P_plan: FloatArray) -> bool:
        return not _loewner_leq(P_prior, P_plan)

    def _discrete_level(self, P_prior: FloatArray, P_plan: FloatArray) -> int:
        """The cheapest level whose realised posterior is at most ``P_plan`` (else the tightest)."""
        options = self._env.sense_options(P_prior)
        under = [o for o in options if _loewner_leq(o[2], P_plan)]
        if under:
            return min(under, key=lambda o: o[0])[1]
        return min(options, key=lambda o: float(np.linalg.eigvalsh(o[2])[-1]))[1]

    def _continuous_amount(self, P_plan: FloatArray) -> float:
        """The sense amount whose target ``f(s) P_max`` is the loosest under ``P_plan``."""
        L = np.linalg.cholesky(self._goal.P_max)
        Linv = np.linalg.inv(L)
        f = float(np.linalg.eigvalsh(Linv @ P_plan @ Linv.T)[0])
        f = min(max(f, self._tightest), self._loosest)
        s = np.log(f / self._loosest) / np.log(self._tightest / self._loosest)
        return float(min(max(s, 1e-6), 1.0))

    def _inside_goal(self, x: FloatArray, inset: float) -> FloatArray:
        """The point of the goal's target box shrunk by ``inset`` nearest ``x``.

        The target box is where a belief at ``P_max`` meets the goal; the inset stops at
        its centre.
        """
        lo, hi = self._goal.target_box
        m = np.minimum(inset, 0.5 * (hi - lo))
        return np.clip(x, lo + m, hi - m)

    # -------------------------------------------------------------- acting
    def _discrete_heading(self, mean: FloatArray, target: FloatArray, last: bool,
                          cov: FloatArray | None = None) -> int:
        """The heading nearest to ``target`` that stays on the plan's current edge.

        Score: distance of the end point to the waypoint plus its distance to the plan's
        current edge (the segment from the previous waypoint); "stay" only within one
        step of the target. With ``cov``, only the headings that are safe from it
        (:meth:`ri_gym.evaluation.AgentView.moves_safe`) are candidates, "stay" always.
        """
        ends = mean + self._moves
        score = np.linalg.norm(ends - target, axis=-1)
        if not last and self._next >= 1:
            a = np.asarray(self.plan.waypoints[self._next - 1].mean, np.float64)
            ab = target - a
            denom = float(ab @ ab)
            t = np.clip(((ends - a) @ ab) / denom, 0.0, 1.0) if denom > 0 else np.zeros(len(ends))
            score = score + np.linalg.norm(ends - (a + t[:, None] * ab), axis=-1)
        if float(np.linalg.norm(mean - target)) > self._env.step_length:
            score = np.where(self._lengths > 0, score, np.inf)
        if cov is not None:
            score = np.where(self._env.moves_safe(mean, cov), score, np.inf)
            if not np.isfinite(score).any():
                return int(np.argmin(self._lengths))
        return int(np.argmin(score))

    def _sense_in_place(self, mean: FloatArray, cov: FloatArray, k: int) -> int | None:
        """The cheapest level that makes heading ``k`` safe.

        When none does: the tightest level if it still tightens ``cov``, else ``None``
        (a sense in place would change nothing: the caller must move instead).
        """
        options = sorted(self._env.sense_options(cov), key=lambda o: o[0])
        for _, level, Q in options:
            if self._env.moves_safe(mean, Q, [k])[0]:
                return level
        _, level, Q = min(options, key=lambda o: float(np.linalg.eigvalsh(o[2])[-1]))
        return None if _loewner_leq(cov, Q + 1e-12 * np.eye(len(cov))) else level

    def __call__(self, obs: Any, info: dict[str, Any]) -> Any:
        """The discrete or continuous action that follows the plan."""
        if self._env is None:
            raise RuntimeError("call reset(view) before the first action")
        mean = np.asarray(info["belief_mean"], dtype=np.float64)
        cov = np.asarray(info["belief_cov"], dtype=np.float64)
        if self._kind == "discrete":
            return self._discrete_action(mean, cov)
        return self._continuous_action(mean, cov)

    def _target(self) -> tuple[bool, FloatArray, FloatArray]:
        """Whether past the last waypoint, the next waypoint and its covariance."""
        wps = self.plan.waypoints
        last = self._next >= len(wps)
        wp = wps[min(self._next, len(wps) - 1)]
        P_plan = self._goal.target_cov if last else np.asarray(wp.cov, np.float64)
        return last, np.asarray(wp.mean, np.float64), P_plan

    def _discrete_action(self, mean: FloatArray, cov: FloatArray) -> int:
        """The discrete action; arriving by standing still without a sense is no action.

        When the heading nearest to the waypoint is "stay" and the plan needs no sense
        there, the follower moves on to the next waypoint in the same call, so that it
        never spends a step doing nothing (and its action is a function of the belief
        and its progress along the plan, which a learner can imitate).
        """
        while True:
            last, target, P_plan = self._target()
            if self._next >= len(self.plan.waypoints) - 1:
                # plans end on the goal box's edge; a discrete step lands within half a
                # step of its target, so aim that far inside the box
                target = self._inside_goal(target, 0.5 * self._env.step_length)
            k = self._discrete_heading(mean, target, last)
            if not self._env.moves_safe(mean, cov, [k])[0]:
                # sense-then-move: tighten in place just enough for the move
                stay = int(np.argmin(self._lengths))
                if self._lengths[stay] == 0:
                    sense = self._sense_in_place(mean, cov, k)
                    if sense is not None:
                        return int(self._env.discrete_action(stay, sense))
                    # already as tight as a sense gets and still unsafe (off the plan,
                    # e.g. in a DAgger state): the best heading that is safe, or, when
                    # none is, the one back toward the plan (a sense would change nothing)
                    safe = self._discrete_heading(mean, target, last, cov)
                    k = safe if self._lengths[safe] > 0 else k
            x1, length = mean + self._moves[k], float(self._lengths[k])
            if last:
                lo, hi = self._goal.target_box
                arrives = bool(np.all((x1 >= lo) & (x1 <= hi)))
            else:
                near = float(np.linalg.norm(x1 - target)) <= 0.5 * self._env.step_length
                arrives = near or length == 0.0
            P1 = cov + length * self._W
            level = 0
            if arrives:
                if self._needs_sense(P1, P_plan):
                    level = self._discrete_level(P1, P_plan)
                self._next += 1
            if length > 0 or level > 0 or last:
                return int(self._env.discrete_action(k, level))

    def _continuous_action(self, mean: FloatArray, cov: FloatArray) -> np.ndarray:
        """The continuous action towards the next waypoint."""
        _, target, P_plan = self._target()
        delta = target - mean
        dist = float(np.linalg.norm(delta))
        step = self._env.step_length
        v = delta / max(dist, step)
        arrives = dist <= step
        P1 = cov + min(dist, step) * self._W
        s = -1.0
        if arrives:
            if self._needs_sense(P1, P_plan):
                s = self._continuous_amount(P_plan)
            self._next += 1
        return np.concatenate([v, [s]]).astype(np.float32)
