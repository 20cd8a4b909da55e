"""Running policies: cells of episodes, evaluated through the one rollout loop.

A :class:`Cell` is one policy on one env id at one alpha over a run of reset seeds; it is
the unit of work of both backends (:func:`run_cell` here, a Ray task in
:mod:`ri_gym.policy_bench.ray_backend`). Episode ``k`` of a benchmark uses reset seed
``seed + k`` for every policy, so all policies meet the same maps, start draws and noise
streams' seeds (paired). Each episode goes through :func:`ri_gym.evaluation.rollout`;
its record is the :class:`~ri_gym.evaluation.EpisodeResult` as a dict plus ``no_plan``
(the planner found no plan and the policy stood still), ``c_ref`` (the reference cost of
the episode's map and alpha, :mod:`ri_gym.baselines.reference`) and ``spc``.

An episode depends only on its seed, never on the episodes a policy ran before it (the
planners cache plans by map, which changes nothing but time), so a benchmark gives the
same records however its seeds are cut into cells and wherever the cells run.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from ri_gym.baselines.reference import episode_spc, reference_cost
from ri_gym.evaluation.rollout import rollout
from ri_gym.policy_bench.specs import PolicySpec

__all__ = [
    "Cell",
    "CellResult",
    "TrajectoryRecorder",
    "env_kwargs_for",
    "run_cell",
    "split_seeds",
]


@dataclass(frozen=True)
class Cell:
    """One policy on one env at one alpha over consecutive reset seeds.

    Attributes:
        env_id: A registered ri_gym id.
        alpha: Weight of a bit (``None``: the id's registered alpha).
        spec: The policy.
        seeds: Reset seeds, in order.
        trajectory_seed: Record the trajectory of the episode with this seed (if in
            ``seeds``) for the overlay figures.
        group: What the cell belongs to: ``"main"`` (the suite, trade-off alphas
            included), ``"generalisation"`` (held-out random maps) or a map of a suite
            (``"heldout/zigzag"``, :mod:`ri_gym.policy_bench.suite`).
        env_kwargs: The user's ``gymnasium.make`` keyword arguments (``--env-kwargs``,
            ``--map``), as sorted ``(key, value)`` pairs.
        spc: Plan each map's reference cost and score SPC (``False``: ``c_ref`` and
            ``spc`` are ``nan``, for runs that need neither, such as CI gates).
    """

    env_id: str
    alpha: float | None
    spec: PolicySpec
    seeds: tuple[int, ...]
    trajectory_seed: int | None = None
    group: str = "main"
    env_kwargs: tuple[tuple[str, Any], ...] = ()
    spc: bool = True


@dataclass
class CellResult:
    """The records of a cell's episodes (and a trajectory, if one was asked for)."""

    cell: Cell
    alpha: float | None  # None: every episode draws its own (its record's "alpha")
    records: list[dict[str, Any]]
    trajectory: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def alpha_text(alpha: float | None) -> str:
    """A result's alpha as reports print it: ``"drawn"`` when every episode drew its own.

    >>> alpha_text(0.1), alpha_text(None)
    ('0.1', 'drawn')
    """
    return "drawn" if alpha is None else f"{alpha:g}"


