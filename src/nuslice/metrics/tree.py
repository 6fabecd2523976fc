"""Facet assignment on a tree of fronts (branch-wise slicing, layers file version 2).

On a single stack a facet belongs to the first layer in build order whose slab
contains its centroid, within a box around the layer's loops
(:func:`nuslice.metrics.facets.assign_facets`). In a tree the slabs of sibling
branches overlap (a tilted plane of one branch passes through the other), so a
box is not enough. Here, as in the engine, a layer's facets are the ones
*connected* to its loops: the faces between its parent plane(s) and its plane,
walked from the faces its own loops cross, through edges that pass between the
planes; of those, a facet goes to the first layer in build
order whose slab holds its centroid. Results read from a file have no loop
faces: they are recovered by sectioning the layer's plane and keeping the section
loops whose points match the stored ones.
"""

from __future__ import annotations

import numpy as np

from ..geometry.mesh import Mesh
from ..geometry.scratch import FaceScratch
from ..geometry.section import section
from ..slicing.connectivity import between_faces, wedge_flood

__all__ = ["assign_tree", "is_tree", "merge_parent_of"]


def _tree(points: np.ndarray):
    """A k-d tree of ``points`` (k, 3) float (scipy.spatial imported here: only a tree's metrics need
    it, and its import, about 0.15 s, would be paid by every command's start)."""
    from scipy.spatial import cKDTree

    return cKDTree(np.asarray(points, float))


def is_tree(result) -> bool:
    """More than one front, a merge, or a front with a start plane of its own."""
    fronts = getattr(result, "fronts", ()) or ()
    if len(fronts) > 1 or any(f.start is not None for f in fronts):
        return True
    return any(len(l.parents) > 1 for l in result.layers)


def _loop_faces(mesh: Mesh, layer, match_tol: float) -> np.ndarray:
    """The faces ``layer``'s loops cross (stored on a fresh result; recovered from a section otherwise)."""
    if layer.faces is not None:
        f = np.asarray(layer.faces)
        return np.unique(f[f >= 0])
    if len(layer.points) == 0:
        return np.zeros(0, np.int64)
    sec = section(mesh, layer.plane, faces=mesh.face_index.near_plane(layer.plane))
    if len(sec.points) == 0:
        return np.zeros(0, np.int64)
    d, _ = _tree(layer.points).query(sec.points, k=1)
    hit = d <= match_tol
    # a segment is the layer's when both its ends are: two loops may share a point (two
    # bodies of a split part touching at the cut), never a segment
    off = np.asarray(sec.offsets, np.int64)
    nxt = np.arange(1, len(sec.points) + 1)
    last = off[1:] - 1
    nxt[last] = np.where(np.asarray(sec.closed, bool), off[:-1], -1)
    both = hit & np.where(nxt >= 0, hit[np.maximum(nxt, 0)], True)
    f = sec.faces[both & (sec.faces >= 0)]
    return np.unique(f)


def assign_tree(result, mesh: Mesh, tol: float) -> np.ndarray:
    """(m,) int: the layer of each facet of a tree result, -1 for none (module docstring)."""
    c = mesh.face_centroids
    fn = mesh.face_normals
    out = np.full(mesh.n_faces, -1, dtype=np.int64)
    index = mesh.face_index
    match_tol = 1e-5 + 1e-7 * mesh.scale  # the file rounds coordinates to 1e-6 mm
    seeds: dict[int, np.ndarray] = {}
    scratch = FaceScratch(mesh.n_faces)
    internal = getattr(result, "internal", None)

    def seeds_of(k: int) -> np.ndarray:
        if k not in seeds:
            f = _loop_faces(mesh, result.layers[k], match_tol)
            # a split part's cuts: where two bodies touch, a section of one matches the loop of
            # the other; a walk started there would leave the layer's own body
            seeds[k] = f[~internal[f]] if internal is not None else f
        return seeds[k]

    for k, layer in enumerate(result.layers):
        K = layer.plane
        planes = result.parent_planes(layer)
        # the walk starts from the layer's own loops only: its parent's loops may hold the
        # sibling branches too (the split layer), its own loops are connected to all of
        # its material between the planes (the engine kept them because they are)
        s = seeds_of(k)
        inside = np.zeros(mesh.n_faces, bool)
        Ku = K.offset(2 * tol)  # faces lying in the layer's own plane (a flat top) are part of it
        for P in planes:
            cand = between_faces(mesh, P, Ku, faces=index.between(P, Ku, pad=tol), pad=tol, opposite=False)
            reached = wedge_flood(mesh, P, Ku, np.union1d(cand, s), s, pad=tol, scratch=scratch)
            cc = c[reached]
            dp = (cc - P.origin) @ P.normal
            dk = (cc - K.origin) @ K.normal
            up = fn[reached] @ K.normal >= 0
            ok = (dp >= -tol) & np.where(up, dk <= tol, dk < -tol)
            inside[reached[ok]] = True
        new = inside & (out < 0)
        out[new] = k
    return out


def merge_parent_of(result, layer, points: np.ndarray) -> np.ndarray:
    """For points of a merge layer, the index (into ``layer.parents``) of the parent under each.

    The rule of the engine and of the layers file: the parent whose loop points are
    nearest; when the point lies less than half ``min_thickness`` above that one,
    the nearest parent it lies at least that far above, if any.
    """
    lo = 0.5 * float((result.params or {}).get("min_thickness") or 0.0)
    ps = [result.layers[p] for p in layer.parents]
    pts = np.asarray(points, float).reshape(-1, 3)
    near = np.stack([_tree(p.points).query(pts, k=1)[0] for p in ps], axis=1)
    d = np.stack([p.plane.signed_distance(pts) for p in ps], axis=1)
    under = near.argmin(axis=1)
    rows = np.arange(len(pts))
    low = d[rows, under] < lo
    alt = np.where(d >= lo, near, np.inf)
    ok = low & np.isfinite(alt.min(axis=1))
    under[ok] = alt[ok].argmin(axis=1)
    return under
