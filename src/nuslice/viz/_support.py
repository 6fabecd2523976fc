"""Which facets need support: a simple facet-to-layer assignment (private to viz).

Each facet is assigned to the layer whose slab (between its parent plane and its
own plane) contains the facet's centroid; where several slabs contain it (the
planes of a bent part extend far beyond their loops) the layer whose loop centroid
is nearest wins, and a facet in no slab goes to the nearest layer. The overhang of
a facet against its layer's build direction ``d`` (the layer normal) is
``asin(max(0, -f . d))`` for the facet's unit normal ``f``: 0 for a wall or an upper
surface, 90 deg for a face looking straight down. Facets resting on the base
plane are supported by it and never count.
"""

from __future__ import annotations

import numpy as np

__all__ = ["mesh_arrays", "assign_faces", "overhang_deg", "support_facets"]

_CHUNK = 8192


def mesh_arrays(mesh) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (n, 3) float64, faces (m, 3) int64)`` of a nuslice Mesh or a trimesh."""
    v = np.asarray(mesh.vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(mesh.faces, dtype=np.int64).reshape(-1, 3)
    return v, f


def _normals_centroids(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t = v[f]
    c = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    n = np.linalg.norm(c, axis=1)
    out = np.zeros_like(c)
    ok = n > 0
    out[ok] = c[ok] / n[ok, None]
    return out, t.mean(axis=1)


def assign_faces(result, mesh) -> np.ndarray:
    """(m,) int: the layer index each facet of ``mesh`` belongs to (-1 if there are no layers)."""
    v, f = mesh_arrays(mesh)
    _, cent = _normals_centroids(v, f)
    layers = result.layers
    if not layers:
        return np.full(len(f), -1, dtype=np.int64)
    top_n = np.array([l.plane.normal for l in layers], dtype=np.float64)
    top_o = np.array([l.plane.origin for l in layers], dtype=np.float64)
    par = [result.parent_plane(l) for l in layers]
    par_n = np.array([p.normal for p in par], dtype=np.float64)
    par_o = np.array([p.origin for p in par], dtype=np.float64)
    scale = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) if len(v) else 1.0
    tol = 1e-6 * max(scale, 1e-12)
    top_c = np.einsum("kj,kj->k", top_o, top_n)
    par_c = np.einsum("kj,kj->k", par_o, par_n)
    out = np.empty(len(f), dtype=np.int64)
    for s in range(0, len(f), _CHUNK):
        c = cent[s : s + _CHUNK]
        d_top = c @ top_n.T - top_c  # <= 0: below the layer's plane
        d_par = c @ par_n.T - par_c  # >= 0: above the parent plane
        inside = (d_top <= tol) & (d_par >= -tol)
        dist = np.linalg.norm(c[:, None, :] - top_o[None, :, :], axis=2)
        big = np.where(inside, dist, np.inf)
        k = np.argmin(big, axis=1)
        none = ~inside.any(axis=1)
        if none.any():
            k[none] = np.argmin(dist[none], axis=1)
        out[s : s + len(c)] = k
    return out


def overhang_deg(result, mesh, assignment: np.ndarray | None = None) -> np.ndarray:
    """(m,) float: each facet's overhang (deg) against its layer's direction; 0 on the base plane."""
    v, f = mesh_arrays(mesh)
    fn, cent = _normals_centroids(v, f)
    if not result.layers:
        return np.zeros(len(f))
    a = assign_faces(result, mesh) if assignment is None else np.asarray(assignment)
    d = result.normals[a]
    s = np.clip(-np.einsum("ij,ij->i", fn, d), 0.0, 1.0)
    ang = np.degrees(np.arcsin(s))
    # facets lying on the base plane rest on the build plate
    scale = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0))) if len(v) else 1.0
    bn = np.asarray(result.base.normal, dtype=np.float64)
    on_base = np.abs((cent - np.asarray(result.base.origin, dtype=np.float64)) @ bn) <= 1e-4 * scale
    ang[on_base & (fn @ bn < 0)] = 0.0
    return ang


def support_facets(result, mesh, angle_deg: float = 45.0) -> np.ndarray:
    """(m,) bool: facets whose overhang against their layer's direction exceeds ``angle_deg``."""
    return overhang_deg(result, mesh) > angle_deg
