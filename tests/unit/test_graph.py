"""``nuslice.geometry.graph.components``: scipy's connected components without scipy; ``geometry.bounds.bounds_of``."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from nuslice.geometry.graph import components


@pytest.mark.parametrize("seed", range(4))
def test_components_are_scipys_undirected_strong_and_weak(seed):
    rng = np.random.default_rng(seed)
    for _ in range(100):
        n = int(rng.integers(1, 400))
        e = int(rng.integers(0, 2 * n))
        u, v = rng.integers(0, n, e), rng.integers(0, n, e)
        count, lab = components(u, v, n)
        assert lab.dtype == np.int32 and lab.shape == (n,)
        g = coo_matrix((np.ones(e), (u, v)), shape=(n, n))
        for kw in ({"directed": False}, {"directed": True, "connection": "weak"}):
            c, ref = connected_components(g, **kw)
            assert count == c and np.array_equal(lab, ref)
        sym = coo_matrix((np.ones(2 * e), (np.r_[u, v], np.r_[v, u])), shape=(n, n))
        c, ref = connected_components(sym, directed=True, connection="strong")
        assert count == c and np.array_equal(lab, ref)


def test_components_of_long_chains_and_no_edges():
    n = 100_000
    order = np.random.default_rng(0).permutation(n)  # one path through every node, numbered at random
    count, lab = components(order[:-1], order[1:], n)
    assert count == 1 and not lab.any()
    count, lab = components(np.zeros(0, np.int64), np.zeros(0, np.int64), 5)
    assert count == 5 and np.array_equal(lab, np.arange(5))
    assert components(np.zeros(0, np.int64), np.zeros(0, np.int64), 0)[0] == 0


def test_bounds_of_is_the_min_and_max_along_the_first_axis():
    from nuslice.geometry.bounds import bounds_of

    rng = np.random.default_rng(5)
    for shape in ((1, 3), (7, 3), (100_003, 3), (50, 2)):
        p = rng.normal(size=shape) * 10.0 ** rng.integers(-3, 4, size=shape)
        p[rng.random(shape) < 0.1] = 0.0
        got = bounds_of(p)
        assert got.dtype == np.float64 and got.shape == (2, shape[1])
        assert np.array_equal(got, np.array([p.min(axis=0), p.max(axis=0)]))
    p = np.array([[0.0, -0.0, 1.0], [-0.0, 0.0, np.nan]])
    got = bounds_of(p)
    assert np.array_equal(got[:, :2], np.zeros((2, 2))) and np.isnan(got[:, 2]).all()  # zeros of either sign; a NaN propagates
