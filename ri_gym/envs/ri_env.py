"""The ri_gym environment: cross a known map under drift, paying for metres and bits."""

from __future__ import annotations

import copy
import dataclasses
import math
from typing import TYPE_CHECKING, Any, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ri_gym.envs.belief import executed_fraction, sense_2d, sense_update, waypoint_move
from ri_gym.envs.config import EnvConfig, EnvConfigError
from ri_gym.envs.draws import NormalDraws
from ri_gym.envs.features import GeodesicField, ObservationBuilder
from ri_gym.envs.physics import BrownianIncrements, Physics
from ri_gym.envs.task import TASK_HIGH, TASK_LOW, TASK_NAMES, draw_alpha, task_features
from ri_gym.information import check_covariance, info_cost, info_cost_2x2, propagate
from ri_gym.types import Belief, FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from ri_gym.maps.generator import MapPool

__all__ = ["DEFAULT_HORIZON", "RIEnv", "StepInfo"]

#: Horizon the default penalties are sized for when no ``horizon`` is given.
DEFAULT_HORIZON = 500
#: Tries to draw a collision-free initial true position before using the start mean.
_START_TRIES = 100


#: Info values a deep copy may share (immutable).
_IMMUTABLE = frozenset((float, int, bool, str, type(None), np.float64, np.bool_))


class StepInfo(dict):  # type: ignore[type-arg]
    """The ``info`` dict of a step or reset: a plain ``dict`` with a faster deep copy.

    SB3's ``DummyVecEnv`` deep-copies every env's info at every step; ``copy.deepcopy``
    walks the 16 entries generically (about 14 µs). This copies the arrays, shares the
    immutable numbers and flags, and deep-copies anything else (what wrappers add, e.g.
    ``Monitor``'s ``"episode"``): the same result in about a quarter of the time.
    """

    __slots__ = ()

    def __deepcopy__(self, memo: dict[int, Any]) -> StepInfo:
        out = StepInfo()
        for key, value in self.items():
            kind = type(value)
            if kind in _IMMUTABLE:
                out[key] = value
            elif kind is np.ndarray:
                out[key] = value.copy()
            else:
                out[key] = copy.deepcopy(value, memo)
        return out


def _vec2(a: float, b: float) -> FloatArray:
    """``np.array((a, b))``, built faster (the 2-D step makes three such arrays a step)."""
    x = _EMPTY(2)
    x[0] = a
    x[1] = b
    return x


def _mat2(a: float, b: float, c: float, d: float) -> FloatArray:
    """``np.array(((a, b), (c, d)))``, built faster."""
    x = _EMPTY((2, 2))
    x[0, 0] = a
    x[0, 1] = b
    x[1, 0] = c
    x[1, 1] = d
    return x


_EMPTY = np.empty


def _upper_2x2(T: FloatArray) -> tuple[float, float, float]:
    """``(t11, t12, t22)`` of a 2x2 matrix, as the fast paths' ``.tolist()`` reads it."""
    (t11, t12), (_, t22) = T.tolist()
    return t11, t12, t22


#: What :meth:`RIEnv._setup_map` derives from the map and the settings alone (none of it is
#: changed afterwards): a pooled map keeps it for later resets onto the same map.
_MAP_DERIVED = (
    "map",
    "dim",
    "step_length",
    "W",
    "_W_chol",
    "_W_chol_T",
    "_brownian",
    "P_max",
    "_goal_lo",
    "_goal_hi",
    "_goal_box",
    "chi2",
    "_moves",
    "_move_lengths",
    "n_levels",
    "_abs_targets",
    "_rel_levels",
    "_tightest",
    "_floor_target",
    "max_step_cost",
    "collision_penalty",
    "timeout_penalty",
    "_field",
    "_obs",
    "_fast_step",
    "_start_chol",
    "_moves_xy",
    "_W_f",
    "_abs_targets_f",
    "_floor_f",
)


class _BeliefArray:
    """``RIEnv._mean`` / ``RIEnv._cov``: the belief's array, kept in ``<name>_a``.

    The 2-D fast path of :meth:`RIEnv.step` leaves the belief in floats (``_bf``) and sets
    both arrays to ``None``; reading either builds both from the floats, assigning either
    (after the other was built) makes the arrays the belief again.
    """

    def __set_name__(self, owner: type, name: str) -> None:
        self.slot = name + "_a"

    def __get__(self, env: Any, owner: type | None = None) -> Any:
        if env is None:
            return self
        value = env.__dict__[self.slot]
        if value is None:
            env._arrays_from_floats()
            value = env.__dict__[self.slot]
        return value

    def __set__(self, env: Any, value: FloatArray) -> None:
        if env.__dict__[self.slot] is None:
            env._arrays_from_floats()
        env.__dict__[self.slot] = value
        env._bf = None


class _Decoded(NamedTuple):
    """An action, decoded: the commanded move and what to sense after it."""

    move: FloatArray  # commanded displacement u [m]
    length: float  # |u| [m]
    level: int  # discrete sense level (0: none), resolved after the move by level_target
    target: FloatArray | None  # absolute target covariance (continuous, waypoint), or None
    landing: FloatArray | None  # exact new mean of an arriving waypoint step, or None