def env_kwargs_for(spec: PolicySpec, alpha: float | None,
                   user: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """``gymnasium.make`` keyword arguments of ``spec``'s env at ``alpha``.

    ``user`` (``--env-kwargs``, ``--map``) come first; what the policy needs (its
    ``action_type``, a model card's ``env_kwargs``) must agree with them. One exception: a
    map the user gives (``map=``, e.g. a suite map) replaces a policy's ``random_map``, so
    a policy that names random maps runs on that map with its other settings
    (``n_headings``, ``goal_confidence``, ...). (A model's spec never names them: it runs
    on its env's own tasks, :func:`ri_gym.envs.config.evaluation_kwargs`.)

    Raises:
        SpecError: If the user's keyword arguments contradict what the policy needs.
    """
    from ri_gym.policy_bench.specs import SpecError

    kwargs = dict(user or {})
    for key, value in spec.env_kwargs.items():
        if key == "random_map" and "map" in kwargs:
            continue
        if key in kwargs and kwargs[key] != value:
            raise SpecError(f"policy {spec.text!r} needs {key}={value!r}, but the env "
                            f"keyword arguments set {key}={kwargs[key]!r}")
        kwargs[key] = value
    if alpha is not None:
        kwargs["alpha"] = float(alpha)
    return kwargs


def split_seeds(seed: int, episodes: int, chunk: int) -> list[tuple[int, ...]]:
    """Seeds ``seed .. seed + episodes - 1`` cut into runs of at most ``chunk``."""
    seeds = list(range(seed, seed + episodes))
    size = max(1, int(chunk))
    return [tuple(seeds[i:i + size]) for i in range(0, len(seeds), size)]


class TrajectoryRecorder(gym.Wrapper):
    """Records the belief (and, for analysis, the true position) while :attr:`active`.

    It changes nothing the policy sees: the policy still gets its view and
    ``agent_info(info)`` from the one loop; the recorder only reads ``info``.
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.active = False
        self.trajectory: dict[str, Any] | None = None

    def _record(self, info: Mapping[str, Any], sensed: bool) -> None:
        assert self.trajectory is not None
        truth = info.get("true_position", info.get("position"))
        self.trajectory["mean"].append(np.asarray(info["belief_mean"], float).tolist())
        self.trajectory["cov"].append(np.asarray(info["belief_cov"], float).tolist())
        self.trajectory["true"].append(None if truth is None
                                       else np.asarray(truth, float).tolist())
        self.trajectory["sensed"].append(bool(sensed))

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Reset; start a new record when active."""
        obs, info = self.env.reset(**kwargs)
        self.trajectory = None
        if self.active:
            base = self.env.unwrapped
            self.trajectory = {"map": base.map.to_dict(), "chi2": float(base.chi2),  # type: ignore[attr-defined]
                               "mean": [], "cov": [], "true": [], "sensed": []}
            self._record(info, False)
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Step; append to the record when active."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self.trajectory is not None:
            self._record(info, bool(info.get("sensed")))
            if terminated or truncated:
                self.trajectory["success"] = bool(info["success"])
                self.trajectory["collision"] = bool(info["collision"])
        return obs, float(reward), terminated, truncated, info


def run_cell(cell: Cell, on_episode: Callable[[], None] | None = None) -> CellResult:
    """Run a cell's episodes in this process.

    Args:
        cell: The work.
        on_episode: Called after each episode (progress bars).

    Returns:
        One record per seed, in seed order.
    """
    env = TrajectoryRecorder(gym.make(cell.env_id, **env_kwargs_for(cell.spec, cell.alpha,
                                                                     dict(cell.env_kwargs))))
    trajectory = None
    try:
        policy = cell.spec.make(cell.env_id)
        u = env.unwrapped
        alpha = None if u.alpha_range is not None else float(u.alpha)  # type: ignore[attr-defined]
        records = []
        for seed in cell.seeds:
            env.active = seed == cell.trajectory_seed
            result = rollout(env, policy, int(seed))
            record = dataclasses.asdict(result)
            record["no_plan"] = bool(getattr(policy, "no_plan", False))
            # the env still holds this episode's map (and alpha) until the next reset
            record["alpha"] = float(u.alpha)  # type: ignore[attr-defined]
            if cell.spc:
                record["c_ref"] = reference_cost(u.map,  # type: ignore[attr-defined]
                                                 record["alpha"], cell.env_id)
                record["spc"] = episode_spc(record, record["c_ref"])
            else:
                record["c_ref"] = record["spc"] = math.nan
            records.append(record)
            if env.active:
                trajectory = env.trajectory
            if on_episode is not None:
                on_episode()
    finally:
        env.close()
    return CellResult(cell, alpha, records, trajectory)
