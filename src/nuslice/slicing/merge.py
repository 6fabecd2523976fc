"""Merges: fronts that meet again continue as one, on a layer that rests on all of them.

A front whose next layer would reach material another front (not one of its
ancestors) already reached *waits*. When every front it meets is waiting too, a
merge layer is planned: one plane whose kept loops are connected to the tops of
all of them, every point measured from the top plane *under it* (the arriving
front whose top loops are nearest). Candidate directions (the fronts' normals,
their mean, the base normal, the Gauss fit of all their loops) are each moved
along themselves until the thickness range is centred in the window; the plane
with the smallest worst violation is taken. When even that one leaves a point
outside ``[min_thickness, max_thickness]``, the arriving fronts are steered: each
goes back up to a few layers and is stepped again with the merge direction
proposed, so their last planes turn towards it. The best plan found is used; if
it still violates the window the layer's step is ``"merge-outside"`` and a
warning gives the worst thickness. A front whose partners all ended without it
resumes on its own, limited to the material no other front reached.
"""

from __future__ import annotations

import numpy as np

from ..directions import fit_direction
from ..geometry.exact import exact_loops
from ..geometry.plane import Plane
from ..geometry.scratch import unique_ids
from ..geometry.section import section
from .wedge import wedge_test, wedge_walk
from .cut import keep_connected
from .fronts import Draft, FrontRun, height_key, make_top
from .marks import OwnerMask

__all__ = ["plan_merge", "resolve_waiting", "try_merge"]

#: Offset refinements per candidate direction of a merge plane.
MERGE_OFFSET_ROUNDS = 4
#: A merged front does not split for its first layers (the engine's ``MERGE_SPLIT_HOLD``).
MERGE_SPLIT_HOLD = 3
#: Layers the arriving fronts go back when no merge plane fits the window (each tried in turn).
STEER_BACK = (3, 6, 12)
#: A top's plane turned round closes a merge only when it advances every other top
#: at less than 90 degrees from that top's own normal (:func:`_facing`).
FACING_COS = 0.0


def _expand(tree, p: int, seen: set):
    """The live fronts partner ``p`` stands for (its children after a split, its merged front)."""
    if p in seen:
        return
    seen.add(p)
    f = tree.fronts[p]
    if f.status == "split":
        for c in f.children:
            yield from _expand(tree, c, seen)
    elif f.status == "merged" and f.merged_into is not None:
        yield from _expand(tree, f.merged_into, seen)
    else:
        yield f


def _group(tree, front: FrontRun) -> tuple[list[FrontRun], bool]:
    """The waiting fronts ``front`` meets (transitively), and whether none of them waits on an active front."""
    group = {front.id: front}
    stack, ready = [front], True
    while stack:
        g = stack.pop()
        for p in list(g.partners):
            for f in _expand(tree, p, set()):
                if f.id in group or f.id in front.ancestors:
                    continue
                if f.status == "active":
                    ready = False
                elif f.status == "waiting":
                    group[f.id] = f
                    stack.append(f)
    return sorted(group.values(), key=lambda f: f.id), ready


def _resume(tree, front: FrontRun) -> None:
    """Go on alone, limited to the faces no other front reached."""
    own = np.isin(tree.owner, np.array([front.id, *front.ancestors, -1]))
    front.mask = own if front.mask is None else (front.mask & own)
    front.no_merge = True
    front.status = "active"


def try_merge(tree, front: FrontRun) -> bool:
    """Merge ``front`` with the fronts it meets; True if something changed.

    The fronts it meets stop where they are (they are at about its height: the
    lowest front is always stepped first), so the merge is planned at first contact.
    """
    for p in list(front.partners):
        for f in _expand(tree, p, set()):
            if f.status == "active" and f.id not in front.ancestors and f.id != front.id:
                f.status = "waiting"
                f.partners.add(front.id)
    group, ready = _group(tree, front)
    if not ready:
        return False
    if len(group) == 1:
        _resume(tree, front)
        return True
    merge(tree, group)
    return True


def resolve_waiting(tree) -> bool:
    """No front is active: merge or resume the waiting ones. False when none waits."""
    return any(f.status == "waiting" and try_merge(tree, f) for f in tree.fronts)


# ---------------------------------------------------------------------- planning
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


