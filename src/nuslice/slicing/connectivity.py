"""Which loops of a new plane belong to the layer (docs/algorithm-notes.md, "The pitfalls", 1).

A tilted plane also cuts distant parts of a bent or branched solid. A loop of the
new plane belongs to the layer only if it is connected to the previous layer's
loops through the part's surface *between the two planes*: the faces that have a
point between the planes, walked by face adjacency from the faces the previous
loops lie on. The holes of a kept region are kept with it (a cavity that starts
between the planes is not surface-connected to the outer wall, but it is part of
the same section region).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..geometry.bounds import bounds_of
from ..geometry.index import vertex_dots
from ..geometry.mesh import Mesh, face_components
from ..geometry.plane import Plane
from ..geometry.regions import classify_loops, inside_loops, nesting_closure
from ..geometry.scratch import FaceScratch, unique_ids
from ..geometry.section import Section, section
from ..parallel import executor
from .wedge import link_components, wedge_flood, wedge_walk

__all__ = ["band_components", "band_faces", "between_faces", "flood", "reachable_faces", "section_and_reach", "wedge_flood"]


def between_faces(mesh: Mesh, lower: Plane, upper: Plane, *, faces: np.ndarray | None = None, pad: float = 0.0, opposite: bool = True) -> np.ndarray:
    """Faces that may hold a point between two planes.

    Parameters
    ----------
    mesh : Mesh
    lower, upper : Plane
        Plane ``i`` and plane ``i + 1``.
    faces : (k,) int, optional
        Candidate faces in any order (all when omitted), e.g. from
        :meth:`~nuslice.geometry.index.FaceIndex.between`; any superset of the
        faces that pass gives the same answer.
    pad : float
        Tolerance added to both planes.
    opposite : bool
        Also count the opposite wedge, below ``lower`` and above ``upper`` (where
        the planes cross). Branch-wise slicing leaves it out: material there would
        have a negative thickness, and it links a branch to its sibling through the
        crotch below.

    Returns
    -------
    (j,) int
        Face ids (a subset of ``faces``, in its order) whose vertices reach above ``lower`` and
        below ``upper`` (or, where the planes cross, below ``lower`` and above
        ``upper``). The test is on vertex ranges, so it is conservative: it never
        misses a face that truly has a point between the planes.
    """
    if faces is None:
        cand = np.arange(mesh.n_faces)
        a = (vertex_dots(mesh.vertices, lower.normal) - float(lower.origin @ lower.normal))[mesh.faces]
        b = (vertex_dots(mesh.vertices, upper.normal) - float(upper.origin @ upper.normal))[mesh.faces]
    else:
        cand = np.asarray(faces, dtype=np.int64).reshape(-1)
        if len(cand) == 0:
            return cand
        # per face corner, with the same elementwise dot as the full path (identical tests)
        corners = mesh.corners(cand)  # (k, 3, 3); take is much faster than [] here
        a = vertex_dots(corners, lower.normal) - float(lower.origin @ lower.normal)
        b = vertex_dots(corners, upper.normal) - float(upper.origin @ upper.normal)
    # min / max over the three corners as two elementwise ops (a reduction over a
    # length-3 axis is several times slower)
    a0 = np.minimum(np.minimum(a[:, 0], a[:, 1]), a[:, 2])
    a1 = np.maximum(np.maximum(a[:, 0], a[:, 1]), a[:, 2])
    b0 = np.minimum(np.minimum(b[:, 0], b[:, 1]), b[:, 2])
    b1 = np.maximum(np.maximum(b[:, 0], b[:, 1]), b[:, 2])
    # the upper plane follows the section's tie rule (a vertex is below it when its
    # distance is < 0): a face lying in the upper plane (the underside of an arm)
    # does not join the loops under it, a face the section crosses always counts
    ok = (a1 >= -pad) & (b0 < 0)
    if opposite:
        ok |= (a0 <= pad) & (b1 >= 0)
    return cand[ok]


def band_faces(mesh: Mesh, plane: Plane, low: float, high: float, *, faces: np.ndarray | None = None) -> np.ndarray:
    """Faces whose vertex range along ``plane``'s normal meets ``[low, high]``.

    Parameters
    ----------
    mesh : Mesh
    plane : Plane
    low, high : float
        Signed distances to ``plane``.
    faces : (k,) int, optional
        Candidate faces in any order (all when omitted), e.g. from
        :meth:`~nuslice.geometry.index.FaceIndex.band`.

    Returns
    -------
    (j,) int
        Face ids (a subset of ``faces``, sorted when ``faces`` is omitted) with
        ``max(d) >= low`` and ``min(d) <= high``, ``d`` the signed distances of
        their vertices.
    """
    off = float(plane.origin @ plane.normal)
    if faces is None:
        cand = np.arange(mesh.n_faces)
        d = (vertex_dots(mesh.vertices, plane.normal) - off)[mesh.faces]
    else:
        cand = np.asarray(faces, dtype=np.int64).reshape(-1)
        if len(cand) == 0:
            return cand
        d = vertex_dots(mesh.corners(cand), plane.normal) - off
    d0 = np.minimum(np.minimum(d[:, 0], d[:, 1]), d[:, 2])
    d1 = np.maximum(np.maximum(d[:, 0], d[:, 1]), d[:, 2])
    return cand[(d1 >= low) & (d0 <= high)]


#: Breadth-first rounds after which :func:`flood` hands over to connected components
#: (a walk that deep is a long thin strip; labelling all allowed faces at once is
#: then cheaper than many small rounds).
FLOOD_MAX_ROUNDS = 256


def flood(mesh: Mesh, allowed: np.ndarray, seeds: np.ndarray, *, sort: bool = True, scratch: FaceScratch | None = None) -> np.ndarray:
    """Faces of ``allowed`` connected to ``seeds`` through edges between allowed faces.

    Parameters
    ----------
    allowed : (k,) int
        Face ids the walk may enter, in any order.
    seeds : (s,) int
        Face ids to start from; seeds not in ``allowed`` are ignored.

    sort : bool
        Sort the answer (the default); ``False`` leaves it in walk order, which
        saves a sort where only the set matters.
    scratch : FaceScratch, optional
        The run's scratch arrays (a fresh one when omitted: correct, but it costs
        an O(m) allocation per call).

    Returns
    -------
    (r,) int
        Face ids reached (a subset of ``allowed``, no repeats), sorted unless
        ``sort=False``.

    Notes
    -----
    A vectorised breadth-first walk from the seeds, with "allowed" and "visited"
    kept as generation stamps in the run's scratch array (no per-call O(m)
    allocation when the run passes its ``scratch``, no sort of ``allowed``): it only touches the
    faces it reaches and their neighbours. Parts of ``allowed`` not connected to
    the seeds cost nothing beyond the stamping. After ``FLOOD_MAX_ROUNDS`` rounds
    it finishes with connected components over the allowed faces instead.
    """
    allowed = np.asarray(allowed, dtype=np.int64).reshape(-1)
    seeds = np.asarray(seeds, dtype=np.int64).reshape(-1)
    if len(allowed) == 0 or len(seeds) == 0:
        return np.zeros(0, np.int64)
    index = scratch if scratch is not None else FaceScratch(mesh.n_faces)
    st, g = index.stamps()  # st[f] == g: allowed, not visited; == g + 1: visited
    st[allowed] = g
    seeds = seeds[(seeds >= 0) & (seeds < mesh.n_faces)]
    front = index.first_occurrences(seeds[st.take(seeds) == g])
    st[front] = g + 1
    parts = [front]
    nbrs = mesh.face_neighbors
    rounds = 0
    while len(front):
        if rounds >= FLOOD_MAX_ROUNDS:
            return _flood_components(mesh, allowed, seeds, index)
        nb = nbrs.take(front, axis=0).ravel()
        nb = nb[nb >= 0]
        nb = nb[st.take(nb) == g]
        if len(nb) == 0:
            break
        front = index.first_occurrences(nb)
        st[front] = g + 1
        parts.append(front)
        rounds += 1
    out = np.concatenate(parts)
    if sort:
        out.sort()
    return out


def _flood_components(mesh: Mesh, allowed: np.ndarray, seeds: np.ndarray, index: FaceScratch) -> np.ndarray:
    """:func:`flood` by connected components of the whole allowed set (for deep walks)."""
    _, lab = face_components(mesh, allowed, positions=lambda ids: index.local_positions(allowed, ids))
    sp = index.local_positions(allowed, seeds)
    seeds_in = sp[sp >= 0]
    if len(seeds_in) == 0:
        return np.zeros(0, np.int64)
    good = np.zeros(lab.max() + 1, bool)
    good[lab[seeds_in]] = True
    out = np.sort(allowed[good[lab]])
    if len(out) > 1 and not np.all(out[1:] != out[:-1]):
        out = np.unique(out)  # ``allowed`` had repeats
    return out


def reachable_faces(
    mesh: Mesh,
    lower: Plane,
    upper: Plane,
    seeds: np.ndarray,
    *,
    faces: np.ndarray | None = None,
    pad: float = 0.0,
    scratch: FaceScratch | None = None,
    opposite: bool = True,
) -> np.ndarray:
    """Faces between ``lower`` and ``upper`` connected to the ``seeds`` (the previous loops' faces)."""
    allowed = between_faces(mesh, lower, upper, faces=faces, pad=pad, opposite=opposite)
    return flood(mesh, allowed, seeds, scratch=scratch) if opposite else wedge_flood(mesh, lower, upper, allowed, seeds, pad=pad, scratch=scratch)


#: With ``NUSLICE_THREADS=1`` in the environment, meshes with at least this many
#: faces compute a trial plane's section on a second thread while this one walks
#: the wedge (numpy releases the GIL in the large array operations). It is off by
#: default: on the 2-core benchmark machine the kernels alone overlap (about 25 %
#: less wall time for sections + wedges of the 4M-face tube), but inside the
#: slicing loop the hand-over and the GIL between the many small numpy calls ate
#: the gain (0-5 %, within noise, at 1M and 4M faces); see docs/performance.md.
PARALLEL_MIN_FACES = 200_000

def _executor() -> ThreadPoolExecutor | None:
    """The worker thread of :mod:`nuslice.parallel` with ``NUSLICE_THREADS=1``, else None."""
    return executor() if os.environ.get("NUSLICE_THREADS", "0") == "1" else None


def section_and_reach(
    mesh: Mesh,
    plane: Plane,
    previous: Plane,
    seeds: np.ndarray,
    *,
    pad: float = 0.0,
    scratch: FaceScratch | None = None,
    opposite: bool = True,
    near: bool = False,
) -> tuple[Section, np.ndarray]:
    """The section of a trial plane and the faces its layer reaches, from the spatial index.

    Equal to ``section(mesh, plane)`` and ``reachable_faces(mesh, previous, plane,
    seeds, pad=pad)``, each computed only from the candidate faces the mesh's
    :class:`~nuslice.geometry.index.FaceIndex` returns for the plane and for the
    wedge between the planes. With ``NUSLICE_THREADS=1``, on meshes of
    ``PARALLEL_MIN_FACES`` faces or more, the section runs on a second thread
    while this one walks the wedge (same results).

    Parameters
    ----------
    mesh : Mesh
    plane, previous : Plane
        The trial plane ``i + 1`` and the previous layer's plane ``i``.
    seeds : (s,) int
        Faces of the previous layer's loops.
    pad : float
        Tolerance of the wedge test.
    scratch : FaceScratch, optional
        The run's scratch arrays (see :func:`flood`).
    opposite : bool
        Passed to :func:`between_faces`; False also walks with :func:`wedge_flood`
        (edges between the planes only), as branch-wise slicing does.
    near : bool
        With ``opposite=False``: section only the faces near the walk (several
        fronts: the plane crosses other branches too); same loops.

    Returns
    -------
    sec : Section
    reached : (r,) int64
        Face ids, no repeats, in no particular order (test membership with
        :meth:`~nuslice.geometry.scratch.FaceScratch.isin`).
    """
    index = mesh.face_index
    mesh.face_edges, mesh.face_neighbors  # built here, not raced by two threads

    def cut() -> Section:
        return section(mesh, plane, faces=index.near_plane(plane))

    if not opposite:  # a front of a tree: its walk first, then the section (only near it with several fronts)
        reached = wedge_walk(mesh, previous, plane, seeds, pad=pad, scratch=scratch)
        if near:
            return _section_near(mesh, plane, reached, pad, scratch), reached
        return section(mesh, plane, faces=index.near_plane(plane)), reached
    pool = _executor() if mesh.n_faces >= PARALLEL_MIN_FACES else None
    job = pool.submit(cut) if pool is not None else None
    allowed = between_faces(mesh, previous, plane, faces=index.between(previous, plane, pad=pad), pad=pad)
    reached = flood(mesh, allowed, seeds, sort=False, scratch=scratch)
    sec = job.result() if job is not None else cut()
    return sec, reached


def _section_near(mesh: Mesh, plane: Plane, reached: np.ndarray, pad: float, scratch: FaceScratch | None) -> Section:
    """The section of ``plane`` from the faces near the box of ``reached`` (the whole section if need be).

    The loops a front keeps touch the faces its walk reached; an accepted layer's
    loops lie on reached faces altogether, so the box around them holds every face
    of those loops and of the holes inside them. Faces are kept by their centroid,
    the box grown by the mesh's largest face radius (so no face reaching into it is
    left out). A loop the box cuts comes out open: a neighbouring branch's loop
    passing the box is dropped when :func:`_drop_open` shows that it cannot change
    the regions kept; otherwise (a trial plane whose loops leave the walk) the whole
    section is taken.
    """
    index = mesh.face_index
    if len(reached):
        cen = mesh.face_centroids
        grow = mesh.face_radius + pad
        lo, hi = bounds_of(cen.take(reached, axis=0))  # column by column (a (k, 3) reduction is slow)
        lo, hi = lo - 2 * grow, hi + 2 * grow
        # only the blocks near the plane that meet the box are read (not the plane's whole section)
        count, cand = index.near_plane_in_box(plane, lo, hi)
        if count > max(64, 2 * len(reached)):
            cc = cen.take(cand, axis=0)
            inside = (cc[:, 0] >= lo[0]) & (cc[:, 0] <= hi[0])  # the box test a column at a time
            for j in (1, 2):
                inside &= (cc[:, j] >= lo[j]) & (cc[:, j] <= hi[j])
            kept = cand[inside]
            if len(kept) < count:  # else these are all of the plane's candidates
                sec = section(mesh, plane, faces=kept)
                if bool(np.all(sec.closed)) or not mesh.closed:
                    return sec
                sec = _drop_open(sec, reached, scratch)
                if sec is not None:
                    return sec
    return section(mesh, plane, faces=index.near_plane(plane))


def _drop_open(sec: Section, reached: np.ndarray, scratch: FaceScratch | None) -> Section | None:
    """``sec`` without its open chains when the regions :func:`~nuslice.slicing.cut.keep_connected` keeps stay the same; else None.

    ``sec`` is a closed mesh's section from the faces in a box, ``reached`` the
    walk's faces (all inside the box). The loops kept are the regions of the
    loops on reached faces ("hit" loops). An open chain is a piece of a loop
    that leaves the box; leaving it out changes nothing kept when

    * it is not hit (a hit loop must be whole);
    * every hit loop runs as its nesting without the chains says (counter-clockwise
      outer loops, clockwise holes): on a closed, outward-oriented mesh a loop directly inside
      another runs the other way, so a hit loop enclosed by a dropped loop (the
      hole of a region whose outer loop leaves the box) would show as an outer
      loop running clockwise. A hit loop at even depth inside dropped loops is
      an outer loop either way;
    * its first point lies outside the outer loop of every kept region: a hole
      of that region lies wholly inside it (the loops of a closed mesh do not cross).
    """
    sc = scratch if scratch is not None else FaceScratch(int(max(sec.faces.max(initial=0), reached.max(initial=0))) + 1)
    touch = sc.isin(sec.faces, reached).astype(np.int8)
    hit = np.maximum.reduceat(touch, sec.offsets[:-1]).astype(bool) if len(touch) else np.zeros(sec.n_loops, bool)
    if (hit & ~sec.closed).any() or not hit.any():
        return None
    out = sec.subset(np.flatnonzero(sec.closed))
    firsts = sec.points[sec.offsets[:-1][~sec.closed]]
    hit = hit[sec.closed]
    hole, region, area = classify_loops(out, nesting_closure(out, hit))
    if ((area[hit] < 0) != hole[hit]).any():
        return None
    if inside_loops(out, unique_ids(region[hit]), firsts).any():
        return None
    return out


def band_components(mesh: Mesh, plane: Plane, low: float, high: float, seeds: np.ndarray, mask: np.ndarray | None = None):
    """The surface in the band ``low <= d <= high`` above ``plane`` reached from ``seeds``, in pieces.

    Faces pass when their vertex range meets the band; two faces are linked only
    through a shared edge that itself meets the band (on a coarse mesh two long
    faces of different branches share an edge far below the band: that does not
    link them here).

    Returns
    -------
    faces : (k,) int
        Sorted face ids reached (the seeds included).
    n : int
        Number of pieces.
    labels : (k,) int
        Piece of each face.
    """
    near = band_faces(mesh, plane, low, high, faces=mesh.face_index.band(plane, low, high))
    if mask is not None:
        near = near[mask[near]]
    faces = unique_ids(np.concatenate([near, seeds]))
    k = len(faces)
    if k == 0:
        return faces, 0, np.zeros(0, np.int64)
    d = plane.signed_distance(mesh.vertices[mesh.faces[faces]])  # (k, 3)
    d2 = np.roll(d, -1, axis=1)
    edge_ok = (np.maximum(d, d2) >= low) & (np.minimum(d, d2) <= high)
    nb = mesh.face_neighbors[faces]
    pos = np.minimum(np.searchsorted(faces, nb), k - 1)
    link = (nb >= 0) & (faces[pos] == nb) & edge_ok
    n, lab = link_components(link, pos, k)
    # keep the pieces that hold a seed
    sp = np.searchsorted(faces, seeds)
    good = np.zeros(n, bool)
    good[lab[sp]] = True
    keep = good[lab]
    faces, lab = faces[keep], lab[keep]
    _, lab = np.unique(lab, return_inverse=True)
    return faces, int(lab.max()) + 1 if len(lab) else 0, lab
