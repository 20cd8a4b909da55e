"""The numpy formulation of the env's dynamics: the oracle the library's float stages match.

The library (:mod:`ri_gym.envs.dynamics`) carries the belief in floats through one
implementation of each stage. This module is the same step written with numpy arrays, the
way the model reads (``x_hat + u``, ``P + |u| W``, ``scale * (xi @ W_chol^T)``, the
observation entry by entry): :class:`OracleEnv` steps an :class:`~ri_gym.envs.RIEnv`'s
true robot with it, and the tests check both give the same step bit for bit. It shares with
the library only what is not the step's formulation: the map's derived data (the setup),
the physics queries (:class:`~ri_gym.envs.physics.Physics`), the random draws, and the
public cost and sense functions the docstring names (``info_cost``, ``sense_update``).

Tests get it through the ``dynamics_oracle`` fixture (``conftest.py``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ri_gym.envs.belief import SenseUpdate, executed_fraction, sense_update, waypoint_move
from ri_gym.envs.features import CLEARANCE_MAX, COST_TO_GO_MAX, LOG_SCALE, RAY_CHI_MAX
from ri_gym.information import info_cost, propagate


# ------------------------------------------------------------------------ the pieces
def brownian(W_chol_T: np.ndarray, xi: np.ndarray, scale: float) -> np.ndarray:
    """The noise increments ``(substeps, d)`` of a move: ``scale * (xi @ W_chol^T)``."""
    return scale * (xi @ W_chol_T)


def move(physics: Any, u: np.ndarray, noise: np.ndarray | None) -> bool:
    """Move ``physics``' robot by ``u`` in its sub-steps ``u / K + noise_j``; ``True`` on a hit."""
    k = physics.substeps
    inc = np.broadcast_to(np.asarray(u, np.float64) / k, (k, len(u)))
    if noise is not None:
        inc = inc + np.asarray(noise, np.float64)
    steps = [(row[0], row[1] if len(row) == 2 else 0.0) for row in inc.tolist()]
    return bool(physics.move_steps(steps))


def sense_update_reference(
    mean: np.ndarray, P_prior: np.ndarray, P_target: np.ndarray, x_true: np.ndarray,
    xi: np.ndarray | None,
) -> SenseUpdate:
    """The Kalman update of ``sense_update`` by eigendecomposition (any dimension)."""
    from ri_gym.envs.belief import NO_INFO_RTOL

    L = np.linalg.cholesky(P_prior)
    S = np.linalg.inv(L) @ P_target @ np.linalg.inv(L).T
    lam, V = np.linalg.eigh(0.5 * (S + S.T))
    D = np.minimum(lam, 1.0)
    if D.min() >= 1.0 - NO_INFO_RTOL:
        return SenseUpdate(mean, P_prior, informative=False)
    M = L @ V
    Q = (M * D) @ M.T
    Q = 0.5 * (Q + Q.T)
    K = (M * (1.0 - D)) @ (V.T @ np.linalg.inv(L))  # K = I - Q P^-1
    new_mean = mean + K @ (x_true - mean)
    if xi is not None:
        new_mean = new_mean + M @ (np.sqrt(np.maximum(D - D * D, 0.0)) * xi)
    return SenseUpdate(new_mean, Q)


def _whitened(builder: Any, cov: list[list[float]]) -> tuple[float, float, float]:
    """``(s11, s12, s22)`` of ``S = L^-1 P L^-T`` (``P_max = L L^T``) of a 2x2 ``P``."""
    (p11, p12), (_, p22) = cov
    w11, w21, w22 = builder._white  # L^-1 = [[w11, 0], [w21, w22]]
    a = w11 * w11 * p11
    b = w11 * (w21 * p11 + w22 * p12)
    c = w21 * w21 * p11 + 2.0 * w21 * w22 * p12 + w22 * w22 * p22
    return a, b, c


def _log_cov_2d(builder: Any, cov: list[list[float]]) -> tuple[float, float, float]:
    """``logm(L^-1 P L^-T) / LOG_SCALE`` (``P_max = L L^T``), unclipped, of a 2x2 ``P``."""
    a, b, c = _whitened(builder, cov)
    mid, rad = 0.5 * (a + c), math.hypot(0.5 * (a - c), b)
    l1, l2 = mid + rad, max(mid - rad, 1e-300)
    g1, g2 = math.log(l1), math.log(l2)
    if rad > 1e-15 * mid:
        cos2, sin2 = (0.5 * (a - c)) / rad, b / rad  # cos(2t), sin(2t) of the major axis
    else:
        cos2, sin2 = 1.0, 0.0
    gm, gd = 0.5 * (g1 + g2), 0.5 * (g1 - g2)
    xx, yy, xy = gm + gd * cos2, gm - gd * cos2, gd * sin2 * math.sqrt(2.0)
    return xx / LOG_SCALE, yy / LOG_SCALE, xy / LOG_SCALE