class RIEnv(gym.Env):
    r"""Cross a known map under stochastic drift; decide where to go and when to sense.

    ## Description

    A disc robot (pymunk) moves on a known map with obstacles. Every move drifts: the true
    position follows ``x <- x + u + n``, ``n ~ N(0, |u| W)`` (Euler-Maruyama over pymunk
    sub-steps). The agent does not see the true position; it keeps a Gaussian belief
    ``(x_hat, P)`` that a move propagates (``x_hat <- x_hat + u``, ``P <- P + |u| W``) and a
    sense tightens. Travelling costs metres; sensing costs bits, the rationally
    inattentive cost of Stefan et al., "Rationally Inattentive Path-Planning via RRT*".
    The task is to bring the belief into the goal region (mean in the goal box,
    ``P <= P_max``) without the true robot touching an obstacle.

    ## Action Space

    ``action_type="discrete"`` (default): ``Discrete(H * S)``; action ``a`` is heading
    ``a // S`` and sense level ``a % S``. Headings ``0 .. n_headings - 1`` move one
    ``step_length`` at angle ``2 pi h / n_headings`` (1-D: +x, -x); the last heading is
    "stay" (no move) when ``allow_stay``. Sense level 0 is "don't sense"; then one level per
    entry of ``sense_levels`` (absolute), then one per ``relative_sense_levels``.

    ``action_type="continuous"``: ``Box(-1, 1, (d + 1,), float32)`` = (move vector ``v``,
    sense amount ``s``). The move is ``step_length * v / max(1, |v|)``; ``s <= 0`` does not
    sense, ``s in (0, 1]`` senses to ``f(s) P_max`` with
    ``f(s) = continuous_loosest^(1 - s) * min(sense_levels)^s``.

    ``action_type="waypoint"`` (to execute plans exactly):
    ``Box(float64, (d + 1 + d(d+1)/2,))`` = (target position, sense flag, lower-triangular
    Cholesky factor of the target covariance, row by row). The belief mean moves straight
    towards the target by at most ``step_length`` (exactly onto it when it is closer);
    when the step arrives and the flag is ``>= 0.5`` the robot senses to ``L L^T``.
    :meth:`waypoint_action` builds such an action; :func:`ri_gym.envs.belief.waypoint_move`
    tells whether a step arrives.

    ## Observation Space

    ``Box(float32)``, every entry clipped to its bounds. In 2-D with the defaults
    (8 rays, cost-to-go on) it has 29 entries (1-D: 11):

    | Num | Observation | Min | Max |
    |-----|-------------|-----|-----|
    | 0-1 | belief mean, ``2 (x_hat - lo) / (hi - lo) - 1`` | -1 | 1 |
    | 2-4 | ``logm(L^-1 P L^-T) / 8`` (``P_max = L L^T``): xx, yy, sqrt(2) xy | -1 | 1 |
    | 5-6 | goal centre minus mean, over the map extent | -1 | 1 |
    | 7-8 | goal box half-size, over the map extent | 0 | 1 |
    | 9 | clearance of the belief in chi^2 radii (safe iff >= 1), / 4 (``obs_clearance``) | 0 | 1 |
    | 10-17 | rays at angles ``2 pi k / 8``: distance in chi^2 radii along the ray, / 4 | 0 | 1 |
    | 18-25 | the same rays: distance [m] over the map diagonal | 0 | 1 |
    | 26 | geodesic cost-to-go from the mean over the map diagonal, / 4 | 0 | 1 |
    | 27-28 | unit direction of the geodesic route at the mean | -1 | 1 |

    In 1-D: mean (1), log variance (1), goal offset (1), goal half-size (1), clearance (1),
    2 rays in chi^2 radii and 2 in diagonals, cost-to-go (1), route direction (1).
    ``obs_rays`` and ``obs_cost_to_go`` change the layout; :meth:`observation_names` lists it.

    ## Rewards

    Each step gives ``-(distance + alpha * bits) - penalty``: ``distance`` the length [m]
    of the commanded move ``u`` (on a crash, of the part executed before the contact,
    see "Episode End"), ``bits = info_cost(P + distance W, P')`` the information cost
    of the sense from the prior at the moment of sensing to the realised posterior
    (0 without a sense). ``penalty`` is ``collision_penalty`` on a collision and
    ``timeout_penalty`` on the last step of the time limit ``N`` (see "Episode End")
    when the goal is not reached.

    *Bound:* any prior at the moment of sensing, within ``N`` steps, satisfies
    ``P <= P0 + N * step_length * W`` (a sense never loosens, a move adds ``|u| W``), so
    one step costs at most ``c_max = step_length + alpha * b_max`` with
    ``b_max = max(info_cost(P0 + N step_length W, min(sense_levels) P_max),
    d/2 log2(1 / min(relative_sense_levels)))`` (a relative level ``r`` costs exactly
    ``d/2 log2(1/r)`` unless it is floored, and then no more than the tightest level).
    A safe arrival within ``N`` steps thus returns ``> -N * c_max``, while a crash or a
    timeout returns ``<= -penalty``; the default penalty ``2 * N * c_max`` makes them
    strictly worse. The penalties are sized for the time limit that ends the episode
    (``max_step_cost``, ``collision_penalty`` and ``timeout_penalty`` follow ``N``).
    (Waypoint actions may target any covariance, so the bound is for the discrete and
    continuous actions.)

    ## Starting State

    The belief is the map's start ``(x0, P0)``; the true position is drawn from
    ``N(x0, P0)`` (redrawn while it touches an obstacle; ``x0`` itself after 100 tries)
    or equals ``x0`` with ``noise=False``. ``RandomObstacles-v0`` (``random_map``) draws a
    new map at every reset from a seeded pool (:class:`ri_gym.maps.generator.MapPool`): map
    ``i`` is :func:`ri_gym.maps.random_obstacles` of seed ``pool_start + i``, ``i`` drawn
    from ``np_random`` (never the current map again on a reset without ``seed=``); each map
    and its cost-to-go field are built once per process. ``random_map={"pool": None}``
    draws a fresh seed in ``[0, 2^31 - 1)`` at every reset instead.

    ## Episode End

    Terminated when the belief is in the goal region (``info["success"]``) or the true
    robot touches an obstacle or a wall (``info["collision"]``). The goal region is the
    paper's (mean in the box, ``P <= P_max``); with ``goal_confidence=c`` the belief's
    chi^2 ellipse at mass ``c`` must lie in the box too, so a success means the true robot
    is inside with probability at least ``c`` (``info["true_in_goal"]`` says if it is).
    A crash stops the robot at the contact, part ``tau`` of the way through its move (of
    the sub-step path, :func:`ri_gym.envs.belief.executed_fraction`; the robot feels the
    bump, so ``tau`` is known to it). The step then charges ``distance = tau |u|`` and the
    belief follows the executed part: ``x_hat <- x_hat + tau u``, ``P <- P + tau |u| W``;
    it does not sense (0 bits).

    Truncated by the time limit ``N`` (:attr:`horizon`): the timeout penalty falls on
    step ``N`` (``info["timeout"]``). The env itself always returns ``truncated=False``
    (Gymnasium's convention); the wrappers truncate. ``gymnasium.make`` wraps every id
    in ``TimeLimit`` and then :class:`ri_gym.envs.SyncedTimeLimit`, which tells the env
    the limit and truncates at it, so ``N`` is the smallest of the registered
    ``max_episode_steps``, the ``max_episode_steps=`` given to ``make`` and the
    ``horizon=`` keyword. A ``TimeLimit`` you add yourself outside is invisible to the
    env: use :class:`ri_gym.envs.SyncedTimeLimit` in its place (same arguments), or pass
    ``horizon=`` as well.

    ## Arguments

    Every field of :class:`ri_gym.envs.config.EnvConfig` is a keyword argument of
    ``gymnasium.make``, plus ``render_mode`` (``"rgb_array"`` or ``"human"``): ``map``,
    ``random_map``, ``alpha``, ``W``, ``step_length``, ``sense_levels``,
    ``relative_sense_levels``, ``n_headings``, ``allow_stay``, ``action_type``,
    ``continuous_loosest``, ``collision_penalty``, ``timeout_penalty``, ``goal_confidence``,
    ``horizon``, ``noise``, ``substeps``, ``obs_rays``, ``obs_cost_to_go``, ``geodesic_resolution``,
    ``render_size``, ``render_fps``. A bad value raises ``EnvConfigError`` (a
    ``ValueError``) at ``make``; a bad map raises ``ri_gym.maps.MapError``.

    ## Sensing

    A step is the paper's move-and-sense edge: first the move, then (maybe) one
    measurement at the new position, from the prior ``P_hat = P + |u| W``. A sense
    targets a covariance ``T``: ``f P_max`` for an absolute level, ``r P_hat`` for a
    relative one (``r`` times the prior *at the moment of sensing*, after the move;
    floored at the tightest absolute level, see :meth:`level_target`). A measurement
    only shrinks the covariance, so it realises the posterior ``Q``, the largest
    covariance below both ``P_hat`` and ``T``
    (:func:`ri_gym.envs.belief.realisable_posterior`). The measurement
    ``y = x + v``, ``v ~ N(0, R)``, ``R = (Q^-1 - P_hat^-1)^-1``, is drawn around the
    *true* position and the belief takes the Kalman update, so the true position stays
    consistent with the belief. Draw order (all from ``np_random``): a step that moves
    draws its sub-steps' noise ``(substeps, d)`` and, when its action asks for a sense,
    the measurement's ``(d,)`` right after, in one call, before the move (also when the
    move then crashes and no sense happens); a sense without a move draws at the sense.
    (The env takes these normals from ``np_random`` a block at a time, the same numbers
    in the same order; ``np_random`` is synced whenever it is read: see
    :mod:`ri_gym.envs.draws`.)
    The tightest absolute level brings any covariance under ``P_max`` in one sense:
    success is reachable by construction.

    ## Information Cost

    ``bits = info_cost(P_hat, Q)`` from :mod:`ri_gym.information`, for every action type
    and level: ``1/2 sum_i log2 max(1, 1/lambda_i)``, ``lambda_i`` the generalized
    eigenvalues of ``Q v = lambda P_hat v``. So every step satisfies
    ``info["bits"] == info_cost(P_before + info["distance"] W, P_after)``.

    ## Info

    Agent-knowable (the belief, the known map, the costs and events the robot feels):
    ``distance``, ``bits``, ``cost`` (``distance + alpha * bits``), ``penalty``,
    ``collision`` (the robot felt a contact; the episode ends), ``success`` (the *belief*
    is in the goal region), ``timeout``, ``sensed``, ``clearance`` (of the belief, in
    chi^2 radii, from the known map: the observation's entry before scaling),
    ``belief_mean``, ``belief_cov``, and the episode's running totals so far
    ``episode_distance``, ``episode_bits``, ``episode_cost`` (what ``Monitor`` logs at the
    end of an episode). Truth, for analysis only (never feed it to a
    policy): ``true_position``, ``true_in_goal`` (the true position is in the goal box).
    The info is a :class:`StepInfo`, a ``dict`` with a faster deep copy; its arrays are
    new at every step (the caller may keep or change them).

    ## Version History

    * v0: Initial version.

    >>> import gymnasium as gym
    >>> import ri_gym
    >>> env = gym.make("ri_gym/DiagonalWall-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, env.action_space
    ((29,), Discrete(45))
    >>> obs, reward, terminated, truncated, info = env.step(0)
    >>> bool(np.isclose(reward, -(info["distance"] + 0.1 * info["bits"]) - info["penalty"]))
    True
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        cfg = EnvConfig.from_kwargs(kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise EnvConfigError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, "
                f"got {render_mode!r}"
            )
        self.config = cfg
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": cfg.render_fps}
        self.alpha = float(cfg.alpha)
        self._pool: MapPool | None = None
        self._map_seed: int | None = None
        if cfg.random_map is not None:
            from ri_gym.maps.generator import MapPool

            try:
                random_map = cfg.random_map_kwargs() or {}
                self._pool = MapPool.from_random_map(
                    {k: v for k, v in random_map.items() if k != "alpha"}
                )
            except ValueError as exc:
                raise EnvConfigError(f"bad random_map arguments: {exc}") from exc
            self._map_seed = self._pool.seed(0)
            try:
                probe = self._pool.map(self._map_seed)
            except TypeError as exc:
                raise EnvConfigError(f"bad random_map arguments: {exc}") from exc
        else:
            from ri_gym.maps import load_map

            probe = load_map(cfg.map)
        if probe.dim not in (1, 2):
            raise EnvConfigError(f"maps must be 1-D or 2-D, got dimension {probe.dim}")
        self._W_override = self._parse_W(cfg.W, probe.dim)
        self._renderer: Any = None
        self._normals = NormalDraws(probe.dim)  # np_random's normals, drawn ahead
        self._horizon: int | None = cfg.horizon
        # what the derived map data depends on besides the map (see _setup_map)
        self._setup_key = (repr(cfg), render_mode, repr(self._W_override))
        self._alpha_range = cfg.alpha_range()
        self._setup_map(probe)
        self._task_obs = self._task_features()
        space = self._obs.space
        self.observation_space = space
        if self._task_obs is not None:
            self.observation_space = spaces.Box(
                np.concatenate((space.low, TASK_LOW)),
                np.concatenate((space.high, TASK_HIGH)),
                dtype=np.float32,
            )
        self.action_space = self._make_action_space()
        self._n_actions = int(getattr(self.action_space, "n", 0))
        # the belief: arrays, or the fast step's floats (see _mean), one of them current
        self._bf: tuple[float, ...] | None = None
        self._mean_a: FloatArray | None = np.array(self.map.start.mean, dtype=np.float64)
        self._cov_a: FloatArray | None = np.array(self.map.start.cov, dtype=np.float64)
        self._elapsed = 0
        self._ep_distance = self._ep_bits = 0.0
        self._trail: list[tuple[FloatArray, FloatArray]] = []
        self._senses: list[tuple[FloatArray, FloatArray]] = []

    # ---------------------------------------------------------------- construction
    @staticmethod
    def _parse_W(W: Any, dim: int) -> FloatArray | None:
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

    def _setup_map(self, map_: Any) -> None:
        """Derive everything that depends on the map (again at reset for random maps).

        A pooled map keeps what it derives (:data:`_MAP_DERIVED`, which depends on the map,
        the config, the render mode and the time limit only) for every env of the process
        with the same settings: a later reset onto that map restores it and only gives the
        env's physics the map's pymunk space.
        """
        shared = self._shared()
        key = ("env_setup", self._setup_key, self._horizon)
        derived = shared.get(key) if shared is not None else None
        if derived is not None:
            self.__dict__.update(derived)
            self._bind_physics(self.map, shared["pymunk_space"])  # type: ignore[index]
            self._obs = derived["_obs"].with_physics(self._physics)
            if self._renderer is not None:
                self._renderer.set_map(self.map)
            return
        self._derive(map_)
        if shared is not None:
            shared[key] = {k: self.__dict__[k] for k in _MAP_DERIVED if k in self.__dict__}

    def _derive(self, map_: Any) -> None:
        """:meth:`_setup_map` from scratch."""
        cfg = self.config
        if self._W_override is not None:
            map_ = dataclasses.replace(map_, W=self._W_override)
        if cfg.goal_confidence is not None:
            from ri_gym.maps import MapError

            try:
                goal = map_.goal.with_confidence(cfg.goal_confidence)
            except MapError as exc:
                raise EnvConfigError(f"goal_confidence: {exc}") from None
            map_ = dataclasses.replace(map_, goal=goal)
        if map_.goal.confidence is not None:
            tightest = min(float(f) for f in cfg.sense_levels) * map_.goal.P_max
            gap = np.linalg.eigvalsh(map_.goal.target_cov - tightest)[0]
            if gap < -1e-12 * float(np.abs(map_.goal.P_max).max()):
                raise EnvConfigError(
                    f"unreachable goal: at confidence {map_.goal.confidence:g} the goal box "
                    f"needs a covariance of {map_.goal.target_cov.tolist()}, tighter than "
                    f"the tightest sense level reaches; add a smaller sense_levels entry"
                )
        self.map = map_
        d = self.dim = int(map_.dim)
        b = np.asarray(map_.bounds, dtype=np.float64)
        ext = b[:, 1] - b[:, 0]
        diag = float(np.linalg.norm(ext))
        goal = map_.goal
        goal_side = float(np.min(np.asarray(goal.max) - np.asarray(goal.min)))
        self.step_length = (
            float(cfg.step_length)
            if cfg.step_length is not None
            else min(diag / 40.0, goal_side / 2.0)
        )
        self.W = np.array(map_.W, dtype=np.float64)
        self._W_chol = np.linalg.cholesky(self.W)
        self._W_chol_T = self._W_chol.T  # a view, as in the original expression
        self._brownian = BrownianIncrements(self._W_chol_T)
        self.P_max = np.array(goal.P_max, dtype=np.float64)
        self._goal_lo = np.asarray(goal.min, dtype=np.float64)
        self._goal_hi = np.asarray(goal.max, dtype=np.float64)
        self._goal_box = list(zip(self._goal_lo.tolist(), self._goal_hi.tolist(), strict=True))
        self.chi2 = float(map_.chi2)
        # headings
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
        self._moves = [self.step_length * h for h in heads]
        self._move_lengths = [float(np.linalg.norm(u)) for u in self._moves]
        self.n_levels = 1 + len(cfg.sense_levels) + len(cfg.relative_sense_levels)
        self._abs_targets = [float(f) * self.P_max for f in cfg.sense_levels]
        self._rel_levels = [float(r) for r in cfg.relative_sense_levels]
        self._tightest = float(min(cfg.sense_levels))
        self._floor_target = self._tightest * self.P_max
        self._size_penalties()
        # physics, cost-to-go field, observation (a pooled map shares its pymunk space)
        shared = self._shared()
        self._bind_physics(map_, shared.get("pymunk_space") if shared is not None else None)
        if shared is not None:
            shared["pymunk_space"] = self._physics.space
        self._field: GeodesicField | None = None
        field = self.geodesic_field() if cfg.obs_cost_to_go else None
        n_rays = cfg.obs_rays if cfg.obs_rays is not None else (2 if d == 1 else 8)
        self._obs = ObservationBuilder(
            map_,
            self._physics,
            n_rays,
            cfg.obs_cost_to_go,
            field,
            exact_clearance=cfg.obs_clearance == "exact",
        )
        # the 2-D discrete fast path of step(): the same constants as floats
        self._fast_step = (  # (SB3's make_vec_env asks for rgb_array by default)
            d == 2
            and cfg.action_type == "discrete"
            and self._obs.fast_2d
            and self.render_mode in (None, "rgb_array")
        )
        self._start_chol = np.linalg.cholesky(np.asarray(map_.start.cov, dtype=np.float64))
        if self._fast_step:
            self._moves_xy = [(float(u[0]), float(u[1])) for u in self._moves]
            self._W_f = tuple(self.W.ravel().tolist())
            self._abs_targets_f = [_upper_2x2(T) for T in self._abs_targets]
            self._floor_f = _upper_2x2(self._floor_target)
        if self._renderer is not None:
            self._renderer.set_map(map_)

    def _bind_physics(self, map_: Any, space: Any) -> None:
        """Put the robot on ``map_``: a pymunk ``space`` of it to share, or ``None``."""
        if space is not None and "_physics" in self.__dict__:  # not the first map
            self._physics.rebind(map_, space)
            return
        bounds = np.asarray(map_.bounds, dtype=np.float64)
        radius = float(map_.robot_radius)
        self._physics: Physics = Physics(
            bounds, map_.obstacles, radius, self.config.substeps, space=space
        )

    def _size_penalties(self) -> None:
        """Size ``max_step_cost`` and the default penalties for the time limit (see "Rewards")."""
        cfg, d = self.config, self.dim
        horizon = self._horizon or DEFAULT_HORIZON
        P_reach = propagate(self.map.start.cov, horizon * self.step_length, self.W)
        b_max = float(info_cost(P_reach, self._floor_target))
        for r in self._rel_levels:  # a relative level r costs exactly info_cost(I, r I)
            b_max = max(b_max, float(info_cost(np.eye(d), r * np.eye(d))))
        self.max_step_cost = self.step_length + self.alpha * b_max
        default_penalty = 2.0 * horizon * self.max_step_cost
        self.collision_penalty = float(cfg.collision_penalty or default_penalty)
        self.timeout_penalty = float(cfg.timeout_penalty or self.collision_penalty)

    def _shared(self) -> dict[Any, Any] | None:
        """What this episode's pooled map shares with every env of the process, or ``None``."""
        if self._pool is None or self._map_seed is None:
            return None
        return self._pool.derived(self._map_seed)

    def _task_features(self) -> np.ndarray | None:
        """The observation's task entries for this episode (``None`` without ``obs_task``)."""
        if not self.config.obs_task:
            return None
        return task_features(self.map, self.alpha, self.step_length)

    def _make_action_space(self) -> spaces.Space:
        d, cfg = self.dim, self.config
        if cfg.action_type == "discrete":
            return spaces.Discrete(len(self._moves) * self.n_levels)
        if cfg.action_type == "continuous":
            return spaces.Box(-1.0, 1.0, shape=(d + 1,), dtype=np.float32)
        b = np.asarray(self.map.bounds, dtype=np.float64)
        scale = 10.0 * float(np.max(b[:, 1] - b[:, 0]))
        n_chol = d * (d + 1) // 2
        low = np.concatenate([b[:, 0], [0.0], np.full(n_chol, -scale)])
        high = np.concatenate([b[:, 1], [1.0], np.full(n_chol, scale)])
        return spaces.Box(low, high, dtype=np.float64)

    # ------------------------------------------------------------------ the belief
    # The 2-D step keeps the belief in floats (``_bf``) and builds no arrays for it;
    # reading ``_mean`` or ``_cov`` builds both, assigning either makes the arrays the
    # belief again (see _BeliefArray).
    _mean = _BeliefArray()  # the belief mean (d,)
    _cov = _BeliefArray()  # the belief covariance (d, d)

    def _arrays_from_floats(self) -> None:
        assert self._bf is not None
        m0, m1, p11, p12, p21, p22 = self._bf
        self._mean_a, self._cov_a = _vec2(m0, m1), _mat2(p11, p12, p21, p22)

    # ------------------------------------------------------------------ public API
    def build_pool(self, progress: bool = False) -> int:
        """Build every map of the env's pool now, with what the env derives from each.

        A ``RandomObstacles`` reset builds its map, and the map's cost-to-go field, the
        first time it draws it (milliseconds each), and finds it built after that (about
        0.1 ms). Building the whole pool up front gives every reset the cached time from
        the start: before timing steps, or before forking vector-env workers, which then
        share the built maps. The episode under way is untouched (its map is set back).

        Args:
            progress: Show a progress bar.

        Returns:
            The number of maps in the pool (0 for a fixed map or an unbounded pool).
        """
        pool = self._pool
        if pool is None or pool.size is None:
            return 0
        from tqdm.auto import tqdm

        current, position = self._map_seed, self._physics.position
        for i in tqdm(range(pool.size), desc="building maps", unit="map", disable=not progress):
            self._map_seed = pool.seed(i)
            self._setup_map(pool.map(self._map_seed))
        self._map_seed = current
        self._setup_map(pool.map(current))  # type: ignore[arg-type]
        self._physics.set_position(position)  # a map set up from scratch made a new robot
        return pool.size

    @property  # type: ignore[override]
    def np_random(self) -> np.random.Generator:
        """The env's generator (gymnasium's), where drawing each normal when needed leaves it.

        The env draws its normals ahead, a block at a time (:mod:`ri_gym.envs.draws`: the
        same numbers in the same order); reading the generator here first puts it back
        where those draws, one at a time, would have left it.
        """
        self._normals.sync()
        return super().np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        self._normals.sync()
        gym.Env.np_random.fset(self, value)  # type: ignore[attr-defined]

    def _normal_rows(self, n: int) -> list[list[float]]:
        """The next ``n`` rows of ``np_random.standard_normal((n, dim))``, as lists."""
        rng = self._np_random
        if rng is None:  # not seeded yet: gymnasium seeds it on first use
            rng = super().np_random
        return self._normals.rows(rng, n)

    @property
    def belief(self) -> Belief:
        """The current belief (copies)."""
        return Belief(self._mean.copy(), self._cov.copy())

    @property
    def true_position(self) -> FloatArray:
        """The true position (a copy; truth, for analysis only)."""
        return self._physics.position

    @property
    def alpha_range(self) -> tuple[float, float] | None:
        """``(lo, hi)`` when every reset draws ``alpha`` (``random_map``'s), else ``None``."""
        return self._alpha_range

    @property
    def horizon(self) -> int | None:
        """The time limit ``N`` [steps] the timeout penalty falls on (``None``: no limit).

        ``gymnasium.make`` sets it to the limit that ends the episode (see "Episode End").
        """
        return self._horizon

    def set_horizon(self, steps: int | None) -> None:
        """Set the time limit ``N`` and resize the default penalties for it.

        :class:`ri_gym.envs.SyncedTimeLimit` calls this; call it yourself only when some
        other wrapper ends the episodes after ``steps`` steps.

        Args:
            steps: The limit [steps], ``>= 1``, or ``None`` for no limit (penalties are then
                sized for ``DEFAULT_HORIZON`` and no timeout penalty applies).

        Raises:
            ValueError: If ``steps`` is not a positive integer or ``None``.
        """
        if steps is not None:
            if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
                raise ValueError(f"the time limit must be an integer >= 1 or None, got {steps!r}")
            steps = int(steps)
        self._horizon = steps
        self._size_penalties()

    def geodesic_field(self) -> GeodesicField:
        """The geodesic cost-to-go of this episode's map (built once per map).

        Routes keep ``2 sqrt(chi2 lambda_max(P_max))`` away from walls where they can.
        """
        if self._field is None:
            # a pooled map keeps its field (which depends on the map only, not on W)
            shared = self._shared()
            key = ("geodesic_field", self.config.geodesic_resolution, self.map.goal.confidence)
            self._field = shared.get(key) if shared is not None else None
            if self._field is not None:
                return self._field
            ref = 2.0 * math.sqrt(self.chi2 * float(np.linalg.eigvalsh(self.P_max)[-1]))
            physics = self._physics
            target_lo, target_hi = self.map.goal.target_box  # where the goal is met at P_max
            self._field = GeodesicField(
                np.asarray(self.map.bounds, dtype=np.float64),
                lambda pts: physics.clearances(pts, 2.0 * ref),
                target_lo,
                target_hi,
                self.config.geodesic_resolution,
                clearance_ref=ref,
            )
            if shared is not None:
                shared[key] = self._field
        return self._field

    @property
    def n_headings(self) -> int:
        """Number of discrete headings, "stay" included."""
        return len(self._moves)

    def moves(self) -> list[FloatArray]:
        """The displacement of each discrete heading [m] (copies)."""
        return [u.copy() for u in self._moves]

    def observation_names(self) -> list[str]:
        """Name of each observation entry, in order."""
        return self._obs.names() + (list(TASK_NAMES) if self._task_obs is not None else [])

    def discrete_action(self, heading: int, level: int) -> int:
        """The discrete action for a heading index and a sense-level index."""
        if not (0 <= heading < len(self._moves) and 0 <= level < self.n_levels):
            raise ValueError(f"no discrete action for heading {heading}, level {level}")
        return heading * self.n_levels + level

    def level_target(self, level: int, P_prior: FloatArray) -> FloatArray | None:
        """The covariance a sense level targets from ``P_prior`` (``None`` for level 0).

        ``P_prior`` is the prior at the moment of sensing, after the step's move
        (``P + |u| W``); the env calls this with it. A relative level ``r`` targets
        ``r P_prior`` (``d/2 log2(1/r)`` bits) but never below the tightest absolute
        level: when ``r P_prior`` would drop under ``min(sense_levels) P_max`` in some
        direction, it targets ``min(sense_levels) P_max`` instead (so repeated relative
        senses cannot shrink ``P`` towards 0).
        """
        if level == 0:
            return None
        if level <= len(self._abs_targets):
            return self._abs_targets[level - 1]
        r = self._rel_levels[level - 1 - len(self._abs_targets)]
        if r * self._obs.min_relative_eig(P_prior) < self._tightest:
            return self._floor_target
        return r * P_prior

    def waypoint_action(self, target: FloatArray, cov: FloatArray | None) -> np.ndarray:
        """A waypoint action: go to ``target``, then sense to ``cov`` (``None``: no sense)."""
        d = self.dim
        t = np.asarray(target, dtype=np.float64).reshape(d)
        if cov is None:
            return np.concatenate([t, [0.0], np.zeros(d * (d + 1) // 2)])
        P = check_covariance(cov, "waypoint cov")
        if P.shape != (d, d):
            raise ValueError(f"waypoint cov must have shape ({d}, {d}), got {P.shape}")
        L = np.linalg.cholesky(P)
        return np.concatenate([t, [1.0], L[np.tril_indices(d)]])

    def observe(self, mean: FloatArray, cov: FloatArray) -> np.ndarray:
        """The observation of a belief (the known map only; used by the env and by tests)."""
        obs = self._obs(np.asarray(mean, np.float64), np.asarray(cov, np.float64))[0]
        return obs if self._task_obs is None else np.concatenate((obs, self._task_obs))

    # ------------------------------------------------------------------- decoding
    def _discrete_index(self, action: Any) -> int:
        """A discrete action as an ``int``, checked (one clear error for a bad one)."""
        try:
            a = int(action)
            whole = a == action
        except (TypeError, ValueError) as exc:
            raise ValueError(f"action must be an integer, got {action!r}") from exc
        if not whole:
            raise ValueError(f"action must be an integer, got {action!r}")
        if not 0 <= a < self._n_actions:
            raise ValueError(f"action {a} outside Discrete({self._n_actions})")
        return a

    def _decode(self, action: Any) -> _Decoded:
        """The move, the sense (a discrete level or an absolute target) and landing."""
        cfg = self.config
        if cfg.action_type == "discrete":
            h, lvl = divmod(self._discrete_index(action), self.n_levels)
            return _Decoded(self._moves[h], self._move_lengths[h], lvl, None, None)
        act = np.asarray(action, dtype=np.float64).reshape(-1)
        if act.shape != self.action_space.shape or not np.all(np.isfinite(act)):
            raise ValueError(f"action must be a finite array of shape {self.action_space.shape}")
        d = self.dim
        if cfg.action_type == "continuous":
            v = np.clip(act[:d], -1.0, 1.0)
            norm = float(np.sqrt(v @ v))
            u = self.step_length * v / max(1.0, norm)
            s = float(act[d])
            target = None
            if s > 0:
                s = min(s, 1.0)
                f = cfg.continuous_loosest ** (1.0 - s) * self._tightest**s
                target = f * self.P_max
            return _Decoded(u, float(np.sqrt(u @ u)), 0, target, None)
        u, arrives = waypoint_move(self._mean, act[:d], self.step_length)
        target = None
        if arrives and act[d] >= 0.5:
            L = np.zeros((d, d))
            L[np.tril_indices(d)] = act[d + 1 :]
            floor = 1e-6 * math.sqrt(float(np.linalg.eigvalsh(self.P_max)[0]))
            diag = np.diagonal(L).copy()
            L[np.diag_indices(d)] = np.where(np.abs(diag) < floor, floor, diag)
            target = L @ L.T
        # arriving puts the mean exactly on the target (mean + (target - mean) may round)
        landing = act[:d].copy() if arrives else None
        return _Decoded(u, float(np.sqrt(u @ u)), 0, target, landing)

    # -------------------------------------------------------------------- episode
    def _in_goal_box(self, x: FloatArray) -> bool:
        if self.dim == 2:
            x0, x1 = x.tolist()
            return self._in_goal_xy(x0, x1)
        for v, (lo, hi) in zip(x.tolist(), self._goal_box, strict=True):
            if not lo <= v <= hi:
                return False
        return True

    def _in_goal_xy(self, x0: float, x1: float) -> bool:
        """:meth:`_in_goal_box` of the 2-D point ``(x0, x1)``."""
        (lo0, hi0), (lo1, hi1) = self._goal_box
        return lo0 <= x0 <= hi0 and lo1 <= x1 <= hi1

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode (a new map first for ``RandomObstacles``); see "Starting State"."""
        super().reset(seed=seed)
        if self._pool is not None:  # a new map: another one from the pool (see MapPool)
            avoid = None if seed is not None else self._map_seed
            self._map_seed = self._pool.draw(self.np_random, avoid)
            self._setup_map(self._pool.map(self._map_seed))
        if self._alpha_range is not None:  # this episode's alpha, and penalties for it
            self.alpha = draw_alpha(self.np_random, *self._alpha_range)
            self._size_penalties()
        if self._pool is not None and self.config.obs_task:
            self._task_obs = self._task_features()
        start = self.map.start
        self._mean = np.array(start.mean, dtype=np.float64)
        self._cov = np.array(start.cov, dtype=np.float64)
        x0 = self._mean.copy()
        if self.config.noise:
            L0 = self._start_chol
            for _ in range(_START_TRIES):
                x = self._mean + L0 @ np.array(self._normal_rows(1)[0])
                if self._physics.is_free(x):
                    x0 = x
                    break
        self._physics.set_position(x0)
        self._elapsed = 0
        self._ep_distance = self._ep_bits = 0.0
        self._trail = [(self._mean.copy(), self._cov.copy())] if self.render_mode else []
        self._senses = []
        obs, clearance = self._obs(self._mean, self._cov)
        mean, cov = self._mean.copy(), self._cov.copy()
        obs, *_, info = self._finish(obs, clearance, 0.0, 0.0, False, False, False, mean, cov)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Move (and maybe sense); see the class docstring for the dynamics and reward.

        A 2-D env with discrete actions (``rgb_array`` or no rendering) takes the hot path
        written out here: the belief is carried in floats through the step, and every
        float operation is the one :meth:`_step_general` does, in the same order (numpy's
        elementwise ``P + d W`` is ``p_ij + d w_ij``; the sense, the bits and the
        observation are the float cores those functions share), with the same random
        draws in the same order; so both give the same step bit for bit (the tests check
        it). Rare branches (a crash, the goal box) build the arrays and call the same
        functions as the general path.
        """
        if not self._fast_step:
            return self._step_general(action)
        if type(action) is int and 0 <= action < self._n_actions:
            h, level = divmod(action, self.n_levels)  # checked: _discrete_index's own test
        else:
            h, level = divmod(self._discrete_index(action), self.n_levels)
        ux, uy = self._moves_xy[h]
        dist = self._move_lengths[h]
        cfg = self.config
        physics = self._physics
        bf = self._bf
        if bf is None:
            (m0, m1), ((p11, p12), (p21, p22)) = self._mean.tolist(), self._cov.tolist()
        else:
            m0, m1, p11, p12, p21, p22 = bf
        collision = False
        xi_m = None
        if dist > 0:
            k = cfg.substeps
            vx, vy = ux / k, uy / k  # Physics.move's u / substeps
            if cfg.noise:  # the move's draws and, for a sense, the measurement's
                rng = self._np_random or self.np_random  # (gymnasium seeds it on first use)
                rows = self._normals.rows(rng, k + 1 if level else k)
                if level:
                    xi_m = rows.pop()
                steps = self._brownian.steps(rows, math.sqrt(dist / k), vx, vy)
            else:
                steps = [(vx, vy)] * k
            sx, sy = physics.x, physics.y
            collision = physics.move_steps(steps)
            if collision:  # as _step_general: the executed part only
                # the sub-steps are _step_general's increments u / k + noise
                tau = executed_fraction((sx, sy), steps, (physics.x, physics.y))
                ux, uy, dist = tau * ux, tau * uy, tau * dist
        m0, m1 = m0 + ux, m1 + uy
        if not (cfg.noise or collision):
            physics.x, physics.y = m0, m1
        if dist > 0:
            w11, w12, w21, w22 = self._W_f
            p11, p12 = p11 + dist * w11, p12 + dist * w12
            p21, p22 = p21 + dist * w21, p22 + dist * w22
        bits = 0.0
        sensed = False
        if level and not collision:
            n_abs = len(self._abs_targets_f)
            if level <= n_abs:
                t11, t12, t22 = self._abs_targets_f[level - 1]
            else:
                r = self._rel_levels[level - 1 - n_abs]
                if r * self._obs.min_relative_eig_2d(p11, p12, p22) < self._tightest:
                    t11, t12, t22 = self._floor_f
                else:
                    t11, t12, t22 = r * p11, r * p12, r * p22
            if cfg.noise and xi_m is None:  # a sense without a move
                xi_m = self._normal_rows(1)[0]
            post = sense_2d(m0, m1, p11, p12, p22, t11, t12, t22, physics.x, physics.y, xi_m)
            if post is not None:
                q0, q1, q11, q12, q22 = post
                b = info_cost_2x2(p11, p12, p22, q11, q12, q22)
                if b is None:  # degenerate: info_cost's batched path, as _step_general
                    prior = np.array(((p11, p12), (p21, p22)))
                    post_cov = np.array(((q11, q12), (q12, q22)))
                    bits = float(info_cost(prior, post_cov, validate=False))
                else:
                    bits = b
                m0, m1, p11, p12, p21, p22 = q0, q1, q11, q12, q12, q22
                sensed = True
        self._bf = (m0, m1, p11, p12, p21, p22)
        self._mean_a = self._cov_a = None  # the floats are the belief now
        mean, cov = _vec2(m0, m1), _mat2(p11, p12, p21, p22)  # info's own arrays
        if self.render_mode:  # rgb_array: what render() draws, as _step_general keeps it
            if sensed:
                self._senses.append((mean.copy(), cov.copy()))
            self._trail.append((mean.copy(), cov.copy()))
        self._elapsed += 1
        success = False
        if not collision and self._in_goal_xy(m0, m1):
            success = self.map.goal.contains(mean, cov)
        obs, clearance = self._obs.observe_2d(m0, m1, p11, p12, p22)
        return self._finish(obs, clearance, dist, bits, collision, success, sensed, mean, cov)

    def _finish(
        self,
        obs: np.ndarray,
        clearance: float,
        dist: float,
        bits: float,
        collision: bool,
        success: bool,
        sensed: bool,
        mean: FloatArray,
        cov: FloatArray,
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """The step's penalty, reward and info (see "Rewards" and "Info"), after the dynamics.

        ``mean`` and ``cov`` are the belief's arrays that the info hands out (new ones).
        """
        if self._task_obs is not None:
            obs = np.concatenate((obs, self._task_obs))
        penalty = self.collision_penalty if collision else 0.0
        timeout = (
            not (collision or success)
            and self._horizon is not None
            and self._elapsed == self._horizon
        )
        if timeout:
            penalty += self.timeout_penalty
        physics = self._physics
        if self.dim == 2:
            x = _vec2(physics.x, physics.y)  # physics.position
            true_in_goal = self._in_goal_xy(physics.x, physics.y)
        else:
            x = physics.position
            true_in_goal = self._in_goal_box(x)
        alpha = self.alpha
        self._ep_distance += dist
        self._ep_bits += bits
        info = StepInfo({
            "distance": dist,
            "bits": bits,
            "cost": dist + alpha * bits,
            "penalty": penalty,
            "collision": collision,
            "success": success,
            "timeout": timeout,
            "sensed": sensed,
            "true_in_goal": true_in_goal,
            "clearance": clearance,
            "belief_mean": mean,
            "belief_cov": cov,
            "true_position": x,
            "episode_distance": self._ep_distance,
            "episode_bits": self._ep_bits,
            "episode_cost": self._ep_distance + alpha * self._ep_bits,
        })
        reward = -(dist + alpha * bits) - penalty
        return obs, float(reward), bool(collision or success), False, info

    def _step_general(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """:meth:`step` for every dimension, action type and render mode."""
        u, dist, level, target, landing = self._decode(action)
        noise = None
        xi_m = None
        if self.config.noise and dist > 0:
            # the move's draws and, when the action senses, the measurement's (see "Sensing")
            k = self.config.substeps
            senses = bool(level) or target is not None
            xi = np.array(self._normal_rows(k + senses))
            if senses:
                xi, xi_m = xi[:k], xi[k]
            noise = self._brownian(xi, math.sqrt(dist / k))
        start = self._physics.position if dist > 0 else None
        collision = self._physics.move(u, noise) if dist > 0 else False
        if collision:  # stopped at the contact: charge and propagate the executed part only
            assert start is not None
            k = self.config.substeps
            increments = np.broadcast_to(u / k, (k, self.dim))
            if noise is not None:
                increments = increments + noise
            tau = executed_fraction(start, increments, self._physics.position)
            u, dist, landing = tau * u, tau * dist, None
        mean, cov = self._mean, self._cov  # the belief's arrays, read once
        mean = mean + u if landing is None else landing
        if not (self.config.noise or collision):
            self._physics.set_position(mean)  # identical, not just equal up to rounding
        if dist > 0:
            cov = propagate(cov, dist, self.W)
        if level and not collision:  # a discrete level: target from the prior when sensing
            target = self.level_target(level, cov)
        bits = 0.0
        sensed = False
        if target is not None and not collision:
            # the one path for every action type and level: bits = info_cost(prior, posterior)
            if self.config.noise and xi_m is None:  # a sense without a move
                xi_m = np.array(self._normal_rows(1)[0])
            upd = sense_update(mean, cov, target, self._physics.position, xi_m)
            if upd.informative:
                bits = float(info_cost(cov, upd.cov, validate=False))
                mean, cov = upd.mean, upd.cov
                sensed = True
            if sensed and self.render_mode:
                self._senses.append((mean.copy(), cov.copy()))
        if self.render_mode:
            self._trail.append((mean.copy(), cov.copy()))
        self._mean_a, self._cov_a, self._bf = mean, cov, None
        self._elapsed += 1
        success = False
        if not collision and self._in_goal_box(mean):
            success = self.map.goal.contains(mean, cov)
        obs, clearance = self._obs(mean, cov)
        mean, cov = mean.copy(), cov.copy()
        out = self._finish(obs, clearance, dist, bits, collision, success, sensed, mean, cov)
        if self.render_mode == "human":
            self.render()
        return out

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        """A frame (``rgb_array``), or draw to the window (``human``)."""
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode; "
                'pass render_mode="rgb_array" or "human" to gymnasium.make.'
            )
            return None
        if self._renderer is None:
            from ri_gym.envs.rendering import Renderer

            self._renderer = Renderer(
                self.map,
                self.config.render_size,
                self.render_mode == "human",
                self.config.render_fps,
            )
        return self._renderer.frame(
            self._physics.position, self._mean, self._cov, self._trail, self._senses, self.chi2
        )

    def close(self) -> None:
        """Release the rendering window/figure."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        self._normals.sync()  # the generator as the draws one at a time leave it
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state
