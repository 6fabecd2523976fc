"""Merge steering: the arriving fronts step again, towards a merge direction, when no merge plane fits.

Each front goes back up to a few layers (:data:`STEER_BACK`, the depth the turn
may need first: :func:`back_order`) and is stepped again with the merge
direction proposed, so that its last planes turn towards it; the merge is
planned again on the new tops (:func:`steer`, used by
:mod:`nuslice.slicing.merge`). Every trial is undone from the face marks' log;
the best plan's state is restored at the end.
"""

from __future__ import annotations

import numpy as np

from .fronts import FrontRun, height_key
from .merge_plan import FACING_COS, _directions, own_faces, plan_merge

__all__ = ["back_order", "steer", "STEER_BACK"]

#: A steered front that went back ``k`` layers stops at most ``k`` and this many layers past where it arrived.
STEER_PAST = 2
#: The share of :func:`turn_layers` a steering depth must reach to be tried first (:func:`back_order`).
STEER_NEED_SHARE = 0.5
#: Layers the arriving fronts go back when no merge plane fits the window (each tried in turn).
STEER_BACK = (3, 6, 12)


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
        tree.pop(front)  # it frees the faces only that layer reached


def _regrow(tree, group: list[FrontRun], direction, budget: int, arrived: dict | None = None, past: int = 0) -> tuple[bool, int, int]:
    """Step the fronts of ``group`` (the lowest first), proposing a direction, until each waits or stops.

    ``direction`` is one (3,) vector for all of them or a dict front id -> (3,) vector.
    ``arrived`` (front id -> its layers when it arrived at the merge) applies to the
    fronts that went back: once back where it arrived, such a front stops when a
    front of the group waits on it (as in :func:`~nuslice.slicing.merge.try_merge`:
    the fronts it meets stop where they are), and in any case ``past`` layers
    further. Without it, a front met by the others while they wait ran on alone
    past the merge, and gave no plan resting on them all: on the collector
    subdivided 3x, one inlet went back 6 layers and climbed 78 up the outlet. A
    front too short to go back grows as before (AnkleBaseV1: new fronts grow 9
    layers from none). Returns ``(ended, steps, added)``: whether every front
    waited or stopped on its own (neither ``budget`` nor ``past`` stopped one), the
    steps made and the most layers a front added.
    """
    ids = {g.id for g in group}
    start = {g.id: len(g.drafts) for g in group}
    for g in group:
        g.status = "active"
        g.steer = direction[g.id] if isinstance(direction, dict) else direction
    n0 = tree.base.normal
    steps, capped = 0, False
    for _ in range(budget):
        live = [g for g in group if g.status == "active"]
        if not live:
            break
        g = min(live, key=lambda f: (height_key(float(f.top.plane.origin @ n0), tree.mesh.scale), f.id))
        added, _ = tree.step(g, tree.stepper)
        steps += 1
        if not added and g.status != "waiting":
            g.status = "waiting"  # cannot go on: it arrives where it is
        if g.status == "active" and arrived is not None and start[g.id] < arrived[g.id] <= len(g.drafts) - past:
            g.status, capped = "waiting", True
        if g.status == "waiting":
            g.partners = {p for p in g.partners if p in ids} or (ids - {g.id})
            for f in group:  # as in try_merge, a front it meets stops there, once back where it arrived
                if arrived is not None and f.id in g.partners and f.status == "active" and start[f.id] < arrived[f.id] <= len(f.drafts):
                    f.status = "waiting"
                    f.partners.add(g.id)
    ended = not capped and not any(g.status == "active" for g in group)
    for g in group:
        g.status, g.steer = "waiting", None
    return ended, steps, max(len(g.drafts) - start[g.id] for g in group)


def _unchanged(tree, group: list[FrontRun], snap: tuple, mark: int) -> bool:
    """The group's fronts have the layers and the face marks of ``snap`` (taken at ``mark``, nothing written since)."""
    fronts = snap[0]
    same = all(g.drafts == fronts[g.id][0] and len(g.tops) == len(fronts[g.id][1])
               and all(a is b for a, b in zip(g.tops, fronts[g.id][1], strict=True)) for g in group)
    return same and not any(len(w[1]) for w in tree.marks.since(mark))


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


