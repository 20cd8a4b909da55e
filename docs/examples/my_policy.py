"""An example of your own sensing policy, evaluated with the same command as ours.

    cd docs/examples
    ri-gym evaluate --env MultiObstacle --policy my_policy:GreedySense --episodes 20
    ri-gym benchmark --envs MultiObstacle --policies rrt never my_policy:GreedySense

A policy is any class with ``reset(view)`` and ``__call__(obs, info) -> action``
(:class:`ri_gym.evaluation.Policy`), built with no arguments. ``view`` is an
:class:`ri_gym.evaluation.AgentView`: the known map, the model (``W``, ``alpha``, sense
levels) and the action encoding, never the true state; ``info`` holds the belief
(``belief_mean``, ``belief_cov``) and the step's accounting.
"""

import numpy as np


class GreedySense:
    """Go down the geodesic cost-to-go; sense (tightest level) when the belief gets wide."""

    name = "greedy-sense"      # its label in tables (default: the class name)
    env_kwargs: dict = {}       # keyword arguments its env needs; {} = discrete actions

    def __init__(self, widen: float = 4.0) -> None:
        self.widen = widen      # sense when trace(P) exceeds widen * trace(P_max)

    def reset(self, view):
        """Read this episode's map (the env is already reset)."""
        self.view = view
        self.field = view.geodesic_field()
        moves = view.moves()
        self.headings = [k for k, m in enumerate(moves) if np.any(m != 0)]
        self.moves = np.array([moves[k] for k in self.headings])
        self.P_max = view.map.goal.P_max
        self.tightest = 1 + int(np.argmin(view.config.sense_levels))

    def __call__(self, obs, info):
        """The discrete action: the best free heading, and a sense level."""
        mean, cov = np.asarray(info["belief_mean"]), np.asarray(info["belief_cov"])
        ends = mean + self.moves
        free = self.view.map.checker.points_free(ends)
        scores = [self.field.value(e) if ok else np.inf for e, ok in zip(ends, free, strict=True)]
        k = int(np.argmin(scores))
        wide = np.trace(cov) > self.widen * np.trace(self.P_max)
        in_goal = bool(np.all((ends[k] >= self.view.map.goal.min)
                              & (ends[k] <= self.view.map.goal.max)))
        return self.view.discrete_action(self.headings[k], self.tightest if wide or in_goal else 0)
