"""The chunked canonical cross products, normals and order-free centroids of :class:`Mesh` equal their plain definitions, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from nuslice.geometry.mesh import Mesh


def _reference(v: np.ndarray, f: np.ndarray):
    """The definition: rotate each face to its lexicographically smallest corner, then cross and normalise."""
    t = v[f]

    def less(a: int, b: int) -> np.ndarray:
        x, y = t[:, a], t[:, b]
        return (x[:, 0] < y[:, 0]) | ((x[:, 0] == y[:, 0]) & ((x[:, 1] < y[:, 1]) | ((x[:, 1] == y[:, 1]) & (x[:, 2] < y[:, 2]))))

    k = np.where(less(0, 1) & less(0, 2), 0, np.where(less(1, 0) & less(1, 2), 1, 2))
    idx = (k[:, None] + np.arange(3)) % 3
    ct = t[np.arange(len(t))[:, None], idx]
    c = np.cross(ct[:, 1] - ct[:, 0], ct[:, 2] - ct[:, 0])
    n = np.linalg.norm(c, axis=1)
    out = np.zeros_like(c)
    ok = n > 0
    out[ok] = c[ok] / n[ok, None]
    return ct, c, out


def _centroids(t: np.ndarray) -> np.ndarray:
    """The definition of :attr:`Mesh.face_centroids`: per coordinate ``((lo + hi) + mid) / 3`` of the sorted corners."""
    s = np.sort(t + 0.0, axis=1)  # (k, 3 corners, 3 coordinates), each coordinate sorted over the corners
    return ((s[:, 0] + s[:, 2]) + s[:, 1]) / 3.0


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.array_equal(np.ascontiguousarray(a).view(np.uint8), np.ascontiguousarray(b).view(np.uint8))


@pytest.mark.parametrize("seed", range(12))
def test_canonical_normals_equal_the_definition(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 60))
    # few distinct values: many ties in x (and in y), signed zeros, coincident corners
    v = rng.integers(-2, 3, size=(n, 3)).astype(float) * rng.choice([1.0, 0.5, 1e-9])
    v[rng.random((n, 3)) < 0.15] = -0.0
    if seed % 3 == 0:
        v[rng.integers(0, n)] = [np.nan, 1.0, np.inf]
    f = rng.integers(0, n, size=(int(rng.integers(1, 400)), 3))
    with np.errstate(all="ignore"):
        _, c, normals = _reference(v, f)
        m = Mesh(v, f, closed=False)
        assert _same(m.face_normals, normals)
        assert _same(m._canonical_cross, c)
        assert _same(m.face_centroids, _centroids(v[f]))
        # the same bits whatever the order of each face's corners (and mirrored faces)
        assert _same(Mesh(v, f[:, [1, 2, 0]], closed=False).face_centroids, m.face_centroids)
        assert _same(Mesh(v, f[:, ::-1], closed=False).face_centroids, m.face_centroids)


def test_canonical_normals_in_chunks(monkeypatch):
    """Several chunks give the values of one pass."""
    import nuslice.geometry.mesh as mesh_mod

    rng = np.random.default_rng(7)
    v = rng.normal(size=(500, 3)).round(1)
    f = rng.integers(0, 500, size=(3000, 3))
    monkeypatch.setattr(mesh_mod, "_CHUNK", 256)
    _, c, normals = _reference(v, f)
    m = Mesh(v, f, closed=False)
    assert _same(m.face_normals, normals)
    assert _same(m.face_centroids, _centroids(v[f]))
