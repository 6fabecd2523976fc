"""A merge that closes a ring: two fronts meeting face to face deposit the gap between them once.

At the crown of a standing ring (or of a U tube) the two sides arrive facing each
other; the merge layer closes the gap and nothing is left above it. Before, the
merge's walks ran on through the other side's layers (down to the ring's foot, whose
section the merge layer then took), and the merged front went on into what one side
had deposited, layer after layer, until the ring rule stopped it 30 layers later.
"""

from __future__ import annotations

import numpy as np
import pytest

import nuslice
from fixtures import parts as P
from invariants import check_no_overlap, check_result

H, A, B = 2.0, 1.0, 3.0


def _crown_front(r):
    """The fronts started by a merge whose plane faces against one of its parents (a closing merge)."""
    out = []
    for l in r.layers:
        if len(l.parents) > 1 and any(float(r.layers[p].plane.normal @ l.plane.normal) < 0 for p in l.parents):
            out.append(l.front)
    return out


@pytest.mark.parametrize(("make", "radius"), [(P.standing_ring, 5.0), (P.u_tube, 6.0)], ids=["standing_ring", "u_tube"])
def test_a_closing_merge_deposits_the_gap_once(make, radius):
    mesh = make()
    r = nuslice.slice_mesh(mesh, layer_height=H, min_thickness=A, max_thickness=B)
    check_result(r, A, B, H, require_all_sliced=True)
    check_no_overlap(r, A)  # nothing deposited twice
    fronts = _crown_front(r)
    assert len(fronts) == 1
    mine = [l for l in r.layers if l.front == fronts[0]]
    assert len(mine) <= 2  # the merge layer (and a thin cap at most): nothing is left above the crown
    top = float(mesh.bounds[1] @ r.base.normal)
    merge = mine[0]
    # the merge layer's loops lie at the crown (within the tube's diameter of the top), none at the foot
    assert float((merge.points @ r.base.normal).min()) > top - 2 * radius - 0.5  # (faceted: the inner rim lies a hair low)


def test_the_ring_layers_add_up_to_the_ring():
    """Each side of the ring is deposited by its own front, the crown once: the layer count is that of
    the two half rings (about half the centre line's circumference each, over the layer height), not
    more. (Before the fix: 130 layers, the merged front re-depositing one side for 30 of them; now 68.)"""
    mesh = P.standing_ring()
    r = nuslice.slice_mesh(mesh, layer_height=H, min_thickness=A, max_thickness=B)
    half = np.pi * 25.0  # the centre line's half circumference, mm
    assert len(r.layers) <= 1.1 * 2 * half / H  # 86: the ring once, never a side twice
    sides = [f for f in r.fronts if f.parent == 0]
    assert len(sides) == 2 and all(f.layers <= 1.1 * half / H for f in sides)
