"""The walk of a tree's front between two planes, through edges that pass between them.

:func:`~nuslice.slicing.connectivity.flood` links two faces through any shared edge.
On a coarse mesh two long faces of different branches may both reach between two
planes while the edge they share lies far below (in the crotch of a Y): a front of
a tree would walk into its sibling. :func:`wedge_flood` links two faces only through
a shared edge some point of which lies above the lower plane and below the upper.
"""

from __future__ import annotations

import numpy as np

from ..geometry.graph import components
from ..geometry.index import vertex_dots
from ..geometry.mesh import Mesh
from ..geometry.plane import Plane
from ..geometry.scratch import FaceScratch, unique_ids

__all__ = ["WEDGE_COMPONENTS_MAX", "WEDGE_MAX_ROUNDS", "link_components", "wedge_flood", "wedge_test", "wedge_walk"]

#: Breadth-first rounds after which :func:`wedge_flood` labels the connected components of
#: the whole allowed set at once instead (a deep walk, e.g. along thin faces, pays a few
#: small numpy calls per round; a shallow one, the usual band round a loop, stays cheap).
WEDGE_MAX_ROUNDS = 16
#: Up to this many allowed faces :func:`wedge_flood` labels the components at once.
WEDGE_COMPONENTS_MAX = 5_000
#: The next corner of each corner of a face (``np.roll(x, -1, axis=1)`` as one gather).
_NEXT = np.array([1, 2, 0])


def link_components(link: np.ndarray, pos: np.ndarray, k: int) -> tuple[int, np.ndarray]:
    """Connected components of ``k`` faces linked through their edges.

    Parameters
    ----------
    link : (k, 3) bool
        Whether edge ``j`` of face ``i`` links it to the face at position ``pos[i, j]``.
    pos : (k, 3) int
        Positions (in ``[0, k)``) of the neighbours.
    k : int

    Returns
    -------
    n : int
    labels : (k,) int
        As :func:`scipy.sparse.csgraph.connected_components` (undirected) gives them (:func:`~nuslice.geometry.graph.components`).
    """
    rows = np.repeat(np.arange(k), 3)[link.ravel()]
    return components(rows, pos[link], k)


def _segment_meets(a0, a1, b0, b1, pad: float) -> np.ndarray:
    """Whether segments with end values ``a`` (to a lower plane) and ``b`` (to an upper plane) have a point with ``a >= -pad`` and ``b <= pad``.

    An end inside passes at once; one with both ends below the lower plane (``a < -pad``)
    or both above the upper one (``b > pad``) fails at once (no point of it can pass:
    the interval test's own answer, without its rounding); the interval test runs only
    for the segments left (a long edge from below the wedge to above it).
    """
    out = ((a0 >= -pad) & (b0 <= pad)) | ((a1 >= -pad) & (b1 <= pad))
    rest = ~out
    if rest.any():
        rest &= _may_cross(a0, a1, b0, b1, pad)
    if not rest.any():
        return out
    a0, a1, b0, b1 = a0[rest], a1[rest], b0[rest], b1[rest]
    lo = np.zeros(a0.shape)
    hi = np.ones(a0.shape)
    ok = np.ones(a0.shape, bool)
    for v0, v1, sign in ((a0, a1, 1.0), (b0, b1, -1.0)):
        # sign * v(t) >= -pad with v(t) = v0 + t (v1 - v0)
        c0, dc = sign * v0 + pad, sign * (v1 - v0)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -c0 / dc
        lo = np.where(dc > 0, np.maximum(lo, t), lo)
        hi = np.where(dc < 0, np.minimum(hi, t), hi)
        ok &= (dc != 0) | (c0 >= 0)
    out[rest] = ok & (lo <= hi)
    return out


def _may_cross(a0, a1, b0, b1, pad: float) -> np.ndarray:
    """Whether a segment (end values as in :func:`_segment_meets`) is neither wholly below the lower plane nor wholly above the upper."""
    return ((a0 >= -pad) | (a1 >= -pad)) & ((b0 <= pad) | (b1 <= pad))


