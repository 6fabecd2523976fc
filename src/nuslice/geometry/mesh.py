"""A frozen triangle mesh with cached derived arrays.

:class:`Mesh` is the one mesh type the kernels take. It holds vertices and faces and
computes, once and on demand, what the slicer needs: unique edges, the edge id of
every half-edge, the faces on each edge, face neighbours, normals and areas. It never
changes after construction, so a cached array is always valid.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import cached_property
from collections.abc import Callable

import numpy as np
from ..errors import MeshError
from ..parallel import for_chunks
from .graph import components
from .bounds import bounds_of
from .index import FaceIndex
from ..tolerances import DIV_EPS

def _ro(a: np.ndarray) -> np.ndarray:
    """``a``, made read-only (a cached array is shared by every caller: nobody may change it)."""
    a.setflags(write=False)
    return a


__all__ = ["Mesh", "coerce_mesh", "face_components", "shell_volumes"]

#: Faces per chunk of the per-face computations (temporaries of a few MB, reused).
_CHUNK = 1 << 17


def _lex_less(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(k,) bool: row ``x`` before row ``y`` in lexicographic order of coordinates (strictly)."""
    return (x[:, 0] < y[:, 0]) | ((x[:, 0] == y[:, 0]) & ((x[:, 1] < y[:, 1]) | ((x[:, 1] == y[:, 1]) & (x[:, 2] < y[:, 2]))))


def _row_norms(x: np.ndarray) -> np.ndarray:
    """(k,) float: ``np.linalg.norm(x, axis=1)`` of a (k, 3) array, bit for bit (the same sum of
    squares in the same order), column by column: a reduction along a length-3 axis is slow."""
    q = x[:, 0] * x[:, 0]
    q += x[:, 1] * x[:, 1]
    q += x[:, 2] * x[:, 2]
    return np.sqrt(q, out=q)


def _centroid_coordinate(x: np.ndarray, out: np.ndarray) -> None:
    """Write ``((lo + hi) + mid) / 3`` of each row of ``x`` (k, 3) float into ``out`` (k,) (strided is fine).

    ``lo`` and ``hi`` are the row's smallest and largest value, ``mid`` the third,
    found exactly as the XOR of the three values' bits with those of ``lo`` and
    ``hi`` (each a bitwise copy of one of them; adding ``0.0`` first makes ``-0.0``
    into ``0.0``, so equal values have equal bits). The result depends only on the
    row's values, not their order. Rows with a NaN give NaN.
    """
    x += 0.0
    lo = np.minimum(np.minimum(x[:, 0], x[:, 1]), x[:, 2])
    hi = np.maximum(np.maximum(x[:, 0], x[:, 1]), x[:, 2])
    b = x.view(np.int64)
    mid = b[:, 0] ^ b[:, 1]
    mid ^= b[:, 2]
    mid ^= lo.view(np.int64)
    mid ^= hi.view(np.int64)
    lo += hi
    lo += mid.view(np.float64)
    np.divide(lo, 3.0, out=out)


