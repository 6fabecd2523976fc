"""Fronts: the tree of layer sequences that branch-wise slicing grows (docs/algorithm-notes.md, "Fronts").

A *front* is a sequence of layers, each deposited on the one before. Where the
material reached from a front's layer falls apart into pieces connected only
through the layers below (a Y, the legs of a bracket, several feet on the plate),
each piece continues as a child front with its own plane sequence. Where fronts
meet again, one *merge* layer rests on all of them and starts a new front.

This module holds the bookkeeping: the top of a front (:class:`Top`), a layer
being built (:class:`Draft`), a front's state (:class:`FrontRun`), the split test
(:func:`split_groups`) and the build order (:func:`build_order`). The stepping
itself is :mod:`nuslice.slicing.engine`.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..geometry.mesh import Mesh
from ..geometry.plane import Plane
from ..geometry.sampling import sample_loops
from ..geometry.section import Section
from ..tolerances import HEIGHT_TIE_RTOL
from .connectivity import band_components

__all__ = ["Draft", "FrontRun", "Top", "build_order", "make_top", "next_front", "split_groups", "subset_top", "ORDERS", "TOP_HISTORY"]

#: Build orders: ``"height"`` interleaves fronts (the lowest ready layer next),
#: ``"branch"`` finishes a front before the next one starts.
ORDERS = ("height", "branch")

#: Tops a front keeps: the current one and the few the closing re-plan (four layers
#: back) and the merge steering (twelve, ``steer.STEER_BACK``) may go back to. Older tops (their loop samples) are
#: dropped, so memory does not grow with the number of layers.
TOP_HISTORY = 14


@dataclass(frozen=True)
class Top:
    """The top of a front: a layer's loops (or a start footprint) and what the next step needs.

    ``plane`` has its origin at the centroid of ``samples``; ``seeds`` are the faces
    the next layer's wedge walk starts from; ``index`` is the layer's draft id
    (None: the base plane or a support plane).
    """

    sec: Section
    hole: np.ndarray
    region: np.ndarray
    plane: Plane
    seeds: np.ndarray
    samples: np.ndarray
    sample_faces: np.ndarray
    index: int | None


def _centroid_on(plane: Plane, pts: np.ndarray) -> Plane:
    """The same plane with its origin moved to the centroid of ``pts`` (kept when there are none)."""
    if len(pts) == 0:
        return plane
    c = pts.mean(axis=0)
    c = c - plane.normal * float((c - plane.origin) @ plane.normal)
    return Plane(c, plane.normal)


def make_top(sec: Section, hole: np.ndarray, region: np.ndarray, plane: Plane, seeds: np.ndarray, index: int | None, spacing: float) -> Top:
    """A :class:`Top` for loops ``sec`` on ``plane``: samples, centroid origin."""
    samples, sfaces = sample_loops(sec, spacing)
    return Top(sec, hole, region, _centroid_on(plane, samples if len(samples) else sec.points), seeds, samples, sfaces, index)


def subset_top(top: Top, loops: np.ndarray, seeds: np.ndarray, spacing: float) -> Top:
    """The part of ``top`` made of the loops ``loops`` (whole regions), with its own seeds and centroid."""
    loops = np.asarray(loops, np.int64)
    remap = np.full(top.sec.n_loops, -1, np.int64)
    remap[loops] = np.arange(len(loops))
    sec = top.sec.subset(loops)
    return make_top(sec, top.hole[loops], remap[top.region[loops]], top.plane, seeds, top.index, spacing)


@dataclass
class Draft:
    """A layer while the tree is built (ids are draft ids; the build order numbers them at the end)."""

    uid: int
    front: int
    parents: tuple[int, ...]
    plane: Plane
    sec: Section
    hole: np.ndarray
    region: np.ndarray
    thickness: np.ndarray
    iterations: int
    kind: str
    step: str
    support: bool = False
    below: Plane | None = None  # the plane its thickness is measured from (one parent's, start or base)


@dataclass
class FrontRun:
    """The state of one front while it grows.

    ``tops[-1]`` is the current top; ``drafts`` its layers in order. ``start`` is the
    plane its first layer is measured from when that is not the parent layer's
    plane (a front grown sideways from a layer, or started on a support plane).
    ``mask`` (faces) limits its wedge walks (a grown front claims only the region it
    was started for). ``ancestors`` are the fronts it grew from (their material is
    its own); ``partners`` the fronts it meets at a merge; ``no_merge`` turns the
    merge test off (a grown front, or one whose partners ended). ``status``: ``"active"``, ``"waiting"`` (at a merge),
    ``"split"`` (continued by child fronts), ``"merged"`` or ``"done"``.
    """

    id: int
    parent: int | None
    tops: list[Top]
    drafts: list[int] = field(default_factory=list)
    status: str = "active"
    support: bool = False
    start: Plane | None = None
    mask: np.ndarray | None = None
    ancestors: frozenset = frozenset()
    partners: set = field(default_factory=set)
    children: list = field(default_factory=list)
    merged_into: int | None = None
    no_merge: bool = False
    steer: np.ndarray | None = None
    split_hold: int = 0
    closed: frozenset = frozenset()  # fronts whose deposited faces its walks never enter (slicing.marks.FreshMask)
    flat: bool = False  # layers parallel to its first, layer_height apart (slicing.growth's last resort)

    @property
    def top(self) -> Top:
        return self.tops[-1]

    def push(self, top: Top, uid: int) -> None:
        self.tops.append(top)
        self.drafts.append(uid)
        if len(self.tops) > TOP_HISTORY:
            del self.tops[0]


def split_groups(mesh: Mesh, top: Top, reach: float, pad: float, mask: np.ndarray | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """Group the regions and seeds of ``top`` by the material above its plane.

    Two regions are in one group when the surface above the plane, within
    ``reach`` of it and walked from the top's seeds, connects them: the next
    layer would join them anyway. Regions connected only through the material
    below (a Y above its crotch, two feet on the plate) are in different groups.

    Parameters
    ----------
    mesh : Mesh
    top : Top
        A layer's loops (``top.sec``, with ``hole`` and ``region``) and its seeds
        (the loops' faces; on the base, also every face near the plate).
    reach : float
        How far above the plane the material is walked (``max_thickness``).
    pad : float
        Tolerance below the plane.
    mask : (m,) bool, optional
        Faces the walk may enter (all when omitted).

    Returns
    -------
    list of ((k,) int, (s,) int)
        Per group, its loop indices (whole regions, in loop order) and its seeds;
        one group when there is nothing to split.
    """
    sec = top.sec
    whole = [(np.arange(sec.n_loops), top.seeds)]
    if top.index is not None and len(np.unique(top.region)) <= 1:
        return whole
    seeds = np.unique(top.seeds)
    reached, n, lab = band_components(mesh, top.plane, -pad, reach, seeds, mask)
    if n <= 1:
        return whole
    # a region (outer loop and holes) is one piece: union the components it touches
    link = np.arange(n)

    def find(c: int) -> int:
        while link[c] != c:
            link[c] = link[link[c]]
            c = int(link[c])
        return c

    for r in np.unique(top.region):
        f = np.concatenate([sec.loop_faces(i) for i in np.flatnonzero(top.region == r)])
        f = f[f >= 0]
        cs = np.unique(lab[np.searchsorted(reached, f)]) if len(f) else []
        for c in cs[1:]:
            a, b = find(int(cs[0])), find(int(c))
            if a != b:
                link[a] = b
    root = np.array([find(c) for c in range(n)])
    seed_root = root[lab[np.searchsorted(reached, seeds)]]
    loop_root = np.full(sec.n_loops, -1)
    for i in range(sec.n_loops):
        f = sec.loop_faces(i)
        f = f[f >= 0]
        if len(f):
            loop_root[i] = root[lab[np.searchsorted(reached, f[0])]]
    groups = []
    for g in np.unique(seed_root):
        loops = np.flatnonzero(loop_root == g)
        groups.append((loops, seeds[seed_root == g]))
    if len(groups) <= 1:
        return whole
    # loops are in canonical order (geometry.canonical); groups of seeds alone by the lowest centroid of
    # their faces (a point of the geometry, not a face id: a renumbered mesh gives the same order)
    def key(g):
        c = mesh.face_centroids[g[1]]
        lo = c[np.lexsort(c.T[::-1])[0]] if len(c) else np.zeros(3)
        return (int(g[0][0]) if len(g[0]) else sec.n_loops, *map(float, lo))

    groups.sort(key=key)
    return groups


def height_key(height: float, scale: float) -> float:
    """``height`` rounded to ``HEIGHT_TIE_RTOL * scale``: fronts and layers level within that are tied.

    Ties then go to the earlier front or draft, not to the rounding of the part's
    position (a rigid motion would otherwise change the build order of equal feet).
    """
    q = HEIGHT_TIE_RTOL * scale
    return round(height / q) * q if q > 0 else height


def build_order(drafts: dict[int, Draft], heights: dict[int, float], rule: str) -> list[int]:
    """A valid print order of the drafts: every layer after all of its parents.

    Parameters
    ----------
    drafts : dict
        Draft id -> :class:`Draft`.
    heights : dict
        Draft id -> height of its plane's origin along the base normal.
    rule : str
        ``"height"``: among the layers whose parents are all printed, the lowest
        next (fronts interleave, the part grows evenly); ``"branch"``: the layer of
        the earliest-started front next (a front is finished before the next one).
        Ties go to the earlier draft.

    Returns
    -------
    list of int
        Draft ids in print order.
    """
    if rule not in ORDERS:
        raise ParameterError(f"order must be one of {', '.join(ORDERS)}, got {rule!r}")
    children: dict[int, list[int]] = {u: [] for u in drafts}
    waiting = {}
    for u, d in drafts.items():
        ps = [p for p in set(d.parents) if p in drafts]
        waiting[u] = len(ps)
        for p in ps:
            children[p].append(u)

    def key(u: int):
        return (heights[u], u) if rule == "height" else (drafts[u].front, u)

    heap = [key(u) + (u,) for u, w in waiting.items() if w == 0]
    heapq.heapify(heap)
    out: list[int] = []
    while heap:
        u = heapq.heappop(heap)[-1]
        out.append(u)
        for c in children[u]:
            waiting[c] -= 1
            if waiting[c] == 0:
                heapq.heappush(heap, key(c) + (c,))
    if len(out) != len(drafts):  # pragma: no cover - a cycle would be an engine bug
        raise RuntimeError("the layer tree has a cycle")
    return out


def next_front(tree) -> FrontRun | None:
    """The active front whose top is lowest along the base normal (the tree grows evenly)."""
    best, key = None, None
    n0 = tree.base.normal
    for f in tree.fronts:
        if f.status != "active":
            continue
        k = (height_key(float(f.top.plane.origin @ n0), tree.mesh.scale), f.id)
        if key is None or k < key:
            best, key = f, k
    return best
