"""The ri_gym environment: cross a known map under drift, paying for metres and bits."""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ri_gym.envs import dynamics
from ri_gym.envs.belief import BeliefFloats, belief_arrays, belief_floats, sense_1d, sense_2d
from ri_gym.envs.config import EnvConfig, EnvConfigError
from ri_gym.envs.draws import NormalDraws
from ri_gym.envs.dynamics import DEFAULT_HORIZON, MapSetup, decode, move, propagate, sense
from ri_gym.envs.features import GeodesicField, heading_cost_names, heading_costs
from ri_gym.envs.physics import Physics
from ri_gym.envs.task import (
    TASK_NAMES,
    draw_alpha,
    goal_margin,
    goal_margin_names,
    task_features,
    with_goal_margin_entries,
    with_heading_cost_entries,
    with_task_entries,
)
from ri_gym.information import check_covariance
from ri_gym.types import Belief, FloatArray

if TYPE_CHECKING:  # pragma: no cover
    from ri_gym.maps.generator import MapPool

__all__ = ["DEFAULT_HORIZON", "RIEnv", "StepInfo"]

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


def _symmetric(upper: tuple[float, ...]) -> FloatArray:
    """The covariance matrix of an upper triangle ``(p,)`` (1-D) or ``(p11, p12, p22)``."""
    if len(upper) == 1:
        return np.array([[upper[0]]])
    p11, p12, p22 = upper
    return np.array([[p11, p12], [p12, p22]])


