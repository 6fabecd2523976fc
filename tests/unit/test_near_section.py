"""Branch-wise speed-ups that must not change a layer: the near section and the nesting closure.

* :func:`nuslice.slicing.connectivity._section_near` (the section of a trial plane from the
  faces near the walk, open chains of neighbouring branches dropped when they cannot matter)
  keeps exactly the loops the whole section keeps;
* :func:`nuslice.geometry.regions.classify_loops` limited to :func:`nesting_closure` gives
  every loop of the closure the hole flag and region of the whole classification.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import trimesh
from fixtures import parts

from nuslice import examples
from nuslice.geometry import Mesh, Plane
from nuslice.geometry.regions import classify_loops, inside_loops, nesting_closure
from nuslice.geometry.scratch import FaceScratch
from nuslice.geometry.section import section
from nuslice.slicing import connectivity
from nuslice.slicing.cut import keep_connected
from nuslice.slicing.wedge import wedge_walk

PARTS = {  # subdivided: the box near a walk then leaves most of a plane's faces out
    "collector": lambda: examples.collector().subdivide(),  # hollow pipes: holes in every section
    "y_branch": lambda: parts.y_branch().subdivide().subdivide(),
    "arch": lambda: parts.arch().subdivide().subdivide(),
    "inverted_y": lambda: parts.inverted_y().subdivide().subdivide(),
    "branches_16": lambda: _shared("branches_16_closed_mid_res.stl"),  # 16 branches side by side
}
SHARED = Path(os.environ["NUSLICE_DATA"]) if os.environ.get("NUSLICE_DATA") else Path(__file__).resolve().parents[2].parent / "shared" / "data"


def _shared(name: str):
    if not (SHARED / name).exists():
        pytest.skip(f"{SHARED / name} absent (set NUSLICE_DATA)")
    return trimesh.load(SHARED / name, force="mesh")


@pytest.fixture(scope="module", params=sorted(PARTS))
def part(request) -> Mesh:
    return Mesh.from_trimesh(PARTS[request.param]())


def _planes(mesh: Mesh, rng, k: int, spread: float = 0.6):
    lo, hi = mesh.bounds
    for _ in range(k):
        o = lo + rng.random(3) * (hi - lo)
        n = np.array([0.0, 0.0, 1.0]) + spread * rng.normal(size=3)
        n /= np.linalg.norm(n)
        yield Plane(o, n)


def _same_cut(a, b) -> bool:
    if (a is None) != (b is None):
        return False
    if a is None:
        return True
    ca, cb = a[0], b[0]
    return all(np.array_equal(x, y) for x, y in ((ca.sec.points, cb.sec.points), (ca.sec.offsets, cb.sec.offsets),
                                                 (ca.sec.faces, cb.sec.faces), (ca.sec.closed, cb.sec.closed),
                                                 (ca.hole, cb.hole), (ca.region, cb.region)))


def test_near_section_keeps_what_the_whole_section_keeps(part):
    # as a front of a tree steps: seeds on one loop of a layer, a trial plane a layer above
    rng = np.random.default_rng(8)
    sc = FaceScratch(part.n_faces)
    eps = 1e-9 * part.scale
    checked = 0
    for below in _planes(part, rng, 30, spread=0.2):
        sec = section(part, below)
        if sec.n_loops == 0:
            continue
        for _ in range(2):
            seeds = sec.loop_faces(int(rng.integers(sec.n_loops)))
            seeds = seeds[seeds >= 0]
            n = below.normal + rng.choice([0.0, 0.1, 0.4]) * rng.normal(size=3)
            plane = Plane(below.origin + rng.uniform(1.0, 3.0) * below.normal, n / np.linalg.norm(n))
            reached = wedge_walk(part, below, plane, seeds, pad=eps, scratch=sc)
            near = connectivity._section_near(part, plane, reached, eps, sc)
            full = section(part, plane, faces=part.face_index.near_plane(plane))
            assert _same_cut(keep_connected(near, reached, sc), keep_connected(full, reached, sc))
            checked += 1
    assert checked >= 20


def test_classification_on_the_nesting_closure_is_the_whole_one(part):
    rng = np.random.default_rng(3)
    n_closure = 0
    for plane in _planes(part, rng, 60):
        sec = section(part, plane)
        if sec.n_loops < 2:
            continue
        hole, region, area = classify_loops(sec)
        for _ in range(3):
            seeds = rng.random(sec.n_loops) < 0.3
            among = nesting_closure(sec, seeds)
            assert not (among & ~sec.closed).any()
            assert (among | ~sec.closed | ~seeds).all()  # every closed seed is in
            h, r, a = classify_loops(sec, among)
            assert np.array_equal(a, area)
            assert np.array_equal(h[among], hole[among])
            assert np.array_equal(r[among], region[among])
            # no loop outside the closure is the region of one inside, nor the other way round
            assert among[region[among]].all()
            assert not among[region[~among & sec.closed]].any() or (region[~among & sec.closed] == np.flatnonzero(~among & sec.closed)).all()
            n_closure += int(among.sum() < sec.closed.sum())
    assert n_closure > 0  # some closures left loops out


def test_inside_loops_of_a_section_with_a_hole():
    # a hollow tube cut across: the point in the wall is inside the outer loop only
    tube = Mesh.from_trimesh(parts.hollow_tube(r_out=12.0, r_in=8.0, height=40.0))
    lo, hi = tube.bounds
    c = 0.5 * (lo + hi)
    sec = section(tube, Plane(c, [0.0, 0.0, 1.0]))
    hole, region, area = classify_loops(sec)
    outer, inner = int(np.flatnonzero(~hole)[0]), int(np.flatnonzero(hole)[0])
    pts = c + np.array([[10.0, 0, 0], [0, 0, 0], [20.0, 0, 0], [0, -10.0, 0]])
    assert inside_loops(sec, [outer], pts).tolist() == [True, True, False, True]
    assert inside_loops(sec, [inner], pts).tolist() == [False, True, False, False]
    assert inside_loops(sec, [], pts).tolist() == [False] * 4


def _dense_closure(sec, seeds):
    """The closure as first written: every pair of boxes at once (a (k, k) table), the boxes loop by loop."""
    from nuslice.tolerances import CULL_RTOL

    p2 = sec.plane.to_2d(sec.points)
    tol = CULL_RTOL * float(np.abs(p2).max(initial=1.0))
    loops = [p2[sec.offsets[i] : sec.offsets[i + 1]] for i in range(sec.n_loops) if sec.closed[i]]
    ids = np.flatnonzero(sec.closed)
    box_lo = np.array([q.min(axis=0) for q in loops]).reshape(-1, 2)
    box_hi = np.array([q.max(axis=0) for q in loops]).reshape(-1, 2)
    meet = np.all((box_lo[:, None, :] <= box_hi[None, :, :] + tol) & (box_hi[:, None, :] >= box_lo[None, :, :] - tol), axis=2)
    taken = np.asarray(seeds, bool)[ids]
    while taken.any() and not taken.all():
        grown = taken | meet[taken].any(axis=0)
        if np.array_equal(grown, taken):
            break
        taken = grown
    out = np.zeros(sec.n_loops, bool)
    out[ids[taken]] = True
    return out


def _squares(centres, half):
    """A Section of closed squares (centre (k, 2), half sizes (k,)) in the plane z = 0."""
    from nuslice.geometry.section import Section

    k = len(centres)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    pts = (centres[:, None, :] + half[:, None, None] * corners[None]).reshape(-1, 2)
    pts = np.column_stack([pts, np.zeros(len(pts))])
    empty = Section.empty(Plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]))
    return type(empty)(**{**{f: getattr(empty, f) for f in empty.__dataclass_fields__},
                          "points": pts, "offsets": np.arange(0, 4 * k + 1, 4), "faces": np.zeros(4 * k, np.int64),
                          "edges": np.zeros(4 * k, np.int64), "closed": np.ones(k, bool)})


@pytest.mark.parametrize("seed", range(6))
def test_nesting_closure_equals_the_dense_table(seed, monkeypatch):
    from nuslice.geometry import regions

    rng = np.random.default_rng(seed)
    k = int(rng.integers(2, 400))
    sec = _squares(rng.uniform(0, 100, (k, 2)), rng.uniform(0.1, 6.0, k))
    seeds = rng.random(k) < rng.choice([0.01, 0.1, 0.5])
    monkeypatch.setattr(regions, "BOX_TESTS", int(rng.choice([1, 7, 1000, 1 << 20])))  # tiny blocks too
    assert np.array_equal(regions.nesting_closure(sec, seeds), _dense_closure(sec, seeds))


def test_nesting_closure_of_many_loops_keeps_its_memory_bounded():
    import tracemalloc

    from nuslice.geometry.regions import nesting_closure

    k = 20_000  # a dense (k, k, 2) table would need 800 MB
    i = np.arange(k)
    sec = _squares(np.column_stack([(i % 200) * 3.0, (i // 200) * 3.0]), np.full(k, 1.0))  # a grid of squares 1 mm apart
    seeds = np.zeros(k, bool)
    seeds[0] = True
    tracemalloc.start()
    got = nesting_closure(sec, seeds)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert got.sum() == 1 and got[0]  # nothing meets the first square
    assert peak < 64 * 2**20
