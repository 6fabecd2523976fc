"""Booleans through manifold3d (imported lazily): conversions and the union of overlapping shells."""

from __future__ import annotations

import numpy as np
from ..errors import MeshError

__all__ = ["to_manifold", "from_manifold", "union_shells"]


def to_manifold(vertices: np.ndarray, faces: np.ndarray):
    """A ``manifold3d.Manifold`` of a closed triangle mesh (float64 where manifold3d has it).

    Raises
    ------
    ValueError
        If manifold3d rejects the mesh (not a closed 2-manifold).
    """
    import manifold3d

    if hasattr(manifold3d, "Mesh64"):
        mesh = manifold3d.Mesh64(
            vert_properties=np.array(vertices, dtype=np.float64, order="C"),  # a writable copy: manifold3d
            tri_verts=np.array(faces, dtype=np.uint64, order="C"),  # refuses read-only arrays
        )
    else:  # older manifold3d: float32 only
        mesh = manifold3d.Mesh(
            vert_properties=np.array(vertices, dtype=np.float32, order="C"),
            tri_verts=np.array(faces, dtype=np.uint32, order="C"),
        )
    solid = manifold3d.Manifold(mesh)
    if solid.status() != manifold3d.Error.NoError:
        raise MeshError(f"manifold3d rejected the mesh: {solid.status()}")
    return solid


def from_manifold(solid) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (n, 3) float64, faces (m, 3) int64)`` of a ``manifold3d.Manifold``."""
    mesh = solid.to_mesh64() if hasattr(solid, "to_mesh64") else solid.to_mesh()
    return np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3], np.asarray(mesh.tri_verts, dtype=np.int64)


def union_shells(vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray, volumes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge the shells of a mesh into one solid: the union of the outward shells minus the cavities.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    labels : (m,) int
        Shell of each face, ``0 .. s-1``.
    volumes : (s,) float
        Signed volume of each shell: positive for a solid, negative for a cavity
        (an inward-wound shell).

    Returns
    -------
    vertices, faces
        The merged solid.
    """
    import manifold3d

    solids, cavities = [], []
    for s, vol in enumerate(volumes):
        f = faces[labels == s]
        used, inv = np.unique(f, return_inverse=True)
        v, f = vertices[used], inv.reshape(-1, 3)
        if vol < 0:
            f = f[:, ::-1]  # the cavity as a solid, to subtract
        (solids if vol > 0 else cavities).append(to_manifold(v, f))
    out = manifold3d.Manifold.batch_boolean(solids, manifold3d.OpType.Add) if len(solids) > 1 else solids[0]
    if cavities:
        holes = manifold3d.Manifold.batch_boolean(cavities, manifold3d.OpType.Add) if len(cavities) > 1 else cavities[0]
        out = out - holes
    return from_manifold(out)
