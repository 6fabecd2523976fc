"""A frozen triangle mesh with cached derived arrays.

:class:`Mesh` is the one mesh type the kernels take. It holds vertices and faces and
computes, once and on demand, what the slicer needs: unique edges, the edge id of
every half-edge, the faces on each edge, face neighbours, normals and areas. It never
changes after construction, so a cached array is always valid.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["Mesh"]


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
            raise ValueError(f"vertices must have shape (n, 3), got {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3:
            raise ValueError(f"faces must have shape (m, 3), got {f.shape}")
        if len(f) and (f.min() < 0 or f.max() >= len(v)):
            raise ValueError("faces reference vertices that do not exist")
        v.setflags(write=False)
        f.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)

    # ------------------------------------------------------------------ conversions
    @classmethod
    def from_trimesh(cls, tm, *, closed: bool | None = None) -> "Mesh":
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
            return np.zeros((2, 3))
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    @cached_property
    def scale(self) -> float:
        """float: diagonal of the bounding box, the length tolerances are relative to."""
        return float(max(np.linalg.norm(self.bounds[1] - self.bounds[0]), 1e-12))

    # ------------------------------------------------------------------ faces
    @cached_property
    def triangles(self) -> np.ndarray:
        """(m, 3, 3) float: the corner coordinates of every face."""
        return self.vertices[self.faces]

    @cached_property
    def _cross(self) -> np.ndarray:
        t = self.triangles
        return np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])

    @cached_property
    def face_areas(self) -> np.ndarray:
        """(m,) float: area of every face."""
        return 0.5 * np.linalg.norm(self._cross, axis=1)

    @cached_property
    def face_normals(self) -> np.ndarray:
        """(m, 3) float: unit normal of every face (zero for a degenerate face)."""
        c = self._cross
        n = np.linalg.norm(c, axis=1)
        out = np.zeros_like(c)
        ok = n > 0
        out[ok] = c[ok] / n[ok, None]
        return out

    @cached_property
    def face_centroids(self) -> np.ndarray:
        """(m, 3) float: centroid of every face."""
        return self.triangles.mean(axis=1)

    # ------------------------------------------------------------------ topology
    @cached_property
    def _edge_data(self) -> tuple[np.ndarray, np.ndarray]:
        f = self.faces
        he = np.stack([f, np.roll(f, -1, axis=1)], axis=2).reshape(-1, 2)  # (3m, 2)
        key = np.sort(he, axis=1)
        edges, inverse = np.unique(key, axis=0, return_inverse=True)
        return edges, inverse.reshape(-1, 3)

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
        return np.bincount(self.face_edges.ravel(), minlength=len(self.edges))

    @cached_property
    def face_neighbors(self) -> np.ndarray:
        """(m, 3) int: the face across half-edge ``k`` of each face, -1 on a boundary.

        On a non-manifold edge (more than two faces) one of the other faces is given.
        """
        fe = self.face_edges.ravel()
        m = len(self.faces)
        face_of = np.repeat(np.arange(m), 3)
        order = np.argsort(fe, kind="stable")
        fe_s = fe[order]
        # for each half-edge, the neighbour is the other half-edge in its edge group
        start = np.searchsorted(fe_s, fe_s, side="left")
        end = np.searchsorted(fe_s, fe_s, side="right")
        pos = np.arange(len(fe_s))
        other = np.where(pos == start, np.minimum(start + 1, end - 1), start)
        nb_sorted = np.where(end - start >= 2, face_of[order][other], -1)
        nb = np.empty_like(nb_sorted)
        nb[order] = nb_sorted
        return nb.reshape(m, 3)

    @cached_property
    def boundary_edge_count(self) -> int:
        """int: number of edges used by one face only (0 on a closed mesh)."""
        return int(np.count_nonzero(self.edge_face_count == 1))

    def __repr__(self) -> str:
        return f"Mesh(vertices={len(self.vertices)}, faces={len(self.faces)}, closed={self.closed})"
