"""What the layer stack did not reach (docs/algorithm-notes.md, "The pitfalls", 5).

Every face that some layer's wedge reached is *covered*. The uncovered faces are
grouped into connected surface regions (face adjacency) and each is reported with
its area, centroid, bounds and the likely reason.
"""

from __future__ import annotations

import numpy as np

from ..geometry.mesh import Mesh, face_components
from ..geometry.plane import Plane

__all__ = ["unreached_regions"]


def unreached_regions(mesh: Mesh, covered: np.ndarray, *, base: Plane, layers) -> list[dict]:
    """Report the connected regions of faces not in ``covered``.

    Parameters
    ----------
    mesh : Mesh
    covered : (m,) bool
        Faces some layer reached.
    base : Plane
        The base plane (regions wholly below it are "below the base plane").
    layers : sequence of Layer
        The stack (to tell a region the stack passed from one beyond its end).

    Returns
    -------
    list of dict
        ``{"area_mm2", "centroid", "bounds", "faces", "reason"}`` per region, the
        largest first. ``faces`` is the number of mesh faces in the region.
    """
    faces = np.flatnonzero(~covered)
    if len(faces) == 0:
        return []
    n, lab = face_components(mesh, faces)
    areas = np.bincount(lab, weights=mesh.face_areas[faces], minlength=n)
    cen = np.stack(
        [np.bincount(lab, weights=mesh.face_areas[faces] * mesh.face_centroids[faces, j], minlength=n) for j in range(3)],
        axis=1,
    )
    safe = np.where(areas > 0, areas, 1.0)
    cen = cen / safe[:, None]
    # fall back to a plain mean for zero-area regions
    cnt = np.bincount(lab, minlength=n)
    plain = np.stack([np.bincount(lab, weights=mesh.face_centroids[faces, j], minlength=n) for j in range(3)], axis=1) / cnt[:, None]
    cen[areas <= 0] = plain[areas <= 0]
    tri = mesh.corners(faces)
    lo = np.full((n, 3), np.inf)
    hi = np.full((n, 3), -np.inf)
    np.minimum.at(lo, lab, tri.min(axis=1))
    np.maximum.at(hi, lab, tri.max(axis=1))
    below = np.full(n, True)
    dmax = mesh.vertices[mesh.faces[faces]] @ base.normal - float(base.origin @ base.normal)
    np.logical_and.at(below, lab, dmax.max(axis=1) <= 0)
    last = layers[-1].plane if layers else base
    beyond = last.signed_distance(cen) > 0
    # does the region share an edge with the sliced surface, or is it a body of its own?
    nb = mesh.face_neighbors[faces]
    touches = np.zeros(n, bool)
    np.logical_or.at(touches, lab, ((nb >= 0) & covered[np.maximum(nb, 0)]).any(axis=1))
    out = []
    for c in np.argsort(-areas):
        if below[c]:
            reason = "below the base plane: the part extends under the support plane"
        elif not touches[c]:
            reason = (
                "a separate body: its surface does not touch the sliced part, so the stack would have "
                "to start it in mid-air (it starts above a layer plane)"
            )
        elif beyond[c]:
            reason = (
                "beyond the last layer: the stack ended before reaching it (a branch that split off "
                "or material thicker than max_thickness above the last plane)"
            )
        else:
            reason = (
                "hangs below or splits off from the sliced region: the stack passed it without "
                "reaching it (an overhang that needs support or a build direction of its own)"
            )
        out.append(
            {
                "area_mm2": round(float(areas[c]), 6),
                "centroid": [round(float(x), 6) for x in cen[c]],
                "bounds": [[round(float(x), 6) for x in lo[c]], [round(float(x), 6) for x in hi[c]]],
                "faces": int(cnt[c]),
                "reason": reason,
            }
        )
    return out
