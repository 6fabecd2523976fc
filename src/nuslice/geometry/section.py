"""Plane sections of a triangle mesh, assembled from mesh topology.

Tie rule (half-open)
--------------------
A vertex whose signed distance to the plane is ``>= -bias - PLANE_SNAP_RTOL * scale``
counts as *above* the plane, any other vertex as *below* (a vertex within that hair
below the plane is on it: a face lying in the plane stays in it whatever the rounding
of a rigid motion of the part). An edge is crossed when its two vertices are on
different sides; a face is crossed when its vertices are not all on one side, and
then exactly two of its half-edges are crossed: one going up (below -> above) and one
going down (above -> below). A vertex exactly on the plane is therefore never a
special case: it is above, and so is a face lying in the plane (it produces no
segment). ``bias > 0`` takes the section a hair *below* the plane, so that a face
lying in the plane is on the side of the material beneath it (the top of a layer);
``bias < 0`` takes it a hair above (the base of a part standing on the plane).

Loops
-----
Every crossed face gives one segment, from the point on its down half-edge to the
point on its up half-edge. The next segment is the one of the face whose down
half-edge is this face's up half-edge: loops are walked through shared *edge ids*,
never by comparing coordinates. The crossing point of an edge is computed from the
edge itself (its sorted vertex pair), so both faces of the edge agree on it exactly.

On a closed, outward-oriented mesh this orientation puts the material on the left
of the direction of travel seen from the tip of the plane normal: outer loops run
counter-clockwise about the normal and holes clockwise. Chains that end on a mesh
boundary (open meshes only) are returned open.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .canonical import canonical_section
from .index import vertex_dots
from ..tolerances import PLANE_SNAP_RTOL, SNAP_RTOL, TINY_LOOP
from .mesh import Mesh, coerce_mesh
from .plane import Plane

__all__ = ["Section", "chain_by_topology", "make_lines", "make_loops", "section", "slice_facets"]


@dataclass(frozen=True, eq=False)
class Section:
    """The loops where a plane cuts a mesh, as ragged arrays.

    Attributes
    ----------
    plane : Plane
        The cutting plane.
    points : (p, 3) float
        All loop points, loop after loop, in walking order. A closed loop's first
        point is not repeated at its end.
    offsets : (l + 1,) int
        Loop ``i`` is ``points[offsets[i]:offsets[i + 1]]``.
    faces : (p,) int
        Mesh face of the segment that starts at each point (for a closed loop the
        last segment wraps to the first point). ``-1`` for the last point of an open
        chain.
    edges : (p,) int
        Mesh edge each point lies on.
    closed : (l,) bool
        Whether each loop is closed.

    Every array is read-only.

    Examples
    --------
    A plane that misses the mesh gives an empty section:

    >>> import trimesh
    >>> from nuslice.geometry import Mesh, Plane, section
    >>> m = Mesh.from_trimesh(trimesh.creation.box())
    >>> section(m, Plane([0, 0, 5], [0, 0, 1])).n_loops
    0
    >>> section(m, Plane([0, 0, 0], [0, 0, 1])).n_loops
    1
    """

    plane: Plane
    points: np.ndarray
    offsets: np.ndarray
    faces: np.ndarray
    edges: np.ndarray
    closed: np.ndarray

    def __post_init__(self) -> None:
        for a in (self.points, self.offsets, self.faces, self.edges, self.closed):
            a.setflags(write=False)

    @property
    def n_loops(self) -> int:
        return int(len(self.offsets) - 1)

    def __len__(self) -> int:
        return self.n_loops

    def loop(self, i: int) -> np.ndarray:
        """(k, 3) float: the points of loop ``i``."""
        return self.points[self.offsets[i] : self.offsets[i + 1]]

    def loop_faces(self, i: int) -> np.ndarray:
        """(k,) int: the face of each segment of loop ``i``."""
        return self.faces[self.offsets[i] : self.offsets[i + 1]]

    def next_index(self) -> np.ndarray:
        """(p,) int: index of the following point (wrapping in closed loops, -1 at the end of an open chain)."""
        nxt = np.arange(1, len(self.points) + 1)
        ends = self.offsets[1:] - 1
        nxt[ends] = np.where(self.closed, self.offsets[:-1], -1)
        return nxt

    def segment_lengths(self) -> np.ndarray:
        """(p,) float: length of the segment starting at each point (0 at an open end)."""
        nxt = self.next_index()
        ok = nxt >= 0
        out = np.zeros(len(self.points))
        out[ok] = np.linalg.norm(self.points[nxt[ok]] - self.points[ok], axis=1)
        return out

    def subset(self, loops) -> Section:
        """A new section with only the loops ``loops`` (indices or a boolean mask), in that order."""
        sel = np.asarray(loops)
        idx = np.flatnonzero(sel) if sel.dtype == bool else sel.astype(np.int64).reshape(-1)
        counts = np.diff(self.offsets)[idx]
        offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        take = np.concatenate([np.arange(self.offsets[i], self.offsets[i + 1]) for i in idx]) if len(idx) else np.zeros(0, np.int64)
        return Section(self.plane, self.points[take], offsets, self.faces[take], self.edges[take], self.closed[idx])

    def reversed_loops(self, mask) -> Section:
        """A new section in which the loops selected by ``mask`` run the other way.

        The face of each segment follows its segment, so the invariant "segment ``j``
        lies on ``faces[j]``" holds after the reversal. A closed loop keeps its
        first point (its canonical start).
        """
        mask = np.asarray(mask, dtype=bool)
        pts, fcs, eds = self.points.copy(), self.faces.copy(), self.edges.copy()
        for i in np.flatnonzero(mask):
            a, b = self.offsets[i], self.offsets[i + 1]
            if self.closed[i]:
                # p0, p[n-1], ..., p1: the segment from p0 to p[n-1] is the old last one, and so on
                order = np.concatenate([[0], np.arange(b - a - 1, 0, -1)]).astype(np.int64)
                p, e, f = pts[a:b][order], eds[a:b][order], fcs[a:b][::-1].copy()
            else:
                p, f, e = pts[a:b][::-1].copy(), fcs[a:b][::-1].copy(), eds[a:b][::-1].copy()
                # reversed, segment j runs from p[j] to p[j+1], which was the segment of the old point p[j+1]
                f = np.concatenate([f[1:], [-1]])
            pts[a:b], fcs[a:b], eds[a:b] = p, f, e
        return Section(self.plane, pts, self.offsets, fcs, eds, self.closed)

    @classmethod
    def empty(cls, plane: Plane) -> Section:
        return cls(plane, np.zeros((0, 3)), np.zeros(1, np.int64), np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, bool))


def _walk(nxt: np.ndarray) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """Label the chains and cycles of a successor map and rank their nodes, by pointer doubling.

    Parameters
    ----------
    nxt : (k,) int
        Successor of each node, -1 at the end of a chain; injective on its
        non-negative values, so the nodes form disjoint simple chains and cycles.

    Returns
    -------
    n : int
        Number of structures (the weak components of the graph).
    label : (k,) int64
        Structure of each node, ``0 .. n - 1``.
    closed : (n,) bool
        Whether each structure is a cycle.
    rank : (k,) int64
        Steps from each node to the end of its structure: to the tail of a chain;
        for a cycle, to the end of the chain obtained by cutting the cycle just
        before its smallest node (which gets rank ``len - 1`` and starts the loop).

    Notes
    -----
    ``ceil(log2 k)`` vectorised rounds; each doubles the window of nodes ahead
    that every node summarises: the smallest node in it and the steps to that
    node, and the steps to the chain's tail (a tail points to itself). No Python
    loop over nodes, no sparse matrices.
    """
    k = len(nxt)
    if k == 0:
        z = np.zeros(0, np.int64)
        return 0, z, np.zeros(0, bool), z
    nodes = np.arange(k)
    ptr = np.where(nxt >= 0, nxt, nodes)
    low = nodes.copy()
    dist = np.zeros(k, np.int64)  # steps to the first occurrence of ``low`` ahead
    rank = (nxt >= 0).astype(np.int64)  # steps to the tail (chains)
    step = 1
    for _ in range(max(1, int(k - 1).bit_length())):
        lp = low.take(ptr)
        better = lp < low
        dist = np.where(better, dist.take(ptr) + step, dist)
        low = np.where(better, lp, low)
        rank += rank.take(ptr)
        ptr = ptr.take(ptr)
        step *= 2
    in_chain = nxt.take(ptr) < 0  # a chain node now points at its tail
    raw = np.where(in_chain, ptr, low)  # tail of a chain, smallest node of a cycle
    present = np.zeros(k, bool)
    present[raw] = True
    ids = np.cumsum(present) - 1
    lab = ids.take(raw)
    n = int(ids[-1] + 1)
    closed = np.zeros(n, bool)
    closed[lab[~in_chain]] = True
    length = np.bincount(lab, minlength=n).take(lab)
    rank = np.where(in_chain, rank, (dist - 1) % length)
    return n, lab, closed, rank


def _half_edge_tables() -> tuple[np.ndarray, np.ndarray]:
    """(8,) int64 each: for a side code (bit j: corner j above), the first half-edge going up / down.

    Half-edge ``k`` runs from corner ``k`` to corner ``k + 1``; it goes up when its
    start is below and its end above. Codes 0 and 7 (not crossed) map to 0.
    """
    up, down = np.zeros(8, np.int64), np.zeros(8, np.int64)
    for c in range(1, 7):
        a = [(c >> j) & 1 for j in range(3)]
        up[c] = next(k for k in range(3) if not a[k] and a[(k + 1) % 3])
        down[c] = next(k for k in range(3) if a[k] and not a[(k + 1) % 3])
    return up, down


_UP_K, _DOWN_K = _half_edge_tables()


@dataclass(frozen=True, eq=False)
class _Facets:
    """The faces a plane crosses (stage 1), in face-id order.

    ``faces`` (k,) the crossed face ids; ``up``, ``down`` (k,) the edge id of each
    face's up half-edge (below -> above) and down half-edge.
    """

    faces: np.ndarray
    up: np.ndarray
    down: np.ndarray


@dataclass(frozen=True, eq=False)
class _Chains:
    """The loops and open chains of the segments (stage 3), in output order.

    ``seq`` (k,) the nodes (crossed faces) in output order; ``structure`` (k,) the
    output structure of each node of ``seq``; ``closed`` (n,) and ``counts`` (n,)
    per output structure; ``n`` the number of structures.
    """

    seq: np.ndarray
    structure: np.ndarray
    closed: np.ndarray
    counts: np.ndarray
    n: int


def slice_facets(mesh: Mesh, plane: Plane, *, faces: np.ndarray | None = None, bias: float = 0.0) -> _Facets | None:
    """Stage 1: the faces ``plane`` crosses and their up and down edges (``None`` if there are none).

    Classifies every vertex by the half-open tie rule (module docstring) and reads
    each crossed face's up and down half-edge from a table of its side code.
    """
    # a vertex within PLANE_SNAP_RTOL of the part's size below the plane is on it (above):
    # the tie rule must not depend on the rounding of a rigid motion (a flat face in a layer plane)
    thr = float(plane.origin @ plane.normal) - bias - PLANE_SNAP_RTOL * mesh.scale
    if faces is None:
        # every vertex once, then its side looked up per face corner
        above = (vertex_dots(mesh.vertices, plane.normal) >= thr)[mesh.faces]
        cand = None
    else:
        cand = np.asarray(faces, dtype=np.int64).reshape(-1)
        if len(cand) == 0:
            return None
        # per face corner: no np.unique over the candidates' vertices; the same
        # elementwise dot as above, so a vertex is classified identically
        above = vertex_dots(mesh.corners(cand), plane.normal) >= thr
    # side code of each face, bit j set when corner j is above: 0 and 7 are not crossed
    code = above[:, 0].view(np.uint8) + 2 * above[:, 1].view(np.uint8) + 4 * above[:, 2].view(np.uint8)
    crossing = (code != 0) & (code != 7)
    if not crossing.any():
        return None
    if cand is None:
        cf = np.flatnonzero(crossing)
        code = code[cf]
    else:
        cf = cand[crossing]
        code = code[crossing]
        # candidate sets come in any order (blocks of a spatial index): order the
        # crossed faces by id, so the result does not depend on the candidates
        o = np.argsort(cf, kind="stable")
        cf, code = cf[o], code[o]
    # the up half-edge (below -> above) and the down one of each crossed face, by table
    fe = mesh.face_edges.take(cf, axis=0).ravel()
    r3 = 3 * np.arange(len(cf))
    return _Facets(cf, fe.take(r3 + _UP_K.take(code)), fe.take(r3 + _DOWN_K.take(code)))


def make_lines(facets: _Facets) -> np.ndarray:
    """Stage 2: link the segments: (k,) int, the successor of each crossed face, -1 at a chain's end.

    The successor of a face is the face whose down edge is its up edge (shared edge
    ids, never coordinates). On a non-manifold edge the first claimant wins, so the
    map stays injective.
    """
    up_e, down_e = facets.up, facets.down
    k = len(up_e)
    order = np.argsort(down_e, kind="stable")
    ds = down_e[order]
    pos = np.searchsorted(ds, up_e)
    pos_c = np.minimum(pos, k - 1)
    hit = (pos < k) & (ds[pos_c] == up_e)
    nxt = np.where(hit, order[pos_c], -1)
    tgt = nxt[nxt >= 0]
    if len(tgt) and np.bincount(tgt, minlength=k).max() > 1:
        src = np.flatnonzero(nxt >= 0)
        _, first = np.unique(nxt[src], return_index=True)
        keep = np.zeros(len(src), bool)
        keep[first] = True
        nxt[src[~keep]] = -1
    return nxt


def chain_by_topology(nxt: np.ndarray, faces: np.ndarray) -> _Chains:
    """Stage 3: the loops and open chains of the successor map, in output order.

    Structures are the weak components of the successor graph (:func:`_walk`),
    ordered closed first, then by their smallest face id (determinism); the nodes
    of each run in walking order.
    """
    n_struct, lab, is_closed_struct, rank = _walk(nxt)
    counts = np.bincount(lab, minlength=n_struct)
    struct_key = np.full(n_struct, np.iinfo(np.int64).max)
    np.minimum.at(struct_key, lab, faces)
    struct_order = np.lexsort((struct_key, ~is_closed_struct))
    # every structure at once (no Python loop over loops): nodes in output order
    srank = np.empty(n_struct, np.int64)
    srank[struct_order] = np.arange(n_struct)
    seq = np.lexsort((-rank, srank[lab]))
    return _Chains(seq, srank[lab[seq]], is_closed_struct[struct_order], counts[struct_order], n_struct)


def _edge_points(mesh: Mesh, plane: Plane, bias: float, eids: np.ndarray) -> np.ndarray:
    """(k, 3) float: where the (biased) plane crosses the edges ``eids``.

    Interpolated from the edge's endpoint below the plane towards the one above (an
    order of the geometry, not of the vertex ids, so renumbering the vertices gives
    the same bits); an endpoint on the plane is returned exactly.
    """
    ab = mesh.edges.take(eids, axis=0)
    pa, pb = mesh.vertices.take(ab[:, 0], axis=0), mesh.vertices.take(ab[:, 1], axis=0)
    da = (pa - plane.origin) @ plane.normal + bias
    db = (pb - plane.origin) @ plane.normal + bias
    swap = db < da  # make a the lower endpoint
    pa, pb = np.where(swap[:, None], pb, pa), np.where(swap[:, None], pa, pb)
    da, db = np.where(swap, db, da), np.where(swap, da, db)
    den = da - db
    t = np.divide(da, den, out=np.zeros_like(da), where=den != 0)
    t = np.clip(t, 0.0, 1.0)
    p = pa + t[:, None] * (pb - pa)
    # an endpoint within the snap distance of the plane is on it (slice_facets): returned exactly
    snap = PLANE_SNAP_RTOL * mesh.scale
    return np.where((np.abs(db) <= snap)[:, None], pb, np.where((np.abs(da) <= snap)[:, None], pa, p))


def _successors(cnt: np.ndarray, closed: np.ndarray, n_points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(start, last, succ)``: each structure's first and last point, each point's successor (cyclic when closed)."""
    start = np.cumsum(cnt) - cnt
    last = start + cnt - 1
    succ = np.arange(1, n_points + 1)
    ok = cnt > 0
    succ[last[ok]] = np.where(closed[ok], start[ok], last[ok])
    return start, last, succ


