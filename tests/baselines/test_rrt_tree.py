"""The search tree: UpdateDes after rewiring, subtree removal, the read-only view."""

import numpy as np
import pytest

from ri_gym.baselines.rrt.tree import SearchTree
from ri_gym.types import Belief


def _path_sum(tree, node):
    ids = tree.path(node)
    return sum(float(tree.edge_cost[i]) for i in ids[1:])


def test_random_rewires_keep_every_cost_equal_to_its_path_sum():
    rng = np.random.default_rng(3)
    tree = SearchTree(Belief(np.zeros(2), np.eye(2)), capacity=4)
    for _ in range(300):
        parent = int(rng.integers(0, tree.size))
        tree.add(rng.normal(size=2), np.eye(2), parent, float(rng.uniform(0.1, 2.0)))
    for _ in range(400):
        node = int(rng.integers(1, tree.size))
        parent = int(rng.integers(0, tree.size))
        banned = {node, *tree.descendants(node)}
        if parent in banned:
            with pytest.raises(ValueError, match="cycle"):
                tree.set_parent(node, parent, 1.0)
            continue
        tree.set_parent(node, parent, float(rng.uniform(0.1, 2.0)))
    for node in range(tree.size):
        assert tree.cost[node] == pytest.approx(_path_sum(tree, node), rel=1e-12, abs=1e-12)
        for c in tree.children[node]:
            assert tree.parent[c] == node
    # every node is reachable from the root exactly once
    seen = [0, *tree.descendants(0)]
    assert sorted(seen) == list(range(tree.size))


def test_remove_subtrees_and_view():
    tree = SearchTree(Belief(np.zeros(1), np.eye(1)))
    a = tree.add(np.ones(1), np.eye(1), 0, 1.0)
    b = tree.add(2 * np.ones(1), np.eye(1), a, 1.0)
    c = tree.add(3 * np.ones(1), np.eye(1), 0, 3.0)
    removed = tree.remove_subtrees([a])
    assert sorted(removed.tolist()) == [a, b]
    assert len(tree) == 2 and tree.children[0] == [c]
    view = tree.view()
    assert view.ids.tolist() == [0, c]
    assert view.parents.tolist() == [-1, 0]
    assert view.costs.tolist() == [0.0, 3.0]
    with pytest.raises(ValueError):
        view.positions[0, 0] = 1.0
