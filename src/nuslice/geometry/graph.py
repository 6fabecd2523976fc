"""Connected components of a graph given by its edges, with numpy alone (no scipy import).

:func:`components` labels the components as
:func:`scipy.sparse.csgraph.connected_components` does for an undirected graph (and
for the strong components of a symmetric one): in the order of each component's
smallest node. Importing scipy's graph module takes 0.2 to 0.3 s, more than a
whole memory estimate or part frame of a million faces; the shells of a mesh and
the pieces of a band of faces are found here instead.
"""

from __future__ import annotations

import numpy as np

__all__ = ["components"]


def components(u: np.ndarray, v: np.ndarray, n: int) -> tuple[int, np.ndarray]:
    """Connected components of the undirected graph of ``n`` nodes with edges ``(u[i], v[i])``.

    Parameters
    ----------
    u, v : (e,) int
        The ends of every edge (in ``[0, n)``; repeats and loops are allowed).
    n : int
        Number of nodes.

    Returns
    -------
    count : int
    labels : (n,) int32
        The component of every node, numbered in the order of each component's
        smallest node (scipy's labels).

    Notes
    -----
    Hook and compress: every node points to a node of its component with a smaller
    index, at first itself. Each round hooks the larger of the two roots of every
    edge between two trees onto the smaller, follows the pointers until each node
    points to its root, and keeps only the edges still between two trees; a root is
    then its component's smallest node. A graph numbered coherently (a mesh's faces
    in an exporter's order) needs a few rounds: the shells of the 1M bent tube 2
    rounds, 0.07 s; its faces shuffled 7 rounds, 0.26 s.
    """
    it = np.int32 if n < 2**31 else np.int64  # (half the memory of the edge lists: 4M faces have 12M)
    parent = np.arange(n, dtype=it)
    u, v = np.asarray(u).astype(it, copy=False), np.asarray(v).astype(it, copy=False)
    keep = u != v
    if not keep.all():
        u, v = u[keep], v[keep]
    del keep
    pu, pv = u, v  # every node is its own root in the first round
    while len(u):
        apart = pu != pv
        if not apart.any():
            break
        if not apart.all():
            u, v, pu, pv = u[apart], v[apart], pu[apart], pv[apart]
        del apart
        np.minimum.at(parent, np.maximum(pu, pv), np.minimum(pu, pv))  # onto roots only: parent[x] <= x, no cycle
        del pu, pv
        while True:
            up = parent.take(parent)
            if np.array_equal(up, parent):
                break
            parent = up
        pu, pv = parent.take(u), parent.take(v)
    rank = np.cumsum(parent == np.arange(n, dtype=it), dtype=np.int64) - 1
    return (int(rank[-1]) + 1 if n else 0), rank.take(parent).astype(np.int32)
