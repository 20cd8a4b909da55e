"""The env's dynamics: what a map derives, and the stages of a step, each written once.

A step of :class:`ri_gym.envs.RIEnv` runs these stages, for every dimension, action type
and render mode:

1. :func:`decode`: the action as a :class:`Command` (the commanded move ``u`` and what to
   sense after it);
2. :func:`move`: the true robot moves along the noisy sub-steps (pymunk, through
   :class:`~ri_gym.envs.physics.Physics`) and stops at a contact;
3. :func:`propagate`: the belief follows the executed move, ``x_hat + u``, ``P + |u| W``;
4. :func:`sense`: the measurement at the new position, and its bits;
5. :meth:`ObservationBuilder.observe <ri_gym.envs.features.ObservationBuilder.observe>`;
6. the env's ``_finish``: penalties, reward and info.

The belief travels through the stages in floats (:data:`ri_gym.envs.belief.BeliefFloats`),
not in numpy arrays: numpy's per-call overhead on 2-element arrays would be most of a
step. The numpy formulation of the same step is the tests' oracle
(``tests/ri_gym/dynamics_oracle.py``): every float operation here is the one it does, in
the same order, with the same random draws, so both give the same step bit for bit (the
tests check it).

What an env derives from its map and settings is a :class:`MapSetup`, the value of the
pure function :func:`derive_setup`; a pooled map keeps it for every env of the process
with the same settings (:meth:`ri_gym.maps.generator.MapPool.derived`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import pymunk

from ri_gym import information
from ri_gym.envs.belief import (
    BeliefFloats,
    executed_fraction,
    sense_1d,
    sense_2d,
    waypoint_move,
)
from ri_gym.envs.config import EnvConfig, EnvConfigError
from ri_gym.envs.features import GeodesicField, ObservationBuilder
from ri_gym.envs.physics import BrownianIncrements, Physics
from ri_gym.information import check_covariance, info_cost, info_cost_2x2
from ri_gym.types import FloatArray

__all__ = [
    "DEFAULT_HORIZON",
    "Command",
    "MapSetup",
    "decode",
    "derive_setup",
    "geodesic_field",
    "move",
    "propagate",
    "sense",
    "sense_target",
    "with_horizon",
]

#: Horizon the default penalties are sized for when no ``horizon`` is given.
DEFAULT_HORIZON = 500

#: ``draw(n)``: the env's next ``n`` rows of standard normals, ``(n, d)`` as lists.
Draw = Callable[[int], list[list[float]]]


class Command(NamedTuple):
    """An action, decoded: the commanded move and what to sense after it."""

    ux: float  #: commanded displacement u [m], x
    uy: float  #: ... y (0 in 1-D)
    length: float  #: |u| [m]
    level: int  #: discrete sense level (0: none), resolved after the move by sense_target
    target: tuple[float, ...] | None  #: upper triangle of an absolute target, or None
    landing: tuple[float, ...] | None  #: exact new mean of an arriving waypoint step, or None
    senses: bool  #: whether it asks for a sense (a level or a target)


@dataclasses.dataclass(frozen=True, slots=True)
class MapSetup:
    """What an env derives from its map and its settings alone (:func:`derive_setup`).

    Read-only and shared: every env of a process on the same pooled map, with the same
    config and time limit, uses one. Covariances given as tuples are upper triangles,
    ``(p11, p12, p22)`` (1-D: ``(p11,)``).
    """

    map: Any  #: the map as the env uses it (``W`` and ``goal_confidence`` applied)
    dim: int
    action_type: str
    noise: bool
    substeps: int
    step_length: float  #: length of a full move [m]
    W: FloatArray  #: process-noise intensity per metre ``(d, d)`` [m^2/m]
    W_f: tuple[float, ...]  #: ``W`` row by row
    brownian: BrownianIncrements
    P_max: FloatArray
    P_max_f: tuple[float, ...]
    chi2: float
    goal_box: tuple[tuple[float, float], ...]  #: ``(lo, hi)`` per axis
    moves: tuple[FloatArray, ...]  #: displacement of each discrete heading [m]
    heading_moves: FloatArray  #: the moves without "stay" ``(n, d)`` (``obs_heading_costs``)
    commands: tuple[Command, ...]  #: each discrete action, decoded
    n_levels: int  #: discrete sense levels, 0 ("don't sense") included
    abs_targets: tuple[tuple[float, ...], ...]  #: ``f P_max`` of each absolute level
    rel_levels: tuple[float, ...]
    tightest: float  #: ``min(sense_levels)``
    floor_target: tuple[float, ...]  #: ``tightest * P_max``
    continuous_loosest: float
    waypoint_floor: float  #: smallest diagonal entry of a waypoint target's factor
    start_chol: FloatArray  #: Cholesky factor of the start covariance
    max_step_cost: float
    collision_penalty: float
    timeout_penalty: float
    obs: ObservationBuilder
    #: the cost-to-go field of the observation's cost-to-go or heading costs (``None``: neither)
    field: GeodesicField | None
    space: pymunk.Space  #: the map's static shapes, for the env's :class:`Physics`

    def in_goal_box(self, x: float, y: float) -> bool:
        """Whether the point ``(x, y)`` (1-D: ``x``; ``y`` is ignored) is in the goal box."""
        if self.dim == 2:
            (lo0, hi0), (lo1, hi1) = self.goal_box
            return lo0 <= x <= hi0 and lo1 <= y <= hi1
        ((lo0, hi0),) = self.goal_box
        return lo0 <= x <= hi0


# ---------------------------------------------------------------------- the map's setup
def parse_W(W: Any, dim: int) -> FloatArray | None:
    """The ``W`` keyword as a ``(dim, dim)`` matrix (``None``: the map's own).

    Raises:
        EnvConfigError: Unless ``W`` is a number ``> 0`` or an SPD ``(dim, dim)`` matrix.
    """
    if W is None:
        return None
    if np.isscalar(W):
        try:
            w = float(W)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            raise EnvConfigError(f"W must be a number or a (d, d) matrix, got {W!r}") from None
        if not math.isfinite(w) or w <= 0:
            raise EnvConfigError(f"W must be > 0, got {W!r}")
        return w * np.eye(dim)
    try:
        arr = check_covariance(W, "W")
    except ValueError as exc:
        raise EnvConfigError(str(exc)) from exc
    if arr.shape != (dim, dim):
        raise EnvConfigError(f"W must have shape ({dim}, {dim}), got {arr.shape}")
    return arr


def _upper(T: FloatArray) -> tuple[float, ...]:
    """The upper triangle of a 1x1 or 2x2 matrix, as the stages carry covariances."""
    if T.shape == (1, 1):
        return (float(T[0, 0]),)
    (t11, t12), (_, t22) = T.tolist()
    return t11, t12, t22


def _frozen(a: Any) -> FloatArray:
    """``a`` as a new read-only float array (a setup is shared)."""
    out = np.array(a, dtype=np.float64)
    out.flags.writeable = False
    return out


def env_map(map_: Any, config: EnvConfig) -> Any:
    """The map as an env with ``config`` uses it: ``W`` and ``goal_confidence`` applied.

    Raises:
        EnvConfigError: On a bad ``W``, or a goal the sense levels cannot reach.
    """
    W = parse_W(config.W, int(map_.dim))
    if W is not None:
        map_ = dataclasses.replace(map_, W=W)
    if config.goal_confidence is not None:
        from ri_gym.maps import MapError

        try:
            goal = map_.goal.with_confidence(config.goal_confidence)
        except MapError as exc:
            raise EnvConfigError(f"goal_confidence: {exc}") from None
        map_ = dataclasses.replace(map_, goal=goal)
    if map_.goal.confidence is not None:
        tightest = min(float(f) for f in config.sense_levels) * map_.goal.P_max
        gap = np.linalg.eigvalsh(map_.goal.target_cov - tightest)[0]
        if gap < -1e-12 * float(np.abs(map_.goal.P_max).max()):
            raise EnvConfigError(
                f"unreachable goal: at confidence {map_.goal.confidence:g} the goal box "
                f"needs a covariance of {map_.goal.target_cov.tolist()}, tighter than "
                f"the tightest sense level reaches; add a smaller sense_levels entry"
            )
    return map_


def geodesic_field(map_: Any, physics: Physics, resolution: int,
                   seeds: tuple[Any, Any] | None = None) -> GeodesicField:
    """The geodesic cost-to-go of an env's map (:func:`env_map`) on a grid of ``resolution``.

    Routes keep ``2 sqrt(chi2 lambda_max(P_max))`` away from walls where they can.
    ``seeds``: the cost-to-go toward these points at these offsets instead of toward the
    goal (:class:`~ri_gym.envs.features.GeodesicField`).
    """
    P_max = np.asarray(map_.goal.P_max, dtype=np.float64)
    ref = 2.0 * math.sqrt(float(map_.chi2) * float(np.linalg.eigvalsh(P_max)[-1]))
    target_lo, target_hi = map_.goal.target_box  # where the goal is met at P_max
    return GeodesicField(
        np.asarray(map_.bounds, dtype=np.float64),
        lambda pts: physics.clearances(pts, 2.0 * ref),
        target_lo,
        target_hi,
        resolution,
        clearance_ref=ref,
        seeds=seeds,
    )


def _penalties(
    map_: Any,
    config: EnvConfig,
    step_length: float,
    W: FloatArray,
    horizon: int | None,
    alpha: float | None = None,
) -> tuple[float, float, float]:
    """``max_step_cost`` and the collision and timeout penalties for the time limit.

    See "Rewards" of :class:`ri_gym.envs.RIEnv`. ``alpha``: the episode's (``None``: the
    config's).
    """
    d = int(map_.dim)
    steps = horizon or DEFAULT_HORIZON
    P_reach = information.propagate(map_.start.cov, steps * step_length, W)
    floor = min(float(f) for f in config.sense_levels) * np.asarray(map_.goal.P_max, np.float64)
    b_max = float(info_cost(P_reach, floor))
    for r in config.relative_sense_levels:  # a relative level r costs exactly info_cost(I, r I)
        b_max = max(b_max, float(info_cost(np.eye(d), float(r) * np.eye(d))))
    a = float(config.alpha) if alpha is None else float(alpha)
    max_step_cost = step_length + a * b_max
    default_penalty = 2.0 * steps * max_step_cost
    collision = float(config.collision_penalty or default_penalty)
    return max_step_cost, collision, float(config.timeout_penalty or collision)


def derive_setup(
    map_: Any,
    config: EnvConfig,
    horizon: int | None,
    *,
    space: pymunk.Space | None = None,
    field: GeodesicField | None = None,
) -> MapSetup:
    """What an env with ``config`` and time limit ``horizon`` derives from ``map_``.

    A pure function of the map, the config and the horizon. ``space`` and ``field`` are
    this map's pymunk space and cost-to-go field when they are built already (they depend
    on the map alone): passing them saves building them again, the setup is the same.

    Raises:
        EnvConfigError: On a bad ``W`` or an unreachable goal (see :func:`env_map`).
    """
    cfg = config
    map_ = env_map(map_, cfg)
    d = int(map_.dim)
    b = np.asarray(map_.bounds, dtype=np.float64)
    diag = float(np.linalg.norm(b[:, 1] - b[:, 0]))
    goal = map_.goal
    goal_side = float(np.min(np.asarray(goal.max) - np.asarray(goal.min)))
    step_length = (
        float(cfg.step_length) if cfg.step_length is not None else min(diag / 40.0, goal_side / 2.0)
    )
    W = _frozen(map_.W)
    P_max = _frozen(goal.P_max)
    lo, hi = np.asarray(goal.min, np.float64).tolist(), np.asarray(goal.max, np.float64).tolist()
    if d == 1:
        heads = [np.array([1.0]), np.array([-1.0])]
    else:
        n = cfg.n_headings or 8
        heads = [
            np.array([math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n)])
            for k in range(n)
        ]
    if cfg.allow_stay:
        heads.append(np.zeros(d))
    moves = tuple(_frozen(step_length * h) for h in heads)
    heading_moves = _frozen([m for m in moves if np.any(m)])
    n_levels = 1 + len(cfg.sense_levels) + len(cfg.relative_sense_levels)
    noop = len(moves) - 1 if cfg.allow_stay and not cfg.allow_noop else -1
    commands = tuple(
        Command(float(u[0]), float(u[1]) if d == 2 else 0.0, float(np.linalg.norm(u)), lvl,
                None, None, lvl > 0)
        for k, u in enumerate(moves)
        for lvl in range(n_levels)
        if not (k == noop and lvl == 0)  # "stay" without a sense, unless allow_noop
    )
    tightest = float(min(cfg.sense_levels))
    physics = Physics(b, map_.obstacles, float(map_.robot_radius), cfg.substeps, space=space)
    needs_field = cfg.obs_cost_to_go or cfg.obs_heading_costs
    if needs_field and field is None:
        field = geodesic_field(map_, physics, cfg.geodesic_resolution)
    field = field if needs_field else None
    n_rays = cfg.obs_rays if cfg.obs_rays is not None else (2 if d == 1 else 8)
    obs = ObservationBuilder(
        map_, n_rays, cfg.obs_cost_to_go, field, exact_clearance=cfg.obs_clearance == "exact",
        ray_steps=step_length if cfg.obs_ray_steps else None,
    )
    max_step_cost, collision_penalty, timeout_penalty = _penalties(
        map_, cfg, step_length, W, horizon
    )
    return MapSetup(
        map=map_,
        dim=d,
        action_type=cfg.action_type,
        noise=bool(cfg.noise),
        substeps=int(cfg.substeps),
        step_length=step_length,
        W=W,
        W_f=tuple(W.ravel().tolist()),
        brownian=BrownianIncrements(np.linalg.cholesky(W).T),
        P_max=P_max,
        P_max_f=_upper(P_max),
        chi2=float(map_.chi2),
        goal_box=tuple(zip(lo, hi, strict=True)),
        moves=moves,
        heading_moves=heading_moves,
        commands=commands,
        n_levels=n_levels,
        abs_targets=tuple(_upper(float(f) * P_max) for f in cfg.sense_levels),
        rel_levels=tuple(float(r) for r in cfg.relative_sense_levels),
        tightest=tightest,
        floor_target=_upper(tightest * P_max),
        continuous_loosest=float(cfg.continuous_loosest),
        waypoint_floor=1e-6 * math.sqrt(float(np.linalg.eigvalsh(P_max)[0])),
        start_chol=_frozen(np.linalg.cholesky(np.asarray(map_.start.cov, dtype=np.float64))),
        max_step_cost=max_step_cost,
        collision_penalty=collision_penalty,
        timeout_penalty=timeout_penalty,
        obs=obs,
        field=field,
        space=physics.space,
    )


def with_horizon(
    setup: MapSetup, config: EnvConfig, horizon: int | None, alpha: float | None = None
) -> MapSetup:
    """``setup`` with its penalties sized for another time limit (``derive_setup`` of it).

    ``alpha``: size them for this episode's alpha instead of the config's (an env whose
    resets draw alpha).
    """
    step_cost, collision, timeout = _penalties(
        setup.map, config, setup.step_length, setup.W, horizon, alpha
    )
    return dataclasses.replace(
        setup, max_step_cost=step_cost, collision_penalty=collision, timeout_penalty=timeout
    )


# ---------------------------------------------------------------------------- the stages
def discrete_index(action: Any, n: int) -> int:
    """A discrete action as an ``int``, checked (one clear error for a bad one).

    Raises:
        ValueError: Unless ``action`` is a whole number in ``[0, n)``.
    """
    try:
        a = int(action)
        whole = a == action
    except (TypeError, ValueError) as exc:
        raise ValueError(f"action must be an integer, got {action!r}") from exc
    if not whole:
        raise ValueError(f"action must be an integer, got {action!r}")
    if not 0 <= a < n:
        raise ValueError(f"action {a} outside Discrete({n})")
    return a


def decode(setup: MapSetup, action: Any, belief: BeliefFloats) -> Command:
    """Stage 1: the action's commanded move and sense (see "Action Space").

    Raises:
        ValueError: For an action outside the action space.
    """
    commands = setup.commands
    if setup.action_type == "discrete":
        if type(action) is int and 0 <= action < len(commands):
            return commands[action]
        return commands[discrete_index(action, len(commands))]
    d = setup.dim
    size = d + 1 if setup.action_type == "continuous" else d + 1 + d * (d + 1) // 2
    act = np.asarray(action, dtype=np.float64).reshape(-1)
    if act.shape != (size,) or not np.all(np.isfinite(act)):
        raise ValueError(f"action must be a finite array of shape {(size,)}")
    if setup.action_type == "continuous":
        v = np.clip(act[:d], -1.0, 1.0)
        norm = float(np.sqrt(v @ v))
        u = setup.step_length * v / max(1.0, norm)
        s = float(act[d])
        target = None
        if s > 0:
            s = min(s, 1.0)
            f = setup.continuous_loosest ** (1.0 - s) * setup.tightest**s
            target = tuple(f * p for p in setup.P_max_f)
        landing = None
    else:  # waypoint
        mean = np.array(belief[:d])
        u, arrives = waypoint_move(mean, act[:d], setup.step_length)
        target = None
        if arrives and act[d] >= 0.5:
            L = np.zeros((d, d))
            L[np.tril_indices(d)] = act[d + 1 :]
            floor = setup.waypoint_floor
            diag = np.diagonal(L).copy()
            L[np.diag_indices(d)] = np.where(np.abs(diag) < floor, floor, diag)
            target = _upper(L @ L.T)
        # arriving puts the mean exactly on the target (mean + (target - mean) may round)
        landing = tuple(act[:d].tolist()) if arrives else None
    ux, uy = (*u.tolist(), 0.0)[:2]
    return Command(ux, uy, float(np.sqrt(u @ u)), 0, target, landing, target is not None)


def move(
    setup: MapSetup, physics: Physics, cmd: Command, draw: Draw
) -> tuple[Command, bool, list[float] | None]:
    """Stage 2: move the true robot; see "Sensing" for the draws and "Episode End".

    A move draws its sub-steps' noise and, when the command senses, the measurement's
    draw right after, in one call (also when the move then crashes and does not sense).

    Returns:
        ``(executed, collision, xi)``: the command as executed (on a crash, the part
        ``tau`` before the contact, and no landing), whether the robot touched
        something, and the measurement's draw (``None`` when the move drew none).
    """
    ux, uy, length, level, target, _, senses = cmd
    if not length > 0:
        return cmd, False, None
    k = setup.substeps
    vx, vy = ux / k, uy / k
    xi = None
    if setup.noise:
        rows = draw(k + 1 if senses else k)
        if senses:
            xi = rows.pop()
        steps = setup.brownian.steps(rows, math.sqrt(length / k), vx, vy)
    else:
        steps = [(vx, vy)] * k
    sx, sy = physics.x, physics.y
    if not physics.move_steps(steps):
        return cmd, False, xi
    tau = executed_fraction((sx, sy), steps, (physics.x, physics.y))
    return Command(tau * ux, tau * uy, tau * length, level, target, None, senses), True, xi


def propagate(
    setup: MapSetup, belief: BeliefFloats, cmd: Command, physics: Physics, collision: bool
) -> BeliefFloats:
    """Stage 3: the belief after the executed move, ``x_hat + u`` and ``P + |u| W``.

    Without noise the true robot is put on the new mean, exactly (not just equal up to
    the rounding of its sub-steps).
    """
    ux, uy, length, _, _, landing, _ = cmd
    if setup.dim == 2:
        m0, m1, p11, p12, p21, p22 = belief
        if landing is None:
            m0, m1 = m0 + ux, m1 + uy
        else:
            m0, m1 = landing
        if not (setup.noise or collision):
            physics.x, physics.y = m0, m1
        if length > 0:
            w11, w12, w21, w22 = setup.W_f
            p11, p12 = p11 + length * w11, p12 + length * w12
            p21, p22 = p21 + length * w21, p22 + length * w22
        return m0, m1, p11, p12, p21, p22
    m0, p11 = belief
    m0 = m0 + ux if landing is None else landing[0]
    if not (setup.noise or collision):
        physics.x = m0
    if length > 0:
        p11 = p11 + length * setup.W_f[0]
    return m0, p11


def sense_target(setup: MapSetup, level: int, prior: tuple[float, ...]) -> tuple[float, ...]:
    """The covariance (upper triangle) a discrete sense level ``>= 1`` targets from ``prior``.

    See :meth:`ri_gym.envs.RIEnv.level_target`.
    """
    n_abs = len(setup.abs_targets)
    if level <= n_abs:
        return setup.abs_targets[level - 1]
    r = setup.rel_levels[level - 1 - n_abs]
    if r * setup.obs.min_relative_eig(prior) < setup.tightest:
        return setup.floor_target
    if len(prior) == 1:
        return (r * prior[0],)
    p11, p12, p22 = prior
    return r * p11, r * p12, r * p22


def sense(
    setup: MapSetup,
    belief: BeliefFloats,
    cmd: Command,
    physics: Physics,
    xi: list[float] | None,
    draw: Draw,
) -> tuple[BeliefFloats, float, bool]:
    """Stage 4: the measurement of a command that senses (see "Sensing", "Information Cost").

    The step calls it when the command senses and the move did not crash (a crash does not
    sense). A sense without a move draws its measurement here.

    Returns:
        ``(belief, bits, sensed)``: the posterior, its cost ``info_cost(P_hat, Q)`` and
        whether a measurement was taken (the belief is unchanged and costs 0 bits when
        the target is not tighter than the prior).
    """
    level, target = cmd.level, cmd.target
    if setup.noise and xi is None:  # a sense without a move
        xi = draw(1)[0]
    if setup.dim == 1:
        m0, p = belief
        (t,) = target if not level else sense_target(setup, level, (p,))  # type: ignore[misc]
        post1 = sense_1d(m0, p, t, physics.x, xi)
        if post1 is None:
            return belief, 0.0, False
        q0, q = post1
        bits = float(info_cost(np.array(((p,),)), np.array(((q,),)), validate=False))
        return (q0, q), bits, True
    m0, m1, p11, p12, p21, p22 = belief
    if level:
        t11, t12, t22 = sense_target(setup, level, (p11, p12, p22))
    else:
        t11, t12, t22 = target  # type: ignore[misc]
    post = sense_2d(m0, m1, p11, p12, p22, t11, t12, t22, physics.x, physics.y, xi)
    if post is None:
        return belief, 0.0, False
    q0, q1, q11, q12, q22 = post
    bits2 = info_cost_2x2(p11, p12, p22, q11, q12, q22)
    if bits2 is None:  # degenerate: info_cost's batched path
        prior, post_cov = np.array(((p11, p12), (p21, p22))), np.array(((q11, q12), (q12, q22)))
        bits2 = float(info_cost(prior, post_cov, validate=False))
    return (q0, q1, q11, q12, q12, q22), bits2, True
