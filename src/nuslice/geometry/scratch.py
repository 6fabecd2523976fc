"""Scratch arrays for face-set operations, owned by one slicing run (never by the frozen mesh).

The wedge walk and the membership tests of the slicer run in O(faces touched) by
keeping one int64 entry per mesh face that is never cleared: generation stamps and
sparse-set positions (stale entries are rejected, not erased). Those arrays are
mutable state, so they belong to the run that uses them: the engine creates one
:class:`FaceScratch` per run; a caller without one gets a fresh one per call.
A FaceScratch is not shared between threads.

>>> import numpy as np
>>> s = FaceScratch(10)
>>> s.isin(np.array([1, 5, -1, 7]), np.array([5, 7])).tolist()
[False, True, False, True]
"""

from __future__ import annotations

import numpy as np

__all__ = ["FaceScratch", "unique_ids"]


def unique_ids(ids: np.ndarray) -> np.ndarray:
    """``np.unique(ids)`` for integer ids (sorted, no repeats), by one sort and a mask.

    The same array as ``np.unique`` (values and dtype), several times faster on the
    slicer's face-id sets: numpy 2's ``unique`` hashes before it sorts.

    Parameters
    ----------
    ids : (k,) int

    Returns
    -------
    (j,) int
        Sorted, without repeats.
    """
    s = np.sort(np.asarray(ids).reshape(-1))
    if len(s) < 2:
        return s
    keep = np.empty(len(s), bool)
    keep[0] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    return s if keep.all() else s[keep]


class FaceScratch:
    """Scratch arrays of one entry per face of a mesh with ``n_faces`` faces (allocated on first use)."""

    def __init__(self, n_faces: int) -> None:
        self.n_faces = int(n_faces)
        self._buffers: dict[str, np.ndarray] = {}
        self._gen = 0

    def _buffer(self, name: str) -> np.ndarray:
        """(m,) int64: a scratch array (one entry per face), created zeroed on first use."""
        buf = self._buffers.get(name)
        if buf is None:
            buf = self._buffers[name] = np.zeros(max(self.n_faces, 1), np.int64)
        return buf

    def stamps(self) -> tuple[np.ndarray, int]:
        """The stamp array and a fresh generation ``g``.

        Returns
        -------
        stamps : (m,) int64
            Every entry is below ``g`` (left over from earlier generations), so a
            caller may mark faces with ``g`` and ``g + 1`` without clearing.
        g : int
        """
        st = self._buffer("stamps")
        self._gen += 2
        return st, self._gen

    def label(self, ids: np.ndarray, values: np.ndarray, n: int) -> tuple[np.ndarray, int]:
        """Give the faces ``ids`` the labels ``values`` (in ``[0, n)``) until the next call.

        Returns ``(buf, base)``: a face ``f`` has label ``buf[f] - base`` when that lies
        in ``[0, n)``, and none otherwise (the bases of successive calls grow, so older
        labels come out negative).
        """
        buf = self._buffer("labels")
        base = self._label_base = getattr(self, "_label_base", 0) + int(n) + 1
        buf[np.asarray(ids, np.int64)] = base + np.asarray(values, np.int64)
        self._label_base += int(n)
        return buf, base

    def isin(self, query: np.ndarray, ids: np.ndarray) -> np.ndarray:
        """``np.isin(query, ids)`` for face ids, in O(len(query) + len(ids)) without sorting.

        Parameters
        ----------
        query : (q,) int
            Face ids (negative ids, e.g. the ``-1`` ends of open chains, give False).
        ids : (k,) int
            Face ids in ``[0, m)``.

        Returns
        -------
        (q,) bool
        """
        query = np.asarray(query, dtype=np.int64)
        st, g = self.stamps()
        st[np.asarray(ids, dtype=np.int64)] = g
        ok = (query >= 0) & (query < self.n_faces)
        return ok & (st.take(np.where(ok, query, 0)) == g)

    def first_occurrences(self, ids: np.ndarray) -> np.ndarray:
        """``ids`` without repeats (one occurrence of each kept), in O(len(ids)) without a sort.

        Parameters
        ----------
        ids : (k,) int
            Face ids in ``[0, m)``.

        Returns
        -------
        (j,) int64
        """
        ids = np.asarray(ids, dtype=np.int64)
        if len(ids) < 2:
            return ids
        buf = self._buffer("first")
        r = np.arange(len(ids))
        buf[ids] = r
        return ids[buf.take(ids) == r]

    def local_positions(self, ids: np.ndarray, query: np.ndarray) -> np.ndarray:
        """Position of each ``query`` face id in the array ``ids``, -1 where it is absent.

        A sparse-set lookup through a scratch array of one entry per
        face: O(len(ids) + len(query)), no sort and no clearing (stale entries are
        rejected by checking ``ids[pos] == query``).

        Parameters
        ----------
        ids : (k,) int
            Face ids (if one repeats, one of its positions is given).
        query : (q,) int
            Face ids to look up; negative ids give -1.

        Returns
        -------
        (q,) int64
        """
        ids = np.asarray(ids, dtype=np.int64)
        query = np.asarray(query, dtype=np.int64)
        buf = self._buffer("positions")
        k = len(ids)
        buf[ids] = np.arange(k)
        valid = query >= 0
        p = buf.take(np.where(valid, query, 0))
        ok = valid & (p >= 0) & (p < k)
        ok[ok] = ids.take(p[ok]) == query[ok]
        return np.where(ok, p, -1)
