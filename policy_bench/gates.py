"""CI gates: evaluation rollouts on fixed seeds against thresholds written beside them.

A :class:`Gate` is an env, a policy spec (anything ``ri-gym evaluate --policy`` takes),
fixed seeds and thresholds: ``min_<column>`` / ``max_<column>`` for any column of the
evaluation metrics (:func:`ri_gym.policy_bench.stats.summarise`: ``success_rate``,
``collision_rate``, ``cost_mean``, ``success_cost_mean``, ``bits_mean``, ...).
:func:`check_gate` runs it through :func:`ri_gym.policy_bench.benchmark.evaluate_spec`, the
same path as ``ri-gym evaluate``.

Where the thresholds live:

* the baselines': :data:`THRESHOLDS` (``policy_bench/thresholds.yml``), a list of gates;
* a zoo model's: the ``thresholds`` key of the ``<algo>.yml`` beside its zip, e.g.
  ``thresholds: {episodes: 20, seed: 0, min_success_rate: 0.9, max_cost_mean: 9.5}``
  (the env is the zoo folder's, or the yml's ``env_id``).

The ``rollout`` pytest marker (``tests/policy_bench/test_rollout_gates.py``) runs them
all; copy that file to gate your own policy in CI.

>>> gate = Gate("ri_gym/MultiObstacle-v0", "never", episodes=2,
...             thresholds={"min_success_rate": 0.5})
>>> check_gate(gate).passed
True
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["THRESHOLDS", "Gate", "GateResult", "baseline_gates", "check_gate", "zoo_gates"]

#: The baselines' gates.
THRESHOLDS = Path(__file__).with_name("thresholds.yml")
_SETTINGS = {"episodes", "seed", "alpha", "env_id"}


@dataclass(frozen=True)
class Gate:
    """A policy, fixed seeds and the thresholds it must meet.

    Attributes:
        env: Env id.
        policy: Policy spec.
        episodes: Episodes; episode ``k`` uses reset seed ``seed + k``.
        seed: First reset seed.
        alpha: Weight of a bit (``None``: the env's).
        thresholds: ``{"min_<column>": value, "max_<column>": value, ...}``.
    """

    env: str
    policy: str
    episodes: int = 20
    seed: int = 0
    alpha: float | None = None
    thresholds: Mapping[str, float] = field(default_factory=dict)

    @property
    def id(self) -> str:
        """A short name for test ids."""
        return f"{self.env.split('/')[-1]}-{Path(self.policy).name}"


@dataclass(frozen=True)
class GateResult:
    """What a gate measured and which thresholds it missed."""

    gate: Gate
    metrics: dict[str, Any]
    failures: list[str]

    @property
    def passed(self) -> bool:
        """Every threshold met."""
        return not self.failures

    def report(self) -> str:
        """One line per missed threshold (or ``passed``)."""
        head = f"{self.gate.policy} on {self.gate.env} ({self.gate.episodes} episodes)"
        if self.passed:
            return f"{head}: passed"
        return f"{head}:\n  " + "\n  ".join(self.failures)


def _check_thresholds(thresholds: Mapping[str, Any], where: str) -> dict[str, float]:
    from ri_gym.policy_bench.report import CSV_COLUMNS

    out = {}
    for key, value in thresholds.items():
        bound, _, column = str(key).partition("_")
        if bound not in ("min", "max") or column not in CSV_COLUMNS:
            raise ValueError(f"{where}: threshold {key!r} is not min_<column> or "
                             "max_<column> of the evaluation metrics")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where}: threshold {key!r} must be a number, got {value!r}")
        out[str(key)] = float(value)
    return out


def check_gate(gate: Gate) -> GateResult:
    """Evaluate the gate's policy on its seeds and compare with its thresholds."""
    from ri_gym.policy_bench.benchmark import evaluate_spec

    thresholds = _check_thresholds(gate.thresholds, gate.id)
    # SPC plans c_ref per map: only for a gate that asks for it
    metrics = evaluate_spec(gate.env, gate.policy, episodes=gate.episodes, seed=gate.seed,
                            alpha=gate.alpha,
                            spc=any("spc" in key for key in thresholds))["metrics"]
    failures = []
    for key, bound in thresholds.items():
        kind, _, column = key.partition("_")
        value = metrics.get(column, float("nan"))
        ok = isinstance(value, (int, float)) and math.isfinite(value) and (
            value >= bound if kind == "min" else value <= bound)
        if not ok:
            failures.append(f"{column} = {value!r}, needs {'>=' if kind == 'min' else '<='} "
                            f"{bound:g}")
    return GateResult(gate, metrics, failures)


def _gate(d: Mapping[str, Any], where: str, env: str | None = None,
          policy: str | None = None) -> Gate:
    settings = {k: d[k] for k in _SETTINGS if k in d}
    thresholds = d.get("thresholds", {k: v for k, v in d.items() if k not in _SETTINGS})
    if not isinstance(thresholds, Mapping):
        raise ValueError(f"{where}: thresholds must be a mapping")
    return Gate(
        env=str(env or settings.get("env_id") or d.get("env")),
        policy=str(policy or d.get("policy")),
        episodes=int(settings.get("episodes", 20)),
        seed=int(settings.get("seed", 0)),
        alpha=None if settings.get("alpha") is None else float(settings["alpha"]),
        thresholds=_check_thresholds(thresholds, where),
    )


def baseline_gates(path: str | Path = THRESHOLDS) -> list[Gate]:
    """The gates of a thresholds file (default: the baselines')."""
    import yaml

    data = yaml.safe_load(Path(path).read_text(encoding="utf-8")) or {}
    return [_gate({k: v for k, v in g.items() if k not in ("env", "policy")}, f"{path}",
                  env=g["env"], policy=g["policy"]) for g in data.get("gates", [])]


def zoo_gates(zoo: str | Path) -> list[Gate]:
    """One gate per zoo model whose yml has ``thresholds``."""
    from ri_gym.policy_bench.specs import model_metadata

    gates = []
    for path in sorted(Path(zoo).glob("*/*.zip")):
        thresholds = model_metadata(path).get("thresholds")
        if not thresholds:
            continue
        env = model_metadata(path).get("env_id") or f"ri_gym/{path.parent.name}-v0"
        gates.append(_gate(thresholds, str(path.with_suffix(".yml")), env=str(env),
                           policy=str(path)))
    return gates
