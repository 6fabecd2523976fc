"""Canonical loops: the same solid gives the same section, whatever the order of its faces and vertices.

A section's loops come out of the mesh's topology, so their order and each
closed loop's first point would follow the face ids. :func:`canonical_section`
makes both a property of the geometry alone, invariant under any renumbering of
faces and vertices and under rigid motions:

* each closed loop starts at its point farthest from the loop's mean point,
  near-ties broken by the geometry of the whole section (:func:`canonical_starts`);
  ties left after that are rotational symmetries of the loop about its own
  centre, for which the sampler spaces its samples so that every tied start gives
  the same samples; the direction of travel is already geometric (material on
  the left seen from the tip of the plane normal);
* loops are ordered closed first, then by decreasing enclosed area, then by
  decreasing perimeter (open chains by decreasing length).

:func:`canonical_starts` gives the start index alone (the sampler starts there).
"""

from __future__ import annotations

import numpy as np

from ..tolerances import CANON_RTOL

__all__ = ["canonical_section", "canonical_starts", "loop_sizes"]


def _loop_ids(offsets: np.ndarray) -> np.ndarray:
    return np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))


def _row_norms(x: np.ndarray) -> np.ndarray:
    """(k,) float: ``np.linalg.norm(x, axis=1)`` of (k, 3) rows, bit for bit (the same sum of squares
    in the same order)."""
    q = x[:, 0] * x[:, 0]
    q += x[:, 1] * x[:, 1]
    q += x[:, 2] * x[:, 2]
    return np.sqrt(q, out=q)


def _segment_lengths(points: np.ndarray, offsets: np.ndarray, closed: np.ndarray) -> np.ndarray:
    n = len(points)
    nxt = np.arange(1, n + 1)
    ends = offsets[1:] - 1
    ok = offsets[1:] > offsets[:-1]
    nxt[ends[ok]] = np.where(closed[ok], offsets[:-1][ok], ends[ok])
    return _row_norms(points[nxt] - points) if n else np.zeros(0)


