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
from ..parallel import for_chunks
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


#: Blocks per chunk of :func:`_normal_cones` (two threads on a large mesh).
_CONE_CHUNK = 1 << 12


def _cones_of(nn: list[np.ndarray], bf: np.ndarray, axis: np.ndarray, reach: np.ndarray) -> None:
    """The cones of the blocks ``bf`` (k, B) int (``-1`` pads) from the face normals' coordinates
    ``nn`` (three contiguous (m,) float), written into ``axis`` (k, 3) and ``reach`` (k,)
    (:func:`_normal_cones`)."""
    k, B = bf.shape
    flat = bf.reshape(-1)
    pad = flat < 0  # (only the last block is padded)
    ids = np.where(pad, 0, flat) if pad.any() else flat
    cols = [x.take(ids).reshape(k, B) for x in nn]  # (k, B) each
    if pad.any():
        for c in cols:
            c.reshape(-1)[pad] = 0.0
    ax = [c.sum(axis=1) for c in cols]  # (k,) each
    length = ax[0] * ax[0]
    length += ax[1] * ax[1]
    length += ax[2] * ax[2]
    np.sqrt(length, out=length)
    good = length > 0
    for j in range(3):
        np.divide(ax[j], length, out=axis[:, j], where=good)
    cos = cols[0] * axis[:, 0:1]
    cos += cols[1] * axis[:, 1:2]
    cos += cols[2] * axis[:, 2:3]
    z = np.flatnonzero(cos.reshape(-1) == 0)  # zero normals (and normals across the axis): not in the cone
    if len(z):
        zero = (cols[0].reshape(-1)[z] == 0) & (cols[1].reshape(-1)[z] == 0) & (cols[2].reshape(-1)[z] == 0)
        cos.reshape(-1)[z[zero]] = 1.0
    half = np.arccos(np.clip(cos.min(axis=1), -1.0, 1.0))
    np.cos(np.minimum(np.pi, half + np.radians(FLAT_DEG) + CONE_SLACK_RAD), out=reach)
    reach[~good] = -1.0


def _normal_cones(mesh) -> tuple[np.ndarray, np.ndarray]:
    """Per block of the spatial index: the unit mean normal of its faces and the cosine of the
    half-angle of the cone about it that holds every face normal within ``FLAT_DEG`` of it.

    Returns ``(axis, cos_reach)``: (b, 3) float and (b,) float; a face's normal ``f`` within
    ``FLAT_DEG`` of a direction ``d`` implies ``axis . d >= cos_reach`` for its block. Degenerate
    faces (zero normals) never pass the flat test and are left out; a block without any, or whose
    normals average to nothing, reaches every direction (``cos_reach = -1``). Kept on the
    mesh's index (they describe its blocks: an index built again gets cones of its own).

    The cone holds its block's normals about whatever unit axis it is built on (the half-angle
    is measured from that axis), so the axis' rounding only widens or narrows the prefilter, never
    what :func:`flat_underside` finds: the normals are gathered and summed one coordinate at a
    time (contiguous reductions), not as (b, B, 3) rows, in chunks of blocks on two threads for a large mesh.
    """
    index = mesh.face_index
    hit = index.__dict__.get("_normal_cones")
    if hit is not None:
        return hit
    bf = index.block_faces
    axis = np.zeros((len(bf), 3))
    reach = np.empty(len(bf))
    nn = [np.ascontiguousarray(mesh.face_normals[:, j]) for j in range(3)]
    B = bf.shape[1]  # (chunks of whole blocks, counted in faces: two threads for a large mesh)
    for_chunks(lambda s, e: _cones_of(nn, bf[s // B : e // B], axis[s // B : e // B], reach[s // B : e // B]), len(bf) * B, _CONE_CHUNK * B)
    axis.setflags(write=False)
    reach.setflags(write=False)
    hit = (axis, reach)
    index.__dict__["_normal_cones"] = hit
    return hit


def _facing_down(mesh, n: np.ndarray, band: tuple | None = None) -> np.ndarray:
    """(k,) int: the faces of the index blocks whose normal cone comes within ``FLAT_DEG`` of ``-n``
    (a superset of the faces facing down along ``n`` within ``FLAT_DEG``; most parts' blocks face
    sideways or up, so a layer's test reads a handful of blocks instead of a band of the mesh).

    ``band``, ``(lower, upper, pad)``: only the blocks that may hold a face between the two
    planes (:meth:`~nuslice.geometry.index.FaceIndex.between_blocks`, tested first: a layer's
    window holds a small share of the blocks) have their cones tested: still a superset of the
    faces facing down whose centroid lies between the planes.
    """
    axis, reach = _normal_cones(mesh)
    d = -np.asarray(n, dtype=np.float64)
    if band is None:
        blocks = np.flatnonzero(vertex_dots(axis, d) >= reach)
    else:
        lower, upper, pad = band
        blocks = mesh.face_index.between_blocks(lower, upper, pad=pad)
        blocks = blocks[vertex_dots(axis.take(blocks, axis=0), d) >= reach.take(blocks)]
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