def observation(builder: Any, physics: Any, mean: np.ndarray, cov: np.ndarray
                ) -> tuple[np.ndarray, float]:
    """The observation vector (float32, clipped to the Box) and the clearance, in steps."""
    d = builder.dim
    m = mean.tolist()
    if d == 2:
        cov_l = cov.tolist()
        (lo0, lo1), (e0, e1), (g0, g1) = builder._lo_l, builder._ext_l, builder._goal_c
        m0, m1 = m
        out = [2.0 * (m0 - lo0) / e0 - 1.0, 2.0 * (m1 - lo1) / e1 - 1.0]
        out += _log_cov_2d(builder, cov_l)
        out += ((g0 - m0) / e0, (g1 - m1) / e1)
    else:
        (m0,), (lo0,), (e0,), (g0,) = m, builder._lo_l, builder._ext_l, builder._goal_c
        c00 = float(cov[0, 0])
        out = [2.0 * (m0 - lo0) / e0 - 1.0, math.log(c00 * builder._white1_sq) / LOG_SCALE]
        out.append((g0 - m0) / e0)
    out += builder._goal_half
    rays: list[float] = []
    ray_m: list[float] = []
    if builder.n_rays:
        dist = physics.ray_distances(mean, builder._ray_dirs, builder.diag)
        if d == 1:
            r = math.sqrt(builder.chi2 * c00)
            rays = [v / r for v in dist]
        else:
            (a, b), (_, c) = cov_l
            det = a * c - b * b
            # e^T P^-1 e with P^-1 = adj(P) / det; distance over the chi^2 radius
            chi2 = builder.chi2
            rays = [
                v / math.sqrt(chi2 / ((c * ex * ex - 2.0 * b * ex * ey + a * ey * ey) / det))
                for v, (ex, ey) in zip(dist, builder._ray_dirs, strict=True)
            ]
        ray_m = [v * (1.0 / builder.diag) for v in dist]
    if builder.exact_clearance or not rays:
        clearance = float(builder.checker.mahalanobis_clearance(mean, cov))
    else:
        clearance = min(rays)
    out.append(clearance / CLEARANCE_MAX)
    out += [v / RAY_CHI_MAX for v in rays]
    out += ray_m
    if builder.cost_to_go:
        value, direction = builder.field.value_direction(mean)
        out.append(value / builder.diag / COST_TO_GO_MAX)
        out += direction
    vec = np.array(out, dtype=np.float32)  # clipped after the cast (the bounds are exact)
    low, high = builder.bounds()
    return np.minimum(np.maximum(vec, low), high), clearance


def min_relative_eig(builder: Any, P: np.ndarray) -> float:
    """Smallest generalized eigenvalue of ``P v = lambda P_max v``.

    In closed form from the whitened ``S = L^-1 P L^-T`` (``P_max = L L^T``), the same
    floats as the observation's log-covariance: a relative level's floor compares it with
    ``min(sense_levels)``, and ties (Corridor1D's round numbers make some) must fall alike.
    """
    if P.shape == (1, 1):
        return float(P[0, 0]) * builder._white1_sq
    a, b, c = _whitened(builder, P.tolist())
    return 0.5 * (a + c) - math.hypot(0.5 * (a - c), b)


def level_target(setup: Any, config: Any, level: int, P_prior: np.ndarray) -> np.ndarray:
    """The covariance a discrete level ``>= 1`` targets from ``P_prior``: the env's docstring."""
    P_max = np.asarray(setup.P_max)
    absolute = [float(f) * P_max for f in config.sense_levels]
    if level <= len(absolute):
        return absolute[level - 1]
    r = float(config.relative_sense_levels[level - 1 - len(absolute)])
    tightest = float(min(config.sense_levels))
    if r * min_relative_eig(setup.obs, P_prior) < tightest:
        return tightest * P_max
    return r * P_prior


