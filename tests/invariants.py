"""Reusable invariant checks for :class:`nuslice.SliceResult` (independent of the engine).

Import from any test (``tests/conftest.py`` puts this folder on ``sys.path``)::

    from invariants import check_result, check_uniform
    report = check_result(result, A, B, H)

Every check recomputes what it verifies from the mesh and the planes with its own
code (its own face adjacency, its own wedge test, its own signed areas); it reads
from the library only the result being checked and, for the "no adjacent loop
dropped" check, the full plane section :func:`nuslice.section`.

Tolerances (``scale`` is the mesh's bounding-box diagonal):

* on the plane / on the surface: ``1e-6 * scale``;
* thickness window: ``[A - 0.005 H, B + 0.005 H]`` (caps: ``<= B + 0.005 H``);
* uniform slicing: normals within ``1e-12``, spacing within ``1e-9``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

__all__ = [
    "check_no_overlap",
    "deposited_before",
    "InvariantError",
    "check_result",
    "check_uniform",
    "check_layer_geometry",
    "wedge_faces",
    "face_adjacency",
    "flood_faces",
    "loop_signed_areas",
]

ON_RTOL = 1e-6
TH_RTOL = 0.005


class InvariantError(AssertionError):
    pass


def _fail(msg: str):
    raise InvariantError(msg)


# ---------------------------------------------------------------------- geometry helpers
def _basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A right-handed in-plane basis (u, v) with u x v = n, chosen independently of the library."""
    n = np.asarray(n, float)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(a, n)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return u, v