def merge(tree, group: list[FrontRun]) -> None:
    """Plan the merge layer of ``group`` (steering the fronts if need be) and start the merged front."""
    own = _own_faces(tree, group)
    plan = plan_merge(tree, [g.top for g in group], own)
    if plan is None or plan[0] > tree.win.tol:
        plan = _steer(tree, group, plan, own)
    if plan is None:  # nothing to rest on: the fronts go on alone
        for g in group:
            _resume(tree, g)
        return
    worst, cut, plane, t, under = plan
    tops = [g.top for g in group]
    cut.reached = _walks(tree, plane, tops, _own_faces(tree, group))  # the evaluation's walks stopped early
    counts = np.bincount(under, minlength=len(group))
    main = int(np.argmax(counts))
    order = [main] + [j for j in range(len(group)) if j != main]  # all the fronts it joins
    parents = tuple(dict.fromkeys(tops[j].index for j in order if tops[j].index is not None))
    uid = tree._uid
    tree._uid += 1
    step = "merge" if worst <= tree.win.tol else "merge-outside"
    anc = frozenset().union(*[g.ancestors | {g.id} for g in group])
    merged = tree.new_front(group[main].id, tops[main], ancestors=anc, split_hold=MERGE_SPLIT_HOLD)
    seeds = unique_ids(cut.sec.faces[cut.sec.faces >= 0])
    top = make_top(cut.sec, cut.hole, cut.region, plane, seeds, uid, tree.params.sampling_distance)
    merged.tops = [top]
    merged.drafts = [uid]
    tree.drafts[uid] = Draft(uid, merged.id, parents, top.plane, cut.sec, cut.hole, cut.region, t, 0, "layer", step, below=tops[main].plane)
    tree.claim(merged, cut.reached, uid)
    tree.claim(merged, seeds, uid)
    tree.merges += 1
    for g in group:
        g.status, g.merged_into = "merged", merged.id
    if step == "merge-outside":
        lo, hi = float(t.min()), float(t.max())
        tree.warnings.append(
            f"merge of fronts {[g.id for g in group]}: no plane rests on all of them within the window; "
            f"the best one has thickness [{lo:.3g}, {hi:.3g}] mm (worst {worst:+.3g} mm outside)"
        )
    tree.report()


def _snapshot(tree, group: list[FrontRun], mark: int) -> tuple:
    """The group's fronts, the drafts and the face marks' writes since ``mark`` (the trial's start)."""
    fronts = {g.id: (list(g.drafts), list(g.tops), g.status, set(g.partners), g.steer) for g in group}
    return fronts, dict(tree.drafts), tree.marks.since(mark)


def _restore(tree, group: list[FrontRun], snap: tuple, mark: int) -> None:
    """Back to ``snap`` (taken after ``mark``): undo the face marks to ``mark``, then redo the snapshot's writes."""
    fronts, drafts, writes = snap
    for g in group:
        g.drafts[:], g.tops[:], g.status, g.partners, g.steer = fronts[g.id][0], fronts[g.id][1], fronts[g.id][2], set(fronts[g.id][3]), fronts[g.id][4]
    tree.drafts.clear()
    tree.drafts.update(drafts)
    tree.marks.undo(mark)
    tree.marks.redo(writes)


def _back(tree, front: FrontRun, k: int) -> None:
    """Take ``front``'s last ``k`` ordinary layers away, and the faces only they reached."""
    k = min(k, len(front.drafts), len(front.tops) - 1)
    for _ in range(k):
        if tree.drafts[front.drafts[-1]].kind != "layer":
            break
        d = tree.pop(front)
        mine = tree.claimed.get(d.uid)  # the faces it was the first to reach (some may have been undone)
        gone = unique_ids(np.concatenate(mine)) if mine else np.zeros(0, np.int64)
        gone = gone[tree.owner_layer[gone] == d.uid]
        tree.marks.set("owner", gone, -1)
        tree.marks.set("owner_layer", gone, -1)
        tree.marks.set("covered", gone, False)


def _regrow(tree, group: list[FrontRun], direction, budget: int) -> bool:
    """Step the fronts of ``group`` (the lowest first), proposing a direction, until each waits or stops.

    ``direction`` is one (3,) vector for all of them or a dict front id -> (3,) vector.
    True when every front waits or stopped within ``budget`` steps (a larger budget would do the same).
    """
    ids = {g.id for g in group}
    for g in group:
        g.status = "active"
        g.steer = direction[g.id] if isinstance(direction, dict) else direction
    n0 = tree.base.normal
    for _ in range(budget):
        live = [g for g in group if g.status == "active"]
        if not live:
            break
        g = min(live, key=lambda f: (height_key(float(f.top.plane.origin @ n0), tree.mesh.scale), f.id))
        added, _ = tree.step(g, tree.stepper)
        if not added and g.status != "waiting":
            g.status = "waiting"  # cannot go on: it arrives where it is
        if g.status == "waiting":
            g.partners = {p for p in g.partners if p in ids} or (ids - {g.id})
    ended = not any(g.status == "active" for g in group)
    for g in group:
        g.status, g.steer = "waiting", None
    return ended