# ------------------------------------------------------------------------- the step
class OracleEnv:
    """Steps an :class:`~ri_gym.envs.RIEnv` (unwrapped) with the numpy formulation.

    It keeps its own belief (arrays), episode totals, trail and senses, and moves the env's
    true robot and takes the env's draws; :meth:`reset` is the env's.
    """

    def __init__(self, env: Any) -> None:
        self.env = env
        self.trail: list[tuple[np.ndarray, np.ndarray]] = []
        self.senses: list[tuple[np.ndarray, np.ndarray]] = []

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        """The env's reset; the oracle takes its belief from there."""
        obs, info = self.env.reset(**kwargs)
        start = self.env.map.start
        self.mean = np.array(start.mean, dtype=np.float64)
        self.cov = np.array(start.cov, dtype=np.float64)
        self.elapsed, self.ep_distance, self.ep_bits = 0, 0.0, 0.0
        self.trail = [(self.mean.copy(), self.cov.copy())] if self.env.render_mode else []
        self.senses = []
        return obs, info

    def decode(self, action: Any) -> tuple[np.ndarray, float, int, np.ndarray | None,
                                           np.ndarray | None]:
        """``(u, |u|, level, target, landing)`` of an action (see "Action Space")."""
        env, cfg = self.env, self.env.config
        d = env.dim
        if cfg.action_type == "discrete":
            a = int(action)
            assert a == action and 0 <= a < env.action_space.n
            h, lvl = divmod(a, env.n_levels)
            u = env.moves()[h]
            return u, float(np.linalg.norm(u)), lvl, None, None
        act = np.asarray(action, dtype=np.float64).reshape(-1)
        if cfg.action_type == "continuous":
            v = np.clip(act[:d], -1.0, 1.0)
            u = env.step_length * v / max(1.0, float(np.sqrt(v @ v)))
            s = float(act[d])
            target = None
            if s > 0:
                s = min(s, 1.0)
                tightest = float(min(cfg.sense_levels))
                target = cfg.continuous_loosest ** (1.0 - s) * tightest**s * env.P_max
            return u, float(np.sqrt(u @ u)), 0, target, None
        u, arrives = waypoint_move(self.mean, act[:d], env.step_length)
        target = None
        if arrives and act[d] >= 0.5:
            L = np.zeros((d, d))
            L[np.tril_indices(d)] = act[d + 1:]
            floor = 1e-6 * math.sqrt(float(np.linalg.eigvalsh(env.P_max)[0]))
            diag = np.diagonal(L).copy()
            L[np.diag_indices(d)] = np.where(np.abs(diag) < floor, floor, diag)
            target = L @ L.T
        return u, float(np.sqrt(u @ u)), 0, target, act[:d].copy() if arrives else None

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One step: decode, move, propagate, sense, observe, finish, in arrays."""
        env, cfg = self.env, self.env.config
        setup, physics = env._setup, env._physics
        u, dist, level, target, landing = self.decode(action)
        senses = bool(level) or target is not None
        noise = xi_m = None
        k = cfg.substeps
        if cfg.noise and dist > 0:  # the move's draws, then the measurement's, in one call
            xi = np.array(env._normal_rows(k + senses))
            if senses:
                xi, xi_m = xi[:k], xi[k]
            noise = brownian(setup.brownian.W_chol_T, xi, math.sqrt(dist / k))
        collision = False
        if dist > 0:
            start = physics.position
            collision = move(physics, u, noise)
            if collision:  # stopped at the contact: the executed part only
                inc = np.broadcast_to(u / k, (k, env.dim)) + (0.0 if noise is None else noise)
                tau = executed_fraction(start, inc, physics.position)
                u, dist, landing = tau * u, tau * dist, None
        mean = self.mean + u if landing is None else landing
        cov = self.cov
        if not (cfg.noise or collision):
            physics.set_position(mean)
        if dist > 0:
            cov = propagate(cov, dist, env.W)
        if level and not collision:
            target = level_target(setup, cfg, level, cov)
        bits, sensed = 0.0, False
        if target is not None and not collision:
            if cfg.noise and xi_m is None:  # a sense without a move
                xi_m = np.array(env._normal_rows(1)[0])
            upd = sense_update(mean, cov, target, physics.position, xi_m)
            if upd.informative:
                bits = float(info_cost(cov, upd.cov, validate=False))
                mean, cov, sensed = upd.mean, upd.cov, True
        self.mean, self.cov = mean, cov
        if env.render_mode:
            if sensed:
                self.senses.append((mean.copy(), cov.copy()))
            self.trail.append((mean.copy(), cov.copy()))
        self.elapsed += 1
        goal = env.map.goal
        success = bool(
            not collision
            and np.all(mean >= goal.min) and np.all(mean <= goal.max)
            and goal.contains(mean, cov)
        )
        obs, clearance = observation(setup.obs, physics, mean, cov)
        penalty = env.collision_penalty if collision else 0.0
        timeout = not (collision or success) and self.elapsed == env.horizon
        penalty += env.timeout_penalty if timeout else 0.0
        x = physics.position
        self.ep_distance += dist
        self.ep_bits += bits
        info = {
            "distance": dist, "bits": bits, "cost": dist + env.alpha * bits, "penalty": penalty,
            "collision": collision, "success": success, "timeout": timeout, "sensed": sensed,
            "true_in_goal": bool(np.all(x >= goal.min) and np.all(x <= goal.max)),
            "clearance": clearance, "belief_mean": mean.copy(), "belief_cov": cov.copy(),
            "true_position": x, "episode_distance": self.ep_distance,
            "episode_bits": self.ep_bits,
            "episode_cost": self.ep_distance + env.alpha * self.ep_bits,
        }
        reward = -(dist + env.alpha * bits) - penalty
        return obs, float(reward), bool(collision or success), False, info