def wedge_flood(
    mesh: Mesh, lower: Plane, upper: Plane, allowed: np.ndarray, seeds: np.ndarray, *, pad: float = 0.0, scratch: FaceScratch | None = None
) -> np.ndarray:
    """Faces of ``allowed`` connected to ``seeds`` through shared edges that pass between the planes.

    :func:`flood` links two allowed faces through any shared edge; on a coarse mesh
    two long faces of different branches can both reach between the planes while
    their shared edge lies far below (in the crotch). Here an edge links its faces
    only when some point of it lies above ``lower`` and below ``upper`` (within
    ``pad``), so a front's walk stays on its own branch.

    A breadth-first walk like :func:`flood` (it touches only the faces it reaches and
    their neighbours; the edge test is made for the walk's frontier only), handing
    over to connected components after ``WEDGE_MAX_ROUNDS`` rounds.

    Returns
    -------
    (r,) int
        Sorted face ids reached.
    """
    allowed = np.asarray(allowed, dtype=np.int64).reshape(-1)
    seeds = np.asarray(seeds, dtype=np.int64).reshape(-1)
    if len(allowed) == 0 or len(seeds) == 0:
        return np.zeros(0, np.int64)
    if len(allowed) <= WEDGE_COMPONENTS_MAX:
        return _wedge_components(mesh, lower, upper, allowed, seeds, pad, scratch)
    sc = scratch if scratch is not None else FaceScratch(mesh.n_faces)
    st, g = sc.stamps()
    st[allowed] = g
    seeds = seeds[(seeds >= 0) & (seeds < mesh.n_faces)]
    front = sc.first_occurrences(seeds[st.take(seeds) == g])
    st[front] = g + 1
    parts = [front]
    nbrs = mesh.face_neighbors
    ol, ou = float(lower.origin @ lower.normal), float(upper.origin @ upper.normal)
    rounds = 0
    while len(front):
        if rounds >= WEDGE_MAX_ROUNDS:
            return _wedge_components(mesh, lower, upper, allowed, seeds, pad, scratch)
        tri = mesh.corners(front)
        a = vertex_dots(tri, lower.normal) - ol
        b = vertex_dots(tri, upper.normal) - ou
        ok = _segment_meets(a, a[:, _NEXT], b, b[:, _NEXT], pad)
        nb = nbrs.take(front, axis=0)
        nb = nb[ok & (nb >= 0)]
        nb = nb[st.take(nb) == g]
        if len(nb) == 0:
            break
        front = sc.first_occurrences(nb)
        st[front] = g + 1
        parts.append(front)
        rounds += 1
    out = np.concatenate(parts)
    out.sort()
    return out


def _wedge_components(
    mesh: Mesh, lower: Plane, upper: Plane, allowed: np.ndarray, seeds: np.ndarray, pad: float, scratch: FaceScratch | None = None
) -> np.ndarray:
    """:func:`wedge_flood` by connected components of the whole allowed set (small sets and deep walks); sorted.

    With ``scratch`` the neighbours are looked up by sparse-set positions (no binary search).
    """
    allowed = unique_ids(allowed)
    k = len(allowed)
    tri = mesh.corners(allowed)
    a = vertex_dots(tri, lower.normal) - float(lower.origin @ lower.normal)
    b = vertex_dots(tri, upper.normal) - float(upper.origin @ upper.normal)
    edge_ok = _segment_meets(a, a[:, _NEXT], b, b[:, _NEXT], pad)
    nb = mesh.face_neighbors.take(allowed, axis=0)
    if scratch is not None:
        pos = scratch.local_positions(allowed, nb)
        link = (pos >= 0) & edge_ok
    else:
        pos = np.minimum(np.searchsorted(allowed, nb), k - 1)
        link = (nb >= 0) & (allowed[pos] == nb) & edge_ok
    _, lab = link_components(link, pos, k)
    sp = np.searchsorted(allowed, seeds)
    sp = sp[(sp < k) & (allowed[np.minimum(sp, k - 1)] == seeds)]
    if len(sp) == 0:
        return np.zeros(0, np.int64)
    good = np.zeros(lab.max() + 1, bool)
    good[lab[sp]] = True
    return allowed[good[lab]]



def _edge_links(a: np.ndarray, b: np.ndarray, pad: float) -> np.ndarray:
    """(k, 3) bool: whether edge ``j`` of each face (corner ``j`` to ``j + 1``) passes between the planes.

    :func:`_segment_meets` on each edge, taken both ways round (the edge as its own
    face sees it and as the face across it does), so the two faces of an edge always
    agree: the test of the undirected graph of :func:`_wedge_components`.
    """
    an, bn = a[:, _NEXT], b[:, _NEXT]
    ins = (a >= -pad) & (b <= pad)
    link = ins | ins[:, _NEXT]
    rest = ~link
    if rest.any():  # most edges left are wholly below or wholly above the wedge: no interval test for them
        rest &= _may_cross(a, an, b, bn, pad)
    if rest.any():
        a0, a1, b0, b1 = a[rest], an[rest], b[rest], bn[rest]
        k = len(a0)
        both = _segment_meets(np.concatenate([a0, a1]), np.concatenate([a1, a0]), np.concatenate([b0, b1]), np.concatenate([b1, b0]), pad)
        link[rest] = both[:k] | both[k:]  # one call for both ways round (the same elementwise tests)
    return link