def _unchanged(tree, group: list[FrontRun], snap: tuple, mark: int) -> bool:
    """The group's fronts have the layers and the face marks of ``snap`` (taken at ``mark``, nothing written since)."""
    fronts = snap[0]
    same = all(g.drafts == fronts[g.id][0] and len(g.tops) == len(fronts[g.id][1])
               and all(a is b for a, b in zip(g.tops, fronts[g.id][1], strict=True)) for g in group)
    return same and not any(len(w[1]) for w in tree.marks.since(mark))


def _own_faces(tree, group: list[FrontRun]) -> OwnerMask:
    """Faces nobody reached yet or reached by the group's fronts or their ancestors (read lazily: valid while the owners stay)."""
    ids = set().union(*[g.ancestors | {g.id} for g in group])
    return OwnerMask(tree.owner, [-1, *ids])


def _targets(tree, group: list[FrontRun], plan) -> list:
    """Steering targets, in the order they are tried: per front, or one direction for all.

    Two fronts that come towards each other (their normals face each other as in
    :func:`_facing`, and each has a positive component towards the other's top:
    the two sides of an arch's crown) are first steered "straight at the other
    one", so they meet face to face. Then one direction for all: the fronts' mean
    normal (a compromise that turns each front by about as much), the best plan's
    normal (often one front's own normal: every other front must turn all the
    way to it), the base normal; each only if it is less than 90 degrees from
    every front's normal (a front never turns back on itself).
    """
    out: list = []
    if len(group) == 2:
        a, b = group[0].top.plane, group[1].top.plane
        ab = b.origin - a.origin
        dist = float(np.linalg.norm(ab))
        facing = float(-a.normal @ b.normal) > FACING_COS
        if dist > 0 and facing and float(a.normal @ ab) > 0 and float(b.normal @ -ab) > 0:
            out.append({group[0].id: ab / dist, group[1].id: -ab / dist})
    common: list[np.ndarray] = []
    normals = np.array([g.top.plane.normal for g in group])
    for d in (_directions(tree, [g.top for g in group])[0], plan[2].normal, tree.base.normal):
        if all(float(d @ e) < 1 - 1e-6 for e in common) and float((normals @ d).min()) > FACING_COS:
            common.append(np.asarray(d, float))
    return out + common


def _steer(tree, group: list[FrontRun], plan, own: np.ndarray | None = None):
    """Step the arriving fronts again, towards a merge direction, and re-plan (best plan kept).

    For each target of :func:`_targets` in turn and ``k`` in :data:`STEER_BACK`,
    every front of the group goes back ``k`` layers and is stepped again with its
    target proposed first (the usual corrections keep each layer in the window,
    so the planes turn as fast as the window allows). The first plan inside the
    window is taken; if none is, the plan with the smallest worst violation.
    """
    if plan is None:
        return None
    mark = tree.marks.begin()
    start = _snapshot(tree, group, mark)
    best, best_snap = plan, None
    tried: dict = {}  # (target, layers per front after going back) -> (budget, ended before it)
    for i, d in enumerate(_targets(tree, group, plan)):
        for k in STEER_BACK:
            _restore(tree, group, start, mark)
            for g in group:
                _back(tree, g, k)
            # a deeper ``k`` that took away no more layers (a front shorter than ``k``) repeats a trial
            # (and so does a larger budget when the earlier re-growth ended before its budget did)
            key, budget = (i, tuple(len(g.drafts) for g in group)), 4 * (k + 2) * len(group)
            if key in tried and (tried[key][1] or tried[key][0] >= budget):
                continue
            tried[key] = (budget, _regrow(tree, group, d, budget=budget))
            if _unchanged(tree, group, start, mark):
                continue  # the fronts are where they arrived: the plan is ``plan``, which cannot win
            res = plan_merge(tree, [g.top for g in group], _own_faces(tree, group))
            if res is not None and res[0] < best[0] - tree.win.tol:
                best, best_snap = res, _snapshot(tree, group, mark)
                if res[0] <= tree.win.tol:
                    break
        if best[0] <= tree.win.tol:
            break
    _restore(tree, group, best_snap if best_snap is not None else start, mark)
    tree.marks.end()
    return best
