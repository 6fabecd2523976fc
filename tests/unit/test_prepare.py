"""The vectorised preparation gives what trimesh's generic processing gave (the legacy oracle)."""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np
import pytest
import trimesh

import nuslice
from fixtures.parts import PARTS
from legacy_prepare import legacy_prepare_mesh
from nuslice.errors import MeshError
from nuslice.io import load_mesh, prepare_mesh
from nuslice.io.orientation import winding_flips
from nuslice.io.prepare import group_rows, prepare_arrays, prepare_soup

DATA = Path(os.environ.get("NUSLICE_DATA", Path(__file__).resolve().parents[2].parent / "shared" / "data"))


def _same(a, b):
    assert a.closed == b.closed
    assert a.vertices.shape == b.vertices.shape and a.faces.shape == b.faces.shape
    assert np.array_equal(a.vertices, b.vertices)
    assert np.array_equal(a.faces, b.faces)


def _both(tm, **kw):
    return legacy_prepare_mesh(tm, **kw), prepare_mesh(tm, **kw)


@pytest.mark.parametrize("name", sorted(PARTS))
def test_fixture_parts_prepare_as_before(name):
    _same(*_both(PARTS[name]()))


@pytest.mark.parametrize("name", ["bent_pipe", "collector"])
def test_examples_prepare_as_before_and_slice_to_the_same_file(name, tmp_path):
    tm = nuslice.examples.get(name)
    old, new = _both(tm)
    _same(old, new)
    assert old.content_sha256 == new.content_sha256
    from nuslice.io.layers_file import dumps

    kw = dict(layer_height=2.0, min_thickness=1.0, max_thickness=3.0)
    a = nuslice.slice_mesh(old, **kw)
    b = nuslice.slice_mesh(tm, **kw)
    da, db = dumps(a), dumps(b)
    strip = lambda s: s.split('"time_s"')[0]  # noqa: E731  (the timing differs)
    assert strip(da) == strip(db)


def _shared():
    if not DATA.is_dir():
        return []
    return sorted(p for p in DATA.iterdir() if p.suffix.lower() in (".stl", ".obj"))


@pytest.mark.parametrize("path", _shared(), ids=lambda p: p.name)
def test_shared_meshes_prepare_as_before(path, caplog):
    caplog.set_level(logging.ERROR)
    allow = "open" in path.name
    tm = trimesh.load(path, force="mesh", process=False)
    old = legacy_prepare_mesh(tm, allow_open=allow, name=path.name)
    _same(old, prepare_mesh(tm, allow_open=allow, name=path.name))
    new, info = load_mesh(path, allow_open=allow)  # our own STL reader for .stl
    _same(old, new)
    assert info["faces"] == old.n_faces


def test_shared_data_present_or_skipped():
    if not DATA.is_dir():
        pytest.skip(f"{DATA} absent (set NUSLICE_DATA)")
    assert _shared()


def test_caches_are_the_lazily_computed_values():
    tm = nuslice.examples.bent_pipe()
    m = prepare_mesh(tm)
    fresh = nuslice.Mesh(m.vertices, m.faces, closed=m.closed)
    for k in ("_cross", "edges", "face_edges", "face_neighbors", "edge_face_count"):
        assert k in vars(m), k
        assert np.array_equal(getattr(m, k), getattr(fresh, k)), k
    assert "triangles" not in vars(m)  # not kept: built on first use by whatever needs all corners
    assert np.array_equal(m.triangles, fresh.triangles)


def test_inverted_and_partly_flipped_shells_are_fixed():
    base = trimesh.creation.icosphere(subdivisions=3, radius=10)
    rng = np.random.default_rng(3)
    f = base.faces.copy()
    flip = rng.random(len(f)) < 0.3
    f[flip] = f[flip][:, ::-1]
    tm = trimesh.Trimesh(base.vertices, f, process=False)
    old, new = _both(tm)
    _same(old, new)
    assert new.closed and new.to_trimesh().volume > 0
    inv = trimesh.Trimesh(base.vertices, base.faces[:, ::-1], process=False)
    _same(*_both(inv))


def test_moebius_strip_is_not_orientable():
    n = 24
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    v = []
    for s in (-1.0, 1.0):
        w = 2.0 * s
        v.append(np.stack([(10 + w * np.cos(t / 2)) * np.cos(t), (10 + w * np.cos(t / 2)) * np.sin(t), w * np.sin(t / 2)], axis=1))
    v = np.concatenate(v)  # 0..n-1 one rim, n..2n-1 the other
    faces = []
    for i in range(n):
        j = (i + 1) % n
        a, b = i, i + n
        c, d = (j, j + n) if j else (j + n, j)  # the half twist joins the rims crosswise
        faces += [[a, c, b], [b, c, d]]
    m = prepare_arrays(v, np.array(faces), allow_open=True)
    assert not m.closed
    flips, orientable = winding_flips(m)
    assert not orientable


