"""Mesh preparation: from raw vertex and face arrays to a clean, closed, outward :class:`Mesh`.

The stages, each a function of its own, run in this order by :func:`prepare_arrays`:

1. :func:`check_input` -- shapes, face indices within the vertex count, finite
   coordinates, and the size of the part *before* anything that could overflow
   (a 10^12 mm box is "too large", not "degenerate").
2. :func:`merge_vertices` -- coincident vertices (coordinates equal after
   rounding to ``MERGE_DIGITS`` decimals, as trimesh does) become one: one sort of a
   64-bit hash of the quantised coordinates, checked for collisions. Vertices are
   numbered in order of first use.
3. :func:`drop_bad_faces` -- duplicate faces (the same three vertices) and
   degenerate faces (an oriented bounding box side of at most ``DEGENERATE_MM``),
   unless dropping the degenerate ones would open a closed mesh; unreferenced
   vertices.
4. :func:`orient` -- closedness (every edge shared by exactly two faces) and winding
   from the edge table of :class:`Mesh` (built once, kept as the mesh's cache), made
   consistent shell by shell when it is not, and the whole mesh turned outward when
   its volume is negative.
5. :func:`check_solid` -- a flat closed mesh is refused; solid shells whose boxes
   overlap are united (manifold3d), cavities kept.

Nothing here uses trimesh: the arrays the slicer needs (edges, half-edge ids,
neighbours, corners, cross products) are computed once and handed to the
:class:`Mesh` as its cached values. ``numpy`` floating-point warnings are
silenced: the checks say what is wrong with the part.
"""

from __future__ import annotations

import logging
import sys

import numpy as np

from ..errors import MeshError
from ..geometry.bounds import bounds_of
from ..geometry.mesh import Mesh
from ..parallel import for_chunks
from .merging import MERGE_DIGITS, group_rows, merge_soup, merge_vertices
from .orientation import check_solid, orient

__all__ = [
    "MAX_EXTENT_MM",
    "MIN_EXTENT_MM",
    "MAX_COORD_MM",
    "MERGE_DIGITS",
    "merge_soup",
    "merge_checked_soup",
    "prepare_merged",
    "prepare_soup",
    "check_input",
    "merge_vertices",
    "drop_bad_faces",
    "orient",
    "check_solid",
    "prepare_arrays",
    "group_rows",
]

log = logging.getLogger(__name__)

MAX_EXTENT_MM = 1e5  # 100 m
MIN_EXTENT_MM = 1e-3
#: Coordinates farther from the origin than this are refused (the merge quantises
#: ``x * 10**MERGE_DIGITS`` to int64, which holds about 9.2e18).
MAX_COORD_MM = 1e9
#: A face whose oriented bounding box has a side of at most this (mm) is degenerate (trimesh's ``tol.merge``).
DEGENERATE_MM = 1e-8
_CHUNK = 1 << 18  # rows per chunk: temporaries of a few MB, reused by the allocator


