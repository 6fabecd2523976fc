"""Merge steering skips the trials whose outcome is known, and gives the layers it gave with every trial made.

Merge planning limits a walk by an earlier whole walk of the same top at a higher parallel plane, and gives
the layers it gave without.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

import nuslice
from fixtures import parts as P
from nuslice.io.layers_file import dumps
from nuslice.slicing import merge as M
from nuslice.slicing import merge_plan as MP
from nuslice.slicing import steer as S

A, H, B = 1.0, 2.0, 3.0
SHARED = Path(os.environ["NUSLICE_DATA"]) if os.environ.get("NUSLICE_DATA") else Path(__file__).resolve().parents[2].parent / "shared" / "data"
_TIME = re.compile(r'"time_s": *[-0-9.eE+]+')


def _run(tm, monkeypatch, *, skip: bool) -> tuple[str, dict]:
    """The layers file of ``tm`` (time blanked) and the steering calls. ``skip=False``: every trial is made."""
    calls = {"regrow": 0, "plan": 0, "steer": 0}
    regrow, plan, steer = S._regrow, S.plan_merge, M.steer

    def counted_regrow(*a, **k):
        calls["regrow"] += 1
        ended = regrow(*a, **k)
        return ended if skip else (False, *ended[1:])  # not ended: a larger budget might go further, so no trial is a repeat

    def counted_plan(*a, **k):
        calls["plan"] += 1
        return plan(*a, **k)

    def counted_steer(*a, **k):
        calls["steer"] += 1
        return steer(*a, **k)

    with monkeypatch.context() as m:
        m.setattr(S, "_regrow", counted_regrow)
        m.setattr(S, "plan_merge", counted_plan)  # the steering trials' plans
        m.setattr(M, "steer", counted_steer)
        if not skip:
            m.setattr(S, "_unchanged", lambda *a, **k: False)
        r = nuslice.slice_mesh(tm, layer_height=H, min_thickness=A, max_thickness=B)
    return _TIME.sub('"time_s": 0', dumps(r)), calls


@pytest.mark.parametrize("part", ["u_tube", "arch", "inverted_y"])
def test_skipping_known_trials_keeps_the_layers(part, monkeypatch):
    tm = getattr(P, part)()
    fast, c_fast = _run(tm, monkeypatch, skip=True)
    full, c_full = _run(tm, monkeypatch, skip=False)
    assert fast == full  # the same layers file, byte for byte
    assert c_fast["steer"] == c_full["steer"]
    assert c_fast["regrow"] <= c_full["regrow"] and c_fast["plan"] <= c_full["plan"]


def test_skipped_trials_on_a_real_part_keep_the_layers(monkeypatch):
    # AnkleBaseV1: three merges steered, some trials repeat (fronts shorter than the steer-back depth)
    path = SHARED / "AnkleBaseV1_original.obj"
    if not path.exists():
        pytest.skip(f"shared mesh not found: {path}")
    from nuslice.io.parts import load_part

    tm = load_part(str(path))[0]
    fast, c_fast = _run(tm, monkeypatch, skip=True)
    full, c_full = _run(tm, monkeypatch, skip=False)
    assert fast == full
    assert c_fast["steer"] == c_full["steer"] > 0
    assert c_fast["regrow"] < c_full["regrow"] and c_fast["plan"] < c_full["plan"]


def _layers_with_certificates(tm, monkeypatch, *, use: bool) -> tuple[str, int]:
    """The layers file of ``tm`` (time blanked) and how many walks a certificate cut short or saved."""
    used = [0]
    cert = MP._certificate

    def counted(*a, **k):
        c = cert(*a, **k)
        used[0] += c is not None
        return c if use else None

    with monkeypatch.context() as m:
        m.setattr(MP, "_certificate", counted)
        r = nuslice.slice_mesh(tm, layer_height=H, min_thickness=A, max_thickness=B)
    return _TIME.sub('"time_s": 0', dumps(r)), used[0]


@pytest.mark.parametrize("part", ["arch", "inverted_y", "collector"])
def test_walk_certificates_keep_the_layers(part, monkeypatch):
    # a merge plan's walks limited by an earlier whole walk at a higher parallel plane give the same plan
    tm = nuslice.examples.collector() if part == "collector" else getattr(P, part)()
    fast, n_used = _layers_with_certificates(tm, monkeypatch, use=True)
    full, _ = _layers_with_certificates(tm, monkeypatch, use=False)
    assert fast == full  # the same layers file, byte for byte
    if part == "collector":
        assert n_used > 0  # the certificates were used (branches_16: benchmarks/same_layers_branched.py)


def _front(normal, radius: float, layers: int, centre=(0.0, 0.0, 0.0)):
    """A stand-in front: ``layers`` layers (as a merged front: one top each), its top a circle of ``radius`` on a plane of ``normal``."""
    from types import SimpleNamespace

    import numpy as np

    from nuslice.geometry.plane import Plane

    n = np.asarray(normal, float) / np.linalg.norm(normal)
    u = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    a = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    pts = np.asarray(centre) + radius * (np.cos(a)[:, None] * u + np.sin(a)[:, None] * v)
    top = SimpleNamespace(plane=Plane(np.asarray(centre, float), n), sec=SimpleNamespace(points=pts))
    return SimpleNamespace(id=id(top), top=top, drafts=list(range(layers)), tops=[top] * layers)  # a merged front: no top under its first


def _tree(lo=A, hi=B):
    from types import SimpleNamespace

    return SimpleNamespace(params=SimpleNamespace(min_thickness=lo, max_thickness=hi))


def test_turn_layers_is_the_tilt_the_window_allows():
    import numpy as np

    # a layer tilted by a over a loop of radius R varies by 2 R tan(a): within a 2 mm window, atan(2 / 2R) a layer
    f = _front([0, 0, 1], 10.0, 20)
    th = np.radians(30.0)
    d = np.array([np.sin(th), 0, np.cos(th)])
    assert S.turn_layers(_tree(), f, d) == pytest.approx(th / np.arctan(2.0 / 20.0), rel=1e-2)
    assert S.turn_layers(_tree(), f, np.array([0, 0, 1.0])) == pytest.approx(0.0, abs=1e-6)
    assert S.turn_layers(_tree(2.0, 2.0), f, d) == 0.0  # a zero-width window: no estimate


def test_back_order_tries_the_needed_depth_first():
    import numpy as np

    # the collector's inlets: 30 degrees to turn over loops of radius 18 mm, at most about 10 layers: 6 first
    th = np.radians(30.0)
    d = np.array([np.sin(th), 0, np.cos(th)])
    assert S.back_order(_tree(), [_front([0, 0, 1], 18.4, 20), _front(d, 26.0, 20)], d) == (6, 12, 3)
    assert S.back_order(_tree(), [_front([0, 0, 1], 2.5, 20)], d) == (3, 6, 12)  # a thin branch turns fast
    assert S.back_order(_tree(), [_front([0, 0, 1], 8.0, 20)], d) == (3, 6, 12)  # at most about 4 layers
    assert S.back_order(_tree(), [_front([0, 0, 1], 12.0, 20)], d) == (6, 12, 3)  # at most about 6 layers
    assert S.back_order(_tree(), [_front([0, 0, 1], 80.0, 20)], d) == (12, 3, 6)  # more than any depth: the deepest
    # a front with no layer to go back (a merged front's first layer) cannot turn: not counted
    assert S.back_order(_tree(), [_front([0, 0, 1], 80.0, 1), _front([0, 0, 1], 2.5, 20)], d) == (3, 6, 12)
    # one direction per front (two fronts steered at each other)
    a, b = _front([1, 0, 1], 18.0, 20), _front([-1, 0, 1], 18.0, 20)
    assert S.back_order(_tree(), [a, b], {a.id: np.array([1.0, 0, 0]), b.id: np.array([-1.0, 0, 0])}) == (12, 3, 6)
    assert sorted(S.back_order(_tree(), [a, b], d)) == sorted(S.STEER_BACK)


def test_the_needed_depth_first_saves_trials_and_keeps_merges_in_the_window(monkeypatch):
    from invariants import check_result

    tm = nuslice.examples.collector()

    def steered(order):
        calls = [0]
        regrow = S._regrow

        def counted(*a, **k):
            calls[0] += 1
            return regrow(*a, **k)

        with monkeypatch.context() as m:
            m.setattr(S, "_regrow", counted)
            if order is not None:
                m.setattr(S, "back_order", order)
            r = nuslice.slice_mesh(tm, layer_height=H, min_thickness=A, max_thickness=B)
        return r, calls[0]

    r_new, n_new = steered(None)
    r_old, n_old = steered(lambda *a: S.STEER_BACK)  # the depths in their plain order
    for r in (r_new, r_old):
        check_result(r, A, B, H)  # the merge layer's thickness from the parent under each point, in the window
        merges = [layer for layer in r.layers if len(layer.parents) > 1]
        assert merges and all(layer.step == "merge" for layer in merges)
    assert 1 <= n_new < n_old  # the collector's inlets need about ten layers to turn: 12 back first


def test_a_repeated_trial_is_known_by_its_budget_and_limits():
    arrived = {4: 10, 6: 10, 7: 1}  # front 7 could not go back (one layer)
    after = (7, 7, 1)  # fronts 4 and 6 went back 3 layers
    ended = (60, 5, True, 16, 4)  # budget, limit past arrival; ended on its own in 16 steps, at most 4 layers added
    assert S._repeats(ended, 60, 5, after, arrived)  # the same trial
    assert S._repeats(ended, 96, 8, after, arrived)  # more room: the same re-growth
    assert not S._repeats(ended, 10, 8, after, arrived)  # fewer steps than it made
    assert not S._repeats(ended, 60, 1, after, arrived)  # a tighter limit: 7 + 4 layers reach 10 + 1
    assert not S._repeats((60, 5, False, 16, 4), 96, 8, after, arrived)  # stopped by a limit: more room may go further
    # only fronts that went back are limited: with none, any budget it stayed within repeats it
    assert S._repeats((60, 5, True, 16, 30), 96, 8, (10, 10, 1), arrived)


def test_steered_fronts_stop_near_where_they_arrived(monkeypatch):
    # on the collector, every re-grown front that went back ends at most k + STEER_PAST layers past its
    # arrival, and the merge is still planned inside the window
    seen = []
    regrow = S._regrow

    def checked(tree, group, direction, budget, arrived=None, past=0):
        before = {g.id: len(g.drafts) for g in group}
        out = regrow(tree, group, direction, budget, arrived, past)
        assert arrived is not None and past > S.STEER_PAST
        for g in group:
            if before[g.id] < arrived[g.id]:
                assert len(g.drafts) <= arrived[g.id] + past
        seen.append(out)
        return out

    monkeypatch.setattr(S, "_regrow", checked)
    r = nuslice.slice_mesh(nuslice.examples.collector(), layer_height=H, min_thickness=A, max_thickness=B)
    assert seen
    assert all(layer.step == "merge" for layer in r.layers if len(layer.parents) > 1)