def wedge_test(mesh: Mesh, lower: Plane, upper: Plane, faces: np.ndarray, pad: float, mask: np.ndarray | None):
    """The test of ``between_faces(..., opposite=False)`` on ``faces``, and their corner distances.

    The same elementwise arithmetic as :func:`~nuslice.slicing.connectivity.between_faces`
    (so the same answer for every face), plus ``mask``. Returns ``(ok, a, b)``: (k,)
    bool and the (k, 3) distances of the corners to ``lower`` and ``upper``.
    """
    tri = mesh.corners(faces)
    a = vertex_dots(tri, lower.normal) - float(lower.origin @ lower.normal)
    b = vertex_dots(tri, upper.normal) - float(upper.origin @ upper.normal)
    a1 = np.maximum(np.maximum(a[:, 0], a[:, 1]), a[:, 2])
    b0 = np.minimum(np.minimum(b[:, 0], b[:, 1]), b[:, 2])
    ok = (a1 >= -pad) & (b0 < 0)
    if mask is not None:
        ok &= mask.take(faces)
    return ok, a, b


#: A walk still going after this many breadth-first rounds, with at most
#: ``WALK_COMPONENTS_MAX`` candidate faces from the spatial index, tests them all and
#: labels their components at once, as :func:`wedge_flood` does.
WALK_EARLY_ROUNDS = 16
WALK_COMPONENTS_MAX = 20_000
#: Breadth-first rounds of :func:`wedge_walk` before it labels whole superblocks of the
#: spatial index at once (most walks, a band round a loop, end within a few rounds).
WALK_ROUNDS = 24


