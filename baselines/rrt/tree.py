"""The RI-RRT* search tree: beliefs, parents, children, path costs.

Every node stores its belief ``(x, P)``, its parent, the cost of the edge from its
parent and its path cost ``Path_z`` (the sum of the edge costs from the root). When a
node is rewired, :meth:`SearchTree.set_parent` updates the path cost of the node and
of all its descendants (UpdateDes of Algorithm 1) by walking the children lists, as
``cost[child] = cost[parent] + edge_cost[child]`` -- the same left-to-right sum as
adding the edge costs along the path from the root.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ri_gym.types import Belief, FloatArray

__all__ = ["SearchTree", "TreeView"]


class TreeView(NamedTuple):
    """A read-only snapshot of the live tree (for figures and tests).

    Attributes:
        positions: ``(n, d)`` node positions [m].
        covs: ``(n, d, d)`` node covariances [m^2].
        parents: ``(n,)`` index of each node's parent in this view (``-1`` for the root).
        costs: ``(n,)`` path cost from the root.
        ids: ``(n,)`` the planner's node ids of the rows.
    """

    positions: FloatArray
    covs: FloatArray
    parents: np.ndarray
    costs: FloatArray
    ids: np.ndarray


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


class SearchTree:
    """Growable arrays of nodes with parent pointers and children lists.

    Args:
        root: The start belief; it becomes node 0 with cost 0.
        capacity: Initial storage (grows by doubling).
    """

    def __init__(self, root: Belief, capacity: int = 1024) -> None:
        d = int(np.asarray(root.mean).shape[-1])
        cap = max(int(capacity), 16)
        self.dim = d
        self.x = np.zeros((cap, d))
        self.P = np.zeros((cap, d, d))
        self.parent = np.full(cap, -1, dtype=np.int64)
        self.cost = np.zeros(cap)
        self.edge_cost = np.zeros(cap)
        self.alive = np.zeros(cap, dtype=bool)
        self.children: list[list[int]] = []
        self.size = 0
        self.add(np.asarray(root.mean, np.float64), np.asarray(root.cov, np.float64), -1, 0.0)

    def __len__(self) -> int:
        return int(np.count_nonzero(self.alive[: self.size]))

    def _grow(self) -> None:
        n = self.x.shape[0]
        self.x = np.concatenate([self.x, np.zeros_like(self.x)])
        self.P = np.concatenate([self.P, np.zeros_like(self.P)])
        self.parent = np.concatenate([self.parent, np.full(n, -1, dtype=np.int64)])
        self.cost = np.concatenate([self.cost, np.zeros(n)])
        self.edge_cost = np.concatenate([self.edge_cost, np.zeros(n)])
        self.alive = np.concatenate([self.alive, np.zeros(n, dtype=bool)])

    def add(self, x: FloatArray, P: FloatArray, parent: int, edge_cost: float) -> int:
        """Append a node under ``parent`` (``-1`` only for the root); return its id."""
        if self.size == self.x.shape[0]:
            self._grow()
        i = self.size
        self.x[i] = x
        self.P[i] = P
        self.parent[i] = parent
        self.edge_cost[i] = edge_cost
        self.cost[i] = edge_cost if parent < 0 else self.cost[parent] + edge_cost
        self.alive[i] = True
        self.children.append([])
        if parent >= 0:
            self.children[parent].append(i)
        self.size += 1
        return i

    def descendants(self, node: int) -> list[int]:
        """All descendants of ``node`` (not itself), parents before children."""
        out: list[int] = []
        stack = list(self.children[node])
        while stack:
            c = stack.pop()
            out.append(c)
            stack.extend(self.children[c])
        return out

    def set_parent(self, node: int, parent: int, edge_cost: float, *, check: bool = True) -> None:
        """Rewire ``node`` under ``parent`` and update every descendant's cost (UpdateDes).

        Args:
            node: The node to move.
            parent: Its new parent.
            edge_cost: Cost of the edge ``parent -> node``.
            check: Walk up from ``parent`` to refuse a cycle. The planner skips it: it
                only rewires when ``Path_node > Path_parent + edge_cost`` and path
                costs never decrease from a node to its descendants, so ``parent``
                cannot lie below ``node``.

        Raises:
            ValueError: If ``check`` and ``parent`` is ``node`` or one of its
                descendants (a cycle).
        """
        old = int(self.parent[node])
        if old == parent and self.edge_cost[node] == edge_cost:
            return
        p = parent if check else -1
        while p >= 0:
            if p == node:
                raise ValueError("rewiring would create a cycle")
            p = int(self.parent[p])
        if old >= 0:
            self.children[old].remove(node)
        self.children[parent].append(node)
        self.parent[node] = parent
        self.edge_cost[node] = edge_cost
        cost = self.cost
        cost[node] = cost[parent] + edge_cost
        stack = list(self.children[node])
        ec, par = self.edge_cost, self.parent
        while stack:
            c = stack.pop()
            cost[c] = cost[par[c]] + ec[c]
            stack.extend(self.children[c])

    def path(self, node: int) -> list[int]:
        """Node ids from the root to ``node``."""
        out = [node]
        while self.parent[out[-1]] >= 0:
            out.append(int(self.parent[out[-1]]))
        out.reverse()
        return out

    def remove_subtrees(self, roots: list[int]) -> np.ndarray:
        """Remove every node in the subtrees of ``roots``; return the removed ids."""
        removed: list[int] = []
        for r in roots:
            if not self.alive[r]:
                continue
            nodes = [r, *self.descendants(r)]
            p = int(self.parent[r])
            if p >= 0:
                self.children[p].remove(r)
            for n in nodes:
                self.alive[n] = False
                self.children[n] = []
            removed.extend(nodes)
        return np.asarray(removed, dtype=np.int64)

    def view(self) -> TreeView:
        """A read-only snapshot of the live nodes, parents re-indexed into the view."""
        ids = np.flatnonzero(self.alive[: self.size])
        row = np.full(self.size, -1, dtype=np.int64)
        row[ids] = np.arange(ids.size)
        par = self.parent[ids]
        parents = np.where(par >= 0, row[np.maximum(par, 0)], -1)
        return TreeView(
            positions=_frozen(self.x[ids]),
            covs=_frozen(self.P[ids]),
            parents=_frozen(parents),
            costs=_frozen(self.cost[ids]),
            ids=_frozen(ids),
        )
