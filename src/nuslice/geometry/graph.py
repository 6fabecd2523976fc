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
    parent = np.arange(n)
    u, v = np.asarray(u, np.int64), np.asarray(v, np.int64)
    keep = u != v
    u, v = u[keep], v[keep]
    while len(u):
        pu, pv = parent.take(u), parent.take(v)
        apart = pu != pv
        if not apart.any():
            break
        u, v, pu, pv = u[apart], v[apart], pu[apart], pv[apart]
        np.minimum.at(parent, np.maximum(pu, pv), np.minimum(pu, pv))  # onto roots only: parent[x] <= x, no cycle
        while True:
            up = parent.take(parent)
            if np.array_equal(up, parent):
                break
            parent = up
    rank = np.cumsum(parent == np.arange(n)) - 1
    return (int(rank[-1]) + 1 if n else 0), rank.take(parent).astype(np.int32)