def _loop_max(offsets: np.ndarray, lab: np.ndarray, counts: np.ndarray):
    """``x (p,) -> (l,)``: each loop's largest value (``-inf`` for an empty loop; NaN if it holds one).

    ``np.maximum.at`` from ``-inf``, or the same maxima by one ``reduceat`` over the loops
    when none is empty (a maximum does not depend on the order it is taken in).
    """
    if len(counts) and counts.min() > 0:
        starts = offsets[:-1]
        return lambda x: np.maximum.reduceat(x, starts)

    def at(x: np.ndarray) -> np.ndarray:
        best = np.full(len(counts), -np.inf)
        np.maximum.at(best, lab, x)
        return best

    return at


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of (k, 3) float rows, bit for bit (the same products and differences), without its copies."""
    out = np.empty_like(a)
    tmp = np.empty(len(a))
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        np.multiply(a[:, j], b[:, k], out=out[:, i])
        np.multiply(a[:, k], b[:, j], out=tmp)
        out[:, i] -= tmp
    return out


def canonical_starts(points: np.ndarray, offsets: np.ndarray, closed: np.ndarray, normal=None, *, ties: bool = False):
    """(l,) int: the index, within each loop, of its canonical first point (0 for open chains and empty loops).

    The start is the point farthest from the loop's mean point ``m``; near-ties
    (within ``CANON_RTOL`` of the loop's size) go to the point farthest from the
    mean ``g`` of all the section's points, then to the one with the largest
    ``((p - m) x (g - m)) . normal`` (which tells mirror images apart), then to the
    longest outgoing segment. Ties left after that are rotational symmetries of a
    loop about its own centre (a cylinder's circle); ``ties=True`` also returns
    their count, so that a sampler can space its samples to respect the symmetry.
    Among them the lexicographically smallest point is taken (renumbering the mesh
    then changes nothing, bit for bit).

    Parameters
    ----------
    points : (p, 3) float
        The loops' points, loop after loop.
    offsets : (l + 1,) int
    closed : (l,) bool
    normal : (3,) float, optional
        The plane normal (the mirror tie-break is skipped without it).

    Returns
    -------
    starts : (l,) int
    count : (l,) int
        Only with ``ties=True``: the number of candidates still tied.
    """
    nl = len(offsets) - 1
    out = np.zeros(nl, np.int64)
    cnt = np.ones(nl, np.int64)
    if nl == 0 or len(points) == 0:
        return (out, cnt) if ties else out
    counts = np.diff(offsets)
    lab = _loop_ids(offsets)
    loop_max = _loop_max(offsets, lab, counts)
    mean = np.zeros((nl, 3))
    np.add.at(mean, lab, points)
    mean /= np.maximum(counts, 1)[:, None]
    ml = mean[lab]
    rel = points - ml
    g = points.mean(axis=0)
    r = np.sqrt(np.einsum("ij,ij->i", rel, rel))
    size = np.maximum(loop_max(r), 0.0)
    sl = size[lab]
    tol = CANON_RTOL * sl
    keys = [r, _row_norms(points - g)]
    if normal is not None:
        keys.append(_cross(rel, g - ml) @ np.asarray(normal, dtype=float) / np.maximum(sl, 1e-300))
    keys.append(_segment_lengths(points, offsets, closed))
    cand = np.ones(len(points), bool)
    for k in keys:  # successive tie-breaks among the candidates left
        best = loop_max(np.where(cand, k, -np.inf))
        cand &= k >= best[lab] - tol
    # the last tie-break, among symmetric images: the lexicographically smallest point. Not invariant
    # under rotations (nothing can tell symmetric images apart), but it makes a renumbered mesh give
    # the same start, hence the same samples in the same order, bit for bit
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
    return (out, cnt) if ties else out


def loop_sizes(points: np.ndarray, offsets: np.ndarray, closed: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(area, length)``: each loop's enclosed area about ``normal`` (absolute; 0 for open chains) and its length."""
    nl = len(offsets) - 1
    if nl == 0:
        return np.zeros(0), np.zeros(0)
    lab = _loop_ids(offsets)
    seg = _segment_lengths(points, offsets, closed)
    length = np.bincount(lab, weights=seg, minlength=nl)
    n = len(points)
    nxt = np.arange(1, n + 1)
    ends = offsets[1:] - 1
    ok = offsets[1:] > offsets[:-1]
    nxt[ends[ok]] = np.where(closed[ok], offsets[:-1][ok], ends[ok])
    p0 = points[np.minimum(offsets[:-1], max(n - 1, 0))][lab]
    c = np.cross(points - p0, points[nxt] - p0) @ np.asarray(normal, dtype=float)
    area = 0.5 * np.abs(np.bincount(lab, weights=c, minlength=nl))
    area[~closed] = 0.0
    return area, length


def canonical_section(sec):
    """``sec`` with every closed loop rolled to its canonical start and the loops in canonical order.

    Each point keeps its face and edge (the face of the segment starting at it),
    so the invariants of :class:`~nuslice.geometry.section.Section` hold.
    """
    from_type = type(sec)
    nl = sec.n_loops
    if nl == 0:
        return sec
    offsets, closed = sec.offsets, sec.closed
    counts = np.diff(offsets)
    starts = canonical_starts(sec.points, offsets, closed, sec.plane.normal)
    area, length = loop_sizes(sec.points, offsets, closed, sec.plane.normal)
    scale = max(float(length.max()), 1e-300)
    # ties within the tolerance keep the order they came in (stable sort on quantised keys)
    q = lambda x: np.round(x / (CANON_RTOL * scale * scale), 0)  # noqa: E731
    ql = np.round(length / (CANON_RTOL * scale), 0)
    first = sec.points[np.minimum(offsets[:-1] + starts, max(len(sec.points) - 1, 0))]
    # last keys, for loops tied in size (mirror images): their first points, lexicographically
    order = np.lexsort((first[:, 2], first[:, 1], first[:, 0], -ql, -q(area), ~closed))
    new_counts = counts[order]
    new_offsets = np.concatenate([[0], np.cumsum(new_counts)]).astype(np.int64)
    lab = _loop_ids(new_offsets)
    j = np.arange(len(sec.points)) - new_offsets[:-1][lab]
    src_loop = order[lab]
    take = offsets[:-1][src_loop] + (j + starts[src_loop]) % np.maximum(counts[src_loop], 1)
    if np.array_equal(take, np.arange(len(take))):
        return sec
    return from_type(sec.plane, sec.points[take], new_offsets, sec.faces[take], sec.edges[take], closed[order])
