"""Oracles shared by the ri_gym tests (fixtures, so no test module imports another)."""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest


def maxdet_bits_oracle(P_prior: np.ndarray, P_post: np.ndarray) -> float:
    """The paper's eq. (d_info_general), solved as a convex program (cvxpy, Clarabel)."""
    import cvxpy as cp  # here, so that tests without the oracle do not pay for the import

    d = P_prior.shape[0]
    Q = cp.Variable((d, d), symmetric=True)
    cons = [Q >> 0, P_post - Q >> 0, P_prior - Q >> 0]
    prob = cp.Problem(cp.Maximize(cp.log_det(Q)), cons)
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-8, tol_gap_rel=1e-8, tol_feas=1e-8)
    assert prob.status == cp.OPTIMAL
    return 0.5 * (np.linalg.slogdet(P_prior)[1] - prob.value) / np.log(2)


@pytest.fixture(scope="session")
def maxdet_bits() -> Callable[[np.ndarray, np.ndarray], float]:
    """The max-det oracle of the information cost, in bits."""
    return maxdet_bits_oracle


@pytest.fixture(scope="session")
def dynamics_oracle() -> ModuleType:
    """The numpy formulation of the env's step (``dynamics_oracle.py``, next to this file)."""
    path = Path(__file__).with_name("dynamics_oracle.py")
    spec = importlib.util.spec_from_file_location("ri_gym_tests_dynamics_oracle", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
