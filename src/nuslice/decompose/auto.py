"""Split planes found automatically: regions that need support, cut off and built along their own axis.

A greedy search, judged by measurement (as :mod:`nuslice.slicing.plans` judges a foot's plans):

1. Slice the part; take the connected regions of facets that need support (overhang above
   45 degrees against their layer, not in a front started on support: a body in the air),
   the largest first (at most ``REGIONS`` per round, each at least ``MIN_SHARE`` of the
   support left).
2. For each region, the axes it would need no support along: the direction its normals are
   all perpendicular to (the smallest eigenvector of their area-weighted second moment: the
   axis of a cylindrical underside); for a flat region (its normals alike), the region's two
   in-plane principal axes. An axis within ``SNAP_DEG`` of a coordinate axis is snapped to it.
3. Along each axis, both ways: the nearest plane, from the region's lowest point along the
   axis upwards, that cuts a body off (:func:`nuslice.geometry.split.split_bodies` does not
   refuse it), found by a coarse scan and then bisection to ``BISECT`` steps, moved
   ``MARGIN`` layer heights beyond the limit.
4. Slice the part with each candidate added to the splits found so far; keep the candidate
   that needs the least support when it saves at least ``MIN_GAIN`` of it (and ``MIN_GAIN_AREA``
   of the surface), leaves nothing unsliced, adds no layer outside the window (a merge layer
   outside it, or a cap thinner than ``min_thickness``), and does
   not make the mean cusp worse than the unsplit part's by more than ``CUSP_SLACK``. Repeat up
   to ``ROUNDS`` times.

Every candidate is a full slicing of the part: the search costs up to
``1 + ROUNDS * REGIONS * 4`` slicings (a pipe tee: 3, the hanging arm: 7).
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np

from ..errors import ParameterError
from ..geometry.mesh import Mesh, face_components
from ..geometry.plane import Plane
from ..geometry.split import split_bodies
from ..metrics.facets import facet_metrics
from ..slicing.split_run import split_tol

__all__ = ["find_splits", "ROUNDS", "REGIONS"]

log = logging.getLogger(__name__)

ROUNDS = 4
REGIONS = 3
MIN_SHARE = 0.1
MIN_GAIN = 0.05
MIN_GAIN_AREA = 1e-3
CUSP_SLACK = 0.1
SNAP_DEG = 3.0
SCAN = 12
BISECT = 8
MARGIN = 0.05
SUPPORT_DEG = 45.0
THIN_CAP_RTOL = 1e-3
FLAT_RATIO = 0.05


def support_regions(result) -> list[np.ndarray]:
    """Faces of ``result.mesh`` that need support, as connected regions, the largest area first.

    Returns
    -------
    list of (k,) int
        Sorted face ids of each region (by shared edges).
    """
    fm = facet_metrics(result)
    # a front started on support is a region in the air (a body standing on nothing): a split builds
    # it from a sliver on support instead, which is no better; its underside is not a candidate
    fronts = result.fronts
    on_support = np.array([bool(fronts and fronts[l.front].support) for l in result.layers] + [False], bool)
    need = np.flatnonzero((fm.layer >= 0) & (fm.overhang_deg > SUPPORT_DEG) & ~on_support[fm.layer])
    if len(need) == 0:
        return []
    n, lab = face_components(result.mesh, need)
    regions = [need[lab == c] for c in range(n)]
    area = fm.area
    return sorted(regions, key=lambda f: -float(area[f].sum()))


def region_axes(mesh: Mesh, faces: np.ndarray) -> list[np.ndarray]:
    """Unit directions along which the region ``faces`` would need no support (module docstring, step 2)."""
    a = mesh.face_areas[faces]
    nrm = mesh.face_normals[faces]
    w, V = np.linalg.eigh((nrm * a[:, None]).T @ nrm / max(float(a.sum()), 1e-300))
    if w[1] > FLAT_RATIO * w[2]:  # normals spread over a plane: its perpendicular is the axis
        axes = [V[:, 0]]
    else:  # a flat region: its in-plane principal axes, the longer first
        m = (nrm * a[:, None]).sum(axis=0)
        m /= max(float(np.linalg.norm(m)), 1e-300)
        c = mesh.face_centroids[faces]
        c = c - (c * a[:, None]).sum(axis=0) / max(float(a.sum()), 1e-300)
        c = c - np.outer(c @ m, m)
        _, V2 = np.linalg.eigh((c * a[:, None]).T @ c)
        axes = [V2[:, 2], V2[:, 1]]
    out = []
    for d in axes:
        d = d / np.linalg.norm(d)
        k = int(np.argmax(np.abs(d)))
        if abs(d[k]) >= np.cos(np.radians(SNAP_DEG)):
            d = np.sign(d[k]) * np.eye(3)[k]
        out.append(d)
    return out


def _cuts(mesh: Mesh, base: Plane, splits: list[Plane], plane: Plane) -> bool:
    try:
        split_bodies(mesh.vertices, mesh.faces, base, [*splits, plane], tol=split_tol(mesh))
    except ParameterError:
        return False
    return True


def nearest_cut(mesh: Mesh, base: Plane, splits: list[Plane], normal: np.ndarray, points: np.ndarray, layer_height: float) -> Plane | None:
    """The nearest plane with ``normal`` that cuts a body off, from the lowest of ``points`` along it (step 3)."""
    normal = np.asarray(normal, float) + 0.0  # no -0.0 in the file
    t = points @ normal
    lo, hi = float(t.min()), float(t.max())
    fail = ok = None
    for o in np.linspace(lo, hi, SCAN)[:-1]:
        if _cuts(mesh, base, splits, Plane(normal * o, normal)):
            ok = o
            break
        fail = o
    if ok is None:
        return None
    if fail is not None:
        for _ in range(BISECT):
            mid = 0.5 * (fail + ok)
            if _cuts(mesh, base, splits, Plane(normal * mid, normal)):
                ok = mid
            else:
                fail = mid
        moved = Plane(normal * (ok + MARGIN * layer_height), normal)
        if _cuts(mesh, base, splits, moved):
            return moved
    return Plane(normal * ok, normal)


def _better(cand: tuple, best: tuple, first: tuple, surface: float) -> bool:
    """Whether a candidate's ``(support, cusp, outside, unsliced)`` beats ``best`` (step 4); the cusp is held to the unsplit ``first``'s."""
    (s, c, out, un), (s0, _, out0, _) = cand, best
    gain = s0 - s
    return un <= 0 and out <= out0 and gain >= MIN_GAIN * s0 and gain >= MIN_GAIN_AREA * surface and c <= (1 + CUSP_SLACK) * first[1] + 1e-9


def find_splits(slice_with: Callable[[list[Plane]], object], judge: Callable, mesh: Mesh, *, layer_height: float,
                progress: Callable[[float, int], None] | None = None):
    """Split planes for ``mesh`` found by measurement (module docstring).

    Parameters
    ----------
    slice_with : callable
        ``slice_with(splits)`` slices the part with the list of :class:`Plane` (``[]``: no split)
        and returns the :class:`~nuslice.slicing.result.SliceResult`.
    judge : callable
        ``judge(result)`` gives ``(support area, mean cusp, merge layers outside the window,
        unsliced area)``; caps thinner than ``min_thickness`` are counted with the merge layers.
    mesh : Mesh
        The prepared part.
    layer_height : float
    progress : callable, optional
        ``progress(fraction, layers)`` after each slicing (``layers``: of the best slicing so far).

    Returns
    -------
    splits : list of Plane
        The planes kept, in order (``[]`` when none helps).
    result : SliceResult
        The slicing with them.
    trials : list of dict
        Every candidate tried: ``origin``, ``normal``, ``round``, ``support_mm2``, ``cusp_mm``, ``kept``.
    """
    raw = judge

    def judge(r):  # layers outside the window: merge layers outside it and caps thinner than min_thickness
        s, c, out, un = raw(r)
        lo = float((r.params or {}).get("min_thickness") or 0.0) * (1 - THIN_CAP_RTOL)
        return s, c, out + sum(1 for l in r.layers if l.kind == "cap" and l.thickness_min < lo), un

    budget = 1 + ROUNDS * REGIONS * 4
    done = [0]

    def tick():
        done[0] += 1
        if progress is not None:
            progress(min(1.0, done[0] / budget), len(best_r.layers))

    best_r = slice_with([])
    tick()
    best = first = judge(best_r)
    base = best_r.base
    surface = float(mesh.face_areas.sum())
    splits: list[Plane] = []
    trials: list[dict] = []
    for rnd in range(ROUNDS):
        regions = [f for f in support_regions(best_r) if float(best_r.mesh.face_areas[f].sum()) >= MIN_SHARE * best[0]][:REGIONS]
        cands: list[tuple] = []
        for faces in regions:
            pts = best_r.mesh.vertices[np.unique(best_r.mesh.faces[faces])]
            for d in region_axes(best_r.mesh, faces):
                for n in (d, -d):
                    plane = nearest_cut(mesh, base, splits, n, pts, layer_height)
                    if plane is None or any(np.allclose(plane.normal, p.normal) and np.allclose(plane.origin, p.origin) for _, p, _ in cands):
                        continue
                    try:
                        r = slice_with([*splits, plane])
                    except ParameterError as e:  # a plane the search let through that the split refuses
                        log.info("split %s not tried: %s", plane, e)
                        continue
                    tick()
                    cands.append((judge(r), plane, r))
                    trials.append({"round": rnd, "origin": plane.origin.tolist(), "normal": plane.normal.tolist(),
                                   "support_mm2": round(float(cands[-1][0][0]), 6), "cusp_mm": round(float(cands[-1][0][1]), 6), "kept": False})
        good = [c for c in cands if _better(c[0], best, first, surface)]
        if not good:
            break
        score, plane, r = min(good, key=lambda c: c[0][0])
        log.info("split %s kept: support %.1f -> %.1f mm^2", plane, best[0], score[0])
        for t in trials:
            if t["round"] == rnd and t["origin"] == plane.origin.tolist() and t["normal"] == plane.normal.tolist():
                t["kept"] = True
        splits, best, best_r = [*splits, plane], score, r
    if progress is not None:
        progress(1.0, len(best_r.layers))
    return splits, best_r, trials