def wedge_walk(
    mesh: Mesh,
    lower: Plane,
    upper: Plane,
    seeds: np.ndarray,
    *,
    pad: float = 0.0,
    scratch: FaceScratch | None = None,
    mask: np.ndarray | None = None,
    goal: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """:func:`wedge_flood` over the faces between the planes, tested only where the walk goes.

    Equal to ``wedge_flood(mesh, lower, upper, allowed, seeds, pad=pad)`` with
    ``allowed = between_faces(mesh, lower, upper, pad=pad, opposite=False)`` (limited
    to ``mask``, (m,) bool, when given), as connected components of the faces
    between the planes linked through edges that pass between them (the undirected
    graph of :func:`_wedge_components`: an edge is tested both ways round). The
    between test is made only near the walk, so the cost follows the faces reached,
    never the mesh nor the whole region between two tilted planes (which, on a
    branched part, takes in other branches).

    A breadth-first walk; one still going after ``WALK_EARLY_ROUNDS`` rounds with at
    most ``WALK_COMPONENTS_MAX`` candidate faces from the spatial index tests them
    all and labels their components at once. Otherwise, after ``WALK_ROUNDS`` rounds, a deeper walk goes on by
    superblocks of the spatial index: every face of the superblocks its frontier
    leads into is tested, and the components of what is between the planes there
    are labelled at once (few rounds however deep the walk).

    ``goal``, ``(faces, groups)`` with ``groups`` (k,) int in ``[0, g)``: the walk may
    stop as soon as it has reached a face of every group (e.g. the loops of a plane,
    when only which loops it reaches matters); the answer is then a part of the
    full one that holds a face of each group. Without it, or when some group is not
    reached, it is the full answer.

    Returns
    -------
    (r,) int
        Sorted face ids reached.
    """
    seeds = np.asarray(seeds, dtype=np.int64).reshape(-1)
    seeds = seeds[(seeds >= 0) & (seeds < mesh.n_faces)]
    if len(seeds) == 0:
        return np.zeros(0, np.int64)
    sc = scratch if scratch is not None else FaceScratch(mesh.n_faces)
    done = _Goal(sc, goal)
    st, g = sc.stamps()
    st, _ = sc.stamps()  # g: reached; g + 1: not between the planes; g + 2: between, not reached yet
    front = sc.first_occurrences(seeds)
    ok, a, b = wedge_test(mesh, lower, upper, front, pad, mask)
    st[front[~ok]] = g + 1
    front, a, b = front[ok], a[ok], b[ok]
    st[front] = g
    parts = [front]
    nbrs = mesh.face_neighbors
    for r in range(WALK_ROUNDS):
        if len(front) == 0 or done(front):
            front = front[:0]
            break
        if r == WALK_EARLY_ROUNDS:  # a deep walk: with few candidates, label them all at once
            index = mesh.face_index
            blocks = index.wedge_blocks(lower, upper, pad=pad)
            if len(blocks) * index.block_size <= WALK_COMPONENTS_MAX:
                cand = index.faces_of(blocks)
                allowed = cand[wedge_test(mesh, lower, upper, cand, pad, mask)[0]]
                return _wedge_components(mesh, lower, upper, allowed, seeds, pad, sc) if len(allowed) else allowed
        nb = nbrs.take(front, axis=0)
        nb = nb[_edge_links(a, b, pad) & (nb >= 0)]
        nb = nb[st.take(nb) < g]
        if len(nb) == 0:
            front = nb
            break
        nb = sc.first_occurrences(nb)
        ok, a, b = wedge_test(mesh, lower, upper, nb, pad, mask)
        st[nb[~ok]] = g + 1
        front, a, b = nb[ok], a[ok], b[ok]
        st[front] = g
        parts.append(front)
    if len(front) and not done(front):
        parts.append(_walk_blocks(mesh, lower, upper, front, a, b, pad, mask, sc, st, g, done))
    out = np.concatenate(parts)
    out.sort()
    return out


class _Goal:
    """``goal(faces)``: whether, with ``faces`` reached too, a face of every group of a walk's goal is reached."""

    def __init__(self, sc: FaceScratch, goal) -> None:
        self.n = 0
        if goal is not None and len(goal[0]):
            groups = np.asarray(goal[1], np.int64)
            self.n = int(groups.max()) + 1
            self.buf, self.base = sc.label(goal[0], groups, self.n)
            self.hit = np.zeros(self.n, bool)
            self.hit[np.setdiff1d(np.arange(self.n), groups)] = True  # groups with no face: nothing to reach

    def __call__(self, faces: np.ndarray) -> bool:
        if self.n == 0:
            return False
        v = self.buf.take(faces) - self.base
        self.hit[v[(v >= 0) & (v < self.n)]] = True
        return bool(self.hit.all())


def _walk_blocks(mesh, lower, upper, front, a, b, pad, mask, sc, st, g, done) -> np.ndarray:
    """The rest of :func:`wedge_walk` from ``front`` (reached, stamped ``g``), by superblocks; the faces it adds.

    Each round tests every untested face of the superblocks the frontier leads into
    (those of their blocks whose bounds can pass) and labels the components of the
    frontier, the faces found between the planes and the ones left open from
    earlier rounds: the components that hold a frontier face are reached. Only
    faces with a link to a face not tested yet go on: as the frontier, if reached;
    as open faces, if not (a component with no such link can never be reached).
    """
    index = mesh.face_index
    fsb = index.face_superblock()
    sb_done = np.zeros(len(index.super_center), bool)
    nbrs = mesh.face_neighbors

    def pending(nb, link):  # (k,) bool: a link to a face of a superblock not tested yet
        q = link & (nb >= 0)
        nq = nb[q]
        q[q] = (st.take(nq) < g) & ~sb_done.take(fsb.take(nq))
        return q.any(axis=1)

    nb = nbrs.take(front, axis=0)
    link = _edge_links(a, b, pad) & (nb >= 0)
    zi, zl = np.zeros((0, 3), np.int64), np.zeros((0, 3), bool)
    open_, onb, olink = np.zeros(0, np.int64), zi, zl  # between the planes, not reached (stamped g + 2)
    out = []
    while len(front):
        todo = nb[link]
        todo = todo[st.take(todo) < g]
        new_sb = unique_ids(fsb.take(todo))
        new_sb = new_sb[~sb_done[new_sb]]
        if len(new_sb) == 0:
            break
        sb_done[new_sb] = True
        cand = index.superblock_faces(new_sb, lower, upper, pad)
        cand = cand[st.take(cand) < g]
        ok, ca, cb = wedge_test(mesh, lower, upper, cand, pad, mask)
        st[cand[~ok]] = g + 1
        cand = cand[ok]
        st[cand] = g + 2
        cnb = nbrs.take(cand, axis=0)
        clink = _edge_links(ca[ok], cb[ok], pad) & (cnb >= 0)
        # the components of the frontier, the open faces and the new ones
        ids = np.concatenate([front, open_, cand])
        inb, ilink = np.concatenate([nb, onb, cnb]), np.concatenate([link, olink, clink])
        pos = sc.local_positions(ids, inb)
        _, lab = link_components(ilink & (pos >= 0), pos, len(ids))
        nf = len(front)
        good = np.zeros(lab.max() + 1, bool)
        good[lab[:nf]] = True
        hit = good[lab]
        hit[:nf] = False
        st[ids[hit]] = g
        out.append(ids[hit])
        if done(ids[hit]):
            break
        go = pending(inb, ilink)
        live = np.zeros(len(good), bool)
        live[lab[go]] = True
        rest = ~hit & live[lab]
        rest[:nf] = False
        nxt = hit & go
        front, nb, link = ids[nxt], inb[nxt], ilink[nxt]
        open_, onb, olink = ids[rest], inb[rest], ilink[rest]
    return np.concatenate(out) if out else np.zeros(0, np.int64)