def make_loops(mesh: Mesh, plane: Plane, facets: _Facets, chains: _Chains, *, bias: float = 0.0) -> Section:
    """Stage 4: the loop points, with repeated points merged and slivers dropped.

    Each node gives the point on its down edge; an open chain ends with the point
    on its tail's up edge. A point equal to its successor is dropped; closed loops
    with fewer than three points or a mean width (area / perimeter) below
    ``TINY_LOOP`` times the part's size are left out.
    """
    cf, up_e, down_e = facets.faces, facets.up, facets.down
    seq, closed_s, cnt, n_struct = chains.seq, chains.closed, chains.counts, chains.n
    P, F, E, S = _edge_points(mesh, plane, bias, down_e)[seq], cf[seq], down_e[seq], chains.structure
    if not closed_s.all():
        open_s = np.flatnonzero(~closed_s)
        ends = np.cumsum(cnt)[open_s]  # insert after each open chain's last node
        tails = seq[ends - 1]
        # one call per chain (open meshes only): a batched product may round differently
        tail_pts = np.vstack([_edge_points(mesh, plane, bias, up_e[t : t + 1]) for t in tails])
        P = np.insert(P, ends, tail_pts, axis=0)
        F = np.insert(F, ends, -1)
        E = np.insert(E, ends, up_e[tails])
        S = np.insert(S, ends, open_s)
        cnt = cnt + ~closed_s
    # merge consecutive repeated points: drop a point equal to its successor (cyclic
    # in a closed loop; an open chain keeps its last point)
    start, last, succ = _successors(cnt, closed_s, len(P))
    # (within SNAP_RTOL of the part's size: the edges meeting at a vertex the plane passes
    # through, up to rounding, give one point, never a zero-length segment)
    keep = np.einsum("ij,ij->i", P - P[succ], P - P[succ]) > (SNAP_RTOL * mesh.scale) ** 2
    keep[last[~closed_s]] = True
    if not keep.all():
        P, F, E, S = P[keep], F[keep], E[keep], S[keep]
        cnt = np.bincount(S, minlength=n_struct)
        start, last, succ = _successors(cnt, closed_s, len(P))
    valid = np.where(closed_s, cnt >= 3, cnt >= 2)
    if valid.any() and closed_s[valid].any():
        # a sliver (the plane touches a vertex or runs along an edge) encloses no
        # area: its mean width, area / perimeter, is below the tolerance
        p0 = P[np.minimum(start, len(P) - 1)][S]
        c = np.cross(P - p0, P[succ] - p0) @ plane.normal
        area = 0.5 * np.abs(np.bincount(S, weights=c, minlength=n_struct))
        perimeter = np.bincount(S, weights=np.linalg.norm(P[succ] - P, axis=1), minlength=n_struct)
        valid &= ~closed_s | (area > TINY_LOOP * mesh.scale * perimeter)
    if not valid.any():
        return Section.empty(plane)
    if not valid.all():
        el = valid[S]
        P, F, E = P[el], F[el], E[el]
        cnt = cnt[valid]
    offsets = np.concatenate([[0], np.cumsum(cnt)]).astype(np.int64)
    return Section(plane, P, offsets, F.astype(np.int64), E.astype(np.int64), closed_s[valid].astype(bool))


