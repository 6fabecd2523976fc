"""The canonical starts of section loops (nuslice.geometry.canonical) equal their definition, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from nuslice.geometry.canonical import canonical_starts
from nuslice.tolerances import CANON_RTOL


def _definition(points, offsets, closed, normal=None):
    """The starts and tie counts as first written (``np.cross``, ``np.linalg.norm``, ``np.maximum.at``)."""
    nl = len(offsets) - 1
    out, cnt = np.zeros(nl, np.int64), np.ones(nl, np.int64)
    if nl == 0 or len(points) == 0:
        return out, cnt
    counts = np.diff(offsets)
    lab = np.repeat(np.arange(nl), counts)
    mean = np.zeros((nl, 3))
    np.add.at(mean, lab, points)
    mean /= np.maximum(counts, 1)[:, None]
    rel = points - mean[lab]
    g = points.mean(axis=0)
    d1 = np.einsum("ij,ij->i", rel, rel)
    size = np.zeros(nl)
    np.maximum.at(size, lab, np.sqrt(d1))
    tol = CANON_RTOL * size[lab]
    nxt = np.arange(1, len(points) + 1)
    ends = offsets[1:] - 1
    ok = offsets[1:] > offsets[:-1]
    nxt[ends[ok]] = np.where(closed[ok], offsets[:-1][ok], ends[ok])
    keys = [np.sqrt(d1), np.linalg.norm(points - g, axis=1)]
    if normal is not None:
        keys.append(np.cross(rel, g - mean[lab]) @ np.asarray(normal, dtype=float) / np.maximum(size[lab], 1e-300))
    keys.append(np.linalg.norm(points[nxt] - points, axis=1))
    cand = np.ones(len(points), bool)
    for k in keys:
        best = np.full(nl, -np.inf)
        np.maximum.at(best, lab, np.where(cand, k, -np.inf))
        cand &= k >= best[lab] - tol
    idx = np.flatnonzero(cand)
    o = np.lexsort((points[idx, 2], points[idx, 1], points[idx, 0], lab[idx]))
    idx, keep = idx[o], np.ones(len(o), bool)
    keep[1:] = lab[idx[1:]] != lab[idx[:-1]]
    first = np.full(nl, np.iinfo(np.int64).max)
    first[lab[idx[keep]]] = idx[keep]
    nonempty = counts > 0
    out[nonempty] = first[nonempty] - offsets[:-1][nonempty]
    out[~closed] = 0
    cnt = np.maximum(np.bincount(lab[cand], minlength=nl), 1)
    cnt[~closed] = 1
    return out, cnt


def _sections(seed: int, n: int):
    """Random sections: loops of random points at many scales, symmetric polygons (ties), rounded
    coordinates (exact ties), empty loops and open chains."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        pts, counts = [], []
        for _ in range(int(rng.integers(1, 5))):
            k = int(rng.choice([0, 1, 2, 3, 4, 6, 8, 12, 50]))
            if k >= 3 and rng.random() < 0.5:
                a = np.arange(k) * 2 * np.pi / k + rng.random()
                q = np.stack([np.cos(a), np.sin(a), np.zeros(k)], axis=1) * 10 * rng.random() + rng.normal(size=3)
            else:
                q = rng.normal(size=(k, 3)) * 10.0 ** rng.integers(-8, 8)
            pts.append(np.round(q, 1) if rng.random() < 0.2 else q)
            counts.append(k)
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        yield np.concatenate(pts), offsets, rng.random(len(counts)) < 0.8, (np.array([0.0, 0.0, 1.0]) if rng.random() < 0.8 else None)


@pytest.mark.parametrize("seed", [0, 1])
def test_canonical_starts_are_their_definition(seed):
    for points, offsets, closed, normal in _sections(seed, 400):
        want = _definition(points, offsets, closed, normal)
        got = canonical_starts(points, offsets, closed, normal, ties=True)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
        assert np.array_equal(canonical_starts(points, offsets, closed, normal), want[0])
