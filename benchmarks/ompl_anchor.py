"""OMPL's ``RRTstar`` on an ri-gym map: the anchor that ``bench_planner.py`` times us against.

The uncertain configuration space ``R^d x S++^d`` is built from OMPL's own pieces, so
that OMPL's planner runs unmodified and only the problem-specific callbacks are ours:

* **State space**: a ``CompoundStateSpace`` of ``RealVectorStateSpace(d)`` (the mean,
  bounded by the map) and ``RealVectorStateSpace(d (d + 1) / 2)`` holding the covariance
  as ``p11`` (1-D) or ``(p11, sqrt(2) p12, p22)`` (2-D), both with weight 1. OMPL's
  compound distance is the weighted *sum* of the component distances, and the
  ``sqrt(2)`` makes the second one the Frobenius norm, so OMPL's metric is exactly the
  paper's ``||x - x'|| + ||P - P'||_F``; its linear interpolation is the paper's
  ``Scale`` (and keeps ``P`` SPD, a convex combination of SPD matrices).
* **Validity**: a ``StateValidityChecker`` (SPD and ``map.checker.beliefs_safe``) and a
  ``MotionValidator`` (the end state's validity and ``map.checker.edges_safe``, the full
  move-and-sense sweep in the direction asked).
* **Objective**: an ``OptimizationObjective`` whose ``motionCost`` is
  ``ri_gym.information.ri_cost`` and whose ``isSymmetric()`` returns ``False``.
* **Goal**: a ``GoalSampleableRegion`` (goal biasing draws from the goal box) whose
  ``distanceGoal`` is 0 exactly when ``map.goal.contains`` holds.

Where OMPL's Python bindings (``ompl`` 2.0.1, nanobind) fall short, and what we do:

* The state sampler cannot be replaced from Python (overriding
  ``allocDefaultStateSampler`` is not dispatched), so OMPL samples the covariance
  coordinates uniformly in their box; samples that are not SPD fail validity.
* OMPL's RNG is seeded once per process (``ompl.util.RNG.setSeed`` only works before
  the first RNG exists), so runs in one process are deterministic as a sequence.
* There is no node budget in OMPL; a termination condition (evaluated once per
  iteration) counts the vertices: the first ``checkMotion`` of an iteration is the
  nearest-to-new extension, and every successful one adds a vertex (no tree pruning).
  The count is checked against ``getPlannerData`` at the end.
* ``RRTstar`` reuses a forward validity result when it rewires (it assumes symmetric
  validity). With ``delayCC`` on (set here) the only result it reuses is a failed
  forward check, so no edge enters the tree unchecked in its own direction; it may
  skip a few valid rewires (conservative).
* The neighbourhood is OMPL's radius ``min(range, r_rrt (log n / n)^(1/D))``
  (``setKNearest(False)``; its k-nearest default returned nearly every vertex for this
  compound space). With ``range`` = our ``ED_nbors`` (our step defaults to it) and a
  large rewire factor, the radius is ``range`` at every tree size: OMPL then uses the
  paper's fixed ``ED_nbors`` and ``ED_min``, as our planner does.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ri_gym.information import ri_cost
from ri_gym.types import FloatArray

_SQRT2 = math.sqrt(2.0)
_GOAL_EPS = 1e-9


@dataclass
class OmplResult:
    """One OMPL ``RRTstar`` run.

    Attributes:
        nodes: Vertices in the tree at the end.
        iterations: Samples drawn (OMPL's ``numIterations``).
        seconds: Wall time of ``solve`` [s].
        best_cost: Best RI cost found (``inf`` if none).
        cost_at: Best cost at each requested checkpoint [s] (``inf`` before the first).
        solved: Whether an exact solution (a vertex in the goal region) exists.
        waypoints: The solution path as ``(mean, cov)`` pairs (empty if none).
        recomputed_cost: Sum of ``ri_cost`` over the solution's edges (cross-check).
        vertices_checked: Vertex count reported by ``getPlannerData`` (cross-check).
        trace: ``(seconds, best_cost)`` each time the best cost improved.
        motion_checks: Calls of the motion validator (move-and-sense sweeps checked).
        cost_evals: Calls of ``motionCost``.
    """

    nodes: int
    iterations: int
    seconds: float
    best_cost: float
    cost_at: dict[float, float]
    solved: bool
    waypoints: list[tuple[FloatArray, FloatArray]] = field(default_factory=list)
    recomputed_cost: float = math.inf
    vertices_checked: int = -1
    trace: list[tuple[float, float]] = field(default_factory=list)
    motion_checks: int = 0
    cost_evals: int = 0


_SEEDED: list[int] = []


def seed_ompl(seed: int) -> bool:
    """Seed OMPL's global RNG; it can only be done once per process.

    Returns:
        True if this call seeded it, False if it had been seeded before.
    """
    import ompl.util as ou

    if _SEEDED:
        return False
    ou.RNG.setSeed(int(seed) + 1)  # OMPL rejects seed 0
    _SEEDED.append(int(seed))
    return True


def _cov_coords(cov: FloatArray) -> list[float]:
    if cov.shape[-1] == 1:
        return [float(cov[0, 0])]
    return [float(cov[0, 0]), float(cov[0, 1]) * _SQRT2, float(cov[1, 1])]


def solve_ompl_rrtstar(
    map_: Any,
    *,
    alpha: float,
    nodes: int,
    step: float,
    cov_range: tuple[float, float],
    seed: int = 0,
    goal_bias: float = 0.05,
    time_limit: float = 600.0,
    checkpoints: Sequence[float] = (1.0, 5.0),
    rewire_factor: float = 1e3,
) -> OmplResult:
    """Run OMPL's ``RRTstar`` with the RI objective on ``map_`` until ``nodes`` vertices.

    Args:
        map_: An ``ri_gym.maps.Map``.
        alpha: Weight of one bit against one metre.
        nodes: Vertex budget (the tree size at which to stop).
        step: OMPL's ``range`` (steering distance, ``ED_min``) in the paper's metric.
        cov_range: ``(lo, hi)``: the box of the covariance coordinates is chosen so that
            every covariance with eigenvalues in ``[lo, hi]`` is inside it.
        seed: Seeds OMPL's RNG (first call in the process only) and the goal sampler.
        goal_bias: Probability of sampling the goal region.
        time_limit: Stop after this many seconds even if the budget is not reached.
        checkpoints: Times [s] at which the best cost is reported.
        rewire_factor: OMPL's ``rewire_factor``; the default makes the neighbour
            radius equal ``step`` at every tree size (a fixed ``ED_nbors``).

    Returns:
        The run's :class:`OmplResult`.
    """
    import ompl.util as ou
    from ompl import base as ob
    from ompl import geometric as og

    ou.setLogLevel(ou.LOG_WARN)
    seed_ompl(seed)
    d = int(map_.dim)
    W = np.asarray(map_.W, dtype=np.float64)
    checker = map_.checker
    goal = map_.goal
    rng = np.random.default_rng(seed)
    lo, hi = float(cov_range[0]), float(cov_range[1])

    xspace = ob.RealVectorStateSpace(d)
    xb = ob.RealVectorBounds(d)
    for i in range(d):
        xb.setLow(i, float(map_.bounds[i, 0]))
        xb.setHigh(i, float(map_.bounds[i, 1]))
    xspace.setBounds(xb)
    npc = 1 if d == 1 else 3
    pspace = ob.RealVectorStateSpace(npc)
    pb = ob.RealVectorBounds(npc)
    if d == 1:
        pb.setLow(0, lo)
        pb.setHigh(0, hi)
    else:
        off = (hi - lo) / 2.0 * _SQRT2
        for i, (a, b) in enumerate([(lo, hi), (-off, off), (lo, hi)]):
            pb.setLow(i, a)
            pb.setHigh(i, b)
    pspace.setBounds(pb)
    space = ob.CompoundStateSpace()
    space.addSubspace(xspace, 1.0)
    space.addSubspace(pspace, 1.0)
    si = ob.SpaceInformation(space)

    def belief(s: Any) -> tuple[FloatArray, FloatArray] | None:
        xs, ps = s[0], s[1]
        if d == 1:
            x = np.array([xs[0]])
            p = ps[0]
            return (x, np.array([[p]])) if p > 0 else None
        x = np.array([xs[0], xs[1]])
        a, c, b = ps[0], ps[1] / _SQRT2, ps[2]
        if a <= 0 or a * b - c * c <= 0:
            return None
        return x, np.array([[a, c], [c, b]])

    counter = {"nodes": 1, "first": False, "checks": 0, "costs": 0}

    class Validity(ob.StateValidityChecker):
        def isValid(self, s: Any) -> bool:  # noqa: N802 (OMPL's name)
            z = belief(s)
            return z is not None and bool(checker.beliefs_safe(z[0], z[1]))

    class Motion(ob.MotionValidator):
        def checkMotion(self, s1: Any, s2: Any, *args: Any) -> bool:  # noqa: N802
            counter["checks"] += 1
            za, zb = belief(s1), belief(s2)
            ok = (
                za is not None
                and zb is not None
                and bool(checker.edges_safe(za[0], za[1], zb[0], zb[1], W))
            )
            if counter["first"]:
                counter["first"] = False
                counter["nodes"] += int(ok)
            return ok

    class Objective(ob.OptimizationObjective):
        def motionCost(self, s1: Any, s2: Any) -> Any:  # noqa: N802
            counter["costs"] += 1
            za, zb = belief(s1), belief(s2)
            if za is None or zb is None:
                return self.infiniteCost()
            return ob.Cost(float(ri_cost(za[0], zb[0], za[1], zb[1], W, alpha, validate=False)))

        def stateCost(self, s: Any) -> Any:  # noqa: N802
            return self.identityCost()

        def isSymmetric(self) -> bool:  # noqa: N802
            return False

    gmin, gmax = np.asarray(goal.min, np.float64), np.asarray(goal.max, np.float64)
    pmax = np.asarray(goal.P_max, np.float64)
    pmax_eigs = np.linalg.eigvalsh(pmax)

    class Goal(ob.GoalSampleableRegion):
        def __init__(self, si_: Any) -> None:
            super().__init__(si_)
            self.setThreshold(_GOAL_EPS)

        def distanceGoal(self, s: Any) -> float:  # noqa: N802
            z = belief(s)
            if z is None:
                return math.inf
            x, P = z
            if bool(goal.contains(x, P)):
                return 0.0
            gap = float(np.linalg.norm(np.maximum(gmin - x, 0) + np.maximum(x - gmax, 0)))
            excess = float(max(np.linalg.eigvalsh(P - pmax)[-1], 0.0))
            return gap + excess + 2 * _GOAL_EPS

        def sampleGoal(self, s: Any) -> None:  # noqa: N802
            x = rng.uniform(gmin, gmax)
            eig = rng.uniform(max(lo, 0.05 * pmax_eigs[0]), pmax_eigs[0], size=d)
            if d == 1:
                P = np.array([[eig[0]]])
            else:
                t = rng.uniform(0, math.pi)
                R = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
                P = R @ np.diag(eig) @ R.T
            for i in range(d):
                s[0][i] = float(x[i])
            for i, v in enumerate(_cov_coords(P)):
                s[1][i] = v

        def maxSampleCount(self) -> int:  # noqa: N802
            return 2**30

    validity = Validity(si)
    motion = Motion(si)
    si.setStateValidityChecker(validity)
    si.setMotionValidator(motion)
    si.setup()

    start = space.allocState()
    for i in range(d):
        start[0][i] = float(map_.start.mean[i])
    for i, v in enumerate(_cov_coords(np.asarray(map_.start.cov, np.float64))):
        start[1][i] = v
    pdef = ob.ProblemDefinition(si)
    pdef.addStartState(start)
    goal_region = Goal(si)
    pdef.setGoal(goal_region)
    objective = Objective(si)
    pdef.setOptimizationObjective(objective)

    planner = og.RRTstar(si)
    planner.setProblemDefinition(pdef)
    planner.setRange(float(step))
    planner.setGoalBias(float(goal_bias))
    planner.setKNearest(False)
    planner.setRewireFactor(float(rewire_factor))
    planner.setDelayCC(True)
    planner.setup()

    marks = sorted(float(c) for c in checkpoints)
    cost_at = {c: math.inf for c in marks}
    trace: list[tuple[float, float]] = []
    t0 = time.perf_counter()
    best = [math.inf]

    def terminate() -> bool:
        counter["first"] = True
        now = time.perf_counter() - t0
        cost = planner.bestCost().value()
        if cost < best[0]:
            best[0] = cost
            trace.append((now, cost))
        for c in marks:
            if now <= c:
                cost_at[c] = best[0]
        return counter["nodes"] >= nodes or now >= time_limit

    planner.solve(ob.PlannerTerminationCondition(terminate))
    seconds = time.perf_counter() - t0
    best_cost = planner.bestCost().value()
    for c in marks:
        if seconds <= c:
            cost_at[c] = best_cost

    data = ob.PlannerData(si)
    planner.getPlannerData(data)
    result = OmplResult(
        nodes=counter["nodes"],
        iterations=int(planner.numIterations()),
        seconds=seconds,
        best_cost=float(best_cost),
        cost_at=cost_at,
        solved=bool(pdef.hasExactSolution()),
        vertices_checked=int(data.numVertices()),
        trace=trace,
        motion_checks=counter["checks"],
        cost_evals=counter["costs"],
    )
    if result.solved:
        path = pdef.getSolutionPath()
        zs = [belief(path.getState(i)) for i in range(path.getStateCount())]
        result.waypoints = [z for z in zs if z is not None]
        xs = np.array([z[0] for z in result.waypoints])
        Ps = np.array([z[1] for z in result.waypoints])
        result.recomputed_cost = float(np.sum(ri_cost(xs[:-1], xs[1:], Ps[:-1], Ps[1:], W, alpha)))
    return result


def run_in_subprocess(
    map_name: str,
    *,
    alpha: float,
    nodes: int,
    step: float,
    cov_range: tuple[float, float],
    seed: int,
    goal_bias: float = 0.05,
    time_limit: float = 600.0,
    checkpoints: Sequence[float] = (1.0, 5.0),
) -> dict[str, Any]:
    """Run :func:`solve_ompl_rrtstar` in a fresh Python process and return its summary.

    A fresh process per run is what makes ``seed`` effective (OMPL's RNG is seeded
    once per process) and keeps the nanobind shutdown noise out of the caller's stderr.
    """
    import json
    import subprocess
    import sys

    args = {
        "map": map_name,
        "alpha": alpha,
        "nodes": nodes,
        "step": step,
        "cov_range": list(cov_range),
        "seed": seed,
        "goal_bias": goal_bias,
        "time_limit": time_limit,
        "checkpoints": list(checkpoints),
    }
    proc = subprocess.run(
        [sys.executable, __file__, json.dumps(args)],
        capture_output=True,
        text=True,
        check=False,
        timeout=time_limit + 120.0,
    )
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = proc.stderr.strip().splitlines()[-1:] or ["no output"]
        raise RuntimeError(f"OMPL run failed (exit {proc.returncode}): {tail[0]}")
    return json.loads(lines[-1])


def _main(argv: Sequence[str]) -> int:
    """Child-process entry point: one JSON argument in, one JSON summary line out."""
    import json
    import os
    import sys

    from ri_gym.maps import load_map

    args = json.loads(argv[0])
    map_ = load_map(args["map"])
    res = solve_ompl_rrtstar(
        map_,
        alpha=args["alpha"],
        nodes=args["nodes"],
        step=args["step"],
        cov_range=tuple(args["cov_range"]),
        seed=args["seed"],
        goal_bias=args["goal_bias"],
        time_limit=args["time_limit"],
        checkpoints=args["checkpoints"],
    )
    summary = {
        "nodes": res.nodes,
        "vertices_checked": res.vertices_checked,
        "iterations": res.iterations,
        "seconds": res.seconds,
        "best_cost": res.best_cost if math.isfinite(res.best_cost) else None,
        "recomputed_cost": res.recomputed_cost if math.isfinite(res.recomputed_cost) else None,
        "cost_at": {str(k): (v if math.isfinite(v) else None) for k, v in res.cost_at.items()},
        "solved": res.solved,
        "waypoints": len(res.waypoints),
        "motion_checks": res.motion_checks,
        "cost_evals": res.cost_evals,
    }
    sys.stdout.write(json.dumps(summary) + "\n")
    sys.stdout.flush()
    # Skip interpreter shutdown: nanobind reports the Python subclasses as leaks there.
    os._exit(0)


if __name__ == "__main__":
    import sys

    raise SystemExit(_main(sys.argv[1:]))
