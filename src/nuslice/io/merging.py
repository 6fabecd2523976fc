"""Merging coincident vertices (stage 2 of :mod:`nuslice.io.prepare`): one sort of hashed quantised coordinates.

Vertices whose coordinates agree after rounding to ``MERGE_DIGITS`` decimals (mm)
become one, as with trimesh's ``merge_vertices`` (``tol.merge = 1e-8``): the rows of
quantised coordinates are hashed to 64 bits, the hashes sorted once, and every row
compared with the first of its group, so a hash collision is detected (the rows are
then grouped exactly). The merged vertices keep the coordinates of the first
member of their group and are numbered in order of first appearance.
"""

from __future__ import annotations

import numpy as np

from ..parallel import for_chunks

__all__ = ["MERGE_DIGITS", "group_rows", "merge_soup", "merge_vertices"]

#: Vertices whose coordinates agree to this many decimals (mm) are merged (trimesh's ``tol.merge``).
MERGE_DIGITS = 8
_CHUNK = 1 << 18  # rows per chunk: temporaries of a few MB, reused by the allocator
_MIX = (np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB), np.uint64(0x9E3779B97F4A7C15))


def _splitmix(z: np.ndarray) -> np.ndarray:
    """The splitmix64 finaliser, in place on a (k,) uint64 array (a bijection with full avalanche)."""
    z ^= z >> np.uint64(30)
    z *= _MIX[0]
    z ^= z >> np.uint64(27)
    z *= _MIX[1]
    z ^= z >> np.uint64(31)
    return z


def _row_hash(q: np.ndarray) -> np.ndarray:
    """(k,) uint64: a 64-bit hash of the rows of a (k, d) int64 array."""
    u = q.view(np.uint64)
    h = _splitmix(u[:, 0] + _MIX[2])
    for j in range(1, u.shape[1]):
        h ^= u[:, j]
        h = _splitmix(h)
    return h


def group_rows(rows, n: int | None = None) -> np.ndarray:
    """For each row, the index of the first row equal to it.

    Parameters
    ----------
    rows : callable or (k, d) int64
        The rows, or ``rows(sel) -> (len(sel), d) int64`` giving the rows selected
        by a slice or an index array (so that a large quantised copy never exists
        at once).
    n : int, optional
        Number of rows (required when ``rows`` is a callable).

    Returns
    -------
    (k,) int64
        ``first[i]`` is the smallest ``j`` with ``rows[j] == rows[i]``.

    Notes
    -----
    One sort: each row's 64-bit hash has its low bits replaced by the row's index,
    so sorting the packed keys groups rows of equal (truncated) hash with their
    indices ascending, and the first of a group is its smallest index. Every row
    is then compared with its group's first: rows of a group with a mismatch (a
    collision of the truncated hash) are grouped again exactly, among themselves
    (equal rows always share a group).
    """
    if not callable(rows):
        arr = np.ascontiguousarray(rows, dtype=np.int64)
        n = len(arr)
        rows = arr.__getitem__
    if n == 0:
        return np.zeros(0, np.int64)
    bits = max(1, (n - 1).bit_length())
    low = np.uint64((1 << bits) - 1)
    key = np.empty(n, np.uint64)

    def hashed(s: int, e: int, out: np.ndarray = key) -> None:  # (chunks: few large temporaries; two threads for a large mesh)
        k = out[s:e]
        k[:] = _row_hash(rows(slice(s, e)))
        k &= ~low
        k |= np.arange(s, e, dtype=np.uint64)

    for_chunks(hashed, n, _CHUNK)
    key.sort()
    order = np.bitwise_and(key, low).view(np.int64)
    key >>= np.uint64(bits)
    start = np.empty(n, bool)
    start[0] = True
    np.not_equal(key[1:], key[:-1], out=start[1:])
    heads = np.flatnonzero(start)
    gid = key.view(np.int64)  # the hashes are not needed any more: their buffer takes the group ids
    np.cumsum(start, out=gid)
    gid -= 1
    del start
    first = np.empty(n, np.int64)
    first[order] = order.take(heads).take(gid)  # the smallest index of each row's group
    del order, gid, heads, key
    # every row against its group's first, in file order (the first is usually close by)
    def mismatched(s: int, e: int) -> np.ndarray:
        a, b = rows(slice(s, e)), rows(first[s:e])
        ne = a[:, 0] != b[:, 0]
        for j in range(1, a.shape[1]):  # column by column: faster than a reduction along the short axis
            ne |= a[:, j] != b[:, j]
        return first[s + np.flatnonzero(ne)]

    bad = [x for x in for_chunks(mismatched, n, _CHUNK) if len(x)]
    if bad:
        _regroup(rows, first, np.unique(np.concatenate(bad)))
    return first


def _regroup(rows, first: np.ndarray, heads: np.ndarray) -> None:
    """Group exactly the rows whose group head is in ``heads`` (hash collisions), fixing ``first`` in place."""
    idx = np.flatnonzero(np.isin(first, heads))
    _, inv = np.unique(rows(idx), axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    low = np.full(int(inv.max()) + 1, len(first), np.int64)
    np.minimum.at(low, inv, idx)
    first[idx] = low[inv]


def _quantised(v: np.ndarray):
    scale = float(10**MERGE_DIGITS)

    def rows(sel) -> np.ndarray:
        return np.rint(np.asarray(v[sel], dtype=np.float64) * scale).astype(np.int64)

    return rows


def merge_vertices(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices whose coordinates agree to ``MERGE_DIGITS`` decimals.

    Parameters
    ----------
    vertices : (n, 3) float
        Checked by :func:`check_input` (finite, within ``MAX_COORD_MM``).
    faces : (m, 3) int64

    Returns
    -------
    vertices : (k, 3) float64
        One vertex per group of coincident *referenced* vertices, with the
        coordinates of its first member, numbered in order of first appearance.
    faces : (m, 3) int64
        The faces re-indexed.
    """
    n = len(vertices)
    used = np.zeros(n, bool)
    used[faces.ravel()] = True
    ids = None if used.all() else np.flatnonzero(used)
    sub = vertices if ids is None else vertices[ids]
    first = group_rows(_quantised(sub), len(sub))
    is_head = first == np.arange(len(sub))
    new_id = np.cumsum(is_head) - 1
    heads = np.flatnonzero(is_head)
    remap = new_id[first]
    if ids is not None:
        full = np.zeros(n, np.int64)
        full[ids] = remap
        remap = full
    v = np.ascontiguousarray(sub[heads], dtype=np.float64)
    return v, remap[faces]


def merge_soup(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`merge_vertices` of a triangle soup (an STL file's corners).

    Parameters
    ----------
    triangles : (m, 3, 3) float

    Returns
    -------
    vertices : (k, 3) float64
    faces : (m, 3) int64
    """
    flat = triangles.reshape(-1, 3)
    first = group_rows(_quantised(flat), len(flat))
    is_head = first == np.arange(len(flat))
    new_id = np.cumsum(is_head) - 1
    v = np.ascontiguousarray(flat[np.flatnonzero(is_head)], dtype=np.float64)
    return v, new_id[first].reshape(-1, 3)
