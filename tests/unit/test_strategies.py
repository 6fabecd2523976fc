"""The baseline strategies: uniform, adaptive (Dolenc and Makela), crown (Zhang and Liou)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

import nuslice
from nuslice.geometry.plane import plane_basis
from nuslice.metrics import part_metrics, strategy_names
from nuslice.strategies import get_strategy

strategy_names()  # registers the strategies kept in their own modules

from nuslice.strategies.adaptive import adaptive_height  # noqa: E402
from nuslice.strategies.crown import minimal_cap  # noqa: E402


def _circle(axis, z, k=36, phase=0.0):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    u, v = plane_basis(a)
    t = np.linspace(0, 2 * np.pi, k, endpoint=False) + phase
    r = math.sqrt(1 - z * z)
    return r * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v) + z * a


@pytest.mark.parametrize("z", [0.0, 0.3, 0.7])
def test_crown_of_a_circle_is_its_axis(z):
    axis = np.array([1.0, -2.0, 3.0]) / math.sqrt(14)
    a, radius = minimal_cap(_circle(axis, z), hint=axis)
    assert float(a @ axis) == pytest.approx(1.0, abs=1e-6)
    assert radius == pytest.approx(math.degrees(math.acos(z)), abs=1e-4)


def test_crown_of_a_great_circle_takes_the_hinted_side():
    a, radius = minimal_cap(_circle([0, 0, 1], 0.0), hint=[0.1, 0, -1])
    np.testing.assert_allclose(a, [0, 0, -1], atol=1e-6)
    assert radius == pytest.approx(90.0, abs=1e-4)


def test_crown_of_two_clusters_is_the_bisector():
    n1 = np.array([1.0, 0, 0])
    n2 = np.array([0, 0.6, 0.8])
    # cluster 1: n1 and a ring of 0.05 rad about it, symmetric about the plane of n1 and n2;
    # cluster 2: its mirror image across the bisecting plane, so the cap axis must be the bisector
    u = n2 - n1 * (n1 @ n2)
    u /= np.linalg.norm(u)
    v = np.cross(n1, u)
    t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    c1 = np.vstack([n1, math.cos(0.05) * n1 + math.sin(0.05) * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)])
    m = (n1 - n2) / np.linalg.norm(n1 - n2)
    c2 = c1 - 2 * np.outer(c1 @ m, m)
    a, radius = minimal_cap(np.vstack([c1, c2]))
    b = (n1 + n2) / np.linalg.norm(n1 + n2)
    assert float(a @ b) == pytest.approx(1.0, abs=1e-8)
    assert radius == pytest.approx(math.degrees(0.5 * math.acos(n1 @ n2) + 0.05), abs=1e-4)
    with pytest.raises(ValueError):
        minimal_cap(np.zeros((3, 3)))


def test_adaptive_height_rule():
    # one facet at 45 degrees in reach: h = cusp / cos45, clamped
    zmin, zmax, nz = np.array([0.0]), np.array([10.0]), np.array([math.sqrt(0.5)])
    assert adaptive_height(zmin, zmax, nz, 0.0, cusp=1.0, hmin=1, hmax=3) == pytest.approx(math.sqrt(2))
    assert adaptive_height(zmin, zmax, nz, 0.0, cusp=0.1, hmin=1, hmax=3) == 1.0
    assert adaptive_height(zmin, zmax, nz, 0.0, cusp=5.0, hmin=1, hmax=3) == 3.0
    # walls do not limit; a flat face in reach ends the layer on it; one out of reach does not
    walls = adaptive_height(zmin, zmax, np.array([0.0]), 0.0, cusp=1.0, hmin=1, hmax=3)
    assert walls == 3.0
    flat = adaptive_height(np.array([0.0, 2.5]), np.array([10.0, 2.5]), np.array([0.0, 1.0]), 0.0, cusp=1.0, hmin=1, hmax=3)
    assert flat == pytest.approx(2.5)
    assert adaptive_height(np.array([0.5]), np.array([0.5]), np.array([1.0]), 0.0, cusp=1.0, hmin=1, hmax=3) == 3.0


def test_adaptive_sphere_is_thin_at_the_poles_and_thick_at_the_equator():
    s = trimesh.creation.icosphere(subdivisions=3, radius=20)
    r = nuslice.slice_mesh(s, layer_height=2, min_thickness=0.5, max_thickness=4, strategy="adaptive")
    assert r.params["strategy"] == "adaptive" and r.params["cusp"] == 1.0
    z = np.array([l.plane.origin[2] for l in r.layers])
    th = np.array([l.thickness_min for l in r.layers])
    assert np.allclose(r.normals, [0, 0, 1])
    assert th[np.abs(z) < 3].min() > 2.5 * th[np.abs(z) > 15].max()
    assert part_metrics(r).cusp_p95 <= 1.0 + 1e-6
    for l in r.layers[:-1]:  # every layer but the closing one keeps every facet it crosses under the bound
        assert l.kind == "layer"


def test_uniform_strategy_is_parallel_and_layer_height_apart():
    box = trimesh.creation.box(extents=(20, 20, 11))
    r = nuslice.slice_mesh(box, layer_height=2, min_thickness=1, max_thickness=3, strategy="uniform")
    assert np.allclose(r.normals, [0, 0, 1])
    heights = np.array([l.plane.origin[2] for l in r.layers]) + 5.5
    np.testing.assert_allclose(heights[:-1], 2 * np.arange(1, len(heights)), atol=1e-9)
    assert heights[-1] == pytest.approx(11.0)
    assert r.summary["strategy"] == "uniform"
    ref = nuslice.slice_mesh(box, layer_height=2, min_thickness=2, max_thickness=2)
    np.testing.assert_allclose(ref.normals, r.normals)
    np.testing.assert_allclose([l.plane.origin for l in ref.layers], [l.plane.origin for l in r.layers])


def test_crown_averages_towards_the_previous_direction_until_the_limits_hold():
    # a cylinder's wall normals are a great circle: its crown axis is the cylinder's, tilted 30 degrees from z
    tilt = math.radians(30)
    rot = trimesh.transformations.rotation_matrix(tilt, [0, 1, 0])
    rod = trimesh.creation.cylinder(radius=8, height=60, sections=32)
    rod.apply_transform(rot)
    rod.apply_translation(-rod.bounds[0])
    r = nuslice.slice_mesh(rod, layer_height=2, min_thickness=1.8, max_thickness=2.2, strategy="crown")
    its = r.iterations
    assert its.max() >= 1  # the jump to the tilted axis violates the narrow window: averaging steps
    tilt_deg = np.degrees(np.arccos(np.clip(r.normals[:, 2], -1, 1)))
    assert tilt_deg.max() <= 30.0 + 1e-6
    # the direction creeps towards the axis (never past it)
    assert tilt_deg[len(tilt_deg) // 2] > 5.0
    body = [l for l in r.layers if l.kind == "layer"]
    assert max(l.thickness_max for l in body) <= 2.2 + 2e-3
    assert min(l.thickness_min for l in body) >= 1.8 - 2e-3


def test_unknown_options_and_strategies_are_rejected():
    with pytest.raises(ValueError, match="unknown strategy"):
        get_strategy("nope")
    m = nuslice.api.as_mesh(trimesh.creation.box(extents=(10, 10, 10)))[0]
    p = nuslice.slicing.make_params(m, layer_height=2, min_thickness=1, max_thickness=3)
    with pytest.raises(ValueError, match="cusp"):
        get_strategy("adaptive")(m, p, input_info={}, cusp=-1)
    with pytest.raises(ValueError, match="no options"):
        get_strategy("crown")(m, p, input_info={}, foo=1)