def loop_signed_areas(points: np.ndarray, offsets: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Signed area of every (closed) loop about ``normal`` (positive = counter-clockwise seen from its tip)."""
    u, v = _basis(normal)
    offsets = np.asarray(offsets)
    nl = len(offsets) - 1
    if nl == 0:
        return np.zeros(0)
    lid = np.repeat(np.arange(nl), np.diff(offsets))
    cnt = np.diff(offsets)
    cen = np.stack([np.bincount(lid, weights=points[:, j], minlength=nl) for j in range(3)], axis=1) / cnt[:, None]
    c = points - cen[lid]
    x, y = c @ u, c @ v
    nxt = np.arange(1, len(points) + 1)
    nxt[offsets[1:] - 1] = offsets[:-1]
    cross = x * y[nxt] - x[nxt] * y
    return 0.5 * np.add.reduceat(cross, offsets[:-1])


def face_adjacency(faces: np.ndarray):
    """Sparse symmetric face-face adjacency through shared undirected edges (own implementation)."""
    f = np.asarray(faces, np.int64)
    m = len(f)
    he = np.stack([f, np.roll(f, -1, axis=1)], axis=2).reshape(-1, 2)
    key = np.sort(he, axis=1)
    fid = np.repeat(np.arange(m), 3)
    order = np.lexsort((key[:, 1], key[:, 0]))
    ks = key[order]
    same = np.all(ks[1:] == ks[:-1], axis=1)
    a = fid[order[:-1][same]]
    b = fid[order[1:][same]]
    g = coo_matrix((np.ones(len(a)), (a, b)), shape=(m, m))
    return (g + g.T).tocsr()


def edge_pairs(faces: np.ndarray):
    """Face pairs sharing an edge, and that edge's two vertices (own implementation): ``(a, b, v0, v1)``."""
    f = np.asarray(faces, np.int64)
    he = np.stack([f, np.roll(f, -1, axis=1)], axis=2).reshape(-1, 2)
    key = np.sort(he, axis=1)
    fid = np.repeat(np.arange(len(f)), 3)
    order = np.lexsort((key[:, 1], key[:, 0]))
    ks = key[order]
    same = np.all(ks[1:] == ks[:-1], axis=1)
    return fid[order[:-1][same]], fid[order[1:][same]], ks[:-1][same, 0], ks[:-1][same, 1]


def _t_interval_ok(v0, v1, bound):
    """Per segment, the parameter interval in [0, 1] where ``v0 + t (v1 - v0) >= bound``: (lo, hi)."""
    dv = v1 - v0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (bound - v0) / dv
    lo = np.where(dv > 0, np.maximum(t, 0.0), 0.0)
    hi = np.where(dv < 0, np.minimum(t, 1.0), 1.0)
    never = (dv == 0) & (v0 < bound)
    return np.where(never, 1.0, lo), np.where(never, 0.0, hi)


def edge_graph(pairs, V, lower_o, lower_n, upper_o=None, upper_n=None, *, low: float, high: float, m: int):
    """Adjacency through the shared edges that have a point with ``lower >= low`` and ``upper <= high``.

    Without an upper plane, ``lower <= high`` (a band above ``lower``). On a coarse
    mesh two long faces of different branches may both pass between two planes
    while the edge they share lies far below: such an edge does not link them.
    """
    a, b, v0, v1 = pairs
    l0, l1 = (V[v0] - lower_o) @ lower_n, (V[v1] - lower_o) @ lower_n
    lo1, hi1 = _t_interval_ok(l0, l1, low)
    if upper_n is None:
        u0, u1 = -l0, -l1
    else:
        u0, u1 = -((V[v0] - upper_o) @ upper_n), -((V[v1] - upper_o) @ upper_n)
    lo2, hi2 = _t_interval_ok(u0, u1, -high)
    ok = np.maximum(lo1, lo2) <= np.minimum(hi1, hi2)
    g = coo_matrix((np.ones(int(ok.sum())), (a[ok], b[ok])), shape=(m, m))
    return (g + g.T).tocsr()


def flood_faces(adj, allowed: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """Boolean mask: faces of ``allowed`` (mask) connected to ``seeds`` (ids) through allowed faces."""
    allowed = np.asarray(allowed, bool)
    idx = np.flatnonzero(allowed)
    if len(idx) == 0:
        return np.zeros_like(allowed)
    sub = adj[idx][:, idx]
    _, lab = connected_components(sub, directed=False)
    pos = np.full(len(allowed), -1)
    pos[idx] = np.arange(len(idx))
    s = pos[np.unique(np.asarray(seeds, np.int64))]
    s = s[s >= 0]
    out = np.zeros_like(allowed)
    if len(s) == 0:
        return out
    good = np.zeros(lab.max() + 1, bool)
    good[lab[s]] = True
    out[idx[good[lab]]] = True
    return out


def wedge_faces(triangles: np.ndarray, lower_o, lower_n, upper_o, upper_n, pad: float, upper_pad: float | None = None) -> np.ndarray:
    """Exact test: which triangles have a point ``x`` with ``lower(x) >= -pad`` and ``upper(x) <= upper_pad``.

    ``upper_pad`` defaults to ``pad``; a negative ``upper_pad`` excludes faces that
    lie in the upper plane (they bound material *above* the layer, not in it).

    The image of a triangle under ``x -> (lower(x), upper(x))`` is the 2-D triangle of
    its corners' values; it meets the quadrant ``{a >= -pad, b <= pad}`` iff a corner
    lies in it, an edge crosses it, or the quadrant's corner lies in the triangle.
    """
    a = (triangles - lower_o) @ lower_n  # (m, 3)
    b = (triangles - upper_o) @ upper_n
    if upper_pad is not None:
        b = b + (pad - upper_pad)  # now the condition reads b <= pad
    inq = (a >= -pad) & (b <= pad)
    hit = inq.any(axis=1)
    rest = np.flatnonzero(~hit & (a.max(axis=1) >= -pad) & (b.min(axis=1) <= pad))
    if len(rest):
        A, Bv = a[rest], b[rest]
        h = np.zeros(len(rest), bool)
        for i in range(3):
            j = (i + 1) % 3
            a0, a1, b0, b1 = A[:, i], A[:, j], Bv[:, i], Bv[:, j]
            lo = np.zeros(len(rest))
            hi = np.ones(len(rest))
            # a0 + t (a1 - a0) >= -pad
            da = a1 - a0
            with np.errstate(divide="ignore", invalid="ignore"):
                ta = (-pad - a0) / da
                tb = (pad - b0) / (b1 - b0)
            lo = np.where(da > 0, np.maximum(lo, ta), lo)
            hi = np.where(da < 0, np.minimum(hi, ta), hi)
            bad_a = (da == 0) & (a0 < -pad)
            db = b1 - b0
            hi = np.where(db > 0, np.minimum(hi, tb), hi)
            lo = np.where(db < 0, np.maximum(lo, tb), lo)
            bad_b = (db == 0) & (b0 > pad)
            h |= (lo <= hi) & ~bad_a & ~bad_b
        # the quadrant's corner inside the 2-D triangle
        cx, cy = -pad, pad
        x0, y0, x1, y1, x2, y2 = A[:, 0], Bv[:, 0], A[:, 1], Bv[:, 1], A[:, 2], Bv[:, 2]
        d1 = (cx - x1) * (y0 - y1) - (x0 - x1) * (cy - y1)
        d2 = (cx - x2) * (y1 - y2) - (x1 - x2) * (cy - y2)
        d3 = (cx - x0) * (y2 - y0) - (x2 - x0) * (cy - y0)
        neg = (d1 < 0) | (d2 < 0) | (d3 < 0)
        pos = (d1 > 0) | (d2 > 0) | (d3 > 0)
        h |= ~(neg & pos)
        hit[rest] = h
    return hit


def _dist_to_triangles(tri: np.ndarray, pts: np.ndarray) -> np.ndarray:
    if len(pts) == 0:
        return np.zeros(0)
    cp = trimesh.triangles.closest_point(tri, pts)
    return np.linalg.norm(cp - pts, axis=1)


def _loop_next(offsets: np.ndarray, closed: np.ndarray) -> np.ndarray:
    p = int(offsets[-1])
    nxt = np.arange(1, p + 1)
    ends = offsets[1:] - 1
    nxt[ends] = np.where(closed, offsets[:-1], -1)
    return nxt


# ---------------------------------------------------------------------- report
def _in_loops(points2: np.ndarray, layer, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Whether each 2-D point (in the layer plane's basis ``u, v``) lies inside the layer's region (even-odd over its loops)."""
    from matplotlib.path import Path as MplPath

    inside = np.zeros(len(points2), bool)
    o = layer.plane.origin
    for k in range(layer.n_loops):
        q = layer.loop(k) - o
        if len(q) >= 3:
            inside ^= MplPath(np.c_[q @ u, q @ v]).contains_points(points2)
    return inside


def deposited_before(result, upto: int, tris: np.ndarray, pad: float, reach: float) -> np.ndarray:
    """(m,) bool: faces lying wholly in material the layers printed before ``upto`` deposited.

    A layer deposits its slab (between the plane its thickness is measured from and
    its own plane) over its loops. A corner of a face counts as deposited when it
    lies in some such slab (``pad`` either way) and projects onto that layer's plane
    inside its loops or within ``reach`` of a loop point (the surface's corners
    project onto the loops' outline); a face, when its three corners do. Computed
    here from the planes and loops alone (own code, not the library's marks).
    """
    pts = tris.reshape(-1, 3)
    dep = np.zeros(len(pts), bool)
    for l in result.layers[:upto]:
        if l.n_loops == 0:
            continue
        below = result.parent_plane(l)
        cand = np.flatnonzero(~dep)
        p = pts[cand]
        cand = cand[((p - below.origin) @ below.normal >= -pad) & ((p - l.plane.origin) @ l.plane.normal <= pad)]
        if len(cand) == 0:
            continue
        u, v = _basis(l.plane.normal)
        c = pts[cand] - l.plane.origin
        c2 = np.c_[c @ u, c @ v]
        q = l.points - l.plane.origin
        near = cKDTree(np.c_[q @ u, q @ v]).query(c2, k=1)[0] <= reach
        dep[cand[near | _in_loops(c2, l, u, v)]] = True
    return dep.reshape(-1, 3).all(axis=1)


def check_no_overlap(result, A: float) -> None:
    """Nothing deposited twice: the middle of each layer's slab lies in no other layer's slab.

    For every layer ``i``, its loop points moved back half their thickness towards the
    plane it rests on; each such point must not lie deeper than ``A / 4`` inside the
    slab of another layer ``j`` (between ``j``'s lower plane and its plane) at a place
    over ``j``'s loops. Quadratic in the layers: for fixtures, not for large parts.

    A merge layer's points are moved back along its main parent's plane, and a merge
    layer's slab is taken above that plane only: on a merge of fronts side by side
    whose planes differ a lot (distorted_a's merge outside the window) this flags
    points over the other parent. It is meant for a ring's or a U tube's crown.
    """
    layers = result.layers
    mids = []
    for l in layers:
        below = result.parent_plane(l)
        t = below.signed_distance(l.points) if len(l.points) else np.zeros(0)
        mids.append(l.points - 0.5 * t[:, None] * below.normal[None, :])
    margin = 0.25 * A
    for j, lj in enumerate(layers):
        below = result.parent_plane(lj)
        u, v = _basis(lj.plane.normal)
        for i, m in enumerate(mids):
            if i == j or len(m) == 0 or lj.n_loops == 0:
                continue
            a = below.signed_distance(m)
            b = lj.plane.signed_distance(m)
            deep = (a > margin) & (b < -margin)
            if not deep.any():
                continue
            q = m[deep] - lj.plane.origin
            hit = _in_loops(np.c_[q @ u, q @ v], lj, u, v)
            if hit.any():
                _fail(f"layer {layers[i].index}'s slab overlaps layer {lj.index}'s (material deposited twice), "
                      f"e.g. at {np.round(m[deep][hit][0], 3).tolist()}")


@dataclass
class Report:
    layers: int = 0
    caps: int = 0
    loops: int = 0
    points: int = 0
    thickness_min: float = np.inf
    thickness_max: float = -np.inf
    max_jump: float = 0.0
    unreached_faces: int = 0
    notes: list = field(default_factory=list)


# ---------------------------------------------------------------------- per layer
def _under(layer, parent_layers, lo) -> np.ndarray:
    """For a merge layer: the parent each point is measured from.

    The parent whose loop points are nearest; when the point lies less than ``lo``
    above that one, the nearest parent it lies at least ``lo`` above (if any).
    """
    P = np.asarray(layer.points, float)
    dist = np.stack([cKDTree(np.asarray(p.points, float)).query(P, k=1)[0] for p in parent_layers], axis=1)
    d = np.stack([(P - p.plane.origin) @ p.plane.normal for p in parent_layers], axis=1)
    under = dist.argmin(axis=1)
    rows = np.arange(len(P))
    low = d[rows, under] < lo
    alt = np.where(d >= lo, dist, np.inf)
    ok = low & np.isfinite(alt.min(axis=1))
    under[ok] = alt[ok].argmin(axis=1)
    return under


def check_layer_geometry(layer, mesh, parent_plane, *, A, B, H, require_closed=True, tol=None, parent_layers=None, warnings=()) -> dict:
    """Arrays, closure, on-plane, on-surface, thickness and orientation of one layer.

    ``parent_plane`` is one plane, or for a merge layer the list of its parents'
    planes (with ``parent_layers``): then every point's thickness is checked against
    the parent whose loops are nearest to it (the one under it).
    """
    scale = float(mesh.scale)
    tol = ON_RTOL * scale if tol is None else tol
    i = layer.index
    P = np.asarray(layer.points, float)
    off = np.asarray(layer.offsets)
    nl = len(off) - 1
    if nl < 1:
        _fail(f"layer {i}: no loops")
    if off[0] != 0 or off[-1] != len(P) or np.any(np.diff(off) < 2):
        _fail(f"layer {i}: bad offsets {off[:10]}... for {len(P)} points")
    for name in ("closed", "hole", "region"):
        if len(getattr(layer, name)) != nl:
            _fail(f"layer {i}: {name} has {len(getattr(layer, name))} entries for {nl} loops")
    if len(layer.thickness) != len(P):
        _fail(f"layer {i}: thickness has {len(layer.thickness)} entries for {len(P)} points")
    if layer.faces is None or len(layer.faces) != len(P):
        _fail(f"layer {i}: faces missing or wrong length")
    if not np.all(np.isfinite(P)):
        _fail(f"layer {i}: non-finite points")
    closed = np.asarray(layer.closed, bool)
    if require_closed and not closed.all():
        _fail(f"layer {i}: {int((~closed).sum())} open loop(s) on a closed mesh")
    if np.any(np.diff(off)[closed] < 3):
        _fail(f"layer {i}: a closed loop with fewer than 3 points")

    n = np.asarray(layer.plane.normal, float)
    if abs(np.linalg.norm(n) - 1) > 1e-12:
        _fail(f"layer {i}: plane normal not unit ({np.linalg.norm(n)})")
    d_plane = (P - layer.plane.origin) @ n
    if np.max(np.abs(d_plane)) > tol:
        j = int(np.argmax(np.abs(d_plane)))
        _fail(f"layer {i}: point {j} is {d_plane[j]:.3g} mm off its plane (tol {tol:.3g})")

    # on the surface: p_j and p_{j+1} on triangle faces[j]
    F = np.asarray(layer.faces, np.int64)
    nxt = _loop_next(off, closed)
    has = F >= 0
    if np.any(~has & (nxt >= 0)):
        _fail(f"layer {i}: a segment without a face (faces == -1 not at an open end)")
    if np.any(mesh.n_faces <= F):
        _fail(f"layer {i}: face index out of range")
    tri = mesh.vertices[mesh.faces[F[has]]]
    d0 = _dist_to_triangles(tri, P[has])
    if len(d0) and d0.max() > tol:
        j = int(np.flatnonzero(has)[np.argmax(d0)])
        _fail(f"layer {i}: point {j} is {d0.max():.3g} mm from its segment's face {F[j]} (tol {tol:.3g})")
    ok = has & (nxt >= 0)
    d1 = _dist_to_triangles(mesh.vertices[mesh.faces[F[ok]]], P[nxt[ok]])
    if len(d1) and d1.max() > tol:
        j = int(np.flatnonzero(ok)[np.argmax(d1)])
        _fail(f"layer {i}: the end of segment {j} is {d1.max():.3g} mm from its face {F[j]} (tol {tol:.3g})")

    # thickness: recomputed against the parent plane (under each point), and within the window
    if isinstance(parent_plane, (list, tuple)):
        under = _under(layer, parent_layers, 0.5 * A)
        th = np.empty(len(P))
        for j, pl in enumerate(parent_plane):
            th[under == j] = (P[under == j] - pl.origin) @ pl.normal
    else:
        th = (P - parent_plane.origin) @ parent_plane.normal
    if np.max(np.abs(th - layer.thickness)) > tol:
        j = int(np.argmax(np.abs(th - layer.thickness)))
        _fail(f"layer {i}: stored thickness {layer.thickness[j]:.9g} != distance to parent plane {th[j]:.9g}")
    lo, hi = A - TH_RTOL * H, B + TH_RTOL * H
    if layer.kind == "layer" and layer.step == "merge-outside":
        # the best merge plane found, outside the window: only allowed with a warning naming it
        if not any("merge" in w and "outside" in w for w in warnings):
            _fail(f"layer {i}: a merge layer outside the window without a warning")
    elif layer.kind == "layer":
        if th.min() < lo or th.max() > hi:
            _fail(f"layer {i}: thickness [{th.min():.6g}, {th.max():.6g}] outside [{lo:.6g}, {hi:.6g}]")
    elif layer.kind == "cap":
        if th.max() > hi or th.min() < -TH_RTOL * H:
            _fail(f"cap layer {i}: thickness [{th.min():.6g}, {th.max():.6g}] outside [0, {hi:.6g}]")
    else:
        _fail(f"layer {i}: unknown kind {layer.kind!r}")

    # orientation: outer loops counter-clockwise about the normal, holes clockwise
    hole = np.asarray(layer.hole, bool)
    region = np.asarray(layer.region, np.int64)
    ar = loop_signed_areas(P, off, n)
    for k in np.flatnonzero(closed):
        if hole[k] and ar[k] >= 0:
            _fail(f"layer {i}: hole loop {k} is not clockwise (signed area {ar[k]:.6g})")
        if not hole[k] and ar[k] <= 0:
            _fail(f"layer {i}: outer loop {k} is not counter-clockwise (signed area {ar[k]:.6g})")
    # regions: an outer loop is its own region; a hole's region is an outer loop that contains it
    if np.any((region < 0) | (region >= nl)):
        _fail(f"layer {i}: region index out of range")
    for k in range(nl):
        r = region[k]
        if not hole[k] and r != k:
            _fail(f"layer {i}: outer loop {k} has region {r}")
        if hole[k]:
            if hole[r]:
                _fail(f"layer {i}: hole {k} belongs to hole {r}")
            import shapely

            u, v = _basis(n)
            q = P[off[r] : off[r + 1]]
            poly = shapely.Polygon(np.column_stack([q @ u, q @ v])).buffer(tol)
            h = P[off[k] : off[k + 1]]
            inside = shapely.contains_xy(poly, h @ u, h @ v)
            if inside.mean() < 0.99:
                _fail(f"layer {i}: hole {k} is not inside its region's outer loop {r}")
    return {"thickness_min": float(th.min()), "thickness_max": float(th.max()), "areas": ar}


# ---------------------------------------------------------------------- the whole result
def check_result(
    result,
    A: float,
    B: float,
    H: float,
    *,
    single_stack: bool | None = None,
    max_jump: float | None = None,
    adjacent: float | None = None,
    require_closed: bool | None = None,
    check_coverage: bool = True,
    check_full_section: bool = True,
    require_all_sliced: bool = False,
) -> Report:
    """Check every invariant of ``result`` (see the module docstring); raise :class:`InvariantError`.

    Parameters
    ----------
    A, B, H : float
        ``min_thickness``, ``max_thickness``, ``layer_height`` the result was made with.
    single_stack : bool, optional
        Require ``parent == index - 1`` (one stack). Otherwise a tree: every parent
        of a layer (``parents``) is an earlier layer (a valid print order), the main
        parent is ``parents[0]``, a layer on the plate or on support has none, and
        each front has at most one cap. Default: single when the result has at most
        one front.
    max_jump : float, optional
        Proxy for "no distant loop picked up": every kept loop must have a point
        within ``max_jump`` of the parent layer's points (3-D). Default
        ``3 B + H + 2 * longest mesh edge``. ``np.inf`` disables the proxy (the exact
        surface-connectivity check always runs). Not applied to the first layer: the
        build plate supports every foot within ``max_thickness`` of it.
    adjacent : float, optional
        Every loop of the full plane section with a point within ``adjacent`` of
        the parent's points must be in the layer. Default ``B / 2``.
    require_closed : bool, optional
        All loops closed (default: when the mesh is closed).
    require_all_sliced : bool
        Nothing unsliced: every face covered, ``unreached`` empty.
    """
    mesh = result.mesh
    if mesh is None:
        _fail("result.mesh is None")
    layers = result.layers
    scale = float(mesh.scale)
    tol = ON_RTOL * scale
    pad = 1e-7 * scale
    V, Fm = mesh.vertices, mesh.faces
    tris = V[Fm]
    edge_len = np.linalg.norm(tris - np.roll(tris, -1, axis=1), axis=2)
    emax = float(edge_len.max())
    if require_closed is None:
        require_closed = bool(mesh.closed)
    if max_jump is None:
        max_jump = 3 * B + H + 2 * emax
    if adjacent is None:
        adjacent = B / 2
    rep = Report(layers=len(layers))
    if len(layers) == 0:
        _fail("no layers")
    base = result.base
    fronts = getattr(result, "fronts", ()) or ()
    if single_stack is None:
        single_stack = len(fronts) <= 1

    # structure
    kinds = [l.kind for l in layers]
    rep.caps = kinds.count("cap")
    for k, l in enumerate(layers):
        if l.index != k:
            _fail(f"layer at position {k} has index {l.index}")
        parents = tuple(getattr(l, "parents", () if l.parent is None else (l.parent,)))
        if single_stack:
            want = None if k == 0 else k - 1
            if l.parent != want:
                _fail(f"layer {k}: parent {l.parent}, expected {want} (single stack)")
        else:
            if any(not (0 <= p < k) for p in parents):
                _fail(f"layer {k}: parents {parents} are not all earlier layers (print order)")
            if (l.parent is None) != (len(parents) == 0) or (parents and parents[0] != l.parent):
                _fail(f"layer {k}: parent {l.parent} is not the first of its parents {parents}")
            if getattr(l, "support", False) and parents:
                _fail(f"layer {k}: starts on support but rests on layers {parents}")
        if l.iterations < 0:
            _fail(f"layer {k}: negative iterations")
    if single_stack and rep.caps > 1:
        _fail(f"{rep.caps} cap layers in a single stack")
    if single_stack and rep.caps == 1 and kinds[-1] != "cap":
        _fail(f"the cap is layer {kinds.index('cap')}, not the last one")
    if not single_stack:
        caps_per_front = np.bincount([l.front for l in layers if l.kind == "cap"], minlength=len(fronts) or 1)
        if caps_per_front.max(initial=0) > 1:
            _fail(f"front {int(np.argmax(caps_per_front))} has {int(caps_per_front.max())} caps")
        for f in fronts:
            mine = [l.index for l in layers if l.front == f.id]
            if not mine or (f.first, f.last, f.layers) != (min(mine), max(mine), len(mine)):
                _fail(f"front {f.id}: first/last/layers {(f.first, f.last, f.layers)} do not match its layers")

    adj = face_adjacency(Fm)
    pairs = edge_pairs(Fm)
    # a part split into bodies (slice_mesh(splits=...)): its mesh is the bodies side by side, each
    # sliced on its own; a loop of another body's section (touching at a cut) is not this layer's
    shells = connected_components(adj, directed=False)[1] if getattr(result, "internal", None) is not None else None
    parent_pts_cache: dict = {}

    def started(l) -> bool:
        """The first layer of a front measured from its own start plane (grown or on support)."""
        return bool(fronts) and fronts[l.front].start is not None and fronts[l.front].first == l.index

    def parent_points(l):
        if started(l):
            return np.zeros((0, 3)), np.zeros(0, np.int64)
        if len(getattr(l, "parents", ())) > 1:
            ps = [layers[p] for p in l.parents]
            return np.concatenate([p.points for p in ps]), np.unique(np.concatenate([p.faces[p.faces >= 0] for p in ps]))
        if l.parent is None:
            if "base" not in parent_pts_cache:
                import nuslice

                # the build plate supports every foot that comes within max_thickness
                # of it: the first layer's seeds are all the faces in that band
                s = nuslice.section(mesh, base.offset(pad))
                d = (tris - base.origin) @ base.normal
                near = np.flatnonzero((d.max(axis=1) >= -pad) & (d.min(axis=1) <= B + TH_RTOL * H + pad))
                parent_pts_cache["base"] = (s.points, np.union1d(near, s.faces[s.faces >= 0]))
            return parent_pts_cache["base"]
        p = layers[l.parent]
        return p.points, np.unique(p.faces[p.faces >= 0])

    def seed_groups(l):
        """(plane, points, faces) the layer may grow from: the whole parent in a single stack;
        in a tree one group per region of each parent (per foot on the plate), so a
        front is checked against its own branch only."""
        ppts, pfaces = parent_points(l)
        pp = result.parent_plane(l)
        if single_stack:
            return [(pp, ppts, pfaces)]
        if l.parent is None:
            lab = flood_labels(pfaces)
            s = nuslice.section(mesh, base.offset(pad))
            out = []
            for c in np.unique(lab):
                fc = pfaces[lab == c]
                on = np.isin(s.faces, fc)
                out.append((pp, s.points[on], fc))
            return out
        out = []
        for p in l.parents:
            par = layers[p]
            for r in np.unique(par.region):
                sel = np.concatenate([np.arange(par.offsets[i], par.offsets[i + 1]) for i in np.flatnonzero(par.region == r)])
                f = par.faces[sel]
                out.append((par.plane, par.points[sel], np.unique(f[f >= 0])))
        return out

    def flood_labels(faces):
        """Components of ``faces`` linked through edges in the band within max_thickness of the plate."""
        idx = np.unique(faces)
        g = edge_graph(pairs, V, base.origin, base.normal, low=-pad, high=B + TH_RTOL * H + pad, m=mesh.n_faces)
        _, lab = connected_components(g[idx][:, idx], directed=False)
        pos = np.searchsorted(idx, faces)
        return lab[pos]

    flooded_any = np.zeros(mesh.n_faces, bool)
    deposited_cache: dict = {}
    import nuslice

    warnings = result.summary.get("warnings", [])
    for l in layers:
        merge = len(getattr(l, "parents", ())) > 1
        pp = result.parent_plane(l)
        if merge:
            g = check_layer_geometry(
                l, mesh, [layers[p].plane for p in l.parents], A=A, B=B, H=H, require_closed=require_closed, tol=tol,
                parent_layers=[layers[p] for p in l.parents], warnings=warnings,
            )
        else:
            g = check_layer_geometry(l, mesh, pp, A=A, B=B, H=H, require_closed=require_closed, tol=tol, warnings=warnings)
        rep.loops += l.n_loops
        rep.points += len(l.points)
        rep.thickness_min = min(rep.thickness_min, g["thickness_min"])
        rep.thickness_max = max(rep.thickness_max, g["thickness_max"])
        thin_cap = l.kind == "cap" and g["thickness_min"] < A - TH_RTOL * H
        if thin_cap and not any("cap" in w or "min_thickness" in w for w in result.summary.get("warnings", [])):
            _fail(f"cap layer {l.index} is {g['thickness_max']:.3g} mm thin, below min_thickness, without a warning")

        # no distant loop: every kept region touches the faces between the planes
        # that are connected (own flood) to the parent's loops. The faces allowed are
        # those with a point on or above the lower plane and strictly below the upper
        # one (a face lying in the upper plane bounds material above the layer and
        # connects nothing in it), plus the faces the upper plane crosses.
        if started(l):
            # the first layer of a front grown from a layer or started on support: it is
            # measured from its front's own start plane; connectivity starts there
            rep.notes.append(f"layer {l.index}: first layer of front {l.front}, from its start plane")
            continue
        full = nuslice.section(mesh, l.plane)
        groups = seed_groups(l)
        reaches = []
        for plane, _gpts, gfaces in groups:
            wedge = wedge_faces(tris, plane.origin, plane.normal, l.plane.origin, l.plane.normal, pad, upper_pad=-pad)
            wedge[full.faces[full.faces >= 0]] = True
            wedge[l.faces[l.faces >= 0]] = True
            g = adj if single_stack else edge_graph(pairs, V, plane.origin, plane.normal, l.plane.origin, l.plane.normal, low=-pad, high=pad, m=mesh.n_faces)
            reaches.append(flood_faces(g, wedge, gfaces))
        lf = l.faces[l.faces >= 0]
        used = [i for i, r in enumerate(reaches) if r[lf].any()] or list(range(len(groups)))
        reach = np.zeros(mesh.n_faces, bool)
        for i in used:
            reach |= reaches[i]
        ppts = np.concatenate([groups[i][1] for i in used]) if used else np.zeros((0, 3))
        flooded_any |= reach
        off = l.offsets
        tree = cKDTree(ppts) if len(ppts) else None
        region = np.asarray(l.region)
        touch = np.array([reach[l.faces[off[k] : off[k + 1]][l.faces[off[k] : off[k + 1]] >= 0]].any() for k in range(l.n_loops)])
        for k in range(l.n_loops):
            if not touch[region == region[k]].any():
                c = l.loop(k).mean(axis=0)
                _fail(
                    f"layer {l.index}: loop {k} (centroid {np.round(c, 3).tolist()}) is not surface-connected "
                    "to the parent's loops through the faces between the two planes (a distant loop)"
                )
            if tree is not None and not l.hole[k] and l.parent is not None:
                dmin = float(tree.query(l.loop(k), k=1)[0].min())
                rep.max_jump = max(rep.max_jump, dmin)
                if dmin > max_jump:
                    _fail(
                        f"layer {l.index}: loop {k} is {dmin:.3g} mm from the parent's loops (> {max_jump:.3g}; "
                        "a distant loop picked up?)"
                    )

        # no adjacent loop dropped (in a tree: adjacent to the parent loops this layer grows from)
        if check_full_section:
            ltree = cKDTree(l.points)
            own = None if shells is None else np.unique(shells[l.faces[l.faces >= 0]])
            for k in range(full.n_loops):
                q = full.loop(k)
                qf = full.loop_faces(k)
                if own is not None and not np.isin(shells[qf[qf >= 0]], own).any():
                    continue
                connected = bool(reach[qf[qf >= 0]].any())
                near = tree is not None and float(tree.query(q, k=1)[0].min()) <= adjacent
                if not (connected or near):
                    continue
                d = ltree.query(q, k=1)[0]
                if np.mean(d <= 10 * tol) < 0.9 and connected and not near:
                    # connected only through material already deposited (a layer closing the gap
                    # between two fronts that face each other): flood again without those faces
                    if l.index not in deposited_cache:
                        deposited_cache.clear()
                        deposited_cache[l.index] = deposited_before(result, l.index, tris, pad, B)
                    dep = deposited_cache[l.index]
                    fresh = np.zeros(mesh.n_faces, bool)
                    for plane, _gpts, gfaces in groups:
                        w2 = wedge_faces(tris, plane.origin, plane.normal, l.plane.origin, l.plane.normal, pad, upper_pad=-pad)
                        w2[full.faces[full.faces >= 0]] = True
                        w2[l.faces[l.faces >= 0]] = True
                        w2 &= ~dep
                        w2[gfaces] = True
                        g2 = adj if single_stack else edge_graph(pairs, V, plane.origin, plane.normal, l.plane.origin, l.plane.normal, low=-pad, high=pad, m=mesh.n_faces)
                        fresh |= flood_faces(g2, w2, gfaces)
                    connected = bool(fresh[qf[qf >= 0]].any())
                if np.mean(d <= 10 * tol) < 0.9 and (connected or near):
                    why = "surface-connected to the parent's loops between the planes" if connected else f"within {adjacent:.3g} mm of the parent's loops"
                    _fail(
                        f"layer {l.index}: a loop of the full section (centroid {np.round(q.mean(axis=0), 3).tolist()}, "
                        f"{len(q)} points) is {why} but missing from the layer"
                    )

    # coverage
    covered = result.covered
    if covered is None or len(covered) != mesh.n_faces:
        _fail("result.covered missing or wrong length")
    n_un = int(np.count_nonzero(~covered))
    rep.unreached_faces = n_un
    s_un = sum(int(u["faces"]) for u in result.unreached)
    if s_un != n_un:
        _fail(f"unreached reports {s_un} faces, but {n_un} faces are not covered")
    a_un = sum(float(u["area_mm2"]) for u in result.unreached)
    if abs(a_un - float(mesh.face_areas[~covered].sum())) > 1e-5 * max(1.0, float(mesh.face_areas.sum())):
        _fail(f"unreached area {a_un} != area of the uncovered faces {mesh.face_areas[~covered].sum()}")
    for u in result.unreached:
        for key in ("area_mm2", "centroid", "bounds", "faces", "reason"):
            if key not in u:
                _fail(f"unreached entry without {key!r}: {u}")
    missing = flooded_any & ~covered
    if missing.any():
        f = int(np.flatnonzero(missing)[0])
        _fail(f"{int(missing.sum())} faces reached between some layer and its parent are not marked covered (e.g. face {f})")
    if check_coverage:
        cen = tris.mean(axis=1)
        ok = np.zeros(mesh.n_faces, bool)
        ctol = 1e-6 * scale
        has_child = np.zeros(len(layers), bool)
        for l in layers:
            for pp in result.parent_planes(l) if hasattr(result, "parent_planes") else [result.parent_plane(l)]:
                a = (cen - pp.origin) @ pp.normal
                b = (cen - l.plane.origin) @ l.plane.normal
                ok |= (a >= -ctol) & (b <= ctol)
            for p in getattr(l, "parents", ()):
                has_child[p] = True
        ends = [layers[-1]] if single_stack else [l for l in layers if not has_child[l.index]]
        for end in ends:
            c = (cen - end.plane.origin) @ end.plane.normal
            ok |= (c >= -ctol) & (c <= B + TH_RTOL * H)
        # faces on or below the base plane are not sliced
        ok |= ((tris - base.origin) @ base.normal).max(axis=1) <= ctol
        bad = covered & ~ok
        if bad.any():
            f = int(np.flatnonzero(bad)[0])
            _fail(
                f"{int(bad.sum())} covered faces lie in no layer's slab nor within max_thickness above the last layer "
                f"(e.g. face {f}, centroid {np.round(cen[f], 3).tolist()})"
            )
    if require_all_sliced and (n_un or result.unreached):
        _fail(f"{n_un} faces ({a_un:.3g} mm^2) are not sliced: {[u['reason'][:40] for u in result.unreached]}")
    return rep


def check_uniform(result, H: float, *, normal_tol: float = 1e-12, spacing_tol: float = 1e-9) -> None:
    """``min = layer = max``: every normal is the base normal, the spacing is exactly ``H`` (but the final cap)."""
    n0 = np.asarray(result.base.normal, float)
    prev = float(result.base.origin @ n0)
    for l in result.layers:
        dn = float(np.max(np.abs(np.asarray(l.plane.normal) - n0)))
        if dn > normal_tol:
            _fail(f"uniform: layer {l.index} normal {l.plane.normal} differs from the base normal by {dn:.3g}")
        h = float(l.plane.origin @ n0)
        if l.kind != "cap" and abs(h - prev - H) > spacing_tol:
            _fail(f"uniform: layer {l.index} is {h - prev:.12g} mm above its parent, not {H}")
        if l.kind == "cap" and not (0 < h - prev <= H + spacing_tol):
            _fail(f"uniform: the cap is {h - prev:.12g} mm above its parent")
        if l.iterations != 0:
            _fail(f"uniform: layer {l.index} needed {l.iterations} iterations")
        prev = h
