"""Planes a tree of fronts tries before the stepper's proposal (docs/algorithm-notes.md, "Fronts").

Two places where the next layer's plane is better dictated by the part than by the
Gauss-map fit, both only in branch-wise slicing (the single stack of the paper is
unchanged):

* a root front's first layer over a foot whose faces near the plate face down
  (the end caps of leaning legs cut by the plate): parallel to the plate,
  ``layer_height`` thick (``tree.plate_height``: a thicker one in the other plans of
  :mod:`nuslice.slicing.plans`), so those faces rest on the plate as in flat slicing;
* a flat underside within the window above a front's top (a deck, the ledge of a
  trunk): the next layer ends on it, so the face lies in a layer plane and has no
  staircase, as the adaptive strategy does with flat faces.
"""

from __future__ import annotations

import numpy as np

from ..defaults import FLAT_DEG, SUPPORT_ANGLE_DEG
from ..geometry.index import vertex_dots
from ..tolerances import CAP_RTOL, CONE_SLACK_RAD
from .fronts import FrontRun
from .step import Candidate

__all__ = ["flat_underside", "on_plate_foot", "tree_hints"]


def tree_hints(tree, front: FrontRun) -> list[Candidate]:
    """The candidates to try first for ``front``'s next layer (possibly none)."""
    if on_plate_foot(tree, front):
        return [Candidate("plate", tree.base.normal, tree.plate_height, correctable=False)]
    flat = flat_underside(tree, front)
    # a front steered towards a merge keeps its target: only a flat face across that direction ends its layer
    if flat is not None and (front.steer is None or float(flat.direction @ front.steer) >= np.cos(np.radians(FLAT_DEG))):
        return [flat]
    return []


def on_plate_foot(tree, front: FrontRun) -> bool:
    """Whether ``front``'s next layer is its first on the plate over a foot that overhangs near the plate.

    A foot whose surface within ``layer_height`` of the plate faces down by more
    than the support angle (the end cap of a leaning leg, cut by the plate) is
    deposited on the plate by a first layer parallel to it, ``layer_height``
    thick: a tilted first layer is thin on one side and would leave that face
    overhanging in the second layer.
    """
    top = front.top
    if top.index is not None or front.support or front.start is not None or len(top.seeds) == 0:
        return False
    mesh, base = tree.mesh, tree.base
    s = top.seeds
    h = (mesh.face_centroids[s] - base.origin) @ base.normal
    down = mesh.face_normals[s] @ base.normal < -np.sin(np.radians(SUPPORT_ANGLE_DEG))
    return bool((down & (h > tree.eps) & (h <= tree.params.layer_height)).any())


def _normal_cones(mesh) -> tuple[np.ndarray, np.ndarray]:
    """Per block of the spatial index: the unit mean normal of its faces and the cosine of the
    half-angle of the cone about it that holds every face normal within ``FLAT_DEG`` of it.

    Returns ``(axis, cos_reach)``: (b, 3) float and (b,) float; a face's normal ``f`` within
    ``FLAT_DEG`` of a direction ``d`` implies ``axis . d >= cos_reach`` for its block. Degenerate
    faces (zero normals) never pass the flat test and are left out; a block without any, or whose
    normals average to nothing, reaches every direction (``cos_reach = -1``). Kept on the
    mesh's index (they describe its blocks: an index built again gets cones of its own).
    """
    index = mesh.face_index
    hit = index.__dict__.get("_normal_cones")
    if hit is not None:
        return hit
    bf = index.block_faces
    ok = bf >= 0
    nn = mesh.face_normals.take(np.where(ok, bf, 0), axis=0)  # (b, B, 3)
    nn[~ok] = 0.0
    axis = nn.sum(axis=1)
    length = np.sqrt(np.einsum("bj,bj->b", axis, axis))
    good = length > 0
    axis[good] /= length[good, None]
    cos = np.einsum("bkj,bj->bk", nn, axis)
    cos[np.einsum("bkj,bkj->bk", nn, nn) == 0] = 1.0  # zero normals: not in the cone
    half = np.arccos(np.clip(cos.min(axis=1), -1.0, 1.0))
    reach = np.cos(np.minimum(np.pi, half + np.radians(FLAT_DEG) + CONE_SLACK_RAD))
    reach[~good] = -1.0
    hit = (axis, reach)
    index.__dict__["_normal_cones"] = hit
    return hit


#: With more candidate blocks than this, the cone's blocks are also limited to the window's band
_BAND_BLOCKS = 8


def _facing_down(mesh, n: np.ndarray, band: tuple | None = None) -> np.ndarray:
    """(k,) int: the faces of the index blocks whose normal cone comes within ``FLAT_DEG`` of ``-n``
    (a superset of the faces facing down along ``n`` within ``FLAT_DEG``; most parts' blocks face
    sideways or up, so a layer's test reads a handful of blocks instead of a band of the mesh).

    ``band``, ``(lower, upper, pad)``: when more than ``_BAND_BLOCKS`` blocks face down (a large
    flat underside, many terraces), only those that may hold a face between the two planes
    (:meth:`~nuslice.geometry.index.FaceIndex.between_blocks`) are kept: still a superset of the
    faces facing down whose centroid lies between the planes.
    """
    axis, reach = _normal_cones(mesh)
    blocks = np.flatnonzero(vertex_dots(axis, -np.asarray(n, dtype=np.float64)) >= reach)
    if band is not None and len(blocks) > _BAND_BLOCKS:
        lower, upper, pad = band
        blocks = np.intersect1d(blocks, mesh.face_index.between_blocks(lower, upper, pad=pad), assume_unique=True)
    return mesh.face_index.faces_of(blocks) if len(blocks) else np.zeros(0, np.int64)


def flat_underside(tree, front: FrontRun) -> Candidate | None:
    """A plane through the lowest flat underside within the window above ``front``'s top, if any.

    Faces facing down along the top's normal (within ``FLAT_DEG``), whose centroid
    lies ``min_thickness .. max_thickness`` above the top and inside the box of its
    loops grown by ``max_thickness``: the next layer ends on them (half
    ``CAP_RTOL * layer_height`` below: a plane through a flat face is a degenerate
    section, its outline joins what lies beside it, and the face still lies on the
    layer's plane within every tolerance of the engine and the metrics).
    """
    p, top, mesh = tree.params, front.top, tree.mesh
    if top.index is None or len(top.sec.points) == 0:
        return None
    n = top.plane.normal
    faces = _facing_down(mesh, n, band=(top.plane.offset(p.min_thickness), top.plane.offset(p.max_thickness), tree.eps))
    if len(faces) == 0:
        return None
    faces = faces[vertex_dots(mesh.face_normals.take(faces, axis=0), n) <= -np.cos(np.radians(FLAT_DEG))]
    if front.mask is not None:
        faces = faces[front.mask[faces]]
    if len(faces) == 0:
        return None
    c = mesh.face_centroids[faces]
    h = (c - top.plane.origin) @ n
    g = p.max_thickness
    box = np.all((c >= top.sec.points.min(axis=0) - g) & (c <= top.sec.points.max(axis=0) + g), axis=1)
    ok = box & (h >= p.min_thickness) & (h <= p.max_thickness)
    if not ok.any():
        return None
    return Candidate("flat", n, float(h[ok].min()) - 0.5 * CAP_RTOL * p.layer_height, correctable=False)