def turn_layers(tree, front: FrontRun, direction: np.ndarray) -> float:
    """About how many layers ``front`` needs to turn its top's normal to ``direction``.

    A layer tilted by ``a`` from the plane under it, over a loop of radius ``R``
    (the farthest loop point from the loops' centroid), varies in thickness by
    about ``2 R tan(a)``: within the window's width ``w`` a front turns by at most
    ``atan(w / 2R)`` a layer. 0 when it has no loop points or the window no width.
    """
    p = tree.params
    w = p.max_thickness - p.min_thickness
    pts = front.top.sec.points
    if w <= 0 or len(pts) == 0:
        return 0.0
    r = float(np.linalg.norm(pts - pts.mean(axis=0), axis=1).max())
    angle = float(np.arccos(np.clip(front.top.plane.normal @ direction, -1.0, 1.0)))
    return angle / np.arctan(w / (2 * r)) if r > 0 else 0.0


def back_order(tree, group: list[FrontRun], direction) -> tuple[int, ...]:
    """:data:`STEER_BACK` from the shallowest depth that may give the turn the fronts need.

    The first depth is the smallest ``k`` of :data:`STEER_BACK` with
    ``k >= need / 2`` (the deepest when none is), ``need`` the most layers a front of
    ``group`` needs to turn to its target (:func:`turn_layers`, a bound: a loop
    centred in the window turns in about half as many); then the deeper depths,
    then the shallower ones. ``direction`` as for :func:`_regrow`. A front that has
    no layer to go back cannot turn and is not counted.
    """
    need = 0.0
    for g in group:
        if min(len(g.drafts), len(g.tops) - 1) < 1:
            continue
        d = direction[g.id] if isinstance(direction, dict) else direction
        need = max(need, turn_layers(tree, g, np.asarray(d, float)))
    first = next((k for k in STEER_BACK if k >= STEER_NEED_SHARE * need), STEER_BACK[-1])
    return (first, *(k for k in STEER_BACK if k > first), *(k for k in STEER_BACK if k < first))


def _repeats(trial: tuple, budget: int, cap: int, after: tuple, arrived: dict) -> bool:
    """Whether a re-growth with ``budget`` and layer limit ``cap`` past arrival repeats ``trial`` (made from the same layers)."""
    b, c, ended, steps, added = trial
    if (b, c) == (budget, cap):
        return True
    # it ended on its own: any budget and limit it stayed within give the same re-growth (a front
    # that did not go back, ``n == arrived``, has no limit; ``after`` is in the group's order, as ``arrived``)
    room = min((arrived[f] + cap - n for f, n in zip(arrived, after, strict=True) if n < arrived[f]), default=np.inf)
    return ended and steps <= budget and added < room


def steer(tree, group: list[FrontRun], plan, own: np.ndarray | None = None):
    """Step the arriving fronts again, towards a merge direction, and re-plan (best plan kept).

    For each target of :func:`_targets` in turn and ``k`` in :data:`STEER_BACK`
    (from the shallowest depth that may give the turn, :func:`back_order`),
    every front of the group goes back ``k`` layers and is stepped again with its
    target proposed first (the usual corrections keep each layer in the window,
    so the planes turn as fast as the window allows); a front that went back
    stops where it arrived once a front of the group waits on it, and at most
    ``k + STEER_PAST`` layers past it (:func:`_regrow`). The first plan inside
    the window is taken; if none is, the plan with the smallest worst violation.
    """
    if plan is None:
        return None
    mark = tree.marks.begin()
    start = _snapshot(tree, group, mark)
    best, best_snap = plan, None
    tried: dict = {}  # (target, layers per front after going back) -> the trials made from there
    arrived = {g.id: len(g.drafts) for g in group}
    for i, d in enumerate(_targets(tree, group, plan)):
        for k in back_order(tree, group, d):
            _restore(tree, group, start, mark)
            for g in group:
                _back(tree, g, k)
            # a trial from the same layers (a front shorter than ``k``) with the same budget and limits, or one
            # whose re-growth ended on its own within this budget and limits, repeats: it is skipped
            key, budget = (i, tuple(len(g.drafts) for g in group)), 4 * (k + 2) * len(group)
            cap = k + STEER_PAST
            if any(_repeats(t, budget, cap, key[1], arrived) for t in tried.get(key, ())):
                continue
            tried.setdefault(key, []).append((budget, cap, *_regrow(tree, group, d, budget, arrived, cap)))
            if _unchanged(tree, group, start, mark):
                continue  # the fronts are where they arrived: the plan is ``plan``, which cannot win
            res = plan_merge(tree, [g.top for g in group], own_faces(tree, group))
            if res is not None and res[0] < best[0] - tree.win.tol:
                best, best_snap = res, _snapshot(tree, group, mark)
                if res[0] <= tree.win.tol:
                    break
        if best[0] <= tree.win.tol:
            break
    _restore(tree, group, best_snap if best_snap is not None else start, mark)
    tree.marks.end()
    return best
