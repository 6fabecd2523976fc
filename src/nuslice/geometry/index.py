"""A spatial index over the faces of a :class:`~nuslice.geometry.mesh.Mesh` for plane queries.

Every query the slicer makes is about planes: which faces a plane may cross, which
faces may have a point between two planes (a layer's wedge), which faces lie within
a band above a plane. On a large part a plane touches a small fraction of the faces,
so scanning them all makes every layer cost O(mesh). :class:`FaceIndex` answers
these queries from a flat bounding-volume set instead:

* faces are put in Morton (Z-curve) order of their centroids, so that consecutive
  faces are close in space, and cut into *blocks* of ``block_size`` faces;
* each block keeps the centre of its vertices' bounding box, its half extents and
  the radius of the sphere about that centre that holds all its vertices.

For a unit normal ``n``, all vertices of a block lie at signed distances within
``c . n +- R`` of the origin, with ``R = min(radius, |n| . half)``; a block whose
range misses the query range holds no face of interest and is skipped. One query
is a few vectorised operations over the blocks (``m / block_size`` of them) plus a
gather of the hit blocks' faces. The answers are *conservative* candidate sets:
supersets of the faces the exact tests select (they are widened by
``CULL_RTOL`` times the part's size against rounding), meant to be passed to the
``faces=`` parameters of :func:`~nuslice.geometry.section.section` and
:func:`~nuslice.slicing.connectivity.between_faces`, whose exact tests then give the
same result as without culling.

Use :func:`face_index` (cached on the mesh) rather than building one per call.
"""

from __future__ import annotations

import threading

import numpy as np

from ..parallel import MIN_ROWS, Background, for_chunks
from .bounds import bounds_of
from ..tolerances import CULL_RTOL, TINY_SPAN
from .plane import Plane

__all__ = ["FaceIndex", "build_caches", "face_index", "face_order", "morton_codes", "vertex_dots"]

#: Faces per block: small enough that a plane's candidate set is tight, large enough that the per-query scan over the blocks stays negligible.
BLOCK_SIZE = 32
#: Blocks per superblock (the coarse level tested first).
SUPER_SIZE = 32
_LOCK = threading.Lock()
#: Rows per chunk of a large :func:`vertex_dots`.
_DOT_CHUNK = 1 << 17


