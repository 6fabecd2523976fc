"""Topology, normals and the spatial index are built once per mesh (and once for the part in its own frame), whatever runs on it."""

from __future__ import annotations

import functools

import numpy as np

import nuslice.geometry.index as gi
import nuslice.geometry.mesh as gm
from nuslice.metrics import compare


def test_compare_builds_topology_and_index_once(monkeypatch):
    calls = {"index": 0, "edges": 0}
    init = gi.FaceIndex.__init__

    def counting_init(self, *a, **k):
        calls["index"] += 1
        init(self, *a, **k)

    edges = gm.Mesh._edge_data.func

    def counting_edges(self):
        calls["edges"] += 1
        return edges(self)

    monkeypatch.setattr(gi.FaceIndex, "__init__", counting_init)
    prop = functools.cached_property(counting_edges)
    prop.__set_name__(gm.Mesh, "_edge_data")
    monkeypatch.setattr(gm.Mesh, "_edge_data", prop)
    rows = compare("example:bent_pipe", ["uniform", "adaptive", "crown", "gauss-fit"])
    assert len(rows) == 4 and all(r[0].layers for r in rows)
    # one index for the part where it stands (the metrics) and one for the part in its own frame (the
    # slicing, nuslice.slicing.frame), shared by the four strategies; the topology is shared by both
    assert calls == {"index": 2, "edges": 1}


def test_loaded_mesh_arrives_with_its_caches(tmp_path):
    import nuslice

    tm = nuslice.examples.bent_pipe()
    p = tmp_path / "p.stl"
    tm.export(p)
    m, _ = nuslice.load_mesh(p)
    for k in ("_edge_data", "face_neighbors", "_cross", "edge_face_count"):
        assert k in vars(m), k
        arrays = vars(m)[k] if isinstance(vars(m)[k], tuple) else (vars(m)[k],)
        assert not any(a.flags.writeable for a in arrays), k
    assert "triangles" not in vars(m)  # the (m, 3, 3) corners are not kept: nothing needs them all at once
    fresh = gm.Mesh(m.vertices, m.faces, closed=m.closed)
    assert np.array_equal(m.face_neighbors, fresh.face_neighbors)
    assert np.array_equal(m.face_normals, fresh.face_normals)
    assert np.array_equal(m._cross, fresh._cross)  # the cached cross products, chunk by chunk, bit for bit


def test_a_given_digest_is_not_computed_again():
    """``slice_mesh`` of a prepared mesh with the caller's ``sha256`` (the command line gives the file's)
    records that digest without hashing the mesh's arrays; without one it records the arrays' digest."""
    import trimesh

    import nuslice
    from nuslice.geometry import Mesh

    mesh = Mesh.from_trimesh(trimesh.creation.box(extents=(20, 20, 10)))
    r = nuslice.slice_mesh(mesh, layer_height=2, min_thickness=2, max_thickness=2, input_info={"file": "box.stl", "sha256": "ab" * 32})
    assert r.input["sha256"] == "ab" * 32 and "content_sha256" not in vars(mesh)
    r = nuslice.slice_mesh(mesh, layer_height=2, min_thickness=2, max_thickness=2)
    assert r.input["sha256"] == mesh.content_sha256 and len(r.input["sha256"]) == 64
