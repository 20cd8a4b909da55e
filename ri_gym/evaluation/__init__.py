"""Evaluating sensing policies: the policy interface, what a policy may see, the loop.

* :mod:`ri_gym.evaluation.policy`: the :class:`Policy` protocol, :class:`AgentView`,
  :func:`agent_info`, :class:`RandomPolicy`, :class:`SB3Policy`;
* :mod:`ri_gym.evaluation.metrics`: :func:`arrival` and :func:`spc`, the benchmark's
  per-episode yardstick;
* :mod:`ri_gym.evaluation.shield`: :class:`ChiSquareShield`, which keeps a discrete
  policy's moves chi^2-safe (sensing first when one is not);
* :mod:`ri_gym.evaluation.rollout`: :func:`rollout`, :func:`evaluate`,
  :class:`EpisodeResult`, :class:`EvaluationSummary`.
"""

from ri_gym.evaluation.metrics import arrival, spc
from ri_gym.evaluation.policy import (
    TRUTH_PREFIX,
    AgentView,
    Policy,
    RandomPolicy,
    SB3Policy,
    agent_info,
    unwrap_ri_env,
)
from ri_gym.evaluation.rollout import EpisodeResult, EvaluationSummary, evaluate, rollout
from ri_gym.evaluation.shield import ChiSquareShield

__all__ = [
    "TRUTH_PREFIX",
    "AgentView",
    "ChiSquareShield",
    "EpisodeResult",
    "EvaluationSummary",
    "Policy",
    "RandomPolicy",
    "SB3Policy",
    "agent_info",
    "arrival",
    "evaluate",
    "rollout",
    "spc",
    "unwrap_ri_env",
]
