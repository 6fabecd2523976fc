"""A root front's first layer chosen by looking ahead (``nuslice.slicing.lookahead``, issue 8).

A leg leaning 60 deg from the vertical, cut by the plate: its underside overhangs
60 deg in flat slicing, and the front that follows it has to turn 60 deg from a
plate-parallel start at most ``atan(2 / w)`` a layer. The tilted first layer (a
wedge towards the leg's axis, corrected into the window) starts that turn on the
plate, where the contact is narrowest, and is taken because its first layers leave
less to support than the plate-parallel one.
"""

from __future__ import annotations

import dataclasses
import math

import manifold3d
import numpy as np
import pytest
import trimesh

import nuslice
import nuslice.slicing.engine as engine
from fixtures import parts as P
from fixtures.variants import three_runs
from invariants import check_result
from nuslice.geometry.mesh import Mesh
from nuslice.geometry.plane import Plane
from nuslice.geometry.section import section
from nuslice.metrics import part_metrics
from nuslice.slicing import make_params
from nuslice.slicing import lookahead
from nuslice.slicing.step import Candidate

A, H, B = 1.0, 2.0, 3.0


def leaning_leg(r: float = 8.0, lean: float = 60.0, length: float = 60.0) -> trimesh.Trimesh:
    """A cylinder of radius ``r`` leaning ``lean`` deg from the vertical, cut by the plate z = 0."""
    a = math.radians(lean)
    c0 = np.array([0.0, 0.0, -r])
    c1 = c0 + length * np.array([math.sin(a), 0.0, math.cos(a)])
    m = P._to_manifold(P._cyl_between(tuple(c0), tuple(c1), r, sections=48))
    m = m - manifold3d.Manifold.cube((400.0, 400.0, 100.0)).translate((-200.0, -200.0, -100.0))
    tm = P._snap_bottom(P._from_manifold(m))
    v, f = trimesh.remesh.subdivide_to_size(tm.vertices, tm.faces, max_edge=4.0)
    return P.finish(v, f)


@pytest.fixture(scope="module")
def runs():
    # as it is, with the plate-parallel start alone, and flat
    return three_runs(leaning_leg(), engine, "first_layer", lambda tree, front, stepper, candidates: candidates,
                      layer_height=H, min_thickness=A, max_thickness=B)


def test_the_tilted_first_layer_is_chosen_and_in_the_window(runs):
    on, off, _ = runs
    check_result(on, A, B, H, require_all_sliced=True)
    first, before = on.layers[0], off.layers[0]
    assert before.step == "plate" and first.step == "ahead"
    tilt = math.degrees(math.acos(float(first.plane.normal @ on.base.normal)))
    assert 2.0 < tilt < 20.0  # towards the leg (a turn the window allows over the contact), not along it
    # as far as one layer turns over its loops (at most atan((B - A) / span), span along the tilt):
    # proposed within that turn through the foot's own section, not beyond it and corrected back
    side = first.plane.normal - float(first.plane.normal @ on.base.normal) * on.base.normal
    span = float(np.ptp(first.points @ (side / np.linalg.norm(side))))
    assert 0.85 * math.degrees(math.atan2(B - A, span)) <= tilt <= 1.05 * math.degrees(math.atan2(B - A, span)), (tilt, span)
    assert float(first.plane.normal[0]) > 0  # the leg leans towards +x
    assert A - 0.005 * H <= first.thickness_min <= first.thickness_max <= B + 0.005 * H


def test_looking_ahead_leaves_less_support_and_staircase(runs):
    on, off, flat = runs
    pon, poff, pflat = part_metrics(on), part_metrics(off), part_metrics(flat)
    assert pon.unsliced_area_mm2 == 0 and poff.unsliced_area_mm2 == 0
    # measured: support 1.28 -> 0.71 % (flat 10.13 %), cusp 0.456 -> 0.392 mm (flat 0.919)
    assert pon.support_area_mm2 <= 0.7 * poff.support_area_mm2, (pon.support_area_fraction, poff.support_area_fraction)
    assert pon.support_area_mm2 <= 0.1 * pflat.support_area_mm2
    assert pon.cusp_mean <= poff.cusp_mean and pon.cusp_mean <= 0.5 * pflat.cusp_mean


