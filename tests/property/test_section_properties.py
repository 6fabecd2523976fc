"""Property tests of the section kernel on random planes through random primitives."""

import numpy as np
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nuslice.geometry import Mesh, Plane, section
from nuslice.geometry.regions import orient_regions, signed_areas

PRIMS = {
    "box": lambda: trimesh.creation.box(extents=(3.0, 2.0, 1.5)),
    "sphere": lambda: trimesh.creation.icosphere(subdivisions=3, radius=1.7),
    "cylinder": lambda: trimesh.creation.cylinder(radius=1.2, height=3.0, sections=24),
    "annulus": lambda: trimesh.creation.annulus(r_min=0.6, r_max=1.4, height=2.0, sections=24),
    "two_boxes": lambda: trimesh.util.concatenate(
        [trimesh.creation.box(extents=(1, 1, 1)), trimesh.creation.box(extents=(1, 1, 1)).apply_translation([2.5, 0, 0])]
    ),
}
MESHES = {}


def mesh(name, seed):
    key = (name, seed)
    if key not in MESHES:
        tm = PRIMS[name]()
        rng = np.random.default_rng(seed)
        q = trimesh.transformations.random_rotation_matrix(rng.random(3))
        tm.apply_transform(q)
        MESHES[key] = (tm, Mesh.from_trimesh(tm))
    return MESHES[key]


unit3 = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    name=st.sampled_from(sorted(PRIMS)),
    seed=st.integers(0, 3),
    normal=unit3,
    offset=st.floats(-1.0, 1.0),
    snap=st.booleans(),
)
def test_random_plane_sections(name, seed, normal, offset, snap):
    tm, m = mesh(name, seed)
    n = np.asarray(normal) / np.linalg.norm(normal)
    o = tm.centroid + offset * n
    if snap:
        # put the plane exactly through a vertex: the tie rule must hold
        o = m.vertices[int(np.argmin(np.abs((m.vertices - o) @ n)))]
    pl = Plane(o, n)
    s = section(m, pl)
    tol = 1e-9 * m.scale
    # every loop of a closed mesh is closed, points on the plane
    assert s.closed.all()
    assert np.all(np.diff(s.offsets) >= 3)
    if s.n_loops:
        assert np.abs(pl.signed_distance(s.points)).max() <= tol
        # both ends of every segment lie on the segment's face
        nxt = s.next_index()
        fn = m.face_normals[s.faces]
        fo = m.vertices[m.faces[s.faces, 0]]
        assert np.abs(((s.points - fo) * fn).sum(1)).max() <= tol
        assert np.abs(((s.points[nxt] - fo) * fn).sum(1)).max() <= tol
        # no repeated consecutive points
        assert np.linalg.norm(s.points - s.points[nxt], axis=1).min() > 0
    # orientation: outer loops counter-clockwise, holes clockwise, without any fix needed
    so, hole, region = orient_regions(s)
    a = signed_areas(so)
    assert np.all(a[~hole] > -tol) and np.all(a[hole] < tol)
    assert np.allclose(np.sort(signed_areas(s)), np.sort(a))
    # the enclosed area equals trimesh's own section area
    ref = tm.section(plane_origin=o, plane_normal=n)
    ref_area = 0.0
    if ref is not None:
        try:
            ref_area = float(ref.to_2D()[0].area)
        except Exception:  # pragma: no cover - trimesh could not polygonise a touching section
            return
    assert abs(a.sum() - ref_area) <= 1e-6 * m.scale**2 + 1e-9


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 3), normal=unit3, offset=st.floats(-0.8, 0.8))
def test_culled_equals_full(seed, normal, offset):
    tm, m = mesh("sphere", seed)
    n = np.asarray(normal) / np.linalg.norm(normal)
    pl = Plane(tm.centroid + offset * n, n)
    d = pl.signed_distance(m.vertices)[m.faces]
    cand = np.flatnonzero((d.max(1) >= -1e-3) & (d.min(1) <= 1e-3))
    a, b = section(m, pl), section(m, pl, faces=cand)
    for f in ("points", "offsets", "faces", "edges", "closed"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
