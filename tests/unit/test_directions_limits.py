"""Gauss-map fit (pitfall 6) and the thickness-window correction (pitfalls 2, 7)."""

import numpy as np
import pytest

from nuslice.directions import fit_direction
from nuslice.geometry.plane import Plane, rotate
from nuslice.limits import Window, correct, within_turn


def ring(axis, half_angle_deg=90.0, n=64):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    u = np.cross(axis, [1, 0, 0] if abs(axis[0]) < 0.9 else [0, 1, 0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    a = np.radians(half_angle_deg)
    return np.cos(a) * axis + np.sin(a) * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)


@pytest.mark.parametrize("axis", [(0, 0, 1), (1, 1, 1), (0.3, -0.8, 0.5)])
def test_great_circle_gives_its_axis(axis):
    fit = fit_direction(ring(axis), np.array([0, 0, 1.0]))
    a = np.asarray(axis) / np.linalg.norm(axis)
    assert fit.condition == "ok"
    assert abs(fit.direction @ a) == pytest.approx(1.0, abs=1e-12)
    assert fit.direction @ [0, 0, 1] >= 0


def test_small_circle_needs_centring():
    # a tapered part: normals on a small circle 60 degrees from the axis
    axis = np.array([0.2, 0.1, 1.0]) / np.linalg.norm([0.2, 0.1, 1.0])
    fit = fit_direction(ring(axis, 60.0), np.array([0, 0, 1.0]))
    assert fit.direction @ axis == pytest.approx(1.0, abs=1e-12)


def test_antipodal_clusters_keep_previous_component():
    # a prism seen from two opposite faces: normals +x and -x only
    n = np.array([[1, 0, 0]] * 10 + [[-1, 0, 0]] * 10, float)
    prev = np.array([0.1, 0.2, 1.0]) / np.linalg.norm([0.1, 0.2, 1.0])
    fit = fit_direction(n, prev)
    assert fit.condition == "line"
    expect = np.array([0, prev[1], prev[2]]) / np.linalg.norm(prev[1:])
    assert np.allclose(fit.direction, expect)


def test_identical_normals_keep_previous():
    fit = fit_direction(np.tile([1.0, 0, 0], (20, 1)), np.array([0, 0, 1.0]))
    assert fit.condition == "point" and np.allclose(fit.direction, [0, 0, 1])
    assert fit_direction(np.zeros((0, 3)), np.array([0, 0, 1.0])).condition == "empty"


def test_translate_when_spread_fits():
    prev = Plane([0, 0, 0], [0, 0, 1])
    w = Window(1.0, 3.0, 1e-3)
    pts = np.array([[0, 0, 3.5], [1, 0, 4.0]])  # spread 0.5, too high
    new, action = correct(Plane([0, 0, 4], [0, 0, 1]), pts, prev, w)
    assert action == "translate"
    assert new.origin[2] == pytest.approx(3.0)


def test_rotate_turns_back_towards_previous_and_not_past_it():
    prev = Plane([0, 0, 0], [0, 0, 1])
    w = Window(1.0, 3.0, 1e-3)
    d = rotate(np.array([0, 0, 1.0]), np.array([0, 1.0, 0]), np.radians(20))
    trial = Plane([0, 0, 2], d)
    # points of a 40 mm wide section on the tilted plane
    x = np.linspace(-20, 20, 11)
    z = 2 - np.tan(np.radians(20)) * x
    pts = np.column_stack([x, np.zeros_like(x), z])
    new, action = correct(trial, pts, prev, w)
    assert action == "rotate"
    tilt_before = np.degrees(np.arccos(d @ prev.normal))
    tilt_after = np.degrees(np.arccos(np.clip(new.normal @ prev.normal, -1, 1)))
    assert tilt_after < tilt_before
    # an excess wider than the section itself clamps at the previous normal (no overshoot)
    pts2 = np.column_stack([x / 100, np.zeros_like(x), 2 - np.tan(np.radians(20)) * x * 100])
    new2, _ = correct(trial, pts2, prev, w)
    assert np.allclose(new2.normal, prev.normal)


def test_vanishing_axis_translates():
    prev = Plane([0, 0, 0], [0, 0, 1])
    w = Window(2.0, 2.0, 1e-3)
    pts = np.array([[0, 0, 2.5], [5, 0, 2.5]])
    new, action = correct(Plane([0, 0, 2.5], [0, 0, 1]), pts, prev, w)
    assert action == "translate" and new.origin[2] == pytest.approx(2.0)


@pytest.mark.parametrize("tilt, span", [(40.0, 20.0), (80.0, 5.0), (3.0, 20.0), (170.0, 20.0)])
def test_within_turn_is_the_most_one_layer_turns_over_the_loops(tilt, span):
    # loops `span` wide along x; a plane tilted by a over them spans span * tan(a) of thickness,
    # so the window [1, 3] allows atan(2 / span); a direction within it is kept as it is
    n = np.array([0.0, 0.0, 1.0])
    a = np.radians(tilt)
    axis = np.array([np.sin(a), 0.0, np.cos(a)])
    pts = np.array([[0.0, 0.0, 0.0], [span, 0.0, 0.0], [0.5 * span, 3.0, 0.0]])
    d = within_turn(axis, pts, n, Window(1.0, 3.0, 1e-6))
    most = np.degrees(np.arctan2(2.0, span))
    got = np.degrees(np.arccos(d @ n))
    assert np.linalg.norm(d) == pytest.approx(1.0) and abs(d[1]) < 1e-12 and d[0] > 0  # turned in the same plane, same side
    assert got == pytest.approx(min(tilt, most), abs=1e-9)
    # the plane through the loops' centre at that tilt keeps their thickness spread inside the window
    z = (pts - pts.mean(axis=0)) @ np.array([-d[0], 0.0, 0.0]) / d[2] + 2.0
    assert np.ptp(z) <= 2.0 + 1e-9
