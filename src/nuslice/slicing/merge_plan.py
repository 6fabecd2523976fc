"""Merge planning: the plane of a merge layer over the tops of the arriving fronts.

Candidate directions (the fronts' normals, their mean, the base normal, the Gauss
fit of all their loops) are each moved along themselves until the thickness range
is centred in the window, every point measured from the top plane *under it* (the
arriving front whose top loops are nearest); the plane with the smallest worst
violation is taken (:func:`plan_merge`, used by :mod:`nuslice.slicing.merge`).
"""

from __future__ import annotations

import numpy as np

from ..directions import fit_direction
from ..geometry.exact import exact_loops
from ..geometry.plane import Plane
from ..geometry.scratch import unique_ids
from ..geometry.section import section
from .cut import keep_connected
from .fronts import FrontRun
from .marks import FreshMask, OwnerMask
from .wedge import wedge_test, wedge_walk

__all__ = ["plan_merge", "own_faces", "FACING_COS", "MERGE_OFFSET_ROUNDS"]

#: Offset refinements per candidate direction of a merge plane.
MERGE_OFFSET_ROUNDS = 4
#: A top's plane turned round closes a merge only when it advances every other top
#: at less than 90 degrees from that top's own normal (:func:`_facing`).
FACING_COS = 0.0


def own_faces(tree, group: list[FrontRun]) -> FreshMask:
    """The faces a merge of ``group`` may walk (read lazily: valid while the face marks stay).

    Faces nobody reached yet or reached by the group's fronts or their ancestors,
    less those an older layer of the group's fronts deposited (the tops' own layers
    and loop faces stay: :class:`~nuslice.slicing.marks.FreshMask`): the walk of a
    top whose plane faces another top never runs on through that front's layers.
    """
    ids = set().union(*[g.ancestors | {g.id} for g in group])
    return FreshMask(tree.marks, [g.top for g in group], [g.id for g in group], OwnerMask(tree.owner, [-1, *ids]))


def _evaluate(tree, plane: Plane, tops, kds, own: np.ndarray | None = None, certs: dict | None = None):
    """Kept loops of ``plane`` over the tops, thickness to the top under each point, worst violation.

    ``own`` (a face mask: ``own.take(faces)``, e.g. an :class:`~nuslice.slicing.marks.OwnerMask`): the faces the merge may walk (not reached by a front outside
    the group): a merge plane never takes the loops of another branch. ``certs``: see :func:`_walks`.
    """
    mesh = tree.mesh
    sec = section(mesh, plane, faces=mesh.face_index.near_plane(plane))
    # only which loops the walks reach matters here: they stop once every loop they can reach is
    # reached (``cut.reached`` is then a part of the faces; merge() walks the chosen plane in full)
    kept = keep_connected(sec, _walks(tree, plane, tops, own, sec, certs), tree.scratch)
    if kept is None:
        return None
    cut = kept[0]
    cut.sec = exact_loops(mesh, plane, cut.sec)  # a B-Rep behind the mesh: the exact loops
    pts = cut.sec.points
    p = tree.params
    lo = 0.5 * p.min_thickness
    under, t, d, near = _under(pts, tops, kds, lo)
    worst = float(np.max(np.maximum(p.min_thickness - t, t - p.max_thickness))) if len(t) else np.inf
    # a merge layer rests on (or closes against) every arriving front: one that has no
    # point over it nor touching it is left out, which is worse than any thickness
    touch = (np.abs(d) <= lo) & (near <= p.max_thickness)
    missed = sum(1 for j in range(len(tops)) if not ((under == j).any() or touch[:, j].any()))
    if missed:
        worst = max(worst, 0.0) + missed * p.max_thickness
    return worst, cut, plane, t, under


def _walks(tree, plane: Plane, tops, own, sec=None, certs: dict | None = None) -> np.ndarray:
    """The faces between each top and ``plane`` reached from its seeds (sorted, no repeats).

    With ``sec`` (the plane's section), each walk stops once it has reached every loop
    of ``sec`` that it can reach and no earlier walk reached (a loop it cannot reach
    has no face between its top and the plane, or none in ``own``); a top with no
    such loop is not walked. The loops reached are the same as with the full walks.

    ``certs`` (one dict per merge plan: the tops and ``own`` stay the same) keeps, per
    top, the whole walk of every evaluation whose walk reached all it could (it did
    not stop at its goal). A plane parallel to such a plane and lower along its
    normal (by more than the walk's pad) has a wedge inside that one's, so its walk
    from the same top reaches only faces of that walk: the loops with no face in
    it are left out of the goal (the walk stops sooner, or is not made at all).
    """
    mesh, eps = tree.mesh, tree.eps
    if sec is not None:
        f = sec.faces
        loop_of = np.repeat(np.arange(sec.n_loops), np.diff(sec.offsets))[f >= 0]
        f = f[f >= 0]
        hit = np.zeros(sec.n_loops, bool)
    off = float(plane.origin @ plane.normal)
    out = []
    for j, t in enumerate(tops):
        goal = None
        if sec is not None:
            ok = wedge_test(mesh, t.plane, plane, f, eps, own)[0] & ~hit[loop_of]
            cert = _certificate(certs, j, plane, off, eps)
            if cert is not None and ok.any():
                ok &= tree.scratch.isin(f, cert)
            if not ok.any():
                continue
            goal = (f[ok], loop_of[ok])
        r = wedge_walk(mesh, t.plane, plane, t.seeds, pad=eps, scratch=tree.scratch, mask=own, goal=goal)
        out.append(r)
        if sec is not None:
            hit[loop_of[tree.scratch.isin(f, r)]] = True
            if certs is not None and not hit[loop_of[ok]].all():  # the whole walk: a certificate for lower planes
                certs.setdefault(j, []).append((plane.normal, off, r))
    return unique_ids(np.concatenate(out)) if out else np.zeros(0, np.int64)


