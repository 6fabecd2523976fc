"""The section kernel: half-open tie rule, topology loops, orientation."""

import numpy as np
import pytest
import trimesh

from nuslice.geometry import Mesh, Plane, section
from nuslice.geometry.regions import orient_regions, signed_areas


def box(extents=(2.0, 2.0, 2.0)):
    return Mesh.from_trimesh(trimesh.creation.box(extents=extents))


def test_empty_section_has_no_loops():
    s = section(box(), Plane([0, 0, 5], [0, 0, 1]))
    assert s.n_loops == 0 and s.points.shape == (0, 3) and list(s.offsets) == [0]


def test_box_mid_section_is_square_ccw():
    m = box()
    s = section(m, Plane([0, 0, 0.3], [0, 0, 1]))
    assert s.n_loops == 1 and s.closed.all()
    p = s.loop(0)
    assert np.allclose(p[:, 2], 0.3)
    assert signed_areas(s)[0] == pytest.approx(4.0)  # counter-clockwise about +Z
    # no repeated end point
    assert not np.allclose(p[0], p[-1])


def test_vertex_on_plane_counts_as_above():
    # the plane through the top face: top vertices are "above", the rest below, so the
    # section is the outline of the top face (the material just below the plane)
    m = box()
    s = section(m, Plane([0, 0, 1], [0, 0, 1]))
    assert s.n_loops == 1
    assert np.allclose(s.points[:, 2], 1.0)
    assert abs(signed_areas(s)[0]) == pytest.approx(4.0)
    # the plane through the bottom face: everything is above, no crossing
    assert section(m, Plane([0, 0, -1], [0, 0, 1])).n_loops == 0
    # with a negative bias the bottom outline appears, a hair above the plane
    s = section(m, Plane([0, 0, -1], [0, 0, 1]), bias=-1e-9)
    assert s.n_loops == 1 and np.allclose(s.points[:, 2], -1 + 1e-9, atol=1e-12)


def test_segments_lie_on_their_faces_and_points_on_edges():
    m = Mesh.from_trimesh(trimesh.creation.icosphere(subdivisions=3))
    pl = Plane([0.1, 0.0, 0.2], [0.3, -0.2, 1.0])
    s = section(m, pl)
    assert s.n_loops == 1
    nxt = s.next_index()
    n = m.face_normals[s.faces]
    o = m.vertices[m.faces[s.faces, 0]]
    assert np.abs(((s.points - o) * n).sum(1)).max() < 1e-12
    assert np.abs(((s.points[nxt] - o) * n).sum(1)).max() < 1e-12
    # each point lies on the edge it is keyed by
    a, b = m.vertices[m.edges[s.edges, 0]], m.vertices[m.edges[s.edges, 1]]
    t = np.einsum("ij,ij->i", s.points - a, b - a) / np.einsum("ij,ij->i", b - a, b - a)
    assert np.allclose(a + t[:, None] * (b - a), s.points)
    assert (t >= 0).all() and (t <= 1).all()
    assert np.abs(pl.signed_distance(s.points)).max() < 1e-12


def test_annulus_outer_ccw_hole_cw():
    m = Mesh.from_trimesh(trimesh.creation.annulus(r_min=1, r_max=2, height=2, sections=48))
    s = section(m, Plane([0, 0, 0.1], [0, 0, 1]))
    s, hole, region = orient_regions(s)
    areas = signed_areas(s)
    assert s.n_loops == 2
    assert hole.sum() == 1
    outer = int(np.flatnonzero(~hole)[0])
    inner = int(np.flatnonzero(hole)[0])
    assert areas[outer] > 0 > areas[inner]
    assert region[inner] == outer and region[outer] == outer
    # the topology already orients them correctly on an outward mesh: nothing reversed
    raw = signed_areas(section(m, Plane([0, 0, 0.1], [0, 0, 1])))
    assert np.allclose(np.sort(raw), np.sort(areas))


def test_two_islands_are_two_outer_regions():
    a = trimesh.creation.box(extents=(1, 1, 1))
    b = trimesh.creation.box(extents=(1, 1, 1))
    b.apply_translation([3, 0, 0])
    m = Mesh.from_trimesh(trimesh.util.concatenate([a, b]))
    s, hole, region = orient_regions(section(m, Plane([0, 0, 0], [0, 0, 1])))
    assert s.n_loops == 2 and not hole.any() and set(region) == {0, 1}


def test_open_mesh_gives_open_chain():
    tm = trimesh.creation.cylinder(radius=1, height=2, sections=16)
    # drop the top and bottom caps: an open tube surface
    keep = np.abs(tm.face_normals[:, 2]) < 0.5
    tm.update_faces(keep)
    # and cut the wall open along one strip
    cut = tm.triangles_center[:, 1].__abs__() < 0.2
    cut &= tm.triangles_center[:, 0] > 0
    tm.update_faces(~cut)
    m = Mesh.from_trimesh(tm, closed=False)
    s = section(m, Plane([0, 0, 0], [0, 0, 1]))
    assert s.n_loops == 1 and not s.closed[0]
    assert s.faces[s.offsets[1] - 1] == -1


def test_culled_candidates_give_identical_section():
    m = Mesh.from_trimesh(trimesh.creation.icosphere(subdivisions=4))
    pl = Plane([0, 0, 0.3], [0.2, 0.1, 1])
    full = section(m, pl)
    d = pl.signed_distance(m.vertices)[m.faces]
    cand = np.flatnonzero((d.max(1) >= 0) & (d.min(1) < 0))
    part = section(m, pl, faces=cand)
    for name in ("points", "offsets", "faces", "edges", "closed"):
        assert np.array_equal(getattr(full, name), getattr(part, name)), name


def test_subset_and_reverse_keep_face_invariant():
    m = Mesh.from_trimesh(trimesh.creation.icosphere(subdivisions=3))
    s = section(m, Plane([0, 0, 0.1], [0, 0, 1]))
    r = s.reversed_loops([True])
    assert signed_areas(r)[0] == pytest.approx(-signed_areas(s)[0])
    nxt = r.next_index()
    n = m.face_normals[r.faces]
    o = m.vertices[m.faces[r.faces, 0]]
    assert np.abs(((r.points[nxt] - o) * n).sum(1)).max() < 1e-12
    assert s.subset([]).n_loops == 0