# ---------------------------------------------------------------------- 1. input checks
def check_input(vertices, faces, name: str = "mesh") -> tuple[np.ndarray, np.ndarray]:
    """Check raw arrays before any arithmetic on them.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int

    Returns
    -------
    vertices : (n, 3) float (float32 or float64, as given)
    faces : (m, 3) int64

    Raises
    ------
    MeshError
        No triangles, a face index outside ``[0, n)``, NaN or infinite
        coordinates, a part larger than ``MAX_EXTENT_MM`` or smaller than
        ``MIN_EXTENT_MM``, or coordinates beyond ``MAX_COORD_MM``.
    """
    v = np.asarray(vertices)
    if v.dtype not in (np.float32, np.float64):
        v = v.astype(np.float64)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3:
        raise MeshError(f"{name}: vertices must have shape (n, 3), got {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise MeshError(f"{name}: faces must be triangles, shape (m, 3), got {f.shape}")
    if len(f) == 0 or len(v) == 0:
        raise MeshError(f"{name}: the mesh has no triangles")
    f = f.astype(np.int64, copy=False)
    lo_i, hi_i = int(f.min()), int(f.max())
    if lo_i < 0 or hi_i >= len(v):
        bad = lo_i if lo_i < 0 else hi_i
        raise MeshError(f"{name}: a face refers to vertex {bad}, but the mesh has {len(v)} vertices (numbered 0 to {len(v) - 1})")
    if not np.isfinite(v).all():
        raise MeshError(f"{name}: the mesh has vertices with NaN or infinite coordinates")
    _check_size(_referenced_bounds(v, f), name)
    return v, f


def _referenced_bounds(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    if len(v) <= 3 * len(f) and len(v) == int(f.max()) + 1 and _all_referenced(f, len(v)):
        w = v
    else:
        w = v[np.unique(f)]
    return bounds_of(w)


def _all_referenced(f: np.ndarray, n: int) -> bool:
    used = np.zeros(n, bool)
    used[f.ravel()] = True
    return bool(used.all())


def _check_size(bounds: np.ndarray, name: str) -> None:
    far = float(np.abs(bounds).max())
    ext = float(np.max(bounds[1] - bounds[0]))  # may be inf: checked before use
    if not np.isfinite(ext) or ext > MAX_EXTENT_MM:
        raise MeshError(f"{name}: the part is too large: {ext:.3g} mm across, more than 100 m; check the units (nuslice works in mm)")
    if far > MAX_COORD_MM:
        raise MeshError(f"{name}: the part is too far from the origin ({far:.3g} mm, more than 1000 km); check the units or move it")
    if ext < MIN_EXTENT_MM:
        raise MeshError(f"{name}: the part is {ext:.3g} mm across; check the units (nuslice works in mm)")


# ---------------------------------------------------------------------- 3. faces
def corners_and_cross(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The corners of every face and their edge cross products.

    Returns
    -------
    triangles : (m, 3, 3) float64
        ``v[f]`` (the value of :attr:`Mesh.triangles`).
    cross : (m, 3) float64
        ``(t1 - t0) x (t2 - t0)``, bitwise equal to ``np.cross`` (the value of
        ``Mesh._cross``).
    """
    t = v.take(f.ravel(), axis=0).reshape(len(f), 3, 3)
    c = np.empty((len(f), 3))
    for s in range(0, len(f), _CHUNK):
        tt = t[s : s + _CHUNK]
        a = tt[:, 1] - tt[:, 0]
        b = tt[:, 2] - tt[:, 0]
        cc = c[s : s + _CHUNK]
        np.subtract(a[:, 1] * b[:, 2], a[:, 2] * b[:, 1], out=cc[:, 0])
        np.subtract(a[:, 2] * b[:, 0], a[:, 0] * b[:, 2], out=cc[:, 1])
        np.subtract(a[:, 0] * b[:, 1], a[:, 1] * b[:, 0], out=cc[:, 2])
    return t, c


def cross_and_nondegenerate(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`corners_and_cross` and :func:`nondegenerate` in chunks, without the (m, 3, 3) corners.

    Returns
    -------
    cross : (m, 3) float64
        The cross products of :func:`corners_and_cross`, bit for bit.
    ok : (m,) bool
        :func:`nondegenerate` of every face, the same answers.
    """
    c = np.empty((len(f), 3))
    ok = np.empty(len(f), bool)

    def rows(s: int, e: int) -> None:  # (chunks on two threads for a large mesh: the same values)
        t, cc = corners_and_cross(v, f[s:e])
        c[s:e] = cc
        ok[s:e] = nondegenerate(t, cc)

    for_chunks(rows, len(f), _CHUNK)
    return c, ok


def nondegenerate(t: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(m,) bool: faces whose oriented bounding box has both sides longer than ``DEGENERATE_MM``.

    The sides are the heights ``|c| / |e|`` over the edges ``e`` from the first
    corner (trimesh's ``nondegenerate_faces``); a face with two coincident corners
    has a zero side. Faces clearly above the limit (by a relative margin of
    ``1e-6`` on squared lengths, far beyond rounding) pass at once; the others are
    measured exactly as :func:`_nondegenerate_exact` does.
    """
    ok = np.empty(len(t), bool)
    lim = (DEGENERATE_MM * (1.0 + 1e-6)) ** 2
    for s in range(0, len(t), _CHUNK):
        tt, cc = t[s : s + _CHUNK], c[s : s + _CHUNK]
        q = cc[:, 0] * cc[:, 0] + cc[:, 1] * cc[:, 1] + cc[:, 2] * cc[:, 2]  # |c|^2
        good = np.ones(len(tt), bool)
        for k in (1, 2):
            e = tt[:, k] - tt[:, 0]
            e2 = e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1] + e[:, 2] * e[:, 2]
            good &= (e2 > lim) & (q > lim * e2)
        sel = np.flatnonzero(~good)
        if len(sel):
            good[sel] = _nondegenerate_exact(tt[sel], cc[sel])
        ok[s : s + _CHUNK] = good
    return ok


def _nondegenerate_exact(t: np.ndarray, c: np.ndarray) -> np.ndarray:
    """:func:`nondegenerate` of a few faces, every height computed as trimesh does."""
    two_area = np.sqrt((c**2).sum(axis=1))
    good = np.ones(len(t), bool)
    for k in (1, 2):
        e = np.sqrt(((t[:, k] - t[:, 0]) ** 2).sum(axis=1))
        h = np.where(e > DEGENERATE_MM, two_area / np.where(e > DEGENERATE_MM, e, 1.0), 0.0)
        good &= h > DEGENERATE_MM
    return good


def _unique_faces(f: np.ndarray) -> np.ndarray:
    """(m,) bool: the first occurrence of every set of three vertices."""
    s = np.sort(f, axis=1)
    return group_rows(s) == np.arange(len(f))


def _closed_neighbors(mesh: Mesh) -> np.ndarray:
    """:attr:`Mesh.face_neighbors` of a mesh whose every edge has exactly two faces (same values, O(m))."""
    order = mesh._edge_data[2]
    h1, h2 = order[0::2], order[1::2]
    nb = np.empty(len(order), np.int64)
    nb[h1] = h2 // 3
    nb[h2] = h1 // 3
    return nb.reshape(-1, 3)


def _provisional(v: np.ndarray, f: np.ndarray, cache: dict) -> Mesh:
    """A Mesh of (v, f) with the given cached values, and its edge table built."""
    m = Mesh(v, f, closed=False)
    for a in cache.values():
        a.setflags(write=False)  # cached arrays are shared by every caller: read-only, as Mesh makes its own
    vars(m).update(cache)
    m.edges, m.face_edges  # the edge table, cached with the mesh
    if np.all(m.edge_face_count == 2):
        nb = _closed_neighbors(m)
        nb.setflags(write=False)
        vars(m)["face_neighbors"] = nb
    return m


def _watertight(mesh: Mesh) -> bool:
    return bool(np.all(mesh.edge_face_count == 2))


def _compact(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop the vertices no face uses (order kept)."""
    used = np.zeros(len(v), bool)
    used[f.ravel()] = True
    if used.all():
        return v, f
    new = np.cumsum(used) - 1
    return np.ascontiguousarray(v[used]), new[f]


def drop_bad_faces(v: np.ndarray, f: np.ndarray, name: str = "mesh") -> Mesh:
    """Drop duplicate and degenerate faces and unused vertices.

    Degenerate faces are kept when dropping them would open a closed mesh (a
    zero-area face closing a T-junction): the kernels cope with them.

    Returns
    -------
    Mesh
        Not yet oriented (``closed=False``), with its edge table and cross products
        cached (not the (m, 3, 3) corners: nothing downstream needs them all at once).

    Raises
    ------
    MeshError
        Every triangle is degenerate.
    """
    c, ok = cross_and_nondegenerate(v, f)
    if ok.all():
        mesh = _provisional(v, f, {"_cross": c})
        if "face_neighbors" in vars(mesh):  # closed: a duplicate pair is two faces sharing all three edges
            nb = mesh.face_neighbors
            dup = (nb[:, 0] == nb[:, 1]) & (nb[:, 1] == nb[:, 2]) & (nb[:, 0] < np.arange(len(f)))
            keep = ~dup
        else:
            keep = _unique_faces(f)
        if keep.all():
            return mesh
        del mesh, c
        v, f = _compact(v, f[keep])
        return _provisional(v, f, {})
    del c
    keep = _unique_faces(f)
    f1, ok1 = f[keep], ok[keep]
    if not ok1.any():
        raise MeshError(f"{name}: every triangle is degenerate (zero area)")
    trial = _provisional(*_compact(v, f1[ok1]), {})
    if _watertight(trial) or not _watertight(_provisional(v, f1, {})):
        return trial
    log.info("%s: kept %d zero-area faces that close the mesh", name, int((~ok1).sum()))
    return _provisional(*_compact(v, f1), {})


# ---------------------------------------------------------------------- the pipeline
def _finish(mesh: Mesh, allow_open: bool, name: str) -> Mesh:
    # (no spatial index here: slicing builds the index of the part in its own frame, nuslice.slicing.frame,
    # and whatever needs the index where the part stands builds it on first use)
    _check_size(mesh.bounds, name)  # of the cleaned part
    out, six_v = orient(mesh, allow_open=allow_open, name=name)
    if out.closed:
        out = check_solid(out, six_v, name=name)
    return out


def prepare_arrays(vertices, faces, *, allow_open: bool = False, name: str = "mesh") -> Mesh:
    """Prepare a mesh given as vertex and face arrays (stages 1 to 5, module docstring).

    Parameters
    ----------
    vertices : (n, 3) float
        Coordinates in mm.
    faces : (m, 3) int
        Vertex indices of each triangle.
    allow_open : bool
        Accept a mesh that is not closed.
    name : str
        The mesh's name in messages (its file name).

    Returns
    -------
    Mesh
        Merged, cleaned, consistently wound; outward and ``closed`` when closed.

    Raises
    ------
    MeshError
        See the stages.
    """
    with np.errstate(all="ignore"):
        v, f = check_input(vertices, faces, name)
        v, f = merge_vertices(v, f)
        return _finish(drop_bad_faces(v, f, name), allow_open, name)


def merge_checked_soup(triangles, name: str = "mesh") -> tuple[np.ndarray, np.ndarray]:
    """Stages 1 and 2 of a triangle soup: merged vertices and faces, coordinates checked.

    Parameters
    ----------
    triangles : (m, 3, 3) float
        Corners of every triangle, float32 or float64 (not needed afterwards: the
        caller may drop it, e.g. the bytes of an STL file, before the later stages).

    Returns
    -------
    vertices : (n, 3) float64
    faces : (m, 3) int64

    Raises
    ------
    MeshError
        No triangles, NaN or infinite coordinates, absurd size.
    """
    t = np.asarray(triangles)
    if t.ndim != 3 or t.shape[1:] != (3, 3):
        raise MeshError(f"{name}: triangles must have shape (m, 3, 3), got {t.shape}")
    if len(t) == 0:
        raise MeshError(f"{name}: the mesh has no triangles")
    with np.errstate(all="ignore"):
        # NaN, infinite or huge coordinates quantise to int64's minimum, so they group
        # only among themselves and the first of each group keeps its coordinates: the
        # checks on the merged vertices see them (six times fewer values to scan)
        v, f = merge_soup(t)
        if not np.isfinite(v).all():
            raise MeshError(f"{name}: the mesh has vertices with NaN or infinite coordinates")
        bounds = bounds_of(v)
        if np.abs(bounds).max() > MAX_COORD_MM:  # the merge may have lumped far vertices: measure the input
            flat = t.reshape(-1, 3)
            parts = [np.asarray(flat[s : s + _CHUNK], np.float64) for s in range(0, len(flat), _CHUNK)]
            bounds = np.array([np.min([p.min(axis=0) for p in parts], axis=0), np.max([p.max(axis=0) for p in parts], axis=0)])
        _check_size(bounds, name)
    return v, f


def prepare_merged(vertices: np.ndarray, faces: np.ndarray, *, allow_open: bool = False, name: str = "mesh") -> Mesh:
    """Stages 3 to 5 of merged, checked arrays (from :func:`merge_checked_soup`)."""
    with np.errstate(all="ignore"):
        return _finish(drop_bad_faces(vertices, faces, name), allow_open, name)


def prepare_soup(triangles, *, allow_open: bool = False, name: str = "mesh") -> Mesh:
    """:func:`prepare_arrays` of a triangle soup (the corners of every face, as an STL file holds them).

    Parameters
    ----------
    triangles : (m, 3, 3) float
        Corners of every triangle, float32 or float64.
    """
    v, f = merge_checked_soup(triangles, name)
    return prepare_merged(v, f, allow_open=allow_open, name=name)


_MM = ("mm", "millimeter", "millimeters", "millimetre", "millimetres")


def prepare_mesh(tm, *, allow_open: bool = False, name: str = "mesh") -> Mesh:
    """Prepare a :class:`trimesh.Trimesh` (read as it is, never modified) into a :class:`Mesh`.

    Its ``units`` (from the file, e.g. glTF metres or a 3MF ``unit``) are converted
    to millimetres first; then see :func:`prepare_arrays`.

    Raises
    ------
    MeshError
        Not a triangle mesh, units nuslice cannot convert, or see :func:`prepare_arrays`.
    """
    trimesh = sys.modules.get("trimesh")  # a Trimesh exists only once trimesh is imported
    if trimesh is None or not isinstance(tm, trimesh.Trimesh):
        raise MeshError(f"{name}: expected a triangle mesh, got {type(tm).__name__}")
    v = np.asarray(tm.vertices)
    f = np.asarray(tm.faces)
    units = getattr(tm, "units", None)
    if units and str(units).lower() not in _MM and len(v):
        from trimesh.units import unit_conversion

        try:
            factor = float(unit_conversion(str(units), "millimeters"))
        except Exception as exc:  # unknown unit name
            raise MeshError(f"{name}: the file says its units are {units!r}, which nuslice cannot convert to mm ({exc})") from None
        with np.errstate(all="ignore"):
            v = v * factor
        log.warning("%s: the file says its units are %s: converted to millimetres", name, units)
    return prepare_arrays(v, f, allow_open=allow_open, name=name)
