"""Nothing unreached: what no front reached is sliced as fronts of its own (``unreached="slice"``).

After the tree has grown, the faces no layer reached are grouped into connected
regions. Each region, the largest first, gets a new front:

* *grown* from the layer it hangs from, when it touches sliced material (a flap
  the stack passed, a branch that splits off sideways or downwards): the front
  starts on a plane through the boundary between the region and the sliced
  surface, its normal into the region (or on that layer's plane, either way), its
  first layer's parent is that layer, and its walks stay inside the region;
* otherwise, or when no grown front gets a layer within the window, *on support*:
  a plane parallel to the base plane through the region's lowest point; its first
  layer has no parent and is flagged ``support``.

The new fronts grow like any other (they may split). Rounds repeat while they
reach something new, at most :data:`MAX_ROUNDS`. What they leave (a region the
grown fronts keep losing, each capping at once, as on a coil whose wire rises a
few degrees) gets *flat* fronts on support: started like the support fronts above,
their layers stay parallel to the base plane, ``layer_height`` apart, so they
never turn away from what they climb; rounds of them repeat while they reach
something new. Only what even they cannot reach is reported in ``unreached``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..geometry.mesh import face_components
from ..geometry.plane import Plane
from ..geometry.regions import orient_regions
from ..geometry.section import Section, section
from .fronts import Top, make_top

__all__ = ["slice_unreached"]

#: Rounds of new fronts (each round handles every region left).
MAX_ROUNDS = 8
#: Rounds of flat fronts on support for what is left after them (each must reach something new).
MAX_FLAT_ROUNDS = 64


def _regions(tree) -> list[np.ndarray]:
    faces = np.flatnonzero(~tree.covered)
    if len(faces) == 0:
        return []
    n, lab = face_components(tree.mesh, faces)
    areas = np.bincount(lab, weights=tree.mesh.face_areas[faces], minlength=n)
    return [faces[lab == c] for c in np.argsort(-areas)]


def _empty_top(plane: Plane, seeds: np.ndarray, index: int | None, spacing: float) -> Top:
    return make_top(Section.empty(plane), np.zeros(0, bool), np.zeros(0, np.int64), plane, seeds, index, spacing)


def _grown_starts(tree, region: np.ndarray, boundary: np.ndarray, hang: int) -> list[Plane]:
    """Start planes for a region attached to sliced material: the boundary fit, the hang layer's plane."""
    mesh = tree.mesh
    cen = np.average(mesh.face_centroids[region], axis=0, weights=mesh.face_areas[region] + 1e-300)
    shared = np.intersect1d(mesh.faces[region].ravel(), mesh.faces[boundary].ravel())
    out = []
    if len(shared) >= 3:
        v = mesh.vertices[shared]
        c = v.mean(axis=0)
        _, s, vt = np.linalg.svd(v - c, full_matrices=False)
        if len(s) >= 2 and s[1] > 1e-6 * max(s[0], 1e-300):
            n = vt[-1]
            out.append(Plane(c, n if float((cen - c) @ n) >= 0 else -n))
    L = tree.drafts[hang].plane
    n = L.normal if float((cen - L.origin) @ L.normal) >= 0 else -L.normal
    out.append(Plane(L.origin, n))
    return out


def _try_front(tree, run: Callable[[], None], top: Top, *, parent: int | None, start: Plane, mask: np.ndarray, support: bool, flat: bool = False) -> bool:
    """Grow one new front from ``top``; True when it reached faces nobody had reached."""
    before = int(tree.covered.sum())
    f = tree.new_front(parent, top, start=start, mask=mask, support=support, no_merge=True, flat=flat)
    run()
    if not f.drafts:
        f.status = "done"
    return int(tree.covered.sum()) > before


def _slice_region(tree, run, region: np.ndarray, flat: bool = False) -> bool:
    """Slice ``region`` (faces) as a new front: grown from the layer it hangs from, else on support.

    With ``flat`` it starts on support at once and its layers stay parallel to the
    base plane (the last resort: such a stack never turns away from what it climbs).
    True when it reached faces nobody had reached.
    """
    mesh, before = tree.mesh, int(tree.covered.sum())
    nb = mesh.face_neighbors[region].ravel()
    nb = np.unique(nb[nb >= 0])
    boundary = nb[tree.covered[nb]]
    inside = np.zeros(mesh.n_faces, bool)
    inside[region] = True
    spacing = tree.params.sampling_distance
    if len(boundary) and not flat:
        hangs = tree.owner_layer[boundary]
        hangs = hangs[hangs >= 0]
        if len(hangs) and int(np.bincount(hangs).argmax()) in tree.drafts:
            hang = int(np.bincount(hangs).argmax())
            mask = inside.copy()
            mask[boundary] = True
            on_b = np.zeros(mesh.n_faces, bool)
            on_b[boundary] = True
            rn = mesh.face_neighbors[region]
            near = region[((rn >= 0) & on_b[np.maximum(rn, 0)]).any(axis=1)]
            seeds = np.union1d(boundary, near)
            for start in _grown_starts(tree, region, boundary, hang):
                top = _empty_top(start, seeds, hang, spacing)
                if _try_front(tree, run, top, parent=tree.drafts[hang].front, start=start, mask=mask, support=False):
                    return True
    # on a support plane through the region's lowest point, parallel to the base plane
    n0 = tree.base.normal
    v = mesh.vertices[np.unique(mesh.faces[region])]
    low = v[int(np.argmin(v @ n0))]
    start = Plane(low, n0)
    d = (mesh.corners(region) - low) @ n0
    seeds = region[d.min(axis=1) <= tree.params.max_thickness + tree.eps]
    sec, hole, reg = orient_regions(section(mesh, start, faces=region, bias=-tree.eps))
    top = make_top(sec, hole, reg, start, np.union1d(seeds, sec.faces[sec.faces >= 0]), None, spacing)
    _try_front(tree, run, top, parent=None, start=start, mask=inside, support=True, flat=flat)
    return int(tree.covered.sum()) > before


def slice_unreached(tree, run: Callable[[], None]) -> None:
    """Slice the regions no front reached as new fronts (``run`` grows the active fronts).

    :data:`MAX_ROUNDS` rounds of grown or support-started fronts; then, for whatever
    is still left, rounds of flat fronts on support (at most :data:`MAX_FLAT_ROUNDS`,
    each reaching something new), so that nothing is left unsliced.
    """
    for flat, rounds in ((False, MAX_ROUNDS), (True, MAX_FLAT_ROUNDS)):
        for _ in range(rounds):
            progress = False
            for region in _regions(tree):
                if tree.covered[region].any():
                    continue  # reached meanwhile by a front of this round
                progress |= _slice_region(tree, run, region, flat)
            if not progress:
                break
