"""Property tests of the whole slicer: random primitives, base normals and windows."""

import numpy as np
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nuslice
from invariants import check_result, check_uniform

PRIMS = {
    "box": lambda: trimesh.creation.box(extents=(20.0, 14.0, 12.0)),
    "sphere": lambda: trimesh.creation.icosphere(subdivisions=3, radius=10.0),
    "cylinder": lambda: trimesh.creation.cylinder(radius=8.0, height=16.0, sections=32),
    "tube": lambda: trimesh.creation.annulus(r_min=5.0, r_max=9.0, height=14.0, sections=32),
    "cone": lambda: trimesh.creation.cone(radius=9.0, height=14.0, sections=32),
}

normals = st.tuples(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6), st.just(1.0))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    name=st.sampled_from(sorted(PRIMS)),
    normal=normals,
    H=st.sampled_from([1.5, 2.0]),
    lo=st.floats(0.5, 1.0),
    hi=st.floats(1.0, 2.0),
)
def test_random_parts_keep_every_invariant(name, normal, H, lo, hi):
    A, B = lo * H, hi * H
    r = nuslice.slice_mesh(PRIMS[name](), layer_height=H, min_thickness=A, max_thickness=B, base_normal=normal)
    check_result(r, A, B, H)
    assert r.unreached == ()  # convex-ish primitives: everything is reachable from the base


@settings(max_examples=10, deadline=None)
@given(name=st.sampled_from(sorted(PRIMS)), normal=normals)
def test_zero_width_window_is_uniform(name, normal):
    r = nuslice.slice_mesh(PRIMS[name](), layer_height=2.0, min_thickness=2.0, max_thickness=2.0, base_normal=normal)
    check_uniform(r, 2.0)
    n = np.asarray(normal) / np.linalg.norm(normal)
    assert all(np.allclose(l.plane.normal, n, atol=1e-12) for l in r.layers)