def section(mesh: Mesh, plane: Plane, *, faces: np.ndarray | None = None, bias: float = 0.0) -> Section:
    """Intersect ``mesh`` with ``plane``.

    The work is done in named stages (PrusaSlicer's ``TriangleMeshSlicer`` is the
    model): :func:`slice_facets` (which faces the plane crosses) ->
    :func:`make_lines` (link the segments through shared edges) ->
    :func:`chain_by_topology` (loops and open chains, in order) ->
    :func:`make_loops` (points, repeated points merged, slivers dropped).

    Parameters
    ----------
    mesh : Mesh or trimesh.Trimesh
        The mesh to cut.
    plane : Plane
        The cutting plane.
    faces : (k,) int, optional
        Only these faces are considered (a culled candidate set, in any order, e.g.
        from :meth:`~nuslice.geometry.index.FaceIndex.near_plane`: it must contain
        every face the plane crosses, or the loops come out open). All faces when
        omitted. A candidate set that holds every crossed face gives exactly the
        section of the whole mesh.
    bias : float
        Vertices with signed distance ``>= -bias`` count as above (see the module's
        tie rule): the section is that of the plane moved by ``-bias`` along its
        normal, and its points lie on that moved plane, within ``|bias|`` of
        ``plane``.

    Returns
    -------
    Section
        Closed loops, then open chains (only where the mesh has a boundary), in the
        canonical order of :mod:`nuslice.geometry.canonical` (by decreasing area;
        each closed loop starts at its point farthest from its mean point), so the
        same solid gives the same section whatever the order of its faces and
        vertices.
        Closed loops with fewer than three distinct points, or whose mean width
        (area / perimeter) is below ``TINY_LOOP`` times the part's size (the plane
        only touches the mesh at a vertex or along an edge), are left out; consecutive repeated points (plane through a
        vertex) are merged.
    """
    mesh = coerce_mesh(mesh)
    facets = slice_facets(mesh, plane, faces=faces, bias=bias)
    if facets is None:
        return Section.empty(plane)
    chains = chain_by_topology(make_lines(facets), facets.faces)
    # loop order and start points from the geometry, not the face ids (geometry.canonical)
    return canonical_section(make_loops(mesh, plane, facets, chains, bias=bias))