def _certificate(certs: dict | None, j: int, plane: Plane, off: float, pad: float) -> np.ndarray | None:
    """The smallest whole walk of top ``j`` at a plane parallel to ``plane`` and above it by more than ``pad`` (None if none)."""
    best = None
    for normal, o, r in (certs or {}).get(j, ()):
        if o > off + pad and np.array_equal(normal, plane.normal) and (best is None or len(r) < len(best)):
            best = r
    return best


def _under(pts: np.ndarray, tops, kds, lo: float) -> tuple:
    """The top under each point and the thickness to it (and the distances to every top's plane and loops).

    The top whose loops are nearest; but when the point lies less than ``lo``
    (half ``min_thickness``) above that one (it is on it, or beside it), the
    nearest top it lies at least ``lo`` above, if any: a layer closing the gap
    between two fronts that face each other rests on one and touches the other.
    """
    d = np.stack([t.plane.signed_distance(pts) for t in tops], axis=1)  # (p, k)
    near = np.stack([k.query(pts, k=1)[0] for k in kds], axis=1)  # distance to each top's loops
    under = near.argmin(axis=1)
    rows = np.arange(len(pts))
    low = d[rows, under] < lo
    if low.any():
        alt = np.where(d >= lo, near, np.inf)
        ok = low & np.isfinite(alt.min(axis=1))
        under[ok] = alt[ok].argmin(axis=1)
    return under, d[rows, under], d, near


def _directions(tree, tops) -> list[np.ndarray]:
    w = np.array([max(len(t.samples), 1) for t in tops], float)
    normals = np.array([t.plane.normal for t in tops])
    mean = (w[:, None] * normals).sum(axis=0)
    mean = mean / np.linalg.norm(mean) if np.linalg.norm(mean) > 1e-9 else tree.base.normal
    sf = np.concatenate([t.sample_faces for t in tops])
    fit = fit_direction(tree.mesh.face_normals[sf], mean).direction if len(sf) else mean
    out: list[np.ndarray] = []
    for d in [mean, fit, *normals, tree.base.normal]:
        if all(float(d @ e) < 1 - 1e-9 for e in out):
            out.append(np.asarray(d, float))
    # a layer resting on a top advances it: a direction at 90 degrees or more from a top's
    # normal would deposit back into that front (its slab would open behind the front)
    ahead = [d for d in out if float((normals @ d).min()) > FACING_COS]
    return ahead or out


def _facing(tops) -> list:
    """The tops a closing plane may lie on: those every other top faces.

    A plane on top ``t`` turned round (normal ``-n_t``) is deposited on the other
    tops and closes against ``t`` (the crown of an arch, two fronts meeting face to
    face). It is a layer only when it advances every other top ``u`` along its own
    direction (``-n_t . n_u >`` :data:`FACING_COS`): on fronts climbing side by
    side (normals alike) the turned plane would point back into them and its slab
    would hold all the material above them.
    """
    out = []
    for i, t in enumerate(tops):
        d = -t.plane.normal
        if all(float(d @ u.plane.normal) > FACING_COS for j, u in enumerate(tops) if j != i):
            out.append(t)
    return out


def plan_merge(tree, tops, own: np.ndarray | None = None) -> tuple | None:
    """The best merge plane over ``tops``: ``(worst, cut, plane, thickness, under)`` or None.

    ``worst`` is the largest amount (mm) by which a point's thickness leaves the
    window (<= 0: inside); ``under`` gives for each loop point the index of the top
    it is measured from. ``own`` limits the walks (see :func:`_evaluate`).
    """
    p = tree.params
    pts = [t.sec.points if len(t.sec.points) else t.plane.origin[None, :] for t in tops]
    from scipy.spatial import cKDTree  # here, not with the module: only merges need it (a command's start pays its import)

    kds = [cKDTree(a) for a in pts]  # each top's loop points, built once per plan
    w = np.array([max(len(a), 1) for a in pts], float)
    centre = (w[:, None] * np.array([t.plane.origin for t in tops])).sum(axis=0) / w.sum()
    mid = 0.5 * (p.min_thickness + p.max_thickness)
    best = None
    certs: dict = {}  # whole walks per top, for the lower parallel planes (see _walks)
    for t in _facing(tops):  # close the gap on the other fronts: a plane on this top, facing them
        res = _evaluate(tree, Plane(t.plane.origin, -t.plane.normal), tops, kds, own, certs)
        if res is not None and (best is None or res[0] < best[0]):
            best = res
    for d in _directions(tree, tops):
        plane = Plane(centre + p.layer_height * d, d)
        for _ in range(MERGE_OFFSET_ROUNDS):
            res = _evaluate(tree, plane, tops, kds, own, certs)
            if res is None:
                break
            if best is None or res[0] < best[0]:
                best = res
            t = res[3]
            shift = mid - 0.5 * (float(t.min()) + float(t.max()))
            if abs(shift) <= tree.win.tol:
                break
            plane = plane.offset(shift)
        if best is not None and best[0] <= -0.25 * (p.max_thickness - p.min_thickness):
            break  # comfortably inside: no need to try more directions
    return best
