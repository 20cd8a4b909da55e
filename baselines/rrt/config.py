"""The planner's parameters, its progress reports and its failure.

:class:`PlannerConfig` is validated once on construction; :class:`Progress` is what
:meth:`~ri_gym.baselines.rrt.planner.RIRRTStar.solve` reports to its callback;
:class:`NoPlanFound` is raised when no node reached the goal region within the budget.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ri_gym.information import check_alpha

__all__ = ["METRICS", "PRESETS", "NoPlanFound", "PlannerConfig", "Progress"]

#: Neighbour metrics: ``"paper"`` is ``||x - x'|| + ||P - P'||_F``; ``"log"`` is
#: ``||x - x'|| + cov_scale ||log P - log P'||_F`` (see :mod:`~ri_gym.baselines.rrt.neighbors`).
METRICS = ("paper", "log")
#: Named configurations (:meth:`PlannerConfig.preset`).
PRESETS = ("default", "paper")


class NoPlanFound(ValueError):
    """No node reached the goal region within the budget (one-line message).

    Attributes:
        iterations: Samples drawn.
        nodes: Vertices added.
        seconds: Time spent [s].
    """

    def __init__(self, message: str, *, iterations: int = 0, nodes: int = 0,
                 seconds: float = 0.0) -> None:
        super().__init__(message)
        self.iterations = iterations
        self.nodes = nodes
        self.seconds = seconds


class Progress(NamedTuple):
    """What the planner reports to its callback.

    Attributes:
        iteration: Samples drawn so far.
        nodes: Vertices added so far (the start included).
        best_cost: Cost of the best goal node (``inf`` before a solution).
        seconds: Wall time since :meth:`RIRRTStar.solve` started [s].
    """

    iteration: int
    nodes: int
    best_cost: float
    seconds: float


def _check_positive(name: str, value: float | None, *, allow_none: bool = True) -> None:
    if value is None and allow_none:
        return
    if (
        value is None
        or isinstance(value, bool)
        or not isinstance(value, (int, float, np.integer, np.floating))
        or not math.isfinite(float(value))
        or value <= 0
    ):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of RI-RRT* (validated on construction).

    Attributes:
        alpha: Weight of one bit against one metre [m/bit], ``>= 0``.
        max_nodes: Vertices to add to the tree, the start included ("N nodes" as the
            paper counts them); vertices later removed by pruning still count.
        max_iterations: Samples to draw at most; ``None`` means ``20 * max_nodes``.
        time_limit: Wall-time budget of :meth:`RIRRTStar.solve` [s]; ``None``: none.
        step: ``ED_min`` of Scale, in the metric ``||x - x'|| + ||P - P'||_F``
            [m and m^2 added]; ``None``: the neighbour radius.
        neighbor_radius: ``ED_nbors`` in the same metric; ``None``: from the map (see
            :func:`default_radius`).
        shrinking_radius: Use RRT*'s radius ``gamma (log n / n)^(1/D)`` (``D`` the
            dimension of the belief space, ``gamma`` such that it equals
            ``neighbor_radius`` at ``n = max_nodes``) instead of a fixed ``ED_nbors``.
        goal_bias: Probability that a sample is drawn in the goal region (``0``: uniform
            sampling, as Algorithm 1's Generate).
        cov_range: Eigenvalue range ``(lo, hi)`` of sampled covariances [m^2];
            ``None``: :func:`~ri_gym.baselines.rrt.sampler.default_cov_range`.
        prune: Branch-and-bound against the best goal node: the paper's periodic
            deletion of the nodes with ``Path_z + h(z) >= Path_min``.
        informed: Three additions on top of ``prune`` that use the same bound: informed
            rejection sampling (samples with ``D(z_start, z) + h(z) > Path_min`` are
            skipped), the bound test on new nodes (``Path_new + h > Path_min`` are not
            added), and early exhaustion (the search stops once fewer than one sample
            in ``INFORMED_RATIO`` passes the bound). ``False``: the deletion only.
        smooth: Return the best shortcut-smoothed solution of the run
            (:func:`~ri_gym.baselines.rrt.smoothing.smooth_path` applied to every new best
            solution); ``False`` returns the raw tree path of the best goal node.
        goal_connect: Also connect every new node whose position is within ``ED_min``
            of the goal box to the goal belief (its position projected on the box,
            ``P_max``) by one move-and-sense edge, when safe: the cheapest way to end
            (the edge costs exactly ``h``), which the ``ED_nbors``-limited edges of
            Algorithm 1 can only approach through a staircase of measurements.
            ``False`` runs Algorithm 1 unchanged.
        batch: Samples per vectorised round; each is connected to the tree as it stood
            at the start of the round (``1`` is Algorithm 1 to the letter). ``None``:
            ``clip(nodes // 64, 1, 64)``, i.e. sequential while the tree is small.
        propagate_bias: Fraction of iterations whose Scale step is a *no-sense
            extension*: ``x_new`` steps ``ED_min`` towards the sampled position and
            ``P_new = P_near + ||x_new - x_near|| W`` (the covariance ``z_near``
            propagates to), so the edge ``z_near -> z_new`` costs no bits. ``0``
            runs Algorithm 1's Scale unchanged. With ``0.5`` the diagonal-wall plans
            pick the paper's corridor in 8 of 10 runs (4 of 10 with ``0``).
        sense_extend: When an extension ``z_near -> z_new`` is unsafe, try
            *sense-then-extend*: a measurement at ``x_near`` to the loosest posterior
            (bisection on the scale of the covariance across the motion, then of the
            whole covariance) from which the no-sense move to ``x_new`` is safe; adds two
            nodes (the measurement and the move); each node does it once at most.
            ``False`` (default) drops the extension, as Algorithm 1 does: on the
            built-in maps it found plans sooner at 5,000 nodes but its measurement nodes
            crowd the corridors, doubling the neighbours per sample and the run time.
        metric: The neighbour metric, one of :data:`METRICS`: ``"paper"`` (Algorithm
            1's ``||x - x'|| + ||P - P'||_F``, position dominated when covariances are
            small) or ``"log"`` (covariance in log coordinates, so that a factor ``e`` in
            a covariance weighs ``cov_scale`` metres); Scale interpolates in the same
            coordinates.
        cov_scale: Metres per unit of ``||log P - log P'||_F`` in the ``"log"`` metric;
            ``None``: a tenth of the map's diagonal divided by ``log(hi / lo)`` of
            ``cov_range``.
        route_seeds: With ``smooth``, on 2-D maps: up to this many geometric routes of
            the known map through distinct bottlenecks, each with its optimal sensing
            (:mod:`~ri_gym.baselines.rrt.routes`), compete with the tree's solutions as route
            candidates; the returned plan is the cheapest after smoothing (a seeded
            plan is returned even when the tree reached no goal). ``0``: the tree's
            solutions only. The tree search itself does not see them.
    """

    alpha: float = 0.1
    max_nodes: int = 4000
    max_iterations: int | None = None
    time_limit: float | None = None
    step: float | None = None
    neighbor_radius: float | None = None
    shrinking_radius: bool = False
    goal_bias: float = 0.05
    cov_range: tuple[float, float] | None = None
    prune: bool = True
    informed: bool = True
    smooth: bool = True
    goal_connect: bool = True
    batch: int | None = None
    propagate_bias: float = 0.5
    sense_extend: bool = False
    metric: str = "paper"
    cov_scale: float | None = None
    route_seeds: int = 3

    def __post_init__(self) -> None:
        check_alpha(self.alpha)
        for name in ("max_nodes", "max_iterations", "batch"):
            v = getattr(self, name)
            if v is None and name != "max_nodes":
                continue
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        _check_positive("time_limit", self.time_limit)
        _check_positive("step", self.step)
        _check_positive("neighbor_radius", self.neighbor_radius)
        _check_positive("cov_scale", self.cov_scale)
        rs = self.route_seeds
        if isinstance(rs, bool) or not isinstance(rs, (int, np.integer)) or rs < 0:
            raise ValueError(f"route_seeds must be an integer >= 0, got {rs!r}")
        if self.metric not in METRICS:
            raise ValueError(f"metric must be one of {', '.join(METRICS)}, got {self.metric!r}")
        pb = self.propagate_bias
        if isinstance(pb, bool) or not isinstance(pb, (int, float)) or not 0.0 <= pb <= 1.0:
            raise ValueError(f"propagate_bias must be a number in [0, 1], got {pb!r}")
        g = self.goal_bias
        if isinstance(g, bool) or not isinstance(g, (int, float)) or not 0.0 <= g <= 1.0:
            raise ValueError(f"goal_bias must be a number in [0, 1], got {g!r}")
        if self.cov_range is not None:
            try:
                lo, hi = (float(v) for v in self.cov_range)
            except (TypeError, ValueError):
                raise ValueError(
                    f"cov_range must be a pair (lo, hi) of numbers, got {self.cov_range!r}"
                ) from None
            if not (0.0 < lo <= hi and math.isfinite(hi)):
                raise ValueError(f"cov_range must satisfy 0 < lo <= hi < inf, got "
                                 f"{self.cov_range!r}")
        for name in ("shrinking_radius", "prune", "informed", "smooth", "goal_connect",
                     "sense_extend"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be a bool, got {getattr(self, name)!r}")

    @classmethod
    def paper(cls, **overrides: Any) -> PlannerConfig:
        """Algorithm 1 of the paper and nothing else (``--preset paper``).

        Uniform sampling (no goal bias), Nearest and Neighbor in the paper's metric,
        Scale, ObsCheck, parent choice, rewire with UpdateDes, one sample at a time,
        and the paper's periodic branch-and-bound deletion; no informed sampling, no
        bound test on new nodes, no early exhaustion, no goal connection, no no-sense
        or sense-then-extend extensions, no smoothing, no route seeds. ``overrides``
        set other fields (e.g. ``alpha``, ``max_nodes``) or deliberately re-enable an
        addition.
        """
        fields: dict[str, Any] = {
            "goal_bias": 0.0, "prune": True, "informed": False, "smooth": False,
            "goal_connect": False, "batch": 1, "propagate_bias": 0.0,
            "sense_extend": False, "metric": "paper", "shrinking_radius": False,
            "route_seeds": 0,
        }
        fields.update(overrides)
        return cls(**fields)

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> PlannerConfig:
        """The named preset: ``"default"`` (every addition on) or ``"paper"``."""
        if name == "paper":
            return cls.paper(**overrides)
        if name == "default":
            return cls(**overrides)
        raise ValueError(f"unknown planner preset {name!r} (choose from {', '.join(PRESETS)})")

    @property
    def iteration_budget(self) -> int:
        """``max_iterations``, or its default ``20 * max_nodes``."""
        return int(self.max_iterations) if self.max_iterations is not None else \
            20 * int(self.max_nodes)
