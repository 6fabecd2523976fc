"""Reading meshes and refusing bad ones with a clear message."""

import numpy as np
import pytest
import trimesh

from nuslice.geometry import Mesh
from nuslice.io import MeshError, load_mesh, prepare_mesh


def test_mesh_topology_of_a_box():
    m = Mesh.from_trimesh(trimesh.creation.box())
    assert m.closed and m.n_faces == 12
    assert len(m.edges) == 18
    assert (m.edge_face_count == 2).all()
    assert (m.face_neighbors >= 0).all()
    # neighbour across half-edge k shares that edge
    f = 3
    for k in range(3):
        g = m.face_neighbors[f, k]
        assert m.face_edges[f, k] in m.face_edges[g]
    assert m.face_areas.sum() == pytest.approx(6.0)
    assert not m.vertices.flags.writeable


def test_mesh_rejects_bad_arrays():
    with pytest.raises(ValueError):
        Mesh(np.zeros((3, 2)), np.zeros((1, 3), int))
    with pytest.raises(ValueError):
        Mesh(np.zeros((3, 3)), np.array([[0, 1, 5]]))


@pytest.mark.parametrize("ext", ["stl", "obj", "ply", "3mf", "glb", "off"])
def test_round_trip_formats(tmp_path, ext):
    tm = trimesh.creation.icosphere(subdivisions=2, radius=10)
    p = tmp_path / f"part.{ext}"
    tm.export(p)
    m, info = load_mesh(p)
    assert m.closed and m.n_faces == len(tm.faces)
    assert len(info["sha256"]) == 64 and info["faces"] == m.n_faces


def test_inverted_mesh_is_fixed():
    tm = trimesh.creation.box(extents=(10, 10, 10))
    tm.invert()
    m = prepare_mesh(tm)
    assert m.to_trimesh().volume > 0


@pytest.mark.parametrize(
    "content,msg",
    [(b"", "empty"), (b"solid x\nendsolid x\n", "no triangles"), (b"\x00\x01garbage" * 10, "bad.stl")],
)
def test_broken_files_raise_mesh_error(tmp_path, content, msg):
    p = tmp_path / "bad.stl"
    p.write_bytes(content)
    with pytest.raises(MeshError, match=msg):
        load_mesh(p)


def test_missing_and_unsupported(tmp_path):
    with pytest.raises(MeshError, match="not found"):
        load_mesh(tmp_path / "nope.stl")
    (tmp_path / "a.txt").write_text("x")
    with pytest.raises(MeshError, match="unsupported"):
        load_mesh(tmp_path / "a.txt")


def test_nan_and_absurd_sizes():
    tm = trimesh.creation.box()
    v = tm.vertices.copy()
    v[0, 0] = np.nan
    with pytest.raises(MeshError, match="NaN"):
        prepare_mesh(trimesh.Trimesh(v, tm.faces, process=False))
    with pytest.raises(MeshError, match="units"):
        prepare_mesh(trimesh.creation.box(extents=(1e6, 1e6, 1e6)))


def test_open_mesh_refused_unless_allowed():
    tm = trimesh.creation.box()
    tm.update_faces(np.arange(10))
    with pytest.raises(MeshError, match="allow-open"):
        prepare_mesh(tm)
    m = prepare_mesh(tm, allow_open=True)
    assert not m.closed
