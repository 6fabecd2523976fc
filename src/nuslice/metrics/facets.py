"""Per-facet quality measures of a layer stack (docs/algorithm-notes.md, "Metrics"), vectorised.

Everything here takes a :class:`~nuslice.SliceResult` and the sliced
:class:`~nuslice.Mesh` and returns arrays (one value per layer or per facet) or
a :class:`PartMetrics` record. It works the same on a fresh result and on one
read back with :func:`nuslice.load_layers` (then pass the mesh explicitly).

Conventions
-----------
Slab of a layer
    Layer ``k`` with plane ``K`` (origin ``o_k``, normal ``d_k``) deposited on
    its parent plane ``P`` (origin ``o_p``, normal ``n_p``; the base plane for a
    root layer) fills the slab ``(c - o_p).n_p >= 0`` and ``(c - o_k).d_k <= 0``.
    A facet belongs to the first layer in build order whose slab contains its
    centroid (up to ``tol``). Two refinements of that rule:

    * a facet lying *on* a plane goes to the layer it bounds: an up-facing facet
      (``f.d_k >= 0``) on ``K`` to layer ``k`` (the plane closes the slab), a
      down-facing one on ``K`` to the layer above (it is the bottom of material
      deposited on ``K``);
    * two non-parallel planes bound a wedge that opens again beyond their line
      of intersection, far from the layer. The slab is therefore also limited to
      the axis-aligned box around the loops of the layer and of its parent,
      grown by the layer's largest thickness. Without it, early tilted layers of
      a bent part would claim facets of a distant leg.

    Facets in no slab (parts the stack did not reach, or anything below the
    base plane) get layer ``-1`` and ``nan`` overhang and cusp; their area is
    reported as ``unassigned_area_mm2``.
Local thickness at a facet
    The length of the segment along the parent normal ``n_p`` from the parent
    plane to the layer plane through the projection of the facet centroid on the
    parent plane: ``t = (o_k - p).d_k / (n_p.d_k)`` with
    ``p = c - ((c - o_p).n_p) n_p``. It is exactly the layers file's
    ``thickness`` definition (distance of a point of the layer plane to the
    parent plane along ``n_p``), evaluated under the facet; for parallel planes
    it is the layer height.
Overhang
    ``asin(max(0, -f.d))`` in degrees, ``d`` the normal of the facet's layer.
    Facets on the base plane (centroid within ``tol`` of it and normal within
    ``flat_deg`` of ``-base_normal``) are not overhangs (0).
Cusp height
    ``t |f.d|``. A flat facet (normal within ``flat_deg`` of ``+-d``) has no
    staircase when it coincides with a boundary plane of its slab (a flat top in
    the layer plane, a bottom on the parent plane, the base face) or when it is
    an up-facing facet of a top layer (a layer no other layer is deposited on: the
    cap faces ending the part); its cusp is 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import MeshError
from ..geometry.mesh import Mesh
from ..geometry.plane import Plane
from ..geometry.scratch import FaceScratch
from ..geometry.split import split_bodies
from ..slicing.split import joined_mesh
from ..slicing.split_run import parse_splits, split_tol
from ..io.parts import as_mesh
from ..defaults import FLAT_DEG
from ..tolerances import CAP_RTOL, DIV_EPS, METRICS_RTOL
from .tree import assign_tree, is_tree, merge_parent_of

__all__ = ["FLAT_DEG", "FacetMetrics", "assign_facets", "facet_metrics", "local_thickness", "resolve", "resolve_mesh"]



def _tol(mesh, tol: float | None, result=None) -> float:
    """Default: ``METRICS_RTOL * scale``, at least ``CAP_RTOL * layer_height`` (the engine's "already covered")."""
    if tol is not None:
        return float(tol)
    h = float((result.params or {}).get("layer_height") or 0.0) if result is not None else 0.0
    return max(METRICS_RTOL * mesh.scale, CAP_RTOL * h)


def _parent_planes(result) -> list[Plane]:
    return [result.parent_plane(l) for l in result.layers]


def _dot(x: np.ndarray, n: np.ndarray) -> np.ndarray:
    """(k,) float: rows of a (k, 3) array dotted with one vector (three elementwise products, no gather)."""
    out = x[:, 0] * float(n[0])
    out += x[:, 1] * float(n[1])
    out += x[:, 2] * float(n[2])
    return out


def _assign_groups(result, mesh, tol: float) -> tuple[np.ndarray, list[tuple[int, np.ndarray]]]:
    """:func:`assign_facets` and, per layer, the faces it got (``[(k, ids), ...]``, ids unsorted)."""
    c = mesh.face_centroids
    f = mesh.face_normals
    out = np.full(mesh.n_faces, -1, dtype=np.int64)
    tree = is_tree(result)
    if tree:
        # sibling slabs overlap: assign by connectivity first (metrics.tree), then the
        # box rule below for what that leaves (large faces a walk does not enter)
        out = assign_tree(result, mesh, tol)
    groups: list[tuple[int, np.ndarray]] = []
    parents = _parent_planes(result)
    index = mesh.face_index
    scratch = FaceScratch(mesh.n_faces)
    for k, layer in enumerate(result.layers):
        K, P = layer.plane, parents[k]
        # only faces near the slab (a superset from the spatial index), not yet assigned
        todo = scratch.first_occurrences(index.between(P, K, pad=tol))
        todo = todo[out[todo] < 0]
        if len(todo) == 0:
            continue
        pts = layer.points
        if layer.parent is not None:
            pts = np.concatenate([pts, result.layers[layer.parent].points])
        else:  # the base section is not stored: use the layer's loops dropped onto the base plane
            pts = np.concatenate([pts, pts - np.outer(P.signed_distance(pts), P.normal)])
        if len(pts) == 0:
            continue
        grow = (layer.thickness_max if np.isfinite(layer.thickness_max) else 0.0) + tol
        lo, hi = pts.min(axis=0) - grow, pts.max(axis=0) + grow
        cc = c.take(todo, axis=0)
        box = np.all((cc >= lo) & (cc <= hi), axis=1)
        dp = (cc - P.origin) @ P.normal
        dk = (cc - K.origin) @ K.normal
        up = f.take(todo, axis=0) @ K.normal >= 0
        top_ok = np.where(up, dk <= tol, dk < -tol)
        ids = todo[box & (dp >= -tol) & top_ok]
        out[ids] = k
        groups.append((k, ids))
    if tree:  # the groups of both rules together
        order = np.argsort(out, kind="stable")
        ks = out[order]
        cuts = np.searchsorted(ks, np.arange(len(result.layers) + 1))
        groups = [(k, order[cuts[k] : cuts[k + 1]]) for k in range(len(result.layers)) if cuts[k + 1] > cuts[k]]
    return out, groups


def assign_facets(result, mesh, *, tol: float | None = None) -> np.ndarray:
    """The layer each facet lies in (module docstring, "Slab of a layer").

    Parameters
    ----------
    result : SliceResult
    mesh : Mesh
        The sliced mesh, ``m`` faces.
    tol : float, optional
        Distance tolerance in mm (default ``METRICS_RTOL * mesh.scale`` = ``1e-6 * mesh.scale``, at least
        ``CAP_RTOL * layer_height``: the engine leaves material that thin above a cap).

    Returns
    -------
    (m,) int
        Layer index per facet, ``-1`` for facets in no slab.
    """
    return _assign_groups(result, mesh, _tol(mesh, tol, result))[0]


def _thickness(result, parents, k: int, cc: np.ndarray) -> np.ndarray:
    """Local thickness of layer ``k`` under the points ``cc`` (module docstring)."""
    layer = result.layers[k]
    if len(layer.parents) > 1:  # a merge layer: each point measured from the parent under it
        under = merge_parent_of(result, layer, cc)
        out = np.full(len(cc), np.nan)
        for j, q in enumerate(layer.parents):
            sel = under == j
            if sel.any():
                out[sel] = _slab_thickness(layer.plane, result.layers[q].plane, cc[sel])
        return out
    return _slab_thickness(layer.plane, parents[k], cc)


def _slab_thickness(K: Plane, P: Plane, cc: np.ndarray) -> np.ndarray:
    p = cc - np.outer(_dot(cc - P.origin, P.normal), P.normal)
    den = float(P.normal @ K.normal)
    if abs(den) <= DIV_EPS:
        return np.full(len(cc), np.nan)
    return _dot(K.origin - p, K.normal) / den


def local_thickness(result, centroids: np.ndarray, layer_of: np.ndarray) -> np.ndarray:
    """Local layer thickness under points (module docstring, "Local thickness").

    Parameters
    ----------
    result : SliceResult
    centroids : (m, 3) float
        Points (facet centroids).
    layer_of : (m,) int
        Layer of each point, ``-1`` for none.

    Returns
    -------
    (m,) float
        Thickness in mm, ``nan`` where ``layer_of`` is -1.
    """
    c = np.asarray(centroids, dtype=float).reshape(-1, 3)
    layer_of = np.asarray(layer_of)
    t = np.full(len(c), np.nan)
    if len(result.layers) == 0 or not (layer_of >= 0).any():
        return t
    parents = _parent_planes(result)
    order = np.argsort(layer_of, kind="stable")
    ks = layer_of[order]
    cuts = np.searchsorted(ks, np.arange(len(result.layers) + 1))
    for k in range(len(result.layers)):
        ids = order[cuts[k] : cuts[k + 1]]
        if len(ids):
            t[ids] = _thickness(result, parents, k, c.take(ids, axis=0))
    return t


@dataclass(frozen=True, eq=False)
class FacetMetrics:
    """Per-facet measures (module docstring for the definitions).

    Attributes
    ----------
    layer : (m,) int
        Layer of each facet, -1 for none.
    area : (m,) float
        Facet areas (mm^2).
    overhang_deg : (m,) float
        Overhang angle against the facet's layer normal; ``nan`` for layer -1,
        0 on the base plane.
    thickness : (m,) float
        Local layer thickness at the facet (mm); ``nan`` for layer -1.
    cusp : (m,) float
        Cusp height (mm); ``nan`` for layer -1.
    on_base : (m,) bool
        Facets lying on the base plane, facing it.
    """

    layer: np.ndarray
    area: np.ndarray
    overhang_deg: np.ndarray
    thickness: np.ndarray
    cusp: np.ndarray
    on_base: np.ndarray


def facet_metrics(result, mesh=None, *, tol: float | None = None, flat_deg: float = FLAT_DEG) -> FacetMetrics:
    """Per-facet layer, overhang and cusp height.

    Parameters
    ----------
    result : SliceResult
    mesh : Mesh, optional
        Default ``result.mesh`` (required after :func:`nuslice.load_layers`).
    tol : float, optional
        Distance tolerance in mm (default ``METRICS_RTOL * mesh.scale`` = ``1e-6 * mesh.scale``, at least
        ``CAP_RTOL * layer_height``: the engine leaves material that thin above a cap).
    flat_deg : float
        Normals within this angle of the layer normal count as flat.

    Returns
    -------
    FacetMetrics

    Notes
    -----
    Computed layer by layer over the facets each layer got, with the layer's
    planes as scalars: no per-facet copies of plane origins and normals.
    """
    result, mesh = resolve(result, mesh)
    tol = _tol(mesh, tol, result)
    m = mesh.n_faces
    f = mesh.face_normals
    c = mesh.face_centroids
    layer, groups = _assign_groups(result, mesh, tol)
    base = result.base
    cos_flat = math.cos(math.radians(flat_deg))
    on_base = (np.abs(base.signed_distance(c)) <= tol) & (_dot(f, base.normal) <= -cos_flat)
    on_base |= _rests_on_plate(result, layer, f)
    overhang = np.full(m, np.nan)
    t = np.full(m, np.nan)
    cusp = np.full(m, np.nan)
    parents = _parent_planes(result)
    has_child = np.zeros(len(result.layers), bool)
    has_child[[p for l in result.layers for p in l.parents]] = True
    for k, ids in groups:
        if len(ids) == 0:
            continue
        K, P = result.layers[k].plane, parents[k]
        d = result.normals[k]
        cc = c.take(ids, axis=0)
        fd = _dot(f.take(ids, axis=0), d)
        # an open surface has no outside: a facet overhangs whichever way it is wound
        lean = fd if mesh.closed else np.abs(fd)
        oh = np.abs(np.degrees(np.arcsin(np.clip(-lean if mesh.closed else lean, 0.0, 1.0))))
        base_k = on_base.take(ids)
        oh[base_k] = 0.0
        overhang[ids] = oh
        tk = _thickness(result, parents, k, cc)
        t[ids] = tk
        ck = tk * np.abs(fd)
        # flat facets on a slab boundary, or ending the part, have no staircase
        dk = _dot(cc - K.origin, K.normal)
        dp = _dot(cc - P.origin, P.normal)
        up_flat = (fd >= cos_flat) & ((np.abs(dk) <= tol) | (not has_child[k]))
        down_flat = (fd <= -cos_flat) & (np.abs(dp) <= tol)
        ck[up_flat | down_flat | base_k] = 0.0
        cusp[ids] = ck
    area = mesh.face_areas.copy()
    internal = getattr(result, "internal", None)
    if internal is not None:  # a split part's cuts: inside the part, not surface (no area, no layer)
        layer, area = layer.copy(), area
        layer[internal], area[internal] = -1, 0.0
        overhang[internal] = t[internal] = cusp[internal] = np.nan
    return FacetMetrics(layer, area, overhang, t, cusp, on_base)




def _rests_on_plate(result, layer_of: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Down-facing facets in the slab of a layer deposited on the base plane: they rest on the plate.

    (A foot a fraction of a degree off flat is not an overhang: the first layer is
    deposited on the plate under it.) Layers of a front started on a support plane
    do not count: they rest on support.
    """
    n = len(result.layers)
    if n == 0:
        return np.zeros(len(layer_of), bool)
    fronts = getattr(result, "fronts", ()) or ()
    root = np.array(
        [l.parent is None and not l.support and not (fronts and getattr(fronts[l.front], "start", None) is not None) for l in result.layers], bool
    )
    k = np.maximum(layer_of, 0)
    return (layer_of >= 0) & root[k] & (normals @ result.base.normal < 0)


def resolve_mesh(result, mesh):
    """The sliced mesh of ``result``: ``mesh`` (a Mesh, trimesh or path) or ``result.mesh``, face count checked."""
    return resolve(result, mesh)[1]


def resolve(result, mesh):
    """``(result, mesh)``: the sliced mesh of ``result`` (:func:`resolve_mesh`), and the result to measure.

    A part split into bodies (``params["splits"]``, ``slice_mesh(splits=...)``) was sliced
    as its bodies side by side: given the part itself (a file read back with
    :func:`nuslice.load_layers`), its bodies are cut again with the same planes, and the
    result returned carries their joined mesh and its internal faces
    (:attr:`~nuslice.slicing.result.SliceResult.internal`, the cuts), which are not surface.
    """
    own = mesh is None or mesh is result.mesh
    mesh = result.mesh if mesh is None else mesh
    if mesh is None:
        raise MeshError("the metrics need the sliced mesh: this result has none", hint="pass mesh=")
    if not isinstance(mesh, Mesh):
        mesh = as_mesh(mesh, allow_open=True)[0]
    internal = getattr(result, "internal", None)
    splits = (result.params or {}).get("splits") or ()
    if splits and (own or (internal is not None and len(internal) == mesh.n_faces)):
        return result, mesh
    expected = result.input.get("faces")
    if expected is not None and int(expected) != mesh.n_faces:
        raise MeshError(f"the mesh has {mesh.n_faces} faces but the layers were sliced from one with {expected}")
    if splits:
        planes = parse_splits([(p["origin"], p["normal"]) for p in splits])
        bodies = split_bodies(mesh.vertices, mesh.faces, result.base, planes, tol=split_tol(mesh))
        mesh, internal, _ = joined_mesh(bodies)
        result = replace(result, mesh=mesh, internal=internal)
    return result, mesh
