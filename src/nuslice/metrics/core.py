"""Quality measures of a layer stack (algorithm.md section 6), vectorised.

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
from dataclasses import asdict, dataclass

import numpy as np

from ..geometry.plane import Plane
from ..tolerances import CAP_RTOL

__all__ = [
    "FacetMetrics",
    "PartMetrics",
    "assign_facets",
    "cusp_heights",
    "facet_metrics",
    "layer_metrics",
    "local_thickness",
    "overhang_angles",
    "part_metrics",
    "weighted_percentile",
]

#: Normals within this angle (degrees) of the layer normal count as flat faces.
FLAT_DEG = 1.0


# ------------------------------------------------------------------ elementary kernels
def overhang_angles(normals: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Overhang angle of facets against their deposition directions.

    Parameters
    ----------
    normals : (m, 3) float
        Unit outward facet normals ``f``.
    directions : (m, 3) or (3,) float
        Unit deposition directions ``d`` (the layer normals), one per facet or
        one for all.

    Returns
    -------
    (m,) float
        ``asin(max(0, -f.d))`` in degrees: 0 for a wall or an up-facing facet,
        90 for a facet looking straight down. (For an open mesh, a surface with no
        inside, :func:`facet_metrics` passes ``-|f.d| d`` as the normal, so the
        overhang is ``asin(|f.d|)`` whichever way a facet is wound: a thin wall
        leaning either way overhangs.)
    """
    f = np.asarray(normals, dtype=float).reshape(-1, 3)
    d = np.broadcast_to(np.asarray(directions, dtype=float), f.shape)
    c = np.einsum("ij,ij->i", f, d)
    return np.abs(np.degrees(np.arcsin(np.clip(-c, 0.0, 1.0))))  # abs: no -0.0


