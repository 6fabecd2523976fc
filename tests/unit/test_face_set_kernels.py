"""The faster face-set kernels give exactly what the numpy / scipy reference computations give.

``unique_ids`` against ``np.unique``; the CSR components of ``link_components`` against a COO
graph; the wedge components with the sparse-set lookup (a run's scratch) against the binary
search, and the walk against the components.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from nuslice import examples
from nuslice.geometry import Mesh, Plane
from nuslice.geometry.scratch import FaceScratch, unique_ids
from nuslice.slicing import wedge
from nuslice.slicing.connectivity import between_faces


@settings(max_examples=200, deadline=None)
@given(
    values=st.lists(st.integers(-3, 60), max_size=80),
    dtype=st.sampled_from([np.int64, np.int32, np.intp, np.uint32]),
    shape2=st.booleans(),
)
def test_unique_ids_is_np_unique(values, dtype, shape2):
    a = np.array(values, dtype=np.int64)
    if dtype == np.uint32:
        a = np.abs(a)
    a = a.astype(dtype)
    if shape2 and len(a) % 3 == 0 and len(a):
        a = a.reshape(-1, 3)
    got, ref = unique_ids(a), np.unique(a)
    assert got.dtype == ref.dtype
    assert np.array_equal(got, ref)


@settings(max_examples=100, deadline=None)
@given(k=st.integers(1, 40), seed=st.integers(0, 10_000), density=st.floats(0.0, 1.0))
def test_link_components_equal_coo_components(k, seed, density):
    rng = np.random.default_rng(seed)
    pos = rng.integers(0, k, size=(k, 3))
    link = rng.random((k, 3)) < density
    n, lab = wedge.link_components(link, pos, k)
    rows = np.repeat(np.arange(k), 3)[link.ravel()]
    cols = pos.ravel()[link.ravel()]
    n_ref, lab_ref = connected_components(coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(k, k)), directed=False)
    assert n == n_ref
    assert np.array_equal(lab, lab_ref)  # the same labels, not only the same partition


@pytest.fixture(scope="module")
def collector() -> Mesh:
    return Mesh.from_trimesh(examples.collector())


@pytest.mark.parametrize("tilt", [0.0, 0.3, 1.2])
def test_wedge_components_scratch_and_walk_agree(collector, tilt, monkeypatch):
    m = collector
    lo, hi = m.bounds
    lower = Plane(0.5 * (lo + hi), [0.0, 0.0, 1.0])
    n = np.array([np.sin(tilt), 0.0, np.cos(tilt)])
    upper = Plane(lower.origin + 4.0 * n, n)
    allowed = between_faces(m, lower, upper, opposite=False)
    assert len(allowed) > 0
    seeds = allowed[:: max(1, len(allowed) // 7)]
    ref = wedge._wedge_components(m, lower, upper, allowed, seeds, 1e-6)
    got = wedge._wedge_components(m, lower, upper, allowed, seeds, 1e-6, FaceScratch(m.n_faces))
    assert np.array_equal(got, ref)
    assert len(ref) >= len(np.unique(seeds))
    # the breadth-first walk (forced for any size) reaches the same set
    monkeypatch.setattr(wedge, "WEDGE_COMPONENTS_MAX", 0)
    assert np.array_equal(wedge.wedge_flood(m, lower, upper, allowed, seeds, pad=1e-6, scratch=FaceScratch(m.n_faces)), ref)


@pytest.fixture(scope="module")
def subdivided() -> Mesh:
    import trimesh

    return Mesh.from_trimesh(trimesh.creation.icosphere(subdivisions=4, radius=20.0))


@pytest.mark.parametrize("rounds", [0, 1, 6])
@pytest.mark.parametrize("masked", [False, True])
def test_wedge_walk_is_the_components_of_the_between_faces(collector, subdivided, rounds, masked, monkeypatch):
    """wedge_walk (tested lazily, breadth first then by superblocks) = the components of between_faces."""
    monkeypatch.setattr(wedge, "WALK_ROUNDS", rounds)
    monkeypatch.setattr(wedge, "WALK_COMPONENTS_MAX", 0 if rounds < 6 else 20_000)
    monkeypatch.setattr(wedge, "WALK_EARLY_ROUNDS", 2)
    rng = np.random.default_rng(7 + rounds)
    for m in (collector, subdivided):
        lo, hi = m.bounds
        sc = FaceScratch(m.n_faces)
        checked = 0
        for _ in range(40):
            o = lo + rng.random(3) * (hi - lo)
            n = rng.normal(size=3)
            n[2] = abs(n[2]) + 1.0
            n /= np.linalg.norm(n)
            n2 = n + 0.3 * rng.normal(size=3)
            n2 /= np.linalg.norm(n2)
            lower, upper = Plane(o, n), Plane(o + 3.0 * n2, n2)
            mask = rng.random(m.n_faces) < 0.85 if masked else None
            allowed = between_faces(m, lower, upper, opposite=False)
            if mask is not None:
                allowed = allowed[mask[allowed]]
            if len(allowed) == 0:
                continue
            seeds = rng.choice(m.n_faces, size=12)  # some outside the wedge: ignored
            seeds = np.concatenate([seeds, allowed[:: max(1, len(allowed) // 5)]])
            ref = wedge._wedge_components(m, lower, upper, allowed, seeds, 1e-6)
            got = wedge.wedge_walk(m, lower, upper, seeds, pad=1e-6, scratch=sc, mask=mask)
            assert np.array_equal(got, ref)
            checked += 1
        assert checked > 10


def test_superblock_queries(subdivided):
    m = subdivided
    idx = m.face_index
    fsb = idx.face_superblock()
    assert fsb.shape == (m.n_faces,)
    flat = idx.block_faces.ravel()
    pos = np.flatnonzero(flat >= 0)
    assert np.array_equal(fsb[flat[pos]], pos // (idx.block_size * 32))
    lower = Plane([0.0, 0.0, -2.0], [0.0, 0.0, 1.0])
    upper = Plane([0.0, 0.0, 3.0], [0.2, 0.0, 0.98])
    sbs = np.unique(fsb)
    got = idx.superblock_faces(sbs, lower, upper, 1e-6)
    exact = between_faces(m, lower, upper, opposite=False)
    assert np.isin(exact, got).all()  # a superset of the faces between the planes
    assert len(np.unique(got)) == len(got)


@pytest.mark.parametrize("seed", range(5))
def test_near_plane_in_box(subdivided, collector, seed):
    rng = np.random.default_rng(seed)
    for m in (subdivided, collector):
        idx = m.face_index
        lo, hi = m.bounds
        n = rng.normal(size=3)
        plane = Plane(lo + rng.random(3) * (hi - lo), n / np.linalg.norm(n))
        a, b = lo + rng.random(3) * (hi - lo), lo + rng.random(3) * (hi - lo)
        blo, bhi = np.minimum(a, b), np.maximum(a, b)
        full = idx.near_plane(plane)
        count, got = idx.near_plane_in_box(plane, blo, bhi)
        assert count == len(full)
        assert np.isin(got, full).all()
        c = m.face_centroids[full]
        inside = full[np.all((c >= blo) & (c <= bhi), axis=1)]
        assert np.isin(inside, got).all()


@pytest.mark.parametrize("rounds", [0, 6])
def test_wedge_walk_goal_reaches_the_same_groups(subdivided, rounds, monkeypatch):
    """With a goal the walk may stop early, but it reaches a face of every group the full walk reaches."""
    monkeypatch.setattr(wedge, "WALK_ROUNDS", rounds)
    monkeypatch.setattr(wedge, "WALK_COMPONENTS_MAX", 0)
    m = subdivided
    rng = np.random.default_rng(3)
    sc = FaceScratch(m.n_faces)
    for _ in range(30):
        n = rng.normal(size=3)
        n[2] = abs(n[2]) + 1.0
        n /= np.linalg.norm(n)
        lower = Plane(rng.normal(size=3) * 5.0, n)
        n2 = n + 0.4 * rng.normal(size=3)
        upper = Plane(lower.origin + 4.0 * n, n2 / np.linalg.norm(n2))
        seeds = between_faces(m, lower, upper, opposite=False)[:5]
        if len(seeds) == 0:
            continue
        full = wedge.wedge_walk(m, lower, upper, seeds, pad=1e-6, scratch=sc)
        faces = rng.choice(m.n_faces, size=60, replace=False)
        groups = rng.integers(0, 6, size=60)
        part = wedge.wedge_walk(m, lower, upper, seeds, pad=1e-6, scratch=sc, goal=(faces, groups))
        assert np.isin(part, full).all()
        assert set(groups[np.isin(faces, part)]) == set(groups[np.isin(faces, full)])


def _interval_test(a0, a1, b0, b1, pad):
    """The interval test alone on every segment (the link test before the wholly-below / wholly-above shortcut)."""
    lo, hi, ok = np.zeros(a0.shape), np.ones(a0.shape), np.ones(a0.shape, bool)
    for v0, v1, sign in ((a0, a1, 1.0), (b0, b1, -1.0)):
        c0, dc = sign * v0 + pad, sign * (v1 - v0)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -c0 / dc
        lo = np.where(dc > 0, np.maximum(lo, t), lo)
        hi = np.where(dc < 0, np.minimum(hi, t), hi)
        ok &= (dc != 0) | (c0 >= 0)
    return ok & (lo <= hi)


@pytest.mark.parametrize("seed", range(4))
def test_edge_links_shortcut_is_the_interval_test(seed):
    """An edge wholly below the lower plane or wholly above the upper one never links (decided without the
    interval test): ``_segment_meets`` and ``_edge_links`` give the interval test's answer on every edge, and
    the shortcut decides most of the edges an end inside does not (the usual case in a walk)."""
    rng = np.random.default_rng(seed)
    k, pad = 4000, 1e-6
    a = rng.normal(0.0, 2.0, size=(k, 3))  # distances to the lower plane
    b = a - rng.uniform(0.5, 3.0, size=(k, 1)) + rng.normal(0.0, 0.3, size=(k, 3))  # to the upper, tilted a little
    a[:50], b[:50] = -pad, pad  # ends exactly on the padded planes
    nxt = np.array([1, 2, 0])
    a0, a1, b0, b1 = a.ravel(), a[:, nxt].ravel(), b.ravel(), b[:, nxt].ravel()
    ins = ((a0 >= -pad) & (b0 <= pad)) | ((a1 >= -pad) & (b1 <= pad))
    ref = ins | _interval_test(a0, a1, b0, b1, pad)
    assert np.array_equal(wedge._segment_meets(a0, a1, b0, b1, pad), ref)
    both = ref.reshape(k, 3) | (ins | _interval_test(a1, a0, b1, b0, pad)).reshape(k, 3)  # each edge both ways round
    assert np.array_equal(wedge._edge_links(a, b, pad), both)
    short = ~ins & ~wedge._may_cross(a0, a1, b0, b1, pad)
    assert short.sum() > 0.5 * (~ins).sum() and not ref[short].any()
