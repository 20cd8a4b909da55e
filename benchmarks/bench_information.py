"""Edges per second of the closed-form information cost against cvxpy's max-det.

Both sides get the same random SPD pairs. ri-gym's ``info_cost`` runs batched over
all edges at once (the way the planner calls it); cvxpy solves the paper's program
(eq. d_info_general) once per edge, as a planner would have to without the closed
form. Prints edges/s for each and the ratio (target: >= 10,000x).

    python benchmarks/bench_information.py [--dim 2] [--batch 200000] [--cvxpy-edges 100]
"""

from __future__ import annotations

import argparse
import time

import cvxpy as cp
import numpy as np

from ri_gym.information import info_cost


def random_spd(rng: np.random.Generator, n: int, d: int) -> np.ndarray:
    a = rng.normal(size=(n, d, d))
    return a @ np.swapaxes(a, -1, -2) + 0.1 * np.eye(d)


def maxdet_bits(prior: np.ndarray, post: np.ndarray) -> float:
    d = prior.shape[0]
    Q = cp.Variable((d, d), symmetric=True)
    prob = cp.Problem(cp.Maximize(cp.log_det(Q)), [Q >> 0, post - Q >> 0, prior - Q >> 0])
    prob.solve(solver=cp.CLARABEL)
    return 0.5 * (np.linalg.slogdet(prior)[1] - prob.value) / np.log(2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dim", type=int, default=2)
    parser.add_argument("--batch", type=int, default=200_000, help="edges for info_cost")
    parser.add_argument("--cvxpy-edges", type=int, default=100, help="edges for cvxpy")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    prior = random_spd(rng, args.batch, args.dim)
    post = random_spd(rng, args.batch, args.dim)

    best = np.inf
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        ours = info_cost(prior, post)
        best = min(best, time.perf_counter() - t0)
    ours_rate = args.batch / best

    n = args.cvxpy_edges
    t0 = time.perf_counter()
    oracle = np.array([maxdet_bits(prior[i], post[i]) for i in range(n)])
    cvx_rate = n / (time.perf_counter() - t0)
    err = np.abs(oracle - ours[:n]).max()

    print(f"d = {args.dim}")
    print(f"info_cost (closed form, batched {args.batch:,}): {ours_rate:14,.0f} edges/s")
    print(f"cvxpy max-det (Clarabel, one per edge, {n}):  {cvx_rate:14,.1f} edges/s")
    print(f"ratio: {ours_rate / cvx_rate:,.0f}x   (max |difference| {err:.1e} bits)")


if __name__ == "__main__":
    main()
