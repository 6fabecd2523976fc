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

A, H, B = 1.0, 2.0, 3.0
SHARED = Path(os.environ["NUSLICE_DATA"]) if os.environ.get("NUSLICE_DATA") else Path(__file__).resolve().parents[2].parent / "shared" / "data"
_TIME = re.compile(r'"time_s": *[-0-9.eE+]+')


def _run(tm, monkeypatch, *, skip: bool) -> tuple[str, dict]:
    """The layers file of ``tm`` (time blanked) and the steering calls. ``skip=False``: every trial is made."""
    calls = {"regrow": 0, "plan": 0, "steer": 0}
    regrow, plan, steer = M._regrow, M.plan_merge, M._steer

    def counted_regrow(*a, **k):
        calls["regrow"] += 1
        ended = regrow(*a, **k)
        return ended if skip else False  # False: a larger budget might go further, so no trial is a repeat

    def counted_plan(*a, **k):
        calls["plan"] += 1
        return plan(*a, **k)

    def counted_steer(*a, **k):
        calls["steer"] += 1
        return steer(*a, **k)

    with monkeypatch.context() as m:
        m.setattr(M, "_regrow", counted_regrow)
        m.setattr(M, "plan_merge", counted_plan)
        m.setattr(M, "_steer", counted_steer)
        if not skip:
            m.setattr(M, "_unchanged", lambda *a, **k: False)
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
    cert = M._certificate

    def counted(*a, **k):
        c = cert(*a, **k)
        used[0] += c is not None
        return c if use else None

    with monkeypatch.context() as m:
        m.setattr(M, "_certificate", counted)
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
