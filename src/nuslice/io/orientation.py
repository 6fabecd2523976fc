"""Closedness, winding and shells of a mesh being prepared (stages 4 and 5 of :mod:`nuslice.io.prepare`).

Everything comes from the edge table of :class:`~nuslice.geometry.mesh.Mesh`
(unique edges, the edge id of every half-edge, the half-edges sorted by edge):
an edge used by one face is a boundary edge, by more than two a non-manifold
edge; the two half-edges of a two-face edge run in opposite directions when the
winding is consistent.
"""

from __future__ import annotations

import logging

import numpy as np

from ..errors import MeshError
from ..geometry.booleans import union_shells
from ..geometry.graph import components
from ..geometry.mesh import Mesh

__all__ = ["orient", "check_solid", "face_signed_volumes", "shell_labels", "winding_flips"]

log = logging.getLogger(__name__)

#: A closed mesh whose volume is below this times the cube of its size is tested for flatness.
FLAT_VOLUME_RTOL = 1e-9
#: Vertices within this times the part's size of one plane make a flat part.
FLAT_RTOL = 1e-9


def _pairs(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """The two half-edges (``3 * face + k``) of every edge shared by exactly two faces."""
    order = mesh._edge_data[2]
    cnt = mesh.edge_face_count
    if len(cnt) and np.all(cnt == 2):
        return order[0::2], order[1::2]
    starts = np.concatenate([[0], np.cumsum(cnt)[:-1]])
    s2 = starts[cnt == 2]
    return order[s2], order[s2 + 1]


def _same_direction(f: np.ndarray, h1: np.ndarray, h2: np.ndarray) -> np.ndarray:
    """(k,) bool: the two half-edges run the same way (the faces' windings disagree)."""
    flat = f.ravel()
    return flat[h1] == flat[h2]


def winding_flips(mesh: Mesh) -> tuple[np.ndarray, bool]:
    """Faces to reverse so that every two-face edge is used in opposite directions.

    Each connected set of faces (across two-face edges) keeps the orientation of
    its lowest face id. The faces and their two orientations form a doubled graph
    (a face and its reverse are two nodes, an edge joins the orientations that
    agree); a set whose face and reverse fall in one component cannot be made
    consistent (a Moebius strip, or a Klein bottle).

    Returns
    -------
    flip : (m,) bool
        Faces to reverse.
    orientable : bool
        False when some set of faces cannot be made consistent (it is left as it is).
    """
    f = mesh.faces
    m = len(f)
    h1, h2 = _pairs(mesh)
    fa, fb = h1 // 3, h2 // 3
    same = _same_direction(f, h1, h2)
    tb = np.where(same, fb + m, fb)  # a consistent pair joins equal orientations
    rows = np.concatenate([fa, fa + m])
    cols = np.concatenate([tb, np.where(same, fb, fb + m)])
    _, lab = components(rows, cols, 2 * m)
    keep_lab, flip_lab = lab[:m], lab[m:]
    bad = keep_lab == flip_lab
    comp = np.minimum(keep_lab, flip_lab)
    root = np.full(int(lab.max()) + 1, m, np.int64)
    np.minimum.at(root, comp, np.arange(m))
    flip = (flip_lab == keep_lab[root[comp]]) & ~bad
    return flip, not bool(bad.any())


def face_signed_volumes(mesh: Mesh) -> np.ndarray:
    """(m,) float: six times the signed volume of the tetrahedron of each face and the origin.

    ``t0 . ((t1 - t0) x (t2 - t0))`` from the cached cross products (equal to
    ``t0 . (t1 x t2)``).
    """
    t = mesh.__dict__.get("triangles")  # (the corners are not built for this: the first corner of each face)
    t0 = t[:, 0] if t is not None else mesh.vertices.take(mesh.faces[:, 0], axis=0)
    c = mesh._cross
    out = t0[:, 0] * c[:, 0]
    out += t0[:, 1] * c[:, 1]
    out += t0[:, 2] * c[:, 2]
    return out


def shell_labels(mesh: Mesh) -> tuple[int, np.ndarray]:
    """Connected sets of faces across shared edges.

    Returns
    -------
    n : int
    labels : (m,) int
        Shell of every face.
    """
    m = mesh.n_faces
    it = np.int32 if m < 2**31 else np.int64
    # each adjacency once (the neighbours list every one from both sides; the components of an
    # undirected graph, and so their labels, do not depend on that): half the edges for every
    # round of the labelling. When every edge has two faces, the two half-edges of each edge
    # (the sorted edge table's pairs) are the neighbours.
    cnt = mesh.edge_face_count
    if len(cnt) and np.all(cnt == 2):
        order = mesh._edge_data[2]
        return components((order[0::2] // 3).astype(it), (order[1::2] // 3).astype(it), m)
    nb = mesh.face_neighbors
    u = np.repeat(np.arange(m, dtype=it), 3)
    v = nb.ravel().astype(it)
    keep = v > u  # (from its lower face; a boundary's -1 is never above its face)
    return components(u[keep], v[keep], m)


def _describe_open(mesh: Mesh) -> list[str]:
    cnt = mesh.edge_face_count
    boundary = int(np.count_nonzero(cnt == 1))
    nonman = int(np.count_nonzero(cnt > 2))
    what = []
    if boundary:
        what.append(f"{boundary} boundary edges (holes in the surface)")
    if nonman:
        what.append(f"{nonman} non-manifold edges")
    return what or ["inconsistent face winding"]


def _reversed(mesh: Mesh, flip: np.ndarray | None = None) -> Mesh:
    f = mesh.faces
    if flip is None:
        g = np.ascontiguousarray(f[:, ::-1])
    else:
        g = f.copy()
        g[flip] = f[flip][:, ::-1]
    return Mesh(mesh.vertices, g, closed=False)


def orient(mesh: Mesh, *, allow_open: bool = False, name: str = "mesh") -> Mesh:
    """Closedness, consistent winding and outward orientation.

    A mesh is closed when every edge has exactly two faces and their windings
    agree (after making them agree where they can). A closed mesh with a
    negative volume is turned inside out.

    Parameters
    ----------
    mesh : Mesh
        From :func:`~nuslice.io.prepare.drop_bad_faces` (its caches are kept when
        no face changes).
    allow_open : bool
        Accept a mesh that is not closed (its winding is still made consistent).

    Returns
    -------
    mesh : Mesh
        With ``closed`` set.
    six_v : (m,) float or None
        :func:`face_signed_volumes` of the result when it is closed.

    Raises
    ------
    MeshError
        Not closed, without ``allow_open``.
    """
    watertight = bool(np.all(mesh.edge_face_count == 2))
    consistent = not _same_direction(mesh.faces, *_pairs(mesh)).any()
    if not consistent:
        flip, orientable = winding_flips(mesh)
        if flip.any():
            mesh = _reversed(mesh, flip)
        consistent = orientable
    closed = watertight and consistent
    six_v = None
    if closed:
        six_v = face_signed_volumes(mesh)
        if six_v.sum() < 0:
            mesh = _reversed(mesh)
            np.negative(six_v, out=six_v)
    else:
        what = ", ".join(_describe_open(mesh))
        if not allow_open:
            raise MeshError(
                f"{name}: the mesh is not closed ({what}); repair it, "
                "or pass allow_open=True to slice it as an open surface"
            )
        log.warning("%s: slicing an open mesh (%s); open contours are kept and marked open", name, what)
    out = Mesh(mesh.vertices, mesh.faces, closed=closed)
    vars(out).update({k: v for k, v in vars(mesh).items() if k not in ("vertices", "faces", "closed")})
    return out, six_v


def _check_flat(mesh: Mesh, six_v: np.ndarray, name: str) -> None:
    ext = float(np.max(mesh.bounds[1] - mesh.bounds[0]))
    if abs(float(six_v.sum())) / 6.0 > FLAT_VOLUME_RTOL * ext**3:
        return
    v = mesh.vertices
    c = v.mean(axis=0)
    _, vec = np.linalg.eigh(np.cov((v - c).T))
    dist = np.abs((v - c) @ vec[:, 0])
    if float(dist.max()) <= FLAT_RTOL * mesh.scale:
        raise MeshError(f"{name}: the part is flat (all its vertices lie in one plane, it encloses no volume): nothing to slice")


def check_solid(mesh: Mesh, six_v: np.ndarray | None = None, *, name: str = "mesh") -> Mesh:
    """Refuse a flat closed mesh; unite solid shells whose bounding boxes overlap.

    Shells whose boxes are apart, and cavities (inward-wound shells), are fine as
    they are. When two solid shells' boxes overlap, the slicer would see one of
    them inside the other or crossing it, and its wedge walk would miss what lies
    inside the other shell: the solids are then merged with a boolean union
    (manifold3d) and the cavities subtracted.

    Raises
    ------
    MeshError
        The part is flat, or overlapping shells could not be united.
    """
    six_v = face_signed_volumes(mesh) if six_v is None else six_v
    _check_flat(mesh, six_v, name)
    n, lab = shell_labels(mesh)
    if n < 2:
        return mesh
    vol = np.bincount(lab, weights=six_v, minlength=n) / 6.0
    solid = np.flatnonzero(vol > 0)
    if len(solid) < 2:
        return mesh
    tri = mesh.triangles
    lo = np.full((n, 3), np.inf)
    hi = np.full((n, 3), -np.inf)
    np.minimum.at(lo, lab, tri.min(axis=1))
    np.maximum.at(hi, lab, tri.max(axis=1))
    lo, hi = lo[solid], hi[solid]
    overlap = np.all((lo[:, None, :] < hi[None, :, :]) & (lo[None, :, :] < hi[:, None, :]), axis=2)
    np.fill_diagonal(overlap, False)
    if not overlap.any():
        return mesh
    try:
        v, f = union_shells(mesh.vertices, mesh.faces, lab, vol)
    except (ValueError, RuntimeError) as exc:
        raise MeshError(f"{name}: the mesh has overlapping shells that could not be merged ({exc}); union them first") from None
    log.warning("%s: merged %d overlapping shells into one solid (boolean union)", name, int(overlap.any(axis=1).sum()))
    return Mesh(v, f, closed=True)