def _canonical_rotation(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """(k, 3) int: the faces ``f`` rotated to start at their lexicographically smallest corner.

    The first corner strictly smaller than both others starts (else the second, else
    the third), comparing coordinates one by one as :func:`_lex_less` does. Only the
    x coordinates are gathered for every face; the faces with two equal x
    coordinates among their corners are compared in full (the same answers: where
    no x coordinates are equal, the x comparison decides, NaN included).
    """
    x = np.ascontiguousarray(v[:, 0]).take(f) if len(f) > len(v) else v[:, 0].take(f)
    x0, x1, x2 = x[:, 0], x[:, 1], x[:, 2]
    l01, l02, l10, l12 = x0 < x1, x0 < x2, x1 < x0, x1 < x2
    tie = np.flatnonzero((x0 == x1) | (x0 == x2) | (x1 == x2))
    if len(tie):
        t = v.take(f[tie].ravel(), axis=0).reshape(-1, 3, 3)
        for arr, (i, j) in zip((l01, l02, l10, l12), ((0, 1), (0, 2), (1, 0), (1, 2)), strict=True):
            arr[tie] = _lex_less(t[:, i], t[:, j])
    first = l01 & l02
    second = ~first & l10 & l12
    c0, c1, c2 = f[:, 0], f[:, 1], f[:, 2]
    out = np.empty_like(f)
    out[:, 0] = np.where(first, c0, np.where(second, c1, c2))
    out[:, 1] = np.where(first, c1, np.where(second, c2, c0))
    out[:, 2] = np.where(first, c2, np.where(second, c0, c1))
    return out


def _cross_into(a: np.ndarray, b: np.ndarray, out: np.ndarray, tmp: np.ndarray) -> None:
    """``out = np.cross(a, b)`` for (k, 3) rows, bit for bit (the same products and differences); ``tmp`` (k, 3) is scratch."""
    t = tmp[:, 0]
    np.multiply(a[:, 1], b[:, 2], out=out[:, 0])
    np.multiply(a[:, 2], b[:, 1], out=t)
    out[:, 0] -= t
    np.multiply(a[:, 2], b[:, 0], out=out[:, 1])
    np.multiply(a[:, 0], b[:, 2], out=t)
    out[:, 1] -= t
    np.multiply(a[:, 0], b[:, 1], out=out[:, 2])
    np.multiply(a[:, 1], b[:, 0], out=t)
    out[:, 2] -= t


@dataclass(frozen=True, eq=False)
class Mesh:
    """An immutable triangle mesh.

    Parameters
    ----------
    vertices : (n, 3) float
        Vertex coordinates in millimetres.
    faces : (m, 3) int
        Vertex indices of each triangle, counter-clockwise seen from outside for a
        closed, outward-oriented mesh.
    closed : bool
        Whether every edge is shared by exactly two faces with opposite winding
        (a watertight, consistently wound solid). Set by the loader.

    Notes
    -----
    Half-edge ``k`` of face ``f`` runs from ``faces[f, k]`` to ``faces[f, (k + 1) % 3]``;
    ``face_edges[f, k]`` is its undirected edge id, an index into ``edges``.
    """

    vertices: np.ndarray
    faces: np.ndarray
    closed: bool = True

    def __post_init__(self) -> None:
        v = np.ascontiguousarray(self.vertices, dtype=np.float64)
        f = np.ascontiguousarray(self.faces, dtype=np.int64)
        if v.ndim != 2 or v.shape[1] != 3:
            raise MeshError(f"vertices must have shape (n, 3), got {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3:
            raise MeshError(f"faces must have shape (m, 3), got {f.shape}")
        if len(f) and (f.min() < 0 or f.max() >= len(v)):
            raise MeshError("faces reference vertices that do not exist")
        v.setflags(write=False)
        f.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)

    # ------------------------------------------------------------------ conversions
    @classmethod
    def from_trimesh(cls, tm, *, closed: bool | None = None) -> Mesh:
        """Wrap a :class:`trimesh.Trimesh` (its arrays are copied)."""
        if closed is None:
            closed = bool(tm.is_watertight and tm.is_winding_consistent)
        return cls(np.array(tm.vertices, dtype=np.float64), np.array(tm.faces, dtype=np.int64), closed=closed)

    def to_trimesh(self):
        """Return a :class:`trimesh.Trimesh` with the same vertices and faces."""
        import trimesh

        return trimesh.Trimesh(self.vertices.copy(), self.faces.copy(), process=False)

    # ------------------------------------------------------------------ sizes
    @property
    def n_faces(self) -> int:
        return int(len(self.faces))

    @cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) float: minimum and maximum corner of the bounding box."""
        if len(self.vertices) == 0:
            return _ro(np.zeros((2, 3)))
        return _ro(bounds_of(self.vertices))

    @cached_property
    def scale(self) -> float:
        """float: diagonal of the bounding box, the length tolerances are relative to."""
        return float(max(np.linalg.norm(self.bounds[1] - self.bounds[0]), DIV_EPS))

    @cached_property
    def content_sha256(self) -> str:
        """str: hex SHA-256 of the vertex bytes followed by the face bytes (computed once).

        Equal to ``hashlib.sha256(vertices.tobytes() + faces.tobytes()).hexdigest()``
        without building the concatenated copy.
        """
        h = hashlib.sha256()
        h.update(memoryview(self.vertices).cast("B"))
        h.update(memoryview(self.faces).cast("B"))
        return h.hexdigest()

    # ------------------------------------------------------------------ faces
    @cached_property
    def triangles(self) -> np.ndarray:
        """(m, 3, 3) float: the corner coordinates of every face (``vertices[faces]``, as one ``take``: 3x faster)."""
        return _ro(self.vertices.take(self.faces.reshape(-1), axis=0).reshape(-1, 3, 3))

    @cached_property
    def face_radius(self) -> float:
        """float: the largest distance from a face's centroid to one of its corners (once per mesh; 0 without faces)."""
        cen, r2 = self.face_centroids, 0.0
        for s in range(0, self.n_faces, 1 << 17):  # in chunks: no (m, 3, 3) temporaries
            ids = np.arange(s, min(s + (1 << 17), self.n_faces))
            d = self.corners(ids) - cen[ids, None, :]
            r2 = max(r2, float(np.einsum("kij,kij->ki", d, d).max()))
        return float(np.sqrt(r2))

    def corners(self, faces: np.ndarray) -> np.ndarray:
        """(k, 3, 3) float: the corner coordinates of ``faces`` (k,) int, a new array.

        ``triangles[faces]`` without the (m, 3, 3) array of all faces: gathered from the
        vertices unless :attr:`triangles` is already cached (then taken from it; the
        same values).
        """
        faces = np.asarray(faces)
        if faces.dtype == bool:
            if faces.shape != (self.n_faces,):
                raise ValueError(f"a face mask must have one entry per face ({self.n_faces}), got shape {faces.shape}")
            faces = np.flatnonzero(faces)
        faces = faces.astype(np.int64, copy=False).ravel()
        t = self.__dict__.get("triangles")
        if t is not None:
            return t.take(faces, axis=0)
        return self.vertices.take(self.faces.take(faces, axis=0).ravel(), axis=0).reshape(-1, 3, 3)

    @cached_property
    def _cross(self) -> np.ndarray:
        t = self.triangles
        return _ro(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]))

    @cached_property
    def _canonical_cross(self) -> np.ndarray:
        """The cross product of each face from its corners rotated to start at the lexicographically
        smallest one (:func:`_canonical_rotation`; the orientation kept), for the normals.

        ``np.cross(t1 - t0, t2 - t0)`` of those rotated corners, bit for bit (the same products
        and differences), computed in chunks without the (m, 3, 3) corners, so the normals are
        the same whatever the numbering of the vertices and of each face's corners.
        """
        f, v = self.faces, self.vertices
        out = np.empty((len(f), 3))

        def rows(s: int, e: int) -> None:
            ff = _canonical_rotation(v, f[s:e])
            p0 = v.take(ff[:, 0], axis=0)
            a = v.take(ff[:, 1], axis=0)
            b = v.take(ff[:, 2], axis=0)
            a -= p0
            b -= p0
            _cross_into(a, b, out[s:e], p0)

        for_chunks(rows, len(f), _CHUNK)  # (chunks on two threads for a large mesh: the same values)
        return _ro(out)

    @cached_property
    def face_areas(self) -> np.ndarray:
        """(m,) float: area of every face."""
        return _ro(0.5 * _row_norms(self._cross))

    @cached_property
    def face_normals(self) -> np.ndarray:
        """(m, 3) float: unit normal of every face (zero for a degenerate face).

        Computed from the corners rotated to start at the lexicographically smallest one, so a
        renumbering of the vertices or of a face's corners gives the same normals bit for bit.
        """
        c = self._canonical_cross
        out = np.zeros_like(c)

        def rows(s: int, e: int) -> None:  # in chunks: the same values as over the whole array
            cc = c[s:e]
            n = _row_norms(cc)
            np.divide(cc, n[:, None], out=out[s:e], where=(n > 0)[:, None])

        for_chunks(rows, len(c), _CHUNK)
        return _ro(out)

    @cached_property
    def face_centroids(self) -> np.ndarray:
        """(m, 3) float: centroid of every face, ``((lo + hi) + mid) / 3`` per coordinate.

        ``lo``, ``mid`` and ``hi`` are a coordinate's three corner values in increasing
        order, so the centroid does not depend on the numbering of the vertices or of a
        face's corners, bit for bit (:func:`_centroid_coordinate`), without gathering
        the (m, 3, 3) corners.
        """
        f, v = self.faces, self.vertices
        out = np.empty((len(f), 3))
        xs = [np.ascontiguousarray(v[:, k]) for k in range(3)]

        def rows(s: int, e: int) -> None:
            for k in range(3):
                _centroid_coordinate(xs[k].take(f[s:e]), out[s:e, k])

        for_chunks(rows, len(f), _CHUNK)
        return _ro(out)

    # ------------------------------------------------------------------ topology
    @cached_property
    def _edge_data(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unique edges, the edge id of every half-edge, and the half-edges sorted by edge.

        Returns
        -------
        edges : (e, 2) int64
            Unique undirected edges, vertex pairs sorted, in lexicographic order.
        face_edges : (m, 3) int64
            Edge id of each half-edge.
        order : (3m,) int64
            Half-edge ids (``3 * face + k``) sorted by edge id, stably (ties keep
            half-edge order); it serves :attr:`face_neighbors` without a second sort.

        Notes
        -----
        Each undirected edge is packed into one int64 key ``lo * n + hi`` and the keys
        are sorted once: the order of the keys is the lexicographic order of the
        pairs, so the ids equal those of ``np.unique(pairs, axis=0)`` at a fraction
        of its time and memory. When the key and the half-edge id fit in 63 bits
        together (meshes up to about a million vertices), the id is packed into the
        key's low bits and the keys sorted in place: the same stable order.
        """
        f = self.faces
        m = len(f)
        n = max(len(self.vertices), 1)
        # few large temporaries, filled in place: a fresh large array costs its page faults
        key = np.empty((m, 3), np.int64)
        tmp = np.empty(m, np.int64)
        for k in range(3):
            a, b = f[:, k], f[:, (k + 1) % 3]
            col = key[:, k]
            np.minimum(a, b, out=col)
            col *= n
            np.maximum(a, b, out=tmp)
            col += tmp  # lo * n + hi; n**2 < 2**63 for n < 3e9
        del tmp
        key = key.reshape(-1)
        hbits = max(1, (3 * m - 1).bit_length())
        if (n * n - 1).bit_length() + hbits <= 63:
            # the half-edge id in the low bits: one plain sort of the packed keys is the stable
            # argsort (ties in half-edge order), without its indirection
            key <<= hbits
            step = 1 << 20
            for s in range(0, 3 * m, step):
                key[s : s + step] |= np.arange(s, min(3 * m, s + step), dtype=np.int64)
            key.sort()
            order = key & ((1 << hbits) - 1)
            key >>= hbits
            ks = key
        else:
            order = np.argsort(key, kind="stable")
            ks = key.take(order)
        del key
        new = np.empty(len(ks), bool)
        if len(ks):
            new[0] = True
            np.not_equal(ks[1:], ks[:-1], out=new[1:])
        uk = ks[new]
        starts = np.flatnonzero(new)
        # the faces on each edge: the sizes of the groups of equal keys (np.bincount of the ids, without it)
        vars(self).setdefault("edge_face_count", _ro(np.diff(starts, append=len(ks))))
        del starts
        eid_sorted = ks  # the sorted keys are not needed any more: their buffer takes the ids
        np.cumsum(new, out=eid_sorted)
        eid_sorted -= 1
        del ks, new
        edges = np.empty((len(uk), 2), np.int64)
        np.floor_divide(uk, n, out=edges[:, 0])
        np.multiply(edges[:, 0], n, out=edges[:, 1])
        np.subtract(uk, edges[:, 1], out=edges[:, 1])
        del uk
        inverse = np.empty(3 * m, np.int64)
        inverse[order] = eid_sorted
        return _ro(edges), _ro(inverse.reshape(m, 3)), _ro(order)

    @cached_property
    def edges(self) -> np.ndarray:
        """(e, 2) int: unique undirected edges, vertex indices sorted."""
        return self._edge_data[0]

    @cached_property
    def face_edges(self) -> np.ndarray:
        """(m, 3) int: edge id of half-edge ``k`` (``faces[:, k] -> faces[:, k+1]``)."""
        return self._edge_data[1]

    @cached_property
    def edge_face_count(self) -> np.ndarray:
        """(e,) int: number of faces using each edge (2 on a closed manifold)."""
        self._edge_data  # builds it on the way (the sizes of the groups of sorted edge keys)
        got = self.__dict__.get("edge_face_count")
        return got if got is not None else _ro(np.bincount(self.face_edges.ravel(), minlength=len(self.edges)))

    @cached_property
    def face_neighbors(self) -> np.ndarray:
        """(m, 3) int: the face across half-edge ``k`` of each face, -1 on a boundary.

        On a non-manifold edge (more than two faces) one of the other faces is given.
        """
        fe = self.face_edges.ravel()
        m = len(self.faces)
        order = self._edge_data[2]  # half-edges sorted by edge id (stable)
        fe_s = fe[order]
        k = len(fe_s)
        # start / end of each half-edge's edge group in the sorted order, O(k)
        pos = np.arange(k)
        first = np.ones(k, bool)
        first[1:] = fe_s[1:] != fe_s[:-1]
        start = np.maximum.accumulate(np.where(first, pos, 0))
        last = np.ones(k, bool)
        last[:-1] = first[1:]
        end = (np.minimum.accumulate(np.where(last, pos, k)[::-1])[::-1]) + 1
        del first, last
        other = np.where(pos == start, np.minimum(start + 1, end - 1), start)
        nb_sorted = np.where(end - start >= 2, order[other] // 3, -1)
        nb = np.empty_like(nb_sorted)
        nb[order] = nb_sorted
        return _ro(nb.reshape(m, 3))

    @cached_property
    def face_index(self):
        """FaceIndex: the spatial index of the faces for plane queries (see :mod:`nuslice.geometry.index`).

        Its faces go into blocks in the order kept as ``_face_order`` when the part was
        sliced in its own frame (the same faces, sorted once), else in their Morton order.
        """
        return FaceIndex(self.vertices, self.faces, order=self.__dict__.get("_face_order"))

    @cached_property
    def boundary_edge_count(self) -> int:
        """int: number of edges used by one face only (0 on a closed mesh)."""
        return int(np.count_nonzero(self.edge_face_count == 1))

    def __repr__(self) -> str:
        return f"Mesh(vertices={len(self.vertices)}, faces={len(self.faces)}, closed={self.closed})"


def coerce_mesh(mesh) -> Mesh:
    """``mesh`` as a :class:`Mesh`: a Mesh as it is, a :class:`trimesh.Trimesh` wrapped (arrays copied).

    For the geometric kernels (a section needs no closedness check); slicing goes
    through :func:`nuslice.io.parts.as_mesh`, which checks and repairs.

    Raises
    ------
    MeshError
        If ``mesh`` has no ``vertices`` and ``faces``.
    """
    if isinstance(mesh, Mesh):
        return mesh
    if not (hasattr(mesh, "vertices") and hasattr(mesh, "faces")):
        raise MeshError(f"expected a nuslice Mesh or a trimesh.Trimesh, got {type(mesh).__name__}")
    if hasattr(mesh, "is_watertight"):
        return Mesh.from_trimesh(mesh)
    return Mesh(np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64), closed=False)


def face_components(mesh: Mesh, faces: np.ndarray, *, positions: Callable[[np.ndarray], np.ndarray] | None = None) -> tuple[int, np.ndarray]:
    """Connected components of the faces ``faces`` by shared edges (the one implementation).

    Parameters
    ----------
    faces : (k,) int
        Face ids: sorted and unique, unless ``positions`` is given.
    positions : callable, optional
        ``positions(ids)`` gives the position of each face id in ``faces``, -1 where it
        is absent (the slicer passes its scratch arrays' sparse-set lookup, which also
        takes ``faces`` in any order, with repeats). Default: a binary search.

    Returns
    -------
    n : int
        Number of components.
    labels : (k,) int
        Component of each face of ``faces``.
    """
    k = len(faces)
    if k == 0:
        return 0, np.zeros(0, np.int64)
    nb = mesh.face_neighbors.take(faces, axis=0).ravel()
    if positions is None:
        pos = np.minimum(np.searchsorted(faces, nb), k - 1)
        pos = np.where((nb >= 0) & (faces[pos] == nb), pos, -1)
    else:
        pos = positions(nb)
    inside = pos >= 0
    rows = np.repeat(np.arange(k), 3)[inside]
    return components(rows, pos[inside], k)


def shell_volumes(mesh: Mesh, labels: np.ndarray, n: int) -> np.ndarray:
    """(n,) float: signed volume enclosed by each shell (faces labelled ``0 .. n-1``).

    Positive for an outward-wound solid, negative for an inward-wound one (a cavity).
    """
    t = mesh.triangles
    six_v = np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2]))
    return np.bincount(labels, weights=six_v, minlength=n) / 6.0