def test_the_trials_leave_nothing_behind(runs):
    # the plans are grown and undone: the stack equals one sliced with the winning plan taken without trials
    on, _, _ = runs
    tm = leaning_leg()

    def no_trials(tree, front, stepper, candidates):
        if candidates and candidates[0].name == "plate" and front.top.index is None:
            return [lookahead._ahead(tree, front, lookahead._axis(tree, front)), *candidates]
        return candidates

    saved = engine.first_layer
    engine.first_layer = no_trials
    try:
        again = nuslice.slice_mesh(tm, layer_height=H, min_thickness=A, max_thickness=B)
    finally:
        engine.first_layer = saved
    assert again.layers[0].step == "ahead"
    assert len(again.layers) == len(on.layers)
    for a, b in zip(again.layers, on.layers, strict=True):
        assert a.parents == b.parents and a.step == b.step and a.front == b.front
        assert np.array_equal(a.points, b.points) and np.array_equal(a.plane.normal, b.plane.normal)


def test_the_tilted_plane_is_laid_on_its_own_foot():
    # a plate top's origin need not lie at its foot (distorted_a: both feet's tops had the base
    # plane's origin, at one of them, and the other leg's plane, tilted 44 deg from there, cut the
    # part 90 mm up): the candidate passes layer_height above the centroid of the foot's own section,
    # within one layer's turn over it, wherever the top's origin is; its loops hold the window as proposed
    mesh = Mesh.from_trimesh(leaning_leg())
    tree = engine.Tree(mesh, make_params(mesh, layer_height=H, min_thickness=A, max_thickness=B), None, branch=True)
    front = tree.fronts[0]
    n = front.top.plane.normal
    front.tops[-1] = far = dataclasses.replace(front.top, plane=Plane(front.top.plane.origin + np.array([150.0, 40.0, 0.0]), n))
    cand = lookahead._ahead(tree, front, lookahead._axis(tree, front))
    contact = section(mesh, Plane(far.plane.origin + H * n, n), faces=np.unique(far.seeds)).points
    plane = Plane(far.plane.origin + cand.height * cand.direction, cand.direction)
    assert abs(float(plane.signed_distance(contact.mean(axis=0)[None])[0])) < 1e-9
    side = cand.direction - float(cand.direction @ n) * n
    span = float(np.ptp(contact @ (side / np.linalg.norm(side))))
    assert math.degrees(math.acos(float(cand.direction @ n))) == pytest.approx(math.degrees(math.atan2(B - A, span)))
    cut = tree.cut(plane, far, front)
    z = far.plane.signed_distance(cut.sec.points)
    assert tree.win.holds(float(z.min()), float(z.max())), (z.min(), z.max())


@pytest.mark.parametrize(
    "plate, tilted, wins",
    [
        ([0.0, 1.0, 2.0, 10.0], [0.0, 0.5], True),  # the tilted plan stopped early: compared over 2 layers
        ([0.0, 1.0, 2.0, 10.0], [0.0, 0.9], False),  # over 2 layers it saves too little
        ([0.0, 1.0], [0.0, 0.5, 0.6, 0.7], True),  # the plate plan stopped early: compared over 2 layers
        ([0.0, 0.0, 5.0], [0.0, 0.1], False),  # over the 2 layers the tilted plan grew, the plate plan needs nothing
        ([0.0, 2.0, 4.0], [0.0, 1.0, 3.5], False),  # lost over all layers (its score reached the stop)
    ],
)
def test_the_two_plans_are_compared_over_as_many_layers(monkeypatch, plate, tilted, wins):
    """Either plan may stop growing early (a split, a merge, a failed step): the scores are compared
    after as many layers as both grew, not as sums over different numbers of layers."""
    plans = iter([plate, tilted])
    monkeypatch.setattr(lookahead, "_axis", lambda tree, front: np.array([0.0, 0.6, 0.8]))
    monkeypatch.setattr(lookahead, "_try", lambda *a, **k: next(plans))
    monkeypatch.setattr(lookahead, "_ahead", lambda tree, front, axis: Candidate("ahead", axis, 2.0))

    class _Tree:
        _first_forced = None
        base = type("B", (), {"normal": np.array([0.0, 0.0, 1.0])})()
        params = type("P", (), {"layer_height": 2.0})()

    class _Front:
        top = type("T", (), {"index": None})()

    plate_cand = Candidate("plate", np.array([0.0, 0.0, 1.0]), 2.0, correctable=False)
    out = lookahead.first_layer(_Tree(), _Front(), None, [plate_cand])
    assert (out[0].name == "ahead") is wins
    assert out[-1] is plate_cand  # the plate plan stays as the fallback