def cusp_heights(thickness: np.ndarray, normals: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Staircase (cusp) height ``t |f.d|`` of facets.

    Parameters
    ----------
    thickness : (m,) float
        Local layer thickness ``t`` at each facet.
    normals : (m, 3) float
        Unit facet normals ``f``.
    directions : (m, 3) or (3,) float
        Unit deposition directions ``d``.

    Returns
    -------
    (m,) float
        Cusp height in mm.
    """
    f = np.asarray(normals, dtype=float).reshape(-1, 3)
    d = np.broadcast_to(np.asarray(directions, dtype=float), f.shape)
    return np.asarray(thickness, dtype=float) * np.abs(np.einsum("ij,ij->i", f, d))


def weighted_percentile(values: np.ndarray, weights: np.ndarray, q: float) -> float:
    """Weighted percentile (inverted CDF: the smallest value whose weight share reaches ``q``).

    Parameters
    ----------
    values, weights : (k,) float
        Samples and their non-negative weights (facet areas). ``nan`` values are
        ignored.
    q : float
        Percentile in [0, 100].

    Returns
    -------
    float
        ``nan`` when there is no weight.
    """
    v = np.asarray(values, dtype=float)
    w = np.asarray(weights, dtype=float)
    ok = np.isfinite(v) & (w > 0)
    v, w = v[ok], w[ok]
    if len(v) == 0:
        return float("nan")
    order = np.argsort(v, kind="stable")
    cw = np.cumsum(w[order])
    i = int(np.searchsorted(cw, q / 100.0 * cw[-1] * (1 - 1e-12), side="left"))
    return float(v[order][min(i, len(v) - 1)])


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    c = np.clip(np.einsum("ij,ij->i", a, b), -1.0, 1.0)
    return np.degrees(np.arccos(c))


# ------------------------------------------------------------------ per layer
def layer_metrics(result) -> dict[str, np.ndarray]:
    """Per-layer measures of a layer stack.

    Parameters
    ----------
    result : SliceResult

    Returns
    -------
    dict of (n,) arrays
        ``index`` and ``parent`` (int, parent -1 for a root layer),
        ``thickness_min``, ``thickness_max``, ``thickness_mean`` (mm, local
        thickness over the layer's loop points), ``tilt_base_deg`` (angle of the
        layer normal to the base normal), ``tilt_parent_deg`` (to the parent's
        normal), ``iterations`` (int).
    """
    layers = result.layers
    n = len(layers)
    normals = result.normals
    par = np.array([-1 if l.parent is None else l.parent for l in layers], dtype=np.int64)
    pn = np.where(par[:, None] >= 0, normals[np.maximum(par, 0)] if n else normals, result.base.normal)
    th_min = np.array([l.thickness_min for l in layers], dtype=float)
    th_max = np.array([l.thickness_max for l in layers], dtype=float)
    th_mean = np.array([float(l.thickness.mean()) if len(l.thickness) else math.nan for l in layers], dtype=float)
    base = np.broadcast_to(result.base.normal, normals.shape)
    return {
        "index": np.arange(n, dtype=np.int64),
        "parent": par,
        "thickness_min": th_min,
        "thickness_max": th_max,
        "thickness_mean": th_mean,
        "tilt_base_deg": _angle_deg(normals, base),
        "tilt_parent_deg": _angle_deg(normals, pn.reshape(-1, 3)),
        "iterations": result.iterations,
    }


# ------------------------------------------------------------------ per facet
def _tol(mesh, tol: float | None, result=None) -> float:
    """Default: ``1e-6 * scale``, at least ``CAP_RTOL * layer_height`` (the engine's "already covered")."""
    if tol is not None:
        return float(tol)
    h = float((result.params or {}).get("layer_height") or 0.0) if result is not None else 0.0
    return max(1e-6 * mesh.scale, CAP_RTOL * h)


def _parent_planes(result) -> list[Plane]:
    return [result.parent_plane(l) for l in result.layers]


def assign_facets(result, mesh, *, tol: float | None = None) -> np.ndarray:
    """The layer each facet lies in (module docstring, "Slab of a layer").

    Parameters
    ----------
    result : SliceResult
    mesh : Mesh
        The sliced mesh, ``m`` faces.
    tol : float, optional
        Distance tolerance in mm (default ``1e-6 * mesh.scale``, at least
        ``CAP_RTOL * layer_height``: the engine leaves material that thin above a cap).

    Returns
    -------
    (m,) int
        Layer index per facet, ``-1`` for facets in no slab.
    """
    tol = _tol(mesh, tol, result)
    c = mesh.face_centroids
    f = mesh.face_normals
    out = np.full(mesh.n_faces, -1, dtype=np.int64)
    parents = _parent_planes(result)
    index = mesh.face_index
    for k, layer in enumerate(result.layers):
        K, P = layer.plane, parents[k]
        # only faces near the slab (a superset from the spatial index), not yet assigned
        todo = np.unique(index.between(P, K, pad=tol))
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
        cc = c[todo]
        box = np.all((cc >= lo) & (cc <= hi), axis=1)
        dp = (cc - P.origin) @ P.normal
        dk = (cc - K.origin) @ K.normal
        up = f[todo] @ K.normal >= 0
        top_ok = np.where(up, dk <= tol, dk < -tol)
        inside = box & (dp >= -tol) & top_ok
        out[todo[inside]] = k
    return out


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
    n = len(result.layers)
    t = np.full(len(c), np.nan)
    ok = layer_of >= 0
    if n == 0 or not ok.any():
        return t
    parents = _parent_planes(result)
    ko = np.array([l.plane.origin for l in result.layers])
    kn = result.normals
    po = np.array([p.origin for p in parents])
    pn = np.array([p.normal for p in parents])
    k = layer_of[ok]
    cc = c[ok]
    p = cc - np.einsum("ij,ij->i", cc - po[k], pn[k])[:, None] * pn[k]
    den = np.einsum("ij,ij->i", pn[k], kn[k])
    num = np.einsum("ij,ij->i", ko[k] - p, kn[k])
    with np.errstate(divide="ignore", invalid="ignore"):
        t[ok] = np.where(np.abs(den) > 1e-12, num / den, np.nan)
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
        Distance tolerance in mm (default ``1e-6 * mesh.scale``, at least
        ``CAP_RTOL * layer_height``: the engine leaves material that thin above a cap).
    flat_deg : float
        Normals within this angle of the layer normal count as flat.

    Returns
    -------
    FacetMetrics
    """
    mesh = _mesh(result, mesh)
    tol = _tol(mesh, tol, result)
    m = mesh.n_faces
    f = mesh.face_normals
    c = mesh.face_centroids
    layer = assign_facets(result, mesh, tol=tol)
    ok = layer >= 0
    d = np.full((m, 3), np.nan)
    if ok.any():
        d[ok] = result.normals[layer[ok]]
    base = result.base
    cos_flat = math.cos(math.radians(flat_deg))
    on_base = (np.abs(base.signed_distance(c)) <= tol) & (f @ base.normal <= -cos_flat)

    overhang = np.full(m, np.nan)
    # an open surface has no outside: a facet overhangs whichever way it is wound
    fo = f if mesh.closed else -np.abs(np.einsum("ij,ij->i", f, np.nan_to_num(d)))[:, None] * np.nan_to_num(d)
    overhang[ok] = overhang_angles(fo[ok], d[ok])
    overhang[on_base & ok] = 0.0

    t = local_thickness(result, c, layer)
    cusp = np.full(m, np.nan)
    cusp[ok] = cusp_heights(t[ok], f[ok], d[ok])
    # flat facets on a slab boundary, or ending the part, have no staircase
    fd = np.einsum("ij,ij->i", f, np.nan_to_num(d))
    flat_up = ok & (fd >= cos_flat)
    flat_down = ok & (fd <= -cos_flat)
    n = len(result.layers)
    if n:
        ko = np.array([l.plane.origin for l in result.layers])
        parents = _parent_planes(result)
        po = np.array([p.origin for p in parents])
        pn = np.array([p.normal for p in parents])
        k = np.maximum(layer, 0)
        dk = np.einsum("ij,ij->i", c - ko[k], result.normals[k])
        dp = np.einsum("ij,ij->i", c - po[k], pn[k])
        has_child = np.zeros(n, bool)
        kids = [l.parent for l in result.layers if l.parent is not None]
        has_child[kids] = True
        top = ~has_child[k]
        zero = (flat_up & ((np.abs(dk) <= tol) | top)) | (flat_down & (np.abs(dp) <= tol)) | (on_base & ok)
        cusp[zero] = 0.0
    return FacetMetrics(layer, mesh.face_areas.copy(), overhang, t, cusp, on_base)


# ------------------------------------------------------------------ per part
@dataclass(frozen=True)
class PartMetrics:
    """The quality of a layer stack in one record (``to_dict`` for tables and JSON).

    Attributes
    ----------
    strategy : str
    layers, cap_layers : int
    iterations_max : int
    iterations_mean : float
    thickness_min, thickness_max : float
        Over all loop points (mm).
    tilt_max_deg : float
        Largest angle of a layer normal to the base normal.
    threshold_deg : float
        Overhang angle above which a facet needs support.
    surface_area_mm2 : float
    support_area_mm2 : float
        Area of the facets whose overhang exceeds ``threshold_deg``.
    support_area_fraction : float
        ``support_area_mm2 / surface_area_mm2``.
    max_overhang_deg : float
    cusp_mean, cusp_p95, cusp_max : float
        Area-weighted mean, area-weighted 95th percentile and maximum cusp
        height over the assigned facets (mm).
    unsliced_area_mm2 : float
        Sum of the areas of ``result.unreached``.
    unassigned_area_mm2 : float
        Area of the facets in no layer's slab.
    time_s : float
        Slicing time (``summary["time_s"]``).
    """

    strategy: str
    layers: int
    cap_layers: int
    iterations_max: int
    iterations_mean: float
    thickness_min: float
    thickness_max: float
    tilt_max_deg: float
    threshold_deg: float
    surface_area_mm2: float
    support_area_mm2: float
    support_area_fraction: float
    max_overhang_deg: float
    cusp_mean: float
    cusp_p95: float
    cusp_max: float
    unsliced_area_mm2: float
    unassigned_area_mm2: float
    time_s: float

    def to_dict(self) -> dict:
        """Plain-Python dict (floats rounded to 6 digits, ``nan`` as ``None``)."""
        out = {}
        for k, v in asdict(self).items():
            if isinstance(v, float):
                v = None if not math.isfinite(v) else round(v, 6)
            out[k] = v
        return out


def _mesh(result, mesh):
    mesh = result.mesh if mesh is None else mesh
    if mesh is None:
        raise ValueError("the metrics need the sliced mesh: this result has none (pass mesh=...)")
    from ..geometry.mesh import Mesh

    if not isinstance(mesh, Mesh):
        from ..api import as_mesh

        mesh = as_mesh(mesh, allow_open=True)[0]
    expected = result.input.get("faces")
    if expected is not None and int(expected) != mesh.n_faces:
        raise ValueError(f"the mesh has {mesh.n_faces} faces but the layers were sliced from one with {expected}")
    return mesh


def part_metrics(
    result,
    mesh=None,
    *,
    threshold_deg: float = 45.0,
    tol: float | None = None,
    facets: FacetMetrics | None = None,
) -> PartMetrics:
    """Summarise a layer stack: layers, support area, overhang, cusp, unsliced area, time.

    Parameters
    ----------
    result : SliceResult
    mesh : Mesh, optional
        Default ``result.mesh``.
    threshold_deg : float
        Facets with an overhang above this angle need support (default 45).
    tol : float, optional
        Distance tolerance in mm (see :func:`facet_metrics`).
    facets : FacetMetrics, optional
        Precomputed :func:`facet_metrics` of ``result`` (to avoid recomputing).

    Returns
    -------
    PartMetrics
    """
    if not (0.0 <= float(threshold_deg) <= 90.0):
        raise ValueError(f"threshold must be an angle between 0 and 90 degrees, got {threshold_deg!r}")
    mesh = _mesh(result, mesh)
    fm = facets if facets is not None else facet_metrics(result, mesh, tol=tol)
    lm = layer_metrics(result)
    area = fm.area
    ok = fm.layer >= 0
    total = float(area.sum())
    support = float(area[ok & (fm.overhang_deg > threshold_deg)].sum())
    wa = area[ok]
    cusp = fm.cusp[ok]
    cusp_mean = float((cusp * wa).sum() / wa.sum()) if wa.sum() > 0 else math.nan
    n = len(result.layers)
    s = result.summary
    nanmax = lambda a: float(np.nanmax(a)) if len(a) and np.isfinite(a).any() else math.nan  # noqa: E731
    nanmin = lambda a: float(np.nanmin(a)) if len(a) and np.isfinite(a).any() else math.nan  # noqa: E731
    return PartMetrics(
        strategy=str(result.params.get("strategy", s.get("strategy", "?"))),
        layers=n,
        cap_layers=sum(1 for l in result.layers if l.kind == "cap"),
        iterations_max=int(lm["iterations"].max()) if n else 0,
        iterations_mean=float(lm["iterations"].mean()) if n else 0.0,
        thickness_min=nanmin(lm["thickness_min"]),
        thickness_max=nanmax(lm["thickness_max"]),
        tilt_max_deg=nanmax(lm["tilt_base_deg"]),
        threshold_deg=float(threshold_deg),
        surface_area_mm2=total,
        support_area_mm2=support,
        support_area_fraction=support / total if total > 0 else math.nan,
        max_overhang_deg=nanmax(fm.overhang_deg[ok]),
        cusp_mean=cusp_mean,
        cusp_p95=weighted_percentile(cusp, wa, 95.0),
        cusp_max=nanmax(cusp),
        unsliced_area_mm2=float(sum(float(u.get("area_mm2", 0.0)) for u in result.unreached)),
        unassigned_area_mm2=float(area[~ok].sum()),
        time_s=float(s.get("time_s", math.nan)),
    )
