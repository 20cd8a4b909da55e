"""The k-d tree neighbour index against brute force in the true metric."""

import numpy as np
import pytest

from ri_gym.baselines.rrt.neighbors import NeighborIndex, belief_distance, embed
from ri_gym.baselines.rrt.sampler import random_rotations


def _beliefs(rng, n, d, spread=1.0):
    x = rng.uniform(0, 10, size=(n, d))
    lam = np.exp(rng.uniform(np.log(1e-3), np.log(spread), size=(n, d)))
    R = random_rotations(rng, n, d)
    P = (R * lam[:, None, :]) @ np.swapaxes(R, -1, -2)
    return x, 0.5 * (P + np.swapaxes(P, -1, -2))


def test_embedding_frobenius_part_is_exact():
    rng = np.random.default_rng(0)
    x, P = _beliefs(rng, 50, 2)
    e = embed(x, P)
    dP = np.linalg.norm(e[:, None, 2:] - e[None, :, 2:], axis=-1)
    ref = np.sqrt(((P[:, None] - P[None]) ** 2).sum(axis=(-2, -1)))
    np.testing.assert_allclose(dP, ref, atol=1e-12)
    # the embedding norm never exceeds the metric, the metric never exceeds sqrt(2) x it
    de = np.linalg.norm(e[:, None] - e[None], axis=-1)
    dm = belief_distance(x[:, None], P[:, None], x[None], P[None])
    assert np.all(de <= dm + 1e-12)
    assert np.all(dm <= np.sqrt(2) * de + 1e-12)


@pytest.mark.parametrize("d", [1, 2])
def test_random_insert_remove_query_sequences_match_brute_force(d):
    rng = np.random.default_rng(42 + d)
    # the P spread is comparable to x so that the metric's two parts compete
    xs, Ps = _beliefs(rng, 700, d, spread=20.0)
    index = NeighborIndex(d, capacity=16, min_buffer=8, rebuild_fraction=0.2)
    alive = np.zeros(len(xs), dtype=bool)
    inserted = 0
    for step in range(60):
        for _ in range(int(rng.integers(1, 25))):
            if inserted == len(xs):
                break
            assert index.add(xs[inserted], Ps[inserted]) == inserted
            alive[inserted] = True
            inserted += 1
        if step % 7 == 6:  # remove a random batch, as pruning does
            ids = np.flatnonzero(alive)
            gone = rng.choice(ids, size=max(1, ids.size // 5), replace=False)
            index.remove(gone)
            alive[gone] = False
        assert len(index) == int(alive.sum())
        qx, qP = _beliefs(rng, 6, d, spread=20.0)
        live = np.flatnonzero(alive)
        dist = belief_distance(qx[:, None], qP[:, None], xs[live][None], Ps[live][None])
        ids, best = index.nearest_many(embed(qx, qP))
        for b in range(len(qx)):
            i, dd = index.nearest(qx[b], qP[b])
            ref = live[np.argmin(dist[b])]
            assert i == ref and ids[b] == ref
            assert dd == pytest.approx(dist[b].min(), abs=1e-12)
            assert best[b] == pytest.approx(dist[b].min(), abs=1e-12)
        r = float(np.quantile(dist, 0.05)) + 1e-9
        rows, cols, dd = index.within_many(embed(qx, qP), r)
        for b in range(len(qx)):
            ref = live[dist[b] <= r]
            got, gd = index.within(qx[b], qP[b], r)
            np.testing.assert_array_equal(got, ref)
            np.testing.assert_array_equal(cols[rows == b], ref)
            np.testing.assert_allclose(gd, dist[b][dist[b] <= r], atol=1e-12)
        loose = index.within_many(embed(qx, qP), r, sort=False)  # the same pairs, unsorted
        order = np.lexsort((loose[1], loose[0]))
        for got, want in zip(loose, (rows, cols, dd), strict=True):
            np.testing.assert_array_equal(got[order], want)


def test_points_exactly_on_the_radius_are_found():
    index = NeighborIndex(1)
    for v in (0.0, 1.0, 2.0):
        index.add(np.array([v]), np.array([[1.0]]))
    ids, dist = index.within(np.array([1.0]), np.array([[1.0]]), 1.0)
    np.testing.assert_array_equal(ids, [0, 1, 2])
    np.testing.assert_allclose(dist, [1.0, 0.0, 1.0])


def test_ties_go_to_the_smallest_id_and_empty_index_raises():
    index = NeighborIndex(1)
    with pytest.raises(LookupError):
        index.nearest(np.array([0.0]), np.array([[1.0]]))
    index.add(np.array([2.0]), np.array([[1.0]]))
    index.add(np.array([0.0]), np.array([[1.0]]))
    assert index.nearest(np.array([1.0]), np.array([[1.0]])) == (0, 1.0)
