"""Rings: a front that comes round to material it (or, later, its ancestors) finished long before.

A front following a closed loop of a lattice (a standing ring, a frame) reaches, after
many layers, the layers it deposited first; it ends there (with a warning) and what is
left between its head and its tail is sliced afterwards like any unreached region
(docs/algorithm-notes.md, "Rings"). Used by :class:`nuslice.slicing.engine.Tree`.
"""

from __future__ import annotations

import numpy as np

from ..tolerances import CAP_RTOL

__all__ = ["came_round", "CYCLE_RECENT", "RING_OWN_LAYERS"]

#: A front may re-reach material its own last layers reached; older finished
#: material means it came round a ring (it ends there; what is left is sliced later).
CYCLE_RECENT = 3
#: Its ancestors' material counts as its own old material only once a front has this many
#: layers (a ring takes many layers to come round; near the junction it grew from, a young
#: front meets its ancestors' layers without having come round anything: at 12, distorted_a
#: lost a front that way and its support rose from 1.83 to 2.00 %).
RING_OWN_LAYERS = 30


def came_round(tree, front, faces: np.ndarray) -> bool:
    """Whether ``faces`` hold material ``front`` finished in an older layer (it came round a ring).

    A face counts as finished when the front (or, once it has
    :data:`RING_OWN_LAYERS` layers, one of its ancestors) first reached it, in a
    layer that is not among the last :data:`CYCLE_RECENT` layers of that front
    nor the layer the front started on, and the face lies wholly in that layer's
    slab (a long face of a coarse mesh, spanning many layers, does not).
    """
    faces = np.asarray(faces, np.int64)
    if len(front.drafts) <= CYCLE_RECENT:
        return False
    ol = tree.owner_layer[faces]
    # its own and its ancestors' material (a front grown from a split or a merge comes round to
    # what its ancestors deposited), except the last CYCLE_RECENT layers of each (where it grew from)
    # and the layer it started on
    mine = [front.id, *front.ancestors] if len(front.drafts) >= RING_OWN_LAYERS else [front.id]
    recent = [u for a in mine for u in tree.fronts[a].drafts[-CYCLE_RECENT:]]
    first = tree.drafts.get(front.drafts[0])
    recent += list(first.parents) if first is not None else []
    sel = np.isin(tree.owner[faces], mine) & (ol >= 0) & ~np.isin(ol, recent)
    if not sel.any():
        return False
    faces, ol = faces[sel], ol[sel]
    ok = np.array([u in tree.drafts and tree.drafts[u].below is not None for u in ol.tolist()])
    if not ok.any():
        return False
    faces, ol = faces[ok], ol[ok]
    ko = np.array([tree.drafts[u].plane.origin for u in ol.tolist()])
    kn = np.array([tree.drafts[u].plane.normal for u in ol.tolist()])
    po = np.array([tree.drafts[u].below.origin for u in ol.tolist()])
    pn = np.array([tree.drafts[u].below.normal for u in ol.tolist()])
    tri = tree.mesh.corners(faces)  # (k, 3, 3)
    tol = 1e-6 * tree.mesh.scale + CAP_RTOL * tree.params.layer_height
    a = np.einsum("kij,kj->ki", tri - po[:, None, :], pn)
    b = np.einsum("kij,kj->ki", tri - ko[:, None, :], kn)
    inside = (a >= -tol).all(axis=1) & (b <= tol).all(axis=1)
    return bool(inside.any())
