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

import numpy as np

from ..tolerances import CULL_RTOL
from .plane import Plane

__all__ = ["FaceIndex", "face_index", "morton_codes", "vertex_dots"]

#: Faces per block: small enough that a plane's candidate set is tight, large
#: enough that the per-query scan over the blocks stays negligible.
BLOCK_SIZE = 32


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
    out = p[..., 0] * n0
    out += p[..., 1] * n1
    out += p[..., 2] * n2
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
    span = np.maximum(np.asarray(hi, float) - np.asarray(lo, float), 1e-300)
    q = np.clip((np.asarray(points) - lo) / span * (2**21 - 1), 0, 2**21 - 1).astype(np.uint64)
    return _spread_bits(q[:, 0]) | (_spread_bits(q[:, 1]) << np.uint64(1)) | (_spread_bits(q[:, 2]) << np.uint64(2))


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
    slack : float
        Widening of every query range (``CULL_RTOL`` times the part's size and
        distance from the origin), so that rounding never drops a face.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, *, block_size: int = BLOCK_SIZE) -> None:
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
            self.slack = 0.0
            return
        lo, hi = v.min(axis=0), v.max(axis=0)
        self.slack = float(CULL_RTOL * (np.linalg.norm(hi - lo) + np.abs(np.concatenate([lo, hi])).max()))
        nb = -(-m // B)
        perm = np.full(nb * B, -1, np.int64)
        # centroids in chunks (bounded temporaries on large meshes)
        codes = np.empty(m, np.uint64)
        step = 1 << 20
        for s in range(0, m, step):
            fc = f[s : s + step]
            cen = (v[fc[:, 0]] + v[fc[:, 1]] + v[fc[:, 2]]) / 3.0
            codes[s : s + step] = morton_codes(cen, lo, hi)
        perm[:m] = np.argsort(codes, kind="stable")
        del codes
        self.block_faces = perm.reshape(nb, B)
        # block bounding boxes: per-face min / max, reduced over the block
        pf = np.concatenate([perm[:m], np.full(nb * B - m, perm[m - 1])])  # pad with a repeat (bounds unaffected)
        bmin = np.full((nb, 3), np.inf)
        bmax = np.full((nb, 3), -np.inf)
        for k in range(3):
            c = v[f[pf, k]].reshape(nb, B, 3)
            np.minimum(bmin, c.min(axis=1), out=bmin)
            np.maximum(bmax, c.max(axis=1), out=bmax)
        self.center = 0.5 * (bmin + bmax)
        self.half = 0.5 * (bmax - bmin)
        r2 = np.zeros(nb)
        for k in range(3):
            d = v[f[pf, k]].reshape(nb, B, 3) - self.center[:, None, :]
            np.maximum(r2, np.einsum("ijk,ijk->ij", d, d).max(axis=1), out=r2)
        self.radius = np.sqrt(r2)
        self._last_padded = nb * B > m

    # ------------------------------------------------------------------ internals
    @property
    def n_blocks(self) -> int:
        return int(len(self.block_faces))

    def nbytes(self) -> int:
        """int: memory held by the index arrays."""
        return int(self.block_faces.nbytes + self.center.nbytes + self.half.nbytes + self.radius.nbytes)

    def _range(self, plane: Plane) -> tuple[np.ndarray, np.ndarray]:
        """(b,) float each: bounds of the signed distances of each block's vertices to ``plane``."""
        n = plane.normal
        c = self.center @ n - float(plane.origin @ n)
        r = np.minimum(self.radius, self.half @ np.abs(n)) + self.slack
        return c - r, c + r

    def _gather(self, hit: np.ndarray) -> np.ndarray:
        """(k,) int64: the faces of the blocks selected by the boolean mask ``hit``."""
        idx = np.flatnonzero(hit)
        out = self.block_faces[idx].ravel()
        if self._last_padded and len(idx) and idx[-1] == self.n_blocks - 1:
            out = out[out >= 0]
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
        lo, hi = self._range(plane)
        return self._gather((lo <= -bias) & (hi >= -bias))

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
        alo, ahi = self._range(lower)
        blo, bhi = self._range(upper)
        hit = ((ahi >= -pad) & (blo <= pad)) | ((alo <= pad) & (bhi >= -pad))
        return self._gather(hit)

    def band(self, plane: Plane, low: float, high: float) -> np.ndarray:
        """Faces that may have a vertex range meeting ``[low, high]`` (signed distance to ``plane``).

        Returns
        -------
        (k,) int64
            Candidate face ids (not sorted): a superset of the faces with
            ``max(d) >= low`` and ``min(d) <= high``.
        """
        lo, hi = self._range(plane)
        return self._gather((hi >= low) & (lo <= high))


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
