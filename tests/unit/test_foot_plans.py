"""A foot's plate layer chosen over the whole part (``nuslice.slicing.plans``, issue 8).

The flared foot (``fixtures.parts.flared_foot``): a column of radius 16 mm on a foot
that flares from radius 6 mm on the plate to 16 mm at z = 6, its surface facing down
59 deg off the vertical. It is round, so no tilt helps (one side gains what the other
loses) and every layer through the flare leaves it overhanging; only what the first
layer holds rests on the plate. The flare's area between heights ``z`` and 6 is
proportional to ``(r(z) + 16) (6 - z)``, ``r(z) = 6 + 10 z / 6``: above z = 2 (the
plate layer ``layer_height`` thick) 101 units, above z = 3 (``max_thickness`` thick)
81, so the thick plate layer needs about 0.80 times the support.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import nuslice
from fixtures import parts as P
from fixtures.variants import three_runs
from invariants import check_result
from nuslice.geometry.plane import Plane
from nuslice.metrics import part_metrics
from nuslice.slicing import plans
from nuslice.slicing.step import Candidate

A, H, B = 1.0, 2.0, 3.0


@pytest.fixture(scope="module")
def runs():
    # as it is, with the default plan alone, and flat
    return three_runs(P.flared_foot(), plans, "plate_heights", lambda params: [], layer_height=H, min_thickness=A, max_thickness=B)


def test_the_thick_plate_layer_is_chosen_and_every_layer_is_in_the_window(runs):
    chosen, default, _ = runs
    check_result(chosen, A, B, H, require_all_sliced=True)
    check_result(default, A, B, H, require_all_sliced=True)
    assert default.layers[0].step == "plate" and abs(default.layers[0].thickness_max - H) < 1e-6
    first = chosen.layers[0]
    assert first.step == "plate" and first.parent is None
    assert B - 0.005 * H <= first.thickness_min <= first.thickness_max <= B  # max_thickness, less the window's tolerance


def test_it_needs_less_support_and_nothing_is_worse(runs):
    chosen, default, flat = runs
    pc, pd, pf = part_metrics(chosen), part_metrics(default), part_metrics(flat)
    assert pc.unsliced_area_mm2 == 0 and pd.unsliced_area_mm2 == 0
    # the default plan is flat slicing here (a round part: its layers stay parallel to the plate)
    assert pd.support_area_mm2 == pytest.approx(pf.support_area_mm2, rel=1e-6)
    # about 0.80x analytically (module notes); measured 11.95 % against 16.27 %
    assert pc.support_area_mm2 <= 0.85 * pd.support_area_mm2, (pc.support_area_fraction, pd.support_area_fraction)
    assert pc.cusp_mean <= pd.cusp_mean


def test_a_part_whose_foot_has_nothing_to_save_is_sliced_once(monkeypatch):
    """No plan is tried where no foot faces down near the plate (a column on its full base)."""

    def fail(*a, **k):
        raise AssertionError("plans tried")

    monkeypatch.setattr(nuslice.slicing.engine, "best_result", fail)
    r = nuslice.slice_mesh(P.cylinder(), layer_height=H, min_thickness=A, max_thickness=B)
    check_result(r, A, B, H, require_all_sliced=True)


@pytest.mark.parametrize(
    "a, b, wins",
    [
        ((90.0, 0.5, 1, 0.0), (100.0, 0.5, 1, 0.0), True),
        ((99.0, 0.5, 1, 0.0), (100.0, 0.5, 1, 0.0), False),  # saves less than MIN_GAIN
        ((50.0, 0.51, 1, 0.0), (100.0, 0.5, 1, 0.0), False),  # a higher staircase
        ((50.0, 0.4, 2, 0.0), (100.0, 0.5, 1, 0.0), False),  # one more merge outside the window
        ((50.0, 0.4, 0, 1.0), (100.0, 0.5, 1, 0.0), False),  # something unsliced
        ((0.0, 0.4, 0, 0.0), (0.0, 0.5, 0, 0.0), False),  # nothing to save
    ],
)
def test_a_plan_wins_only_when_nothing_is_worse(a, b, wins):
    assert plans.beats(a, b) is wins


def test_the_other_plate_layers():
    p = nuslice.slicing.make_params(P.cube(), layer_height=H, min_thickness=A, max_thickness=B)
    assert plans.plate_heights(p) == pytest.approx([0.5 * (H + B - p.window.tol), B - p.window.tol])
    assert plans.plate_heights(nuslice.slicing.make_params(P.cube(), layer_height=H, min_thickness=A, max_thickness=H)) == []


def test_the_other_plans_and_their_limited_turns():
    p = nuslice.slicing.make_params(P.cube(), layer_height=H, min_thickness=A, max_thickness=B)
    h2, h3 = plans.plate_heights(p)
    assert plans.other_plans(p) == [(h2, False), (h3, False), (H, True), (h2, True), (h3, True)]
    assert plans.other_plans(nuslice.slicing.make_params(P.cube(), layer_height=H, min_thickness=A, max_thickness=H)) == []
    # in a limited plan a correctable trial turns at most atan((B - A) / span) over the top's loops (span 40 mm
    # along the turn: 2.86 deg); a plan that is not limited, or a candidate that is not corrected, keeps its direction
    top = SimpleNamespace(samples=np.array([[0.0, 0.0, 0.0], [40.0, 0.0, 0.0], [20.0, 5.0, 0.0]]), plane=Plane(np.zeros(3), np.array([0.0, 0.0, 1.0])))
    d = np.array([np.sin(0.5), 0.0, np.cos(0.5)])
    fit, fixed = Candidate("fit", d, H), Candidate("parallel", d, H, correctable=False)
    tree = SimpleNamespace(turn_limited=True, win=p.window)
    assert np.degrees(np.arccos(plans.trial_direction(tree, fit, top)[2])) == pytest.approx(np.degrees(np.arctan2(B - A, 40.0)))
    assert plans.trial_direction(tree, fixed, top) is d
    assert plans.trial_direction(SimpleNamespace(turn_limited=False, win=p.window), fit, top) is d


class _Marks:
    in_trial = False


class _Tree:
    def __init__(self, h):
        self.h, self.params, self.progress, self.drafts, self.claimed, self.marks = h, None, "caller", {}, {}, _Marks()

    def grow(self, n):
        self.drafts.update(dict.fromkeys(range(len(self.drafts), len(self.drafts) + n)))


def test_the_judge_decides_and_a_lost_plan_is_abandoned(monkeypatch):
    monkeypatch.setattr(plans, "other_plans", lambda params: [2.5, 3.0])  # (plans are opaque to best_result)
    monkeypatch.setattr(plans, "overhanging", lambda tree: 10.0 if tree.h is None else 5.0)
    verdicts = {None: (100.0, 0.5, 0, 0.0), 2.5: (80.0, 0.6, 0, 0.0), 3.0: (70.0, 0.5, 0, 0.0)}
    built = []

    def build(h, watch):
        t = _Tree(h)
        built.append(h)
        check, cb = watch(t)
        if h == 2.5:
            cb(0.5, 1)
            t.grow(plans.WATCH_EVERY)
            check(t)  # 5 mm^2 overhanging is under the budget (0.98 x 100 scaled by 10 / 100): it goes on
        return t

    first = _Tree(None)
    seen = []
    out = plans.best_result(first, build, lambda t: t, lambda t: verdicts[t.h], lambda f, c: seen.append(f))
    assert built == [2.5, 3.0] and out.h == 3.0 and out.progress is None
    assert seen == [pytest.approx((1 + 0.5) / 3), 1.0]  # plan 1 of 3 half done, then the end

    monkeypatch.setattr(plans, "overhanging", lambda tree: 1e9)  # every other plan loses while it grows

    def build_lost(h, watch):
        t = _Tree(h)
        check, _ = watch(t)
        t.grow(plans.WATCH_EVERY - 1)
        check(t)  # not yet: it looks every WATCH_EVERY layers
        t.grow(1)
        t.marks.in_trial = True
        check(t)  # nor inside a trial (steering may undo what it counts)
        t.marks.in_trial = False
        check(t)
        raise AssertionError("not abandoned")

    assert plans.best_result(first, build_lost, lambda t: t, lambda t: verdicts[t.h]) is first


def test_a_plan_is_abandoned_by_its_layers_not_by_the_clock(monkeypatch):
    """Where the other plans are abandoned does not depend on when progress is reported: the same
    part gives the same layers with a report at every step or none at all (the inverted Y gave
    42, 44 or 45 layers from run to run when the check ran from the timed progress callback)."""
    from nuslice.slicing import engine

    mesh = P.inverted_y()
    runs = []
    for every in (0.0, 1e9):
        monkeypatch.setattr(engine, "REPORT_EVERY", every)
        r = nuslice.slice_mesh(mesh.copy(), layer_height=2, min_thickness=1, max_thickness=3, progress=lambda f, c: None)
        runs.append([(l.front, l.step, l.plane.origin.tobytes(), l.plane.normal.tobytes(), l.points.tobytes()) for l in r.layers])
    assert runs[0] == runs[1]


def test_the_progress_runs_once_over_all_plans(monkeypatch):
    """The bar does not reach 1.0 before the last plan: the default plan reports a third of its way
    once its foot shows plans will follow, each other plan the next third, then 1.0."""
    from nuslice.slicing import engine

    monkeypatch.setattr(engine, "REPORT_EVERY", 0.0)  # every report, not one in REPORT_EVERY seconds
    seen = []
    r = nuslice.slice_mesh(P.flared_foot(), layer_height=H, min_thickness=A, max_thickness=B, progress=lambda f, c: seen.append(f))
    assert r.layers[0].step == "plate" and len(seen) > 10
    assert seen[-1] == 1.0 and all(0.0 <= f <= 1.0 for f in seen)
    assert seen.count(1.0) == 1  # the end, once
    early = next(i for i, f in enumerate(seen) if f > 0.0)
    assert all(b >= a - 1e-12 for a, b in zip(seen[early:-1], seen[early + 1 :], strict=True)), "the fraction went back"
    assert any(1 / 3 + 1e-6 < f < 1.0 for f in seen)  # another plan reported its share