def _from_setup(name: str, doc: str) -> Any:
    """A read-only attribute of the env that is its map setup's ``name``."""
    return property(lambda env: getattr(env._setup, name), doc=doc)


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
    entry of ``sense_levels`` (absolute), then one per ``relative_sense_levels``. With
    ``allow_noop=False`` "stay" without a sense, the last heading's level 0, is dropped:
    ``Discrete(H * S - 1)``, the stay heading's sense levels one index lower
    (:meth:`discrete_action` maps a heading and a level to the index either way).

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
    ``obs_ray_steps=True`` adds, after the rays over the diagonal, the same rays in step
    lengths (``ray_step_k``, / 2, clipped to ``[0, 1]``: 0.5 means one full move is free).
    ``obs_goal_margin=True`` appends one entry per axis, the goal's margin
    (:func:`ri_gym.envs.task.goal_margin`: how far the mean is inside the box, in reaches of
    the goal's ellipse, / 4, in ``[-1, 1]``; the box is met on an axis at ``>= 1/4``),
    ``obs_heading_costs=True`` then one entry per heading (:func:`ri_gym.envs.features.
    heading_costs`: the cost-to-go its move gains, scaled to ``[-1, 1]``; 1: blocked), and
    ``obs_task=True`` then the task's entries (:mod:`ri_gym.envs.task`).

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
    ``relative_sense_levels``, ``n_headings``, ``allow_stay``, ``allow_noop``, ``action_type``,
    ``continuous_loosest``, ``collision_penalty``, ``timeout_penalty``, ``goal_confidence``,
    ``horizon``, ``noise``, ``substeps``, ``obs_rays``, ``obs_cost_to_go``, ``obs_ray_steps``,
    ``obs_goal_margin``, ``obs_heading_costs``, ``obs_task``, ``obs_clearance``,
    ``geodesic_resolution``, ``render_size``, ``render_fps``. A bad value raises
    ``EnvConfigError`` (a ``ValueError``) at ``make``; a bad map raises ``ri_gym.maps.MapError``.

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
    _physics: Physics  # the true robot, on this episode's map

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

            random_map = cfg.random_map_kwargs() or {}
            try:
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
        self._renderer: Any = None
        self._normals = NormalDraws(probe.dim)  # np_random's normals, drawn ahead
        self._horizon: int | None = cfg.horizon
        self._setup_key = repr(cfg)  # what a pooled map's setup depends on besides the map
        self._alpha_range = cfg.alpha_range()
        self._setup_map(probe)
        self._task_obs = self._task_features()
        space = self._setup.obs.space
        if cfg.obs_goal_margin:
            space = with_goal_margin_entries(space, int(probe.dim))
        if cfg.obs_heading_costs:
            space = with_heading_cost_entries(space, len(self._setup.heading_moves))
        self.observation_space = space if self._task_obs is None else with_task_entries(space)
        self.action_space = self._make_action_space()
        #: The belief in floats (:data:`ri_gym.envs.belief.BeliefFloats`).
        self._belief: BeliefFloats = belief_floats(
            np.asarray(self.map.start.mean, np.float64), np.asarray(self.map.start.cov, np.float64)
        )
        self._elapsed = 0
        self._ep_distance = self._ep_bits = 0.0
        self._trail: list[tuple[FloatArray, FloatArray]] = []
        self._senses: list[tuple[FloatArray, FloatArray]] = []

    # ---------------------------------------------------------------- construction
    map = _from_setup("map", "This episode's map, as the env uses it (``W`` and the goal set).")
    dim = _from_setup("dim", "Dimension of the configuration space (1 or 2).")
    step_length = _from_setup("step_length", "Length of a full move [m].")
    W = _from_setup("W", "Process-noise intensity per metre ``(d, d)`` [m^2/m] (read-only).")
    P_max = _from_setup("P_max", "The goal's covariance bound ``(d, d)`` [m^2] (read-only).")
    chi2 = _from_setup("chi2", "The map's chi^2 safety quantile.")
    n_levels = _from_setup("n_levels", "Discrete sense levels, 0 (\"don't sense\") included.")
    max_step_cost = _from_setup("max_step_cost", "Bound on one step's cost (see \"Rewards\").")
    collision_penalty = _from_setup("collision_penalty", "Penalty of a collision.")
    timeout_penalty = _from_setup("timeout_penalty", "Penalty of a timeout.")

    def _setup_map(self, map_: Any) -> None:
        """Derive everything that depends on the map (again at reset for random maps).

        A pooled map keeps its :class:`~ri_gym.envs.dynamics.MapSetup` (which depends on
        the map, the config and the time limit only) for every env of the process with the
        same settings, and its pymunk space and cost-to-go field for every setting: a
        later reset onto that map finds them and only binds the env's physics to the space.
        """
        shared = self._shared()
        key = ("env_setup", self._setup_key, self._horizon)
        setup = shared.get(key) if shared is not None else None
        if setup is None:
            field_key = ("geodesic_field", self.config.geodesic_resolution,
                         self.config.goal_confidence)
            space = field = None
            if shared is not None:
                space, field = shared.get("pymunk_space"), shared.get(field_key)
            setup = dynamics.derive_setup(map_, self.config, self._horizon, space=space,
                                          field=field)
            if shared is not None:
                shared[key] = setup
                shared["pymunk_space"] = setup.space
                if setup.field is not None:
                    shared[field_key] = setup.field
        self._setup: MapSetup = setup
        self._field: GeodesicField | None = setup.field
        if "_physics" in self.__dict__:  # not the first map: keep the robot's query structs
            self._physics.rebind(setup.map, setup.space)
        else:
            m = setup.map
            self._physics = Physics(np.asarray(m.bounds, dtype=np.float64), m.obstacles,
                                    float(m.robot_radius), self.config.substeps, space=setup.space)
        if self._renderer is not None:
            self._renderer.set_map(setup.map)

    def _shared(self) -> dict[Any, Any] | None:
        """What this episode's pooled map shares with every env of the process, or ``None``."""
        if self._pool is None or self._map_seed is None:
            return None
        return self._pool.derived(self._map_seed)

    def _make_action_space(self) -> spaces.Space:
        d, cfg = self.dim, self.config
        if cfg.action_type == "discrete":
            return spaces.Discrete(len(self._setup.commands))
        if cfg.action_type == "continuous":
            return spaces.Box(-1.0, 1.0, shape=(d + 1,), dtype=np.float32)
        b = np.asarray(self.map.bounds, dtype=np.float64)
        scale = 10.0 * float(np.max(b[:, 1] - b[:, 0]))
        n_chol = d * (d + 1) // 2
        low = np.concatenate([b[:, 0], [0.0], np.full(n_chol, -scale)])
        high = np.concatenate([b[:, 1], [1.0], np.full(n_chol, scale)])
        return spaces.Box(low, high, dtype=np.float64)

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
        self._physics.set_position(position)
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
        return Belief(*belief_arrays(self._belief))

    @property
    def true_position(self) -> FloatArray:
        """The true position (a copy; truth, for analysis only)."""
        return self._physics.position

    @property
    def alpha_range(self) -> tuple[float, float] | None:
        """``(lo, hi)`` when every reset draws ``alpha`` (``random_map``'s), else ``None``."""
        return self._alpha_range

    def _task_features(self) -> np.ndarray | None:
        """The observation's task entries for this episode (``None`` without ``obs_task``)."""
        if not self.config.obs_task:
            return None
        return task_features(self.map, self.alpha, self.step_length)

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
        # sized for this episode's alpha (an env whose resets draw it keeps it)
        self._setup = dynamics.with_horizon(self._setup, self.config, steps, alpha=self.alpha)
        shared = self._shared()
        if shared is not None:  # the next reset onto this map finds it
            shared.setdefault(("env_setup", self._setup_key, steps), self._setup)

    def geodesic_field(self) -> GeodesicField:
        """The geodesic cost-to-go of this episode's map (built once per map).

        Routes keep ``2 sqrt(chi2 lambda_max(P_max))`` away from walls where they can.
        """
        if self._field is None:
            # a pooled map keeps its field (which depends on the map only, not on W)
            shared = self._shared()
            key = ("geodesic_field", self.config.geodesic_resolution, self.map.goal.confidence)
            self._field = shared.get(key) if shared is not None else None
            if self._field is None:
                self._field = dynamics.geodesic_field(
                    self.map, self._physics, self.config.geodesic_resolution
                )
                if shared is not None:
                    shared[key] = self._field
        return self._field

    def route_field(self, points: FloatArray, offsets: FloatArray) -> GeodesicField:
        """The cost-to-go of "reach the route through ``points``, then follow it".

        A :class:`GeodesicField` of this map (the grid and wall weights of
        :meth:`geodesic_field`) seeded at ``points`` with ``offsets``, the route's remaining
        cost at each (not cached: a route is the caller's).
        """
        return dynamics.geodesic_field(self.map, self._physics, self.config.geodesic_resolution,
                                       seeds=(points, offsets))

    @property
    def n_headings(self) -> int:
        """Number of discrete headings, "stay" included."""
        return len(self._setup.moves)

    def moves(self) -> list[FloatArray]:
        """The displacement of each discrete heading [m] (copies)."""
        return [u.copy() for u in self._setup.moves]

    def command(self, action: Any) -> tuple[FloatArray, FloatArray | None]:
        """What ``action`` commands from the current belief: the move and the sense target.

        The env's own decoding (stage 1 of a step, "Action Space"), before the move: the
        displacement ``u`` [m] of shape ``(d,)`` and the covariance an absolute sense
        targets (``None`` when the action does not sense, or senses at a discrete level
        whose target :meth:`level_target` resolves after the move). A policy wrapper such as
        :class:`~ri_gym.evaluation.shield.ChiSquareShield` reads a continuous action here.

        Raises:
            ValueError: For an action outside the action space.
        """
        cmd = decode(self._setup, action, self._belief)
        u = np.array([cmd.ux, cmd.uy][: self.dim], dtype=np.float64)
        return u, None if cmd.target is None else _symmetric(cmd.target)

    def observation_names(self) -> list[str]:
        """Name of each observation entry, in order."""
        names = self._setup.obs.names()
        if self.config.obs_goal_margin:
            names += goal_margin_names(self._setup.dim)
        if self.config.obs_heading_costs:
            names += heading_cost_names(len(self._setup.heading_moves))
        return names + (list(TASK_NAMES) if self._task_obs is not None else [])

    def discrete_action(self, heading: int, level: int) -> int:
        """The discrete action for a heading index and a sense-level index."""
        if not (0 <= heading < self.n_headings and 0 <= level < self.n_levels):
            raise ValueError(f"no discrete action for heading {heading}, level {level}")
        index = heading * self.n_levels + level
        if self.config.allow_stay and not self.config.allow_noop and \
                heading == self.n_headings - 1:
            if level == 0:
                raise ValueError('no discrete action for "stay" without a sense '
                                 "(allow_noop=False)")
            index -= 1
        return index

    def action_masks(self) -> np.ndarray:
        """Which discrete actions change something now (sb3-contrib's ``MaskablePPO`` reads it).

        ``False`` for "stay" with no sense (the no-op, when ``allow_noop``) and for "stay"
        with a sense that takes no measurement because the belief already meets its target
        (:func:`ri_gym.envs.belief.sense_1d` / ``sense_2d`` return ``None``): such an action
        leaves the belief, the robot and the cost as they are, so a deterministic policy
        that picks it picks it again and stands still until the timeout. Every move and
        every sense that measures stays ``True``. Without "stay" every action is allowed.

        Returns:
            ``bool`` array of shape ``(action_space.n,)``.

        Raises:
            ValueError: For an action type other than ``"discrete"``.
        """
        if self.config.action_type != "discrete":
            raise ValueError(f"action masks need discrete actions, not "
                             f"action_type={self.config.action_type!r}")
        space = self.action_space
        assert isinstance(space, spaces.Discrete)
        mask = np.ones(int(space.n), dtype=np.bool_)
        if not self.config.allow_stay:
            return mask
        setup, b = self._setup, self._belief
        stay = self.n_headings - 1
        prior = (b[1],) if self.dim == 1 else (b[2], b[3], b[5])  # P's upper triangle
        for level in range(self.n_levels):
            if level == 0:  # "stay" without a sense (the no-op)
                if self.config.allow_noop:
                    mask[self.discrete_action(stay, 0)] = False
                continue
            T = dynamics.sense_target(setup, level, prior)  # as the step's sense takes it
            if self.dim == 1:
                measures = sense_1d(b[0], b[1], T[0], b[0], None) is not None
            else:
                measures = sense_2d(b[0], b[1], b[2], b[3], b[5], T[0], T[1], T[2], b[0],
                                    b[1], None) is not None
            if not measures:
                mask[self.discrete_action(stay, level)] = False
        return mask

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
        P = np.asarray(P_prior, dtype=np.float64)
        upper = (float(P[0, 0]),) if self.dim == 1 else (P[0, 0], P[0, 1], P[1, 1])
        return _symmetric(dynamics.sense_target(self._setup, level,
                                                tuple(float(t) for t in upper)))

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
        mean, cov = np.asarray(mean, np.float64), np.asarray(cov, np.float64)
        obs = self._setup.obs(self._physics, mean, cov)[0]
        return self._with_extra_entries(obs, mean, cov)

    def _with_extra_entries(self, obs: np.ndarray, mean: FloatArray, cov: FloatArray
                            ) -> np.ndarray:
        """``obs`` with the goal margin, heading cost and task entries appended (as set)."""
        if self.config.obs_goal_margin:
            obs = np.concatenate((obs, goal_margin(self.map.goal, mean, cov)))
        if self.config.obs_heading_costs:
            assert self._field is not None
            obs = np.concatenate((obs, heading_costs(self._field, self._physics, mean,
                                                     self._setup.heading_moves)))
        return obs if self._task_obs is None else np.concatenate((obs, self._task_obs))

    # -------------------------------------------------------------------- episode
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
            self._setup = dynamics.with_horizon(self._setup, self.config, self._horizon,
                                                alpha=self.alpha)
        if self._pool is not None and self.config.obs_task:
            self._task_obs = self._task_features()
        start = self.map.start
        mean = np.array(start.mean, dtype=np.float64)
        x0 = mean
        if self.config.noise:
            L0 = self._setup.start_chol
            for _ in range(_START_TRIES):
                x = mean + L0 @ np.array(self._normal_rows(1)[0])
                if self._physics.is_free(x):
                    x0 = x
                    break
        self._physics.set_position(x0)
        self._belief = belief_floats(mean, np.asarray(start.cov, dtype=np.float64))
        self._elapsed = 0
        self._ep_distance = self._ep_bits = 0.0
        self._trail, self._senses = [], []
        obs, clearance = self._setup.obs.observe(self._physics, self._belief)
        obs, *_, info = self._finish(obs, clearance, 0.0, 0.0, False, False, False)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Move (and maybe sense); see the class docstring for the dynamics and reward.

        The stages of :mod:`ri_gym.envs.dynamics`, each written once for every dimension,
        action type and render mode: decode, move, propagate, sense, observe, finish.
        """
        setup, physics, draw = self._setup, self._physics, self._normal_rows
        cmd = decode(setup, action, self._belief)
        cmd, collision, xi = move(setup, physics, cmd, draw)
        belief = propagate(setup, self._belief, cmd, physics, collision)
        bits, sensed = 0.0, False
        if cmd.senses and not collision:  # a crash does not sense
            belief, bits, sensed = sense(setup, belief, cmd, physics, xi, draw)
        self._belief = belief
        self._elapsed += 1
        obs, clearance = setup.obs.observe(physics, belief)
        out = self._finish(obs, clearance, cmd.length, bits, collision, sensed, not collision)
        if self.render_mode == "human":
            self.render()
        return out

    def _finish(
        self,
        obs: np.ndarray,
        clearance: float,
        dist: float,
        bits: float,
        collision: bool,
        sensed: bool,
        goal: bool,
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Stage 6: the step's penalty, reward and info (see "Rewards" and "Info").

        ``goal``: whether the belief may have reached the goal (not at a reset or a crash).
        """
        setup = self._setup
        belief = self._belief
        mean, cov = belief_arrays(belief)  # info's own arrays
        if (self._task_obs is not None or self.config.obs_goal_margin
                or self.config.obs_heading_costs):
            obs = self._with_extra_entries(obs, mean, cov)
        if self.render_mode:  # what render() draws
            if sensed:
                self._senses.append((mean.copy(), cov.copy()))
            self._trail.append((mean.copy(), cov.copy()))
        success = (
            goal
            and setup.in_goal_box(belief[0], belief[1] if setup.dim == 2 else 0.0)
            and setup.map.goal.contains(mean, cov)
        )
        penalty = setup.collision_penalty if collision else 0.0
        timeout = (
            not (collision or success)
            and self._horizon is not None
            and self._elapsed == self._horizon
        )
        if timeout:
            penalty += setup.timeout_penalty
        physics = self._physics
        x = physics.position
        true_in_goal = setup.in_goal_box(physics.x, physics.y)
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
        mean, cov = belief_arrays(self._belief)
        return self._renderer.frame(
            self._physics.position, mean, cov, self._trail, self._senses, self.chi2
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
