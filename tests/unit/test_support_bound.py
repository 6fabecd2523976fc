"""The turn-rate bound (``nuslice.metrics.bound``, printed by ``benchmarks/where_support.py``) (issue 8: why some support remains).

A layer's plane turns from its parent's by at most ``atan((B - A) / w)`` (``w`` the
narrowest width of its loops), so a facet whose layer cannot have reached a direction
it does not overhang needs support whatever the plan. The bound must never exceed the
support of the run it is computed on (the run's own directions are inside the cones),
must find the support of a foot that flares faster than any plane can turn, and must
find none on parts whose support is a planning matter (a ledge a front could have
turned to, or grown sideways under).
"""

from __future__ import annotations


import manifold3d
import numpy as np
import pytest
import trimesh

import nuslice
from fixtures import parts as P
from invariants import check_result
from nuslice.metrics import bound as ws
from nuslice.metrics import facet_metrics, part_metrics

A, H, B = 1.0, 2.0, 3.0
_cache: dict = {}


def flared_foot(r0: float = 5.0, r1: float = 25.0, flare: float = 15.0, top: float = 10.0) -> trimesh.Trimesh:
    """A cone frustum standing on its narrow end (radius ``r0`` on the plate, ``r1`` at ``flare``), a cylinder on it.

    Its underside leans 53 deg from the vertical all round: 8 deg past the support
    angle, from the first layer on, while a plane over a 10 mm foot turns at most
    about 11 deg a layer, and one plane cannot lean towards every side at once.
    """
    m = manifold3d.Manifold.cylinder(flare, r0, r1, 64) + manifold3d.Manifold.cylinder(top, r1, r1, 64).translate((0.0, 0.0, flare))
    tm = P._snap_bottom(P._from_manifold(m))
    v, f = trimesh.remesh.subdivide_to_size(tm.vertices, tm.faces, max_edge=4.0)
    return P.finish(v, f)


def _run(name: str):
    if name not in _cache:
        tm = flared_foot() if name == "flared_foot" else getattr(P, name)()
        flat = nuslice.slice_mesh(tm, layer_height=H, min_thickness=A, max_thickness=B, strategy="uniform")
        tree = nuslice.slice_mesh(tm, layer_height=H, min_thickness=A, max_thickness=B)
        fm = facet_metrics(tree)
        theta = ws.turn_bound(tree, A, B)
        bound = ws.cone_support(tree, tree.mesh, fm, theta, tree.base.normal) / float(fm.area.sum())
        _cache[name] = flat, tree, part_metrics(flat), part_metrics(tree), theta, bound
    return _cache[name]


@pytest.mark.parametrize("name", ["flared_foot", "hanging_arm", "y_branch"])
def test_the_bound_never_exceeds_the_runs_support(name):
    _, tree, _, pm, theta, bound = _run(name)
    assert 0.0 <= bound <= pm.support_area_fraction + 1e-12, (bound, pm.support_area_fraction)
    # cones only widen up a front (a layer turns from its parent), and the first layer's is the narrowest
    for k, l in enumerate(tree.layers):
        for p in l.parents:
            assert theta[k] >= theta[p]


def test_a_foot_flaring_faster_than_any_plane_turns_keeps_its_support():
    flat, tree, pf, pm, _, bound = _run("flared_foot")
    check_result(tree, A, B, H, require_all_sliced=True)
    assert pm.unsliced_area_mm2 == 0
    assert pf.support_area_fraction > 0.3  # the whole underside overhangs in flat slicing
    # branch-wise is not worse, and at least 40 % of its support is beyond what any direction in reach avoids
    assert pm.support_area_fraction <= pf.support_area_fraction + 1e-9
    assert bound >= 0.4 * pm.support_area_fraction, (bound, pm.support_area_fraction)


def test_a_ledge_is_not_a_turning_limit():
    # the hanging arm's underside needs support in the branch-wise stack as in flat slicing, yet the
    # bound finds none of it forced: a front had room to turn towards it (or to grow under it sideways)
    _, _, pf, pm, _, bound = _run("hanging_arm")
    assert pm.support_area_fraction > 0.04
    assert abs(pm.support_area_fraction - pf.support_area_fraction) <= 1e-9
    assert bound <= 1e-3
    assert np.isfinite(bound)
