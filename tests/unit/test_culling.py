"""Culling by the spatial face index must not change any result.

A section computed from the index's candidate faces must be identical (same points,
offsets, faces, edges, closed flags) to the section of the whole mesh, and so must
the wedge (``between_faces``), band and flood queries. The mesh topology built from
packed edge keys must equal the reference built with ``np.unique(axis=0)``.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nuslice import examples
from nuslice.geometry import Mesh, Plane, section
from nuslice.geometry.index import FaceIndex, morton_codes
from nuslice.slicing.connectivity import band_faces, between_faces, flood


def _grid_box() -> Mesh:
    """A subdivided box with integer-like coordinates: planes through vertices and edges are easy to hit."""
    tm = trimesh.creation.box(extents=(8.0, 6.0, 4.0))
    tm = tm.subdivide().subdivide()
    return Mesh.from_trimesh(tm)


@pytest.fixture(scope="module")
def meshes() -> dict[str, Mesh]:
    return {
        "pipe": Mesh.from_trimesh(examples.bent_pipe(path_segments=60, sides=24)),
        "collector": Mesh.from_trimesh(examples.collector()),
        "box": _grid_box(),
        "sphere": Mesh.from_trimesh(trimesh.creation.icosphere(subdivisions=3, radius=5.0)),
    }


def _assert_same(a, b) -> None:
    assert np.array_equal(a.offsets, b.offsets)
    assert np.array_equal(a.points, b.points)
    assert np.array_equal(a.faces, b.faces)
    assert np.array_equal(a.edges, b.edges)
    assert np.array_equal(a.closed, b.closed)


def _plane(mesh: Mesh, data) -> Plane:
    """A random plane through the part: through a vertex (ties) or a random point, axis-aligned or not."""
    lo, hi = mesh.bounds
    if data.draw(st.booleans(), label="through a vertex"):
        origin = mesh.vertices[data.draw(st.integers(0, len(mesh.vertices) - 1), label="vertex")]
    else:
        t = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3), label="t"))
        origin = lo + t * (hi - lo)
    if data.draw(st.booleans(), label="axis normal"):
        normal = np.zeros(3)
        normal[data.draw(st.integers(0, 2), label="axis")] = data.draw(st.sampled_from([-1.0, 1.0]), label="sign")
    else:
        v = np.array(data.draw(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3), label="n"))
        if np.linalg.norm(v) < 1e-3:
            v = np.array([0.0, 0.0, 1.0])
        normal = v
    return Plane(origin, normal)


NAMES = ["pipe", "collector", "box", "sphere"]
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@SETTINGS
@given(data=st.data(), name=st.sampled_from(NAMES), bias=st.sampled_from([0.0, 1e-9, -1e-9, 0.05]))
def test_culled_section_is_identical(meshes, data, name, bias):
    m = meshes[name]
    p = _plane(m, data)
    full = section(m, p, bias=bias)
    cand = m.face_index.near_plane(p, bias=bias)
    culled = section(m, p, faces=cand, bias=bias)
    _assert_same(full, culled)
    # the candidate order does not matter either
    rng = np.random.default_rng(len(cand))
    _assert_same(full, section(m, p, faces=rng.permutation(cand), bias=bias))
    # and a candidate set is a real cull on a large enough mesh only; it must hold every crossed face
    assert np.isin(full.faces[full.faces >= 0], cand).all()


@SETTINGS
@given(data=st.data(), name=st.sampled_from(NAMES), pad=st.sampled_from([0.0, 1e-9, 0.1]))
def test_culled_wedge_band_and_flood_are_identical(meshes, data, name, pad):
    m = meshes[name]
    lower = _plane(m, data)
    upper = _plane(m, data)
    full = between_faces(m, lower, upper, pad=pad)
    culled = between_faces(m, lower, upper, faces=m.face_index.between(lower, upper, pad=pad), pad=pad)
    assert np.array_equal(np.sort(culled), full)
    lo, hi = sorted(data.draw(st.lists(st.floats(-5.0, 5.0), min_size=2, max_size=2), label="band"))
    bf = band_faces(m, lower, lo, hi)
    bc = band_faces(m, lower, lo, hi, faces=m.face_index.band(lower, lo, hi))
    assert np.array_equal(np.sort(bc), bf)
    if len(full):
        seeds = full[:: max(1, len(full) // 3)]
        ref = flood(m, full, seeds)
        got = flood(m, np.random.default_rng(1).permutation(culled), seeds)
        assert np.array_equal(ref, got)
        assert np.all(np.diff(got) > 0)


def _reference_topology(v, f):
    """The original construction: np.unique on sorted pairs, stable argsort for neighbours."""
    he = np.stack([f, np.roll(f, -1, axis=1)], axis=2).reshape(-1, 2)
    edges, inverse = np.unique(np.sort(he, axis=1), axis=0, return_inverse=True)
    fe = inverse.reshape(-1)
    m = len(f)
    face_of = np.repeat(np.arange(m), 3)
    order = np.argsort(fe, kind="stable")
    fe_s = fe[order]
    start = np.searchsorted(fe_s, fe_s, side="left")
    end = np.searchsorted(fe_s, fe_s, side="right")
    pos = np.arange(len(fe_s))
    other = np.where(pos == start, np.minimum(start + 1, end - 1), start)
    nb_sorted = np.where(end - start >= 2, face_of[order][other], -1)
    nb = np.empty_like(nb_sorted)
    nb[order] = nb_sorted
    return edges, fe.reshape(m, 3), nb.reshape(m, 3)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), nv=st.integers(3, 40), nf=st.integers(1, 150))
def test_packed_edge_keys_match_unique(seed, nv, nf):
    rng = np.random.default_rng(seed)
    v = rng.random((nv, 3))
    f = rng.integers(0, nv, (nf, 3))  # non-manifold, repeated and degenerate faces included
    m = Mesh(v, f, closed=False)
    edges, fe, nb = _reference_topology(m.vertices, m.faces)
    assert np.array_equal(m.edges, edges)
    assert np.array_equal(m.face_edges, fe)
    assert np.array_equal(m.face_neighbors, nb)


def test_index_bounds_hold_every_vertex(meshes):
    for m in meshes.values():
        ix = FaceIndex(m.vertices, m.faces, block_size=8)
        bf = ix.block_faces
        assert np.array_equal(np.sort(bf[bf >= 0]), np.arange(m.n_faces))
        for b in range(ix.n_blocks):
            fs = bf[b][bf[b] >= 0]
            pts = m.vertices[m.faces[fs]].reshape(-1, 3)
            assert np.all(np.linalg.norm(pts - ix.center[b], axis=1) <= ix.radius[b] + 1e-12)
            assert np.all(np.abs(pts - ix.center[b]) <= ix.half[b] + 1e-12)


def test_empty_and_tiny_meshes():
    tiny = Mesh(np.eye(3), np.array([[0, 1, 2]]))
    p = Plane([0.5, 0, 0], [1, 0, 0])
    _assert_same(section(tiny, p), section(tiny, p, faces=tiny.face_index.near_plane(p)))
    empty = FaceIndex(np.zeros((0, 3)), np.zeros((0, 3), np.int64))
    assert len(empty.near_plane(p)) == 0 and len(empty.between(p, p)) == 0
    assert morton_codes(np.zeros((0, 3)), np.zeros(3), np.ones(3)).shape == (0,)


def test_flood_fallback_and_walk_order_give_the_same_set(meshes, monkeypatch):
    import nuslice.slicing.connectivity as con

    m = meshes["pipe"]
    lower = Plane(m.bounds.mean(axis=0), [0.0, 0.0, 1.0])
    upper = lower.offset(5.0)
    allowed = between_faces(m, lower, upper)
    seeds = allowed[:3]
    ref = flood(m, allowed, seeds)
    assert np.array_equal(np.sort(flood(m, allowed, seeds, sort=False)), ref)
    monkeypatch.setattr(con, "FLOOD_MAX_ROUNDS", 1)  # force the connected-components path
    assert np.array_equal(flood(m, allowed, seeds), ref)
    assert np.array_equal(flood(m, np.concatenate([allowed, allowed[:10]]), seeds), ref)  # repeats


def test_sparse_set_helpers(meshes):
    from nuslice.geometry.scratch import FaceScratch

    ix = FaceScratch(meshes["collector"].n_faces)
    rng = np.random.default_rng(3)
    for _ in range(20):
        ids = rng.choice(ix.n_faces, size=rng.integers(1, 200), replace=False)
        query = np.concatenate([rng.integers(0, ix.n_faces, 50), ids[:5], [-1]])
        assert np.array_equal(ix.isin(query, ids), np.isin(query, ids))
        pos = ix.local_positions(ids, query)
        assert np.array_equal(pos >= 0, np.isin(query, ids))
        assert np.array_equal(ids[pos[pos >= 0]], query[pos >= 0])
        rep = np.concatenate([ids, ids[: len(ids) // 2]])
        assert np.array_equal(np.sort(ix.first_occurrences(rep)), np.sort(ids))


def test_threads_and_parallel_cache_build_change_nothing(meshes, monkeypatch):
    import nuslice.slicing.connectivity as con
    from nuslice.geometry.index import build_caches

    m = meshes["pipe"]
    fresh = Mesh(m.vertices, m.faces, closed=m.closed)
    build_caches(fresh, parallel=True)
    assert np.array_equal(fresh.face_index.block_faces, m.face_index.block_faces)
    assert np.array_equal(fresh.face_neighbors, m.face_neighbors)
    lower = Plane(m.bounds.mean(axis=0), [0.1, 0.0, 1.0])
    upper = Plane(lower.origin + [0, 0, 2.0], [0.0, 0.2, 1.0])
    seeds = section(m, lower).faces
    s0, r0 = con.section_and_reach(m, upper, lower, seeds, pad=1e-9)
    monkeypatch.setenv("NUSLICE_THREADS", "1")
    monkeypatch.setattr(con, "PARALLEL_MIN_FACES", 0)
    s1, r1 = con.section_and_reach(m, upper, lower, seeds, pad=1e-9)
    _assert_same(s0, s1)
    _assert_same(s0, section(m, upper))
    assert np.array_equal(np.sort(r0), np.sort(r1))
    ref = flood(m, between_faces(m, lower, upper, pad=1e-9), seeds)
    assert np.array_equal(np.sort(r0), ref)


def test_mesh_with_index_pickles(meshes):
    import pickle

    m = meshes["sphere"]
    m.face_index  # build the index (its scratch arrays belong to a run, not to the mesh)
    m2 = pickle.loads(pickle.dumps(m))
    p = Plane(m.bounds.mean(axis=0), [0.3, 0.1, 1.0])
    _assert_same(section(m2, p, faces=m2.face_index.near_plane(p)), section(m, p))


@pytest.mark.parametrize("name", ["pipe", "collector", "box"])
def test_any_face_order_gives_the_same_sections(meshes, name):
    """An index built on any face order (a random one, or the Morton order of the part moved
    elsewhere, as slicing in the part's frame does) culls to the same sections and wedges."""
    mesh = meshes[name]
    rng = np.random.default_rng(5)
    orders = [rng.permutation(mesh.n_faces), np.arange(mesh.n_faces)[::-1].copy()]
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    for order in orders:
        idx = FaceIndex(mesh.vertices, mesh.faces, order=order)
        assert sorted(idx.block_faces[idx.block_faces >= 0].tolist()) == list(range(mesh.n_faces))
        for _ in range(6):
            n = rng.normal(size=3)
            n /= np.linalg.norm(n)
            p = Plane(lo + (hi - lo) * rng.random(3), n)
            full = section(mesh, p)
            _assert_same(section(mesh, p, faces=idx.near_plane(p)), full)
            q = Plane(p.origin + 0.7 * n, n)
            got = np.sort(between_faces(mesh, p, q, faces=idx.between(p, q)))
            np.testing.assert_array_equal(got, np.sort(between_faces(mesh, p, q)))
    with pytest.raises(ValueError, match="order"):
        FaceIndex(mesh.vertices, mesh.faces, order=np.arange(3))
    with pytest.raises(ValueError, match="permutation"):
        FaceIndex(mesh.vertices, mesh.faces, order=np.zeros(mesh.n_faces, np.int64))


def test_corners_equal_triangles(meshes):
    """``Mesh.corners(faces)`` gathers ``triangles[faces]`` without the whole array (and from it once cached)."""
    mesh = Mesh(meshes["collector"].vertices, meshes["collector"].faces)
    ids = np.array([5, 0, 5, mesh.n_faces - 1])
    got = mesh.corners(ids)
    assert "triangles" not in mesh.__dict__
    np.testing.assert_array_equal(got, mesh.vertices[mesh.faces[ids]])
    mask = np.zeros(mesh.n_faces, bool)
    mask[[3, 9]] = True
    np.testing.assert_array_equal(mesh.corners(mask), mesh.vertices[mesh.faces[[3, 9]]])
    np.testing.assert_array_equal(mesh.corners(np.zeros(0, int)).shape, (0, 3, 3))
    with pytest.raises(ValueError, match="mask"):
        mesh.corners(mask[:-1])
    mesh.triangles
    np.testing.assert_array_equal(mesh.corners(ids), got)


def test_triangles_and_face_radius(meshes):
    """``Mesh.triangles`` is ``vertices[faces]`` bit for bit; ``Mesh.face_radius`` is the largest
    centroid-to-corner distance, kept on the mesh (every slicing run on it reads the same value)."""
    mesh = Mesh(meshes["collector"].vertices, meshes["collector"].faces)
    np.testing.assert_array_equal(mesh.triangles, mesh.vertices[mesh.faces])
    dist = np.linalg.norm(mesh.triangles - mesh.face_centroids[:, None, :], axis=2)  # (m, 3)
    r = mesh.face_radius
    assert "face_radius" in vars(mesh)
    assert r == pytest.approx(float(dist.max()), rel=1e-14, abs=0.0)
    assert np.all(dist <= r * (1 + 1e-14))
    fresh = Mesh(mesh.vertices, mesh.faces)  # from the gathered corners (no triangles cached): the same value
    assert "triangles" not in vars(fresh) and fresh.face_radius == r
    assert Mesh(np.zeros((0, 3)), np.zeros((0, 3), np.int64)).face_radius == 0.0