def test_open_mesh_messages_count_holes_and_non_manifold_edges():
    box = trimesh.creation.box(extents=(10, 10, 10))
    with pytest.raises(MeshError, match="2 boundary edges|boundary edges"):
        prepare_arrays(box.vertices, box.faces[:-1])
    fin = np.array([[box.vertices[0], box.vertices[1], [20.0, 20.0, 20.0]]])
    v = np.concatenate([box.vertices, [[20.0, 20.0, 20.0]]])
    e = box.edges_unique[0]
    f = np.concatenate([box.faces, [[e[0], e[1], 8]]])
    assert fin.shape == (1, 3, 3)
    with pytest.raises(MeshError, match="non-manifold"):
        prepare_arrays(v, f)


def test_soup_and_arrays_agree():
    tm = PARTS["y_branch"]()
    a = prepare_arrays(tm.vertices, tm.faces)
    b = prepare_soup(np.asarray(tm.vertices)[tm.faces])
    assert a.n_faces == b.n_faces and a.closed and b.closed
    assert np.allclose(np.sort(a.vertices, axis=0), np.sort(b.vertices, axis=0))


def test_group_rows_falls_back_on_a_hash_collision(monkeypatch):
    import nuslice.io.merging as prep

    rows = np.random.default_rng(0).integers(0, 5, (2000, 3))
    want = group_rows(rows)
    monkeypatch.setattr(prep, "_row_hash", lambda q: np.zeros(len(q), np.uint64))  # everything collides
    assert np.array_equal(prep.group_rows(rows), want)
    _, inv = np.unique(rows, axis=0, return_inverse=True)
    first = {}
    ref = np.array([first.setdefault(int(k), i) for i, k in enumerate(inv.ravel())])
    assert np.array_equal(want, ref)


@pytest.mark.parametrize("seed", range(6))
def test_nondegenerate_fast_pass_equals_the_exact_heights(seed):
    """Faces near the degeneracy limit, NaN and infinite corners: the quick pass never changes an answer."""
    from nuslice.io.prepare import DEGENERATE_MM, _nondegenerate_exact, nondegenerate

    rng = np.random.default_rng(seed)
    n = 3000
    t = rng.normal(size=(n, 3, 3)) * 10.0 ** rng.uniform(-9, 2)
    sel = rng.random(n) < 0.3
    t[sel, 1] = t[sel, 0] + rng.normal(size=(int(sel.sum()), 3)) * DEGENERATE_MM * rng.uniform(0.5, 2.0)
    sel = rng.random(n) < 0.3
    t[sel, 2] = t[sel, 0] + (t[sel, 1] - t[sel, 0]) * rng.uniform(0, 2, size=(int(sel.sum()), 1)) + rng.normal(size=(int(sel.sum()), 3)) * DEGENERATE_MM
    t[0, 0, 0], t[1, 2, 1] = np.nan, np.inf
    with np.errstate(all="ignore"):
        c = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        fast, exact = nondegenerate(t, c), _nondegenerate_exact(t, c)
    assert np.array_equal(fast, exact)
    assert 0 < int(exact.sum()) < n  # both kinds of faces are there


def test_cross_and_nondegenerate_in_chunks_equal_the_whole(monkeypatch):
    """The chunked cross products and degeneracy test give the values of one pass over all corners."""
    import nuslice.io.prepare as prep

    rng = np.random.default_rng(11)
    v = rng.normal(size=(300, 3)).round(2)
    f = rng.integers(0, 300, size=(2000, 3))
    f[:50, 1] = f[:50, 0]  # coincident corners: degenerate
    t, c = prep.corners_and_cross(v, f)
    ok = prep.nondegenerate(t, c)
    monkeypatch.setattr(prep, "_CHUNK", 128)
    c2, ok2 = prep.cross_and_nondegenerate(v, f)
    assert np.array_equal(c2.view(np.uint8), c.view(np.uint8)) and np.array_equal(ok2, ok)
    assert not ok2[:50].any()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_shell_labels_are_scipys(seed):
    """``shell_labels`` (numpy, :mod:`nuslice.geometry.graph`) gives scipy's count and labels (strong
    components of a closed mesh, weak ones of an open one), shells of faces in any order."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    from nuslice.geometry import Mesh
    from nuslice.io.orientation import shell_labels

    rng = np.random.default_rng(seed)
    parts = [trimesh.creation.icosphere(subdivisions=int(rng.integers(1, 4))) for _ in range(int(rng.integers(1, 5)))]
    parts += [trimesh.creation.box(extents=(1, 2, 3)) for _ in range(int(rng.integers(0, 3)))]
    for i, p in enumerate(parts):
        p.apply_translation([3.0 * i, 0.0, 0.0])
    tm = trimesh.util.concatenate(parts)
    faces = tm.faces[rng.permutation(len(tm.faces))]
    for f in (faces, faces[: len(faces) - 5]):  # closed, then open (holes: -1 neighbours)
        mesh = Mesh(tm.vertices, f, closed=False)
        nb = mesh.face_neighbors
        ok = nb >= 0
        indptr = np.concatenate([[0], np.cumsum(ok.sum(axis=1))])
        g = csr_matrix((np.ones(int(ok.sum())), nb[ok], indptr), shape=(len(f), len(f)))
        n, lab = connected_components(g, directed=True, connection="strong" if ok.all() else "weak")
        got = shell_labels(mesh)
        assert got[0] == n and np.array_equal(got[1], lab)
    assert shell_labels(Mesh(tm.vertices, faces, closed=False))[0] == len(parts)
