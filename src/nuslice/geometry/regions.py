"""Grouping the loops of a section into regions: an outer loop and its holes.

Orientation convention: seen from the tip of the plane normal, an outer loop runs
counter-clockwise (positive signed area in the plane's ``(u, v)`` axes) and a hole
clockwise. Nesting depth decides what a loop is: depth 0 and every even depth is an
outer loop (an island inside a hole starts a new region), odd depth is a hole,
belonging to the smallest loop that contains it.
"""

from __future__ import annotations

import numpy as np

from ..tolerances import CULL_RTOL
from .section import Section

__all__ = ["signed_areas", "classify_loops", "inside_loops", "nesting_closure", "orient_regions"]


def signed_areas(sec: Section) -> np.ndarray:
    """(l,) float: signed area of every loop about the plane normal (0 for open chains)."""
    if sec.n_loops == 0:
        return np.zeros(0)
    p2 = sec.plane.to_2d(sec.points)
    nxt = sec.next_index()
    ok = nxt >= 0
    cross = np.zeros(len(p2))
    cross[ok] = p2[ok, 0] * p2[nxt[ok], 1] - p2[nxt[ok], 0] * p2[ok, 1]
    area = 0.5 * np.add.reduceat(cross, sec.offsets[:-1]) if len(p2) else np.zeros(sec.n_loops)
    area[~sec.closed] = 0.0
    return area


#: Box pairs tested at once by :func:`nesting_closure` (bounds its temporaries to a few MB).
BOX_TESTS = 1 << 20


def nesting_closure(sec: Section, seeds: np.ndarray) -> np.ndarray:
    """(l,) bool: the closed loops that may nest with ``seeds`` (l,) bool, transitively.

    A loop inside another lies inside its bounding box, so two loops whose boxes
    (in the plane's axes) do not meet never nest. Starting from the closed seed
    loops, every closed loop whose box meets a box already taken is taken, until
    nothing changes: no loop outside the answer contains, or lies inside, a loop
    of it. :func:`classify_loops` limited to these loops (``among``) gives every
    one of them the hole flag and region of the whole section.

    The boxes newly taken are tested against the loops not taken yet, in blocks of
    at most :data:`BOX_TESTS` pairs: memory stays bounded on a section of many
    thousand loops (the time is at most quadratic in the loops, as before).
    """
    closed = np.flatnonzero(sec.closed)
    out = np.zeros(sec.n_loops, bool)
    take = np.asarray(seeds, bool)[closed]
    if not take.any() or take.all():
        out[closed[take]] = True
        return out
    p2 = sec.plane.to_2d(sec.points)
    lo, hi = np.minimum.reduceat(p2, sec.offsets[:-1], axis=0)[closed], np.maximum.reduceat(p2, sec.offsets[:-1], axis=0)[closed]
    tol = CULL_RTOL * float(np.abs(p2).max(initial=1.0))  # (rounding never separates boxes that touch)
    front, rest = np.flatnonzero(take), np.flatnonzero(~take)
    while len(front) and len(rest):  # the loops taken last against those not taken yet
        hit = np.zeros(len(rest), bool)
        up, down = hi[rest] + tol, lo[rest] - tol
        step = max(1, BOX_TESTS // len(rest))
        for s in range(0, len(front), step):
            f = front[s : s + step]
            meet = (lo[f, None, :] <= up[None, :, :]) & (hi[f, None, :] >= down[None, :, :])
            hit |= (meet[:, :, 0] & meet[:, :, 1]).any(axis=0)
        front, rest = rest[hit], rest[~hit]
        take[front] = True
    out[closed[take]] = True
    return out


def inside_loops(sec: Section, loops: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(k,) bool: whether each of ``points`` (k, 3), taken in the plane, lies inside one of the closed ``loops`` of ``sec``."""
    import shapely

    pts = np.asarray(points, float).reshape(-1, 3)
    out = np.zeros(len(pts), bool)
    if len(pts) == 0:
        return out
    p2, q2 = sec.plane.to_2d(sec.points), sec.plane.to_2d(pts)
    for i in np.asarray(loops, np.int64).reshape(-1):
        ring = p2[sec.offsets[i] : sec.offsets[i + 1]]
        near = ~out & np.all((q2 >= ring.min(axis=0)) & (q2 <= ring.max(axis=0)), axis=1)
        if not near.any() or len(ring) < 3:
            continue
        poly = shapely.Polygon(ring)
        if not poly.is_valid:
            poly = shapely.make_valid(poly)
        out[near] = shapely.contains_xy(poly, q2[near, 0], q2[near, 1])
    return out


def classify_loops(sec: Section, among: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Find holes and regions.

    ``among`` (l,) bool limits the work to those loops (a set closed under
    nesting, see :func:`nesting_closure`): the others are left as outer loops of
    their own region.

    Returns
    -------
    hole : (l,) bool
        Whether each loop is a hole (odd nesting depth). Open chains are never holes.
    region : (l,) int
        Region id of each loop: the index of its outer loop. Outer loops and open
        chains are their own region.
    area : (l,) float
        Signed area of each loop as walked (before any re-orientation).
    """
    import shapely

    n = sec.n_loops
    area = signed_areas(sec)
    hole = np.zeros(n, bool)
    region = np.arange(n)
    closed = np.flatnonzero(sec.closed if among is None else sec.closed & among)
    if len(closed) <= 1:
        return hole, region, area
    p2 = sec.plane.to_2d(sec.points)
    polys = []
    reps = []
    for i in closed:
        ring = p2[sec.offsets[i] : sec.offsets[i + 1]]
        poly = shapely.Polygon(ring)
        if not poly.is_valid:
            poly = shapely.make_valid(poly)
        polys.append(poly)
        try:
            rp = poly.representative_point()
            reps.append((rp.x, rp.y))
        except Exception:  # pragma: no cover - degenerate ring
            reps.append(tuple(ring[0]))
    polys_arr = np.array(polys, dtype=object)
    shapely.prepare(polys_arr)
    reps = np.asarray(reps)
    absa = np.abs(area[closed])
    m = len(closed)
    # contains[j, i]: loop j contains loop i
    contains = np.zeros((m, m), bool)
    for j in range(m):
        cand = absa < absa[j]
        if cand.any():
            contains[j, cand] = shapely.contains_xy(polys_arr[j], reps[cand, 0], reps[cand, 1])
    depth = contains.sum(axis=0)
    hole_c = depth % 2 == 1
    hole[closed] = hole_c
    for ii in np.flatnonzero(hole_c):
        parents = np.flatnonzero(contains[:, ii] & (depth == depth[ii] - 1))
        if len(parents):
            region[closed[ii]] = closed[parents[np.argmin(absa[parents])]]
    return hole, region, area


def orient_regions(sec: Section, among: np.ndarray | None = None) -> tuple[Section, np.ndarray, np.ndarray]:
    """Reorient loops to the convention (outer counter-clockwise, holes clockwise).

    Returns the re-oriented section, ``hole`` (l,) bool and ``region`` (l,) int.
    On a closed, outward-oriented mesh the section already follows the convention
    and nothing is reversed. With ``among`` (see :func:`classify_loops`) only those
    loops are classified and re-oriented; the others keep their walking order.
    """
    hole, region, area = classify_loops(sec, among)
    wrong = sec.closed & (((area < 0) & ~hole) | ((area > 0) & hole))
    if among is not None:
        wrong &= among
    if wrong.any():
        sec = sec.reversed_loops(wrong)
    return sec, hole, region
