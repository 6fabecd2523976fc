"""Branch-wise quality on the real meshes of ``../shared/data`` (issue 8), skipped when the folder is absent.

The figures of ``benchmarks/branch_table.py`` (docs/results.md) kept with a margin,
so a change that makes them worse fails here, and the turn-rate bound of
``benchmarks/where_support.py`` that says why the issue's support target is out of
reach on distorted_v: more of its surface than the target allows overhangs every
direction its layer's plane could have turned to.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import nuslice
from invariants import check_result
from nuslice.metrics import bound as ws
from nuslice.metrics import facet_metrics, part_metrics

ROOT = Path(__file__).resolve().parents[2]

A, H, B = 1.0, 2.0, 3.0
DATA = Path(os.environ["NUSLICE_DATA"]) if os.environ.get("NUSLICE_DATA") else ROOT.parent / "shared" / "data"
#: name -> (largest support ratio to flat, largest cusp ratio to flat): measured 0.72 / 0.63
#: (0.99 / 0.65 before the plate plans of slicing/plans.py), 0.21 / 0.54 (0.28 / 0.58 before its
#: tilted first layers were laid on their own feet and the plans with limited turns, 0.34 / 0.58
#: before its feet's first layers looked ahead: the issue's targets, 0.25 / 0.60, are met) and
#: 0.30 / 0.92 (0.32 / 0.94 before the plate plans) (docs/results.md), plus a margin
LIMITS = {
    "distorted_v_closed_mid_res.stl": (0.75, 0.65),
    "distorted_a_closed_mid_res.stl": (0.25, 0.60),
    "AnkleBaseV1_original.obj": (0.32, 0.94),
}
_cache: dict = {}


def _run(name: str):
    if not DATA.is_dir():
        pytest.skip(f"shared test data folder not found: {DATA} (set NUSLICE_DATA to point at it)")
    if not (DATA / name).is_file():
        pytest.skip(f"{name} not in {DATA}")
    if name not in _cache:
        kw = dict(layer_height=H, min_thickness=A, max_thickness=B)
        flat = nuslice.slice_mesh(DATA / name, strategy="uniform", **kw)
        tree = nuslice.slice_mesh(DATA / name, **kw)
        fm = facet_metrics(tree)
        bound = ws.cone_support(tree, tree.mesh, fm, ws.turn_bound(tree, A, B), tree.base.normal) / float(fm.area.sum())
        _cache[name] = tree, part_metrics(flat), part_metrics(tree), bound
    return _cache[name]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(LIMITS))
def test_branch_wise_support_and_cusp_not_worse_than_measured(name):
    tree, pf, pm, bound = _run(name)
    sup, cusp = LIMITS[name]
    assert pm.unsliced_area_mm2 == 0
    assert pm.support_area_mm2 <= sup * pf.support_area_mm2, (pm.support_area_fraction, pf.support_area_fraction)
    assert pm.cusp_mean <= cusp * pf.cusp_mean, (pm.cusp_mean, pf.cusp_mean)
    assert 0.0 <= bound <= pm.support_area_fraction + 1e-12


@pytest.mark.slow
def test_anklebase_branch_wise_invariants():
    # (distorted_a and distorted_v are checked in test_shared_data.py)
    tree, _, _, _ = _run("AnkleBaseV1_original.obj")
    check_result(tree, A, B, H, require_all_sliced=True)


@pytest.mark.slow
def test_distorted_v_support_target_is_below_the_turn_rate_bound():
    # the issue asks for at most 0.25x flat (or 0.5 % of the surface); the facets of the flaring
    # bottom that overhang every direction in reach of their layer are more than that
    _, pf, pm, bound = _run("distorted_v_closed_mid_res.stl")
    assert bound > max(0.25 * pf.support_area_fraction, 0.005), (bound, pf.support_area_fraction)
    assert bound >= 0.8 * pm.support_area_fraction  # the branch-wise stack is within 20 % of it
