"""Which loops of a new plane belong to the layer (algorithm.md, pitfall 1).

A tilted plane also cuts distant parts of a bent or branched solid. A loop of the
new plane belongs to the layer only if it is connected to the previous layer's
loops through the part's surface *between the two planes*: the faces that have a
point between the planes, walked by face adjacency from the faces the previous
loops lie on. The holes of a kept region are kept with it (a cavity that starts
between the planes is not surface-connected to the outer wall, but it is part of
the same section region).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..geometry.index import vertex_dots
from ..geometry.mesh import Mesh
from ..geometry.plane import Plane

__all__ = ["between_faces", "flood", "reachable_faces"]


def between_faces(mesh: Mesh, lower: Plane, upper: Plane, *, faces: np.ndarray | None = None, pad: float = 0.0) -> np.ndarray:
    """Faces that may hold a point between two planes.

    Parameters
    ----------
    mesh : Mesh
    lower, upper : Plane
        Plane ``i`` and plane ``i + 1``.
    faces : (k,) int, optional
        Candidate faces in any order (all when omitted), e.g. from
        :meth:`~nuslice.geometry.index.FaceIndex.between`; any superset of the
        faces that pass gives the same answer.
    pad : float
        Tolerance added to both planes.

    Returns
    -------
    (j,) int
        Face ids (a subset of ``faces``, in its order) whose vertices reach above ``lower`` and
        below ``upper`` (or, where the planes cross, below ``lower`` and above
        ``upper``). The test is on vertex ranges, so it is conservative: it never
        misses a face that truly has a point between the planes.
    """
    if faces is None:
        cand = np.arange(mesh.n_faces)
        a = (vertex_dots(mesh.vertices, lower.normal) - float(lower.origin @ lower.normal))[mesh.faces]
        b = (vertex_dots(mesh.vertices, upper.normal) - float(upper.origin @ upper.normal))[mesh.faces]
    else:
        cand = np.asarray(faces, dtype=np.int64).reshape(-1)
        if len(cand) == 0:
            return cand
        # per face corner, with the same elementwise dot as the full path (identical tests)
        corners = mesh.vertices[mesh.faces[cand]]  # (k, 3, 3)
        a = vertex_dots(corners, lower.normal) - float(lower.origin @ lower.normal)
        b = vertex_dots(corners, upper.normal) - float(upper.origin @ upper.normal)
    # min / max over the three corners as two elementwise ops (a reduction over a
    # length-3 axis is several times slower)
    a0 = np.minimum(np.minimum(a[:, 0], a[:, 1]), a[:, 2])
    a1 = np.maximum(np.maximum(a[:, 0], a[:, 1]), a[:, 2])
    b0 = np.minimum(np.minimum(b[:, 0], b[:, 1]), b[:, 2])
    b1 = np.maximum(np.maximum(b[:, 0], b[:, 1]), b[:, 2])
    ok = ((a1 >= -pad) & (b0 <= pad)) | ((a0 <= pad) & (b1 >= -pad))
    return cand[ok]


def flood(mesh: Mesh, allowed: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """Faces of ``allowed`` connected to ``seeds`` through edges between allowed faces.

    Parameters
    ----------
    allowed : (k,) int
        Face ids the walk may enter (unique).
    seeds : (s,) int
        Face ids to start from; seeds not in ``allowed`` are ignored.

    Returns
    -------
    (r,) int
        Sorted face ids reached (a subset of ``allowed``).
    """
    allowed = np.asarray(allowed, dtype=np.int64)
    if len(allowed) == 0 or len(seeds) == 0:
        return np.zeros(0, np.int64)
    allowed = np.unique(allowed)
    k = len(allowed)
    nb = mesh.face_neighbors[allowed]  # (k, 3)
    pos = np.searchsorted(allowed, nb)
    pos_c = np.minimum(pos, k - 1)
    inside = (nb >= 0) & (allowed[pos_c] == nb)
    rows = np.repeat(np.arange(k), 3)[inside.ravel()]
    cols = pos_c.ravel()[inside.ravel()]
    g = coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(k, k))
    _, lab = connected_components(g, directed=False)
    seeds = np.unique(np.asarray(seeds, dtype=np.int64))
    sp = np.searchsorted(allowed, seeds)
    spc = np.minimum(sp, k - 1)
    seeds_in = spc[allowed[spc] == seeds]
    if len(seeds_in) == 0:
        return np.zeros(0, np.int64)
    good = np.zeros(lab.max() + 1, bool)
    good[lab[seeds_in]] = True
    return allowed[good[lab]]


def reachable_faces(mesh: Mesh, lower: Plane, upper: Plane, seeds: np.ndarray, *, faces: np.ndarray | None = None, pad: float = 0.0) -> np.ndarray:
    """Faces between ``lower`` and ``upper`` connected to the ``seeds`` (the previous loops' faces)."""
    return flood(mesh, between_faces(mesh, lower, upper, faces=faces, pad=pad), seeds)
