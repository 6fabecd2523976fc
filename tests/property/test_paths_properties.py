"""Paths over random layers: star-shaped outlines with a hole, in random tilted planes.

For any such layer, every printing point lies on the layer's plane, inside its region and at least
W/2 from the outline; the first perimeter is at W/2; bead footprints cover >= 98 % of what a bead
of width W can reach (the region opened by W/2);
the thickness is the parent-plane formula; speed x thickness is constant along each path; the
deposited volume matches the layer's volume.
"""

from __future__ import annotations

import numpy as np
import shapely
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from nuslice.geometry.plane import Plane, plane_basis
from nuslice.paths import KINDS, plan_paths
from nuslice.paths.frames import layer_frames, to_plane
from nuslice.paths.outline import layer_regions
from nuslice.slicing.result import Layer, SliceResult
from nuslice.tolerances import PATH_SIMPLIFY_RTOL

TRAVEL = KINDS.index("travel")


def _layer_result(radii: list[float], hole: float, tilt: tuple[float, float], z: float) -> SliceResult:
    """One layer over the base plane z = 0: a star-shaped outline (CCW) with a round hole (CW) in a tilted plane."""
    n = np.array([tilt[0], tilt[1], 1.0])
    n /= np.linalg.norm(n)
    origin = np.array([0.0, 0.0, z])
    u, v = plane_basis(n)
    k = len(radii)
    t = np.linspace(0, 2 * np.pi, k, endpoint=False)
    outer = np.column_stack([np.array(radii) * np.cos(t), np.array(radii) * np.sin(t)])
    th = np.linspace(0, 2 * np.pi, 48, endpoint=False)[::-1]
    inner = np.column_stack([hole * np.cos(th), hole * np.sin(th)])
    pts2 = np.concatenate([outer, inner])
    pts = origin + pts2[:, :1] * u + pts2[:, 1:] * v
    base = Plane((0, 0, 0), (0, 0, 1))
    layer = Layer(
        index=0, parent=None, plane=Plane(origin, n), points=pts, offsets=np.array([0, k, k + 48]),
        closed=np.array([True, True]), hole=np.array([False, True]), region=np.array([0, 0]),
        thickness=base.signed_distance(pts),
    )
    return SliceResult(layers=(layer,), unreached=(), params={"layer_height": 2.0}, input={}, summary={}, base=base)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    radii=st.lists(st.floats(28.0, 45.0), min_size=5, max_size=14),
    hole=st.floats(4.0, 10.0),
    tilt=st.tuples(st.floats(-0.03, 0.03), st.floats(-0.03, 0.03)),  # thickness stays positive over the layer
    z=st.floats(2.0, 2.5),
    infill=st.sampled_from(["zigzag", "contour"]),
    perimeters=st.integers(1, 3),
)
@example(radii=[28.0] * 6, hole=4.0, tilt=(0.0, 0.0), z=2.0, infill="zigzag", perimeters=3)  # a gap between the hole's and the outline's third perimeters (96.5 % before the gap beads)
def test_paths_over_random_layers(radii, hole, tilt, z, infill, perimeters):
    result = _layer_result(radii, hole, tilt, z)
    W = 4.0
    tp = plan_paths(result, width=W, perimeters=perimeters, infill=infill, process={"speed_min": 0.1, "speed_max": 1e4})
    layer = result.layers[0]
    frame = layer_frames(result)[0]
    region = shapely.union_all(layer_regions(layer, frame))
    tol = PATH_SIMPLIFY_RTOL * W + 1e-9
    grown = region.buffer(tol)
    beads = []
    first_perimeters = 0
    for i in range(len(tp)):
        if tp.kind[i] == TRAVEL:
            continue
        a, b = tp.offsets[i], tp.offsets[i + 1]
        p = tp.points[a:b]
        assert np.abs(layer.plane.signed_distance(p)).max() < 1e-9
        xy = to_plane(p, frame)
        assert shapely.contains_xy(grown, xy[:, 0], xy[:, 1]).all()
        d = shapely.distance(region.boundary, shapely.points(xy))
        assert d.min() >= W / 2 - tol
        if KINDS[tp.kind[i]] == "perimeter" and abs(d.mean() - W / 2) < tol:
            first_perimeters += 1
        np.testing.assert_allclose(tp.thickness[a:b], result.base.signed_distance(p), rtol=0, atol=1e-12)
        vt = tp.speed[a:b] * tp.thickness[a:b]
        np.testing.assert_allclose(vt, vt[0], rtol=1e-12)
        beads.append(shapely.LineString(xy).buffer(W / 2))
    assert first_perimeters == 2  # round the outline and round the hole
    # what a bead of width W can reach at all: the region opened by W / 2 (a round bead cannot fill
    # the tip of a sharp corner); the beads cover nearly all of it, gaps between perimeters included
    reach = region.buffer(-W / 2).buffer(W / 2)
    cover = shapely.union_all(beads).intersection(reach).area / reach.area
    assert cover >= 0.98, cover
    assert abs(tp.summary["deposited_over_layers"] - 1) < 0.02, tp.summary["deposited_over_layers"]