def vertex_dots(points: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Dot products of points with a normal, elementwise (bitwise reproducible).

    ``x * n0 + y * n1 + z * n2`` evaluated in that order with separate numpy
    operations, so the value for a point does not depend on which other points are
    in the array (a BLAS product may take different code paths for different
    lengths). The section tie rule relies on this: a culled and an unculled section
    must classify every vertex identically.

    Parameters
    ----------
    points : (..., 3) float
        Points.
    normal : (3,) float
        The direction.

    Returns
    -------
    (...) float
        ``points . normal``.
    """
    p = np.asarray(points, dtype=np.float64)
    n0, n1, n2 = (float(x) for x in normal)
    if p.ndim != 2 or len(p) < MIN_ROWS:
        out = p[..., 0] * n0
        out += p[..., 1] * n1
        out += p[..., 2] * n2
        return out
    out = np.empty(len(p))

    def rows(s: int, e: int) -> None:  # (a large array in chunks on two threads: the same values)
        o, q = out[s:e], p[s:e]
        np.multiply(q[:, 0], n0, out=o)
        o += q[:, 1] * n1
        o += q[:, 2] * n2

    for_chunks(rows, len(p), _DOT_CHUNK)
    return out


def _spread_bits(x: np.ndarray) -> np.ndarray:
    """(k,) uint64: the low 21 bits of ``x`` spread to every third bit."""
    x = x.astype(np.uint64) & np.uint64(0x1FFFFF)
    x = (x | (x << np.uint64(32))) & np.uint64(0x1F00000000FFFF)
    x = (x | (x << np.uint64(16))) & np.uint64(0x1F0000FF0000FF)
    x = (x | (x << np.uint64(8))) & np.uint64(0x100F00F00F00F00F)
    x = (x | (x << np.uint64(4))) & np.uint64(0x10C30C30C30C30C3)
    x = (x | (x << np.uint64(2))) & np.uint64(0x1249249249249249)
    return x


def morton_codes(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Morton (Z-order) codes of points quantised to 21 bits per axis in a box.

    Parameters
    ----------
    points : (k, 3) float
        Points inside the box ``[lo, hi]``.
    lo, hi : (3,) float
        Corners of the box.

    Returns
    -------
    (k,) uint64
        Interleaved codes; nearby points tend to have nearby codes.
    """
    span = np.maximum(np.asarray(hi, float) - np.asarray(lo, float), TINY_SPAN)
    q = np.clip((np.asarray(points) - lo) / span * (2**21 - 1), 0, 2**21 - 1).astype(np.uint64)
    return _spread_bits(q[:, 0]) | (_spread_bits(q[:, 1]) << np.uint64(1)) | (_spread_bits(q[:, 2]) << np.uint64(2))


def face_order(vertices: np.ndarray, faces: np.ndarray, centroids: np.ndarray | None = None) -> np.ndarray:
    """(m,) int64: the faces sorted by the Morton code of their centroid (stable), for :class:`FaceIndex`.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    centroids : (m, 3) float, optional
        The faces' centroids if at hand (else computed in chunks from the corners).
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    m = len(f)
    if m == 0:
        return np.zeros(0, np.int64)
    lo, hi = bounds_of(v)
    codes = np.empty(m, np.uint64)
    step = 1 << 20
    for s in range(0, m, step):  # in chunks: bounded temporaries on large meshes
        if centroids is not None:
            cen = centroids[s : s + step]
        else:
            fc = f[s : s + step]
            cen = (v.take(fc[:, 0], axis=0) + v.take(fc[:, 1], axis=0) + v.take(fc[:, 2], axis=0)) / 3.0
        codes[s : s + step] = morton_codes(cen, lo, hi)
    return np.argsort(codes, kind="stable")


class FaceIndex:
    """Blocks of spatially close faces with bounding volumes, for plane queries.

    Parameters
    ----------
    vertices : (n, 3) float
        Mesh vertices.
    faces : (m, 3) int
        Mesh faces.
    block_size : int
        Faces per block.
    order : (m,) int, optional
        The faces in the order they are grouped into blocks (a permutation): default
        :func:`face_order` of these corners. Any order gives correct queries (a
        block's bounds hold its faces, whatever they are); a spatially coherent one
        (the order of the same part elsewhere: a rigid motion keeps neighbours near)
        gives tight blocks.

    Attributes
    ----------
    block_faces : (b, block_size) int64
        Face ids of each block (Morton order), the last block padded with ``-1``.
    center : (b, 3) float
        Centre of each block's vertex bounding box.
    half : (b, 3) float
        Half extents of that box.
    radius : (b,) float
        Radius of the sphere about ``center`` that holds every vertex of the block.
    super_center, super_half : (s, 3) float
        The same box for each superblock (``SUPER_SIZE`` consecutive blocks).
    super_radius : (s,) float
        A sphere about ``super_center`` holding the spheres of its blocks.
    slack : float
        Widening of every query range (``CULL_RTOL`` times the part's size and
        distance from the origin), so that rounding never drops a face.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, *, block_size: int = BLOCK_SIZE,
                 order: np.ndarray | None = None) -> None:
        v = np.asarray(vertices, dtype=np.float64)
        f = np.asarray(faces, dtype=np.int64)
        m = len(f)
        self.block_size = B = int(block_size)
        self.n_faces = m
        if m == 0:
            self.block_faces = np.zeros((0, B), np.int64)
            self.center = np.zeros((0, 3))
            self.half = np.zeros((0, 3))
            self.radius = np.zeros(0)
            self.super_center = np.zeros((0, 3))
            self.super_half = np.zeros((0, 3))
            self.super_radius = np.zeros(0)
            self.slack = 0.0
            self._last_padded = False
            self._freeze()
            return
        lo, hi = bounds_of(v)
        self.slack = float(CULL_RTOL * (np.linalg.norm(hi - lo) + np.abs(np.concatenate([lo, hi])).max()))
        nb = -(-m // B)
        perm = np.full(nb * B, -1, np.int64)
        if order is None:
            order = face_order(v, f)
        else:
            order = np.asarray(order, dtype=np.int64)
            if len(order) != m or np.bincount(order, minlength=m).max(initial=0) != 1 or order.min() < 0:
                raise ValueError(f"order must be a permutation of the {m} face ids")
        perm[:m] = order
        self.block_faces = perm.reshape(nb, B)
        # block bounds, a chunk of blocks at a time (bounded temporaries, cache friendly)
        pf = np.concatenate([perm[:m], np.full(nb * B - m, perm[m - 1])])  # pad with a repeat (bounds unaffected)
        fb = f.take(pf, axis=0).ravel()  # (nb * B * 3,) corner vertex ids in block order
        cols = [np.ascontiguousarray(v[:, j]) for j in range(3)]
        self.center = np.empty((nb, 3))
        self.half = np.empty((nb, 3))
        r2 = np.empty(nb)
        chunk = 1 << 14
        for b0 in range(0, nb, chunk):
            b1 = min(nb, b0 + chunk)
            ids = fb[b0 * B * 3 : b1 * B * 3]
            # one coordinate at a time, reductions along the last (contiguous) axis
            g = [c.take(ids).reshape(b1 - b0, 3 * B) for c in cols]
            lo_j = np.stack([x.min(axis=1) for x in g], axis=1)
            hi_j = np.stack([x.max(axis=1) for x in g], axis=1)
            cen = 0.5 * (lo_j + hi_j)
            self.center[b0:b1] = cen
            self.half[b0:b1] = 0.5 * (hi_j - lo_j)
            d2 = (g[0] - cen[:, 0:1]) ** 2
            d2 += (g[1] - cen[:, 1:2]) ** 2
            d2 += (g[2] - cen[:, 2:3]) ** 2
            r2[b0:b1] = d2.max(axis=1)
        del fb
        self.radius = np.sqrt(r2)
        self._last_padded = nb * B > m
        # second level: superblocks of SUPER_SIZE consecutive blocks, bounding their blocks
        S = SUPER_SIZE
        ns = -(-nb // S)
        padb = np.concatenate([np.arange(nb), np.full(ns * S - nb, nb - 1)]).reshape(ns, S)
        smin = (self.center - self.half)[padb].min(axis=1)
        smax = (self.center + self.half)[padb].max(axis=1)
        self.super_center = 0.5 * (smin + smax)
        self.super_half = 0.5 * (smax - smin)
        reach = np.linalg.norm(self.center[padb] - self.super_center[:, None, :], axis=2) + self.radius[padb]
        self.super_radius = reach.max(axis=1)
        self._freeze()

    def _freeze(self) -> None:
        """Make every array read-only: the index is cached on a frozen mesh and shared by every caller."""
        for a in (self.block_faces, self.center, self.half, self.radius, self.super_center, self.super_half, self.super_radius):
            a.setflags(write=False)

    # ------------------------------------------------------------------ internals
    @property
    def n_blocks(self) -> int:
        return int(len(self.block_faces))

    def nbytes(self) -> int:
        """int: memory held by the index arrays."""
        return int(self.block_faces.nbytes + self.center.nbytes + self.half.nbytes + self.radius.nbytes)

    def _ranges(self, planes, test) -> np.ndarray:
        """Face ids of the blocks whose distance ranges to ``planes`` pass ``test``.

        Parameters
        ----------
        planes : sequence of Plane
        test : callable
            ``test(ranges) -> (j,) bool`` with ``ranges`` a list of ``(lo, hi)``
            pairs of (j,) float arrays, one pair per plane: bounds of the signed
            distances of each volume's vertices to that plane.

        Returns
        -------
        (k,) int64
            Faces of the passing blocks, block by block. Superblocks are tested
            first, then only the blocks inside the passing ones.
        """
        return self._block_faces(self._blocks(planes, test))

    def _blocks(self, planes, test) -> np.ndarray:
        """(j,) int64: the blocks whose distance ranges pass ``test`` (see :meth:`_ranges`), ascending."""
        ns = len(self.super_center)
        if ns == 0:
            return np.zeros(0, np.int64)
        ns_hit = np.flatnonzero(test(self._bounds(planes, self.super_center, self.super_half, self.super_radius)))
        if len(ns_hit) == 0:
            return np.zeros(0, np.int64)
        blocks = (ns_hit[:, None] * SUPER_SIZE + np.arange(SUPER_SIZE)).ravel()
        if blocks[-1] >= self.n_blocks:
            blocks = blocks[blocks < self.n_blocks]
        ok = test(self._bounds(planes, self.center[blocks], self.half[blocks], self.radius[blocks]))
        return blocks[ok]

    def _block_faces(self, idx: np.ndarray) -> np.ndarray:
        """(k,) int64: the faces of the blocks ``idx`` (ascending), block by block."""
        out = self.block_faces.take(idx, axis=0).ravel()
        if self._last_padded and len(idx) and idx[-1] == self.n_blocks - 1:
            out = out[out >= 0]
        return out

    def _bounds(self, planes, center, half, radius) -> list[tuple[np.ndarray, np.ndarray]]:
        out = []
        for plane in planes:
            n = plane.normal
            c = center @ n - float(plane.origin @ n)
            r = np.minimum(radius, half @ np.abs(n))
            r += self.slack
            out.append((c - r, c + r))
        return out

    # ------------------------------------------------------------------ queries
    def near_plane(self, plane: Plane, *, bias: float = 0.0) -> np.ndarray:
        """Faces that ``plane`` may cross (with the section tie rule's ``bias``).

        Parameters
        ----------
        plane : Plane
        bias : float
            As in :func:`~nuslice.geometry.section.section`: the section is taken at
            signed distance ``-bias``.

        Returns
        -------
        (k,) int64
            Candidate face ids, block by block (not sorted): a superset of the faces
            with vertices on both sides of the plane.
        """
        return self._ranges([plane], lambda r: (r[0][0] <= -bias) & (r[0][1] >= -bias))

    def near_plane_in_box(self, plane: Plane, lo: np.ndarray, hi: np.ndarray, *, bias: float = 0.0) -> tuple[int, np.ndarray]:
        """How many faces :meth:`near_plane` gives, and those of its blocks that meet a box.

        Parameters
        ----------
        plane : Plane
        lo, hi : (3,) float
            Corners of an axis-aligned box.
        bias : float
            As in :meth:`near_plane`.

        Returns
        -------
        count : int
            ``len(near_plane(plane, bias=bias))``.
        faces : (k,) int64
            The faces of ``near_plane``'s blocks whose bounding box meets the box
            (widened by the index's slack): every candidate face with a vertex, or
            its centroid, in the box is among them.
        """
        blocks = self._blocks([plane], lambda r: (r[0][0] <= -bias) & (r[0][1] >= -bias))
        count = len(blocks) * self.block_size
        if self._last_padded and len(blocks) and blocks[-1] == self.n_blocks - 1:
            count -= int(np.count_nonzero(self.block_faces[-1] < 0))
        c, h = self.center[blocks], self.half[blocks] + self.slack
        meet = np.all((c + h >= lo) & (c - h <= hi), axis=1)
        return count, self._block_faces(blocks[meet])

    def between(self, lower: Plane, upper: Plane, *, pad: float = 0.0) -> np.ndarray:
        """Faces that may pass :func:`~nuslice.slicing.connectivity.between_faces`.

        Parameters
        ----------
        lower, upper : Plane
            The two planes of a layer.
        pad : float
            The tolerance given to ``between_faces``.

        Returns
        -------
        (k,) int64
            Candidate face ids (not sorted): a superset of the faces whose vertices
            reach above ``lower`` and below ``upper``, or below ``lower`` and above
            ``upper``.
        """
        return self._block_faces(self.between_blocks(lower, upper, pad=pad))

    def between_blocks(self, lower: Plane, upper: Plane, *, pad: float = 0.0) -> np.ndarray:
        """(j,) int64: the blocks of :meth:`between` (ascending), as block ids (:meth:`faces_of`)."""
        def test(r):
            (alo, ahi), (blo, bhi) = r
            return ((ahi >= -pad) & (blo <= pad)) | ((alo <= pad) & (bhi >= -pad))

        return self._blocks([lower, upper], test)

    def wedge_blocks(self, lower: Plane, upper: Plane, *, pad: float = 0.0) -> np.ndarray:
        """(j,) int64: blocks that may hold a face above ``lower`` and below ``upper`` (ascending).

        The one-sided half of :meth:`between` (no opposite wedge), as block ids: their
        faces (:meth:`faces_of`) are a superset of the faces a tree's walk may enter.
        """
        return self._blocks([lower, upper], lambda r: (r[0][1] >= -pad) & (r[1][0] <= pad))

    def faces_of(self, blocks: np.ndarray) -> np.ndarray:
        """(k,) int64: the faces of ``blocks`` (ascending block ids), block by block."""
        return self._block_faces(np.asarray(blocks, np.int64))

    def face_superblock(self) -> np.ndarray:
        """(m,) int32: the superblock of each face (built on first use, kept, read-only)."""
        fsb = self.__dict__.get("_face_superblock")
        if fsb is None:
            with _LOCK:
                fsb = self.__dict__.get("_face_superblock")
                if fsb is None:
                    flat = self.block_faces.ravel()
                    ok = flat >= 0
                    fsb = np.empty(self.n_faces, np.int32)
                    fsb[flat[ok]] = (np.flatnonzero(ok) // (self.block_size * SUPER_SIZE)).astype(np.int32)
                    fsb.setflags(write=False)
                    self._face_superblock = fsb
        return fsb

    def superblock_faces(self, superblocks: np.ndarray, lower: Plane, upper: Plane, pad: float = 0.0) -> np.ndarray:
        """Faces of ``superblocks`` whose block may hold a face above ``lower`` and below ``upper``.

        Parameters
        ----------
        superblocks : (s,) int
            Superblock ids (see :meth:`face_superblock`).
        lower, upper : Plane
        pad : float
            Tolerance of both planes.

        Returns
        -------
        (k,) int64
            Face ids, block by block: a superset of the faces of those superblocks
            with a vertex at or above ``lower - pad`` and one below ``upper + pad``.
        """
        sbs = np.asarray(superblocks, np.int64).reshape(-1)
        if len(sbs) == 0:
            return np.zeros(0, np.int64)
        blocks = (sbs[:, None] * SUPER_SIZE + np.arange(SUPER_SIZE)).ravel()
        blocks = blocks[blocks < self.n_blocks]
        (alo, ahi), (blo, bhi) = self._bounds([lower, upper], self.center[blocks], self.half[blocks], self.radius[blocks])
        out = self.block_faces.take(blocks[(ahi >= -pad) & (blo <= pad)], axis=0).ravel()
        return out[out >= 0] if self._last_padded else out

    def band(self, plane: Plane, low: float, high: float) -> np.ndarray:
        """Faces that may have a vertex range meeting ``[low, high]`` (signed distance to ``plane``).

        Returns
        -------
        (k,) int64
            Candidate face ids (not sorted): a superset of the faces with
            ``max(d) >= low`` and ``min(d) <= high``.
        """
        return self._ranges([plane], lambda r: (r[0][1] >= low) & (r[0][0] <= high))


def face_index(mesh) -> FaceIndex:
    """The :class:`FaceIndex` of ``mesh``, built on first use and cached on the mesh.

    Parameters
    ----------
    mesh : Mesh

    Returns
    -------
    FaceIndex
    """
    return mesh.face_index


#: Meshes with at least this many faces build their index on a second thread in :func:`build_caches`
#: (measured: 2.2 s -> 1.4 s for all caches of the 4M-face tube on 2 cores).
PARALLEL_BUILD_MIN_FACES = MIN_ROWS


def build_caches(mesh, *, parallel: bool | None = None) -> None:
    """Compute the cached arrays the slicer uses, the spatial index on a second thread.

    Edges, face edges and neighbours and normals on the calling thread (not the
    (m, 3, 3) corners: :meth:`~nuslice.geometry.mesh.Mesh.corners`), the index on
    another (:class:`nuslice.parallel.Background`; numpy releases the GIL). The
    results are the same cached arrays as on first use.

    Parameters
    ----------
    mesh : Mesh
    parallel : bool, optional
        Use the second thread (when the machine has two usable cores, see
        :func:`nuslice.parallel.workers`); default: for meshes of
        ``PARALLEL_BUILD_MIN_FACES`` faces or more.
    """
    if parallel is None:
        parallel = mesh.n_faces >= PARALLEL_BUILD_MIN_FACES
    worker = None
    if parallel and "face_index" not in mesh.__dict__:
        worker = Background(lambda: mesh.face_index, max(mesh.n_faces, PARALLEL_BUILD_MIN_FACES), name="nuslice-index")
    mesh.face_edges, mesh.face_neighbors, mesh.face_normals
    if worker is not None:
        worker.result()
    mesh.face_index
