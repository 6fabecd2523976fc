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

from ..geometry.scratch import unique_ids
from .fronts import Draft, FrontRun, make_top
from .merge_plan import _walks, own_faces, plan_merge
from .steer import steer

__all__ = ["plan_merge", "resolve_waiting", "try_merge"]

#: A merged front does not split for its first layers (the engine's ``MERGE_SPLIT_HOLD``).
MERGE_SPLIT_HOLD = 3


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


def merge(tree, group: list[FrontRun]) -> None:
    """Plan the merge layer of ``group`` (steering the fronts if need be) and start the merged front."""
    own = own_faces(tree, group)
    plan = plan_merge(tree, [g.top for g in group], own)
    if plan is None or plan[0] > tree.win.tol:
        plan = steer(tree, group, plan, own)
    if plan is None:  # nothing to rest on: the fronts go on alone
        for g in group:
            _resume(tree, g)
        return
    worst, cut, plane, t, under = plan
    tops = [g.top for g in group]
    cut.reached = _walks(tree, plane, tops, own_faces(tree, group))  # the evaluation's walks stopped early
    counts = np.bincount(under, minlength=len(group))
    main = int(np.argmax(counts))
    order = [main] + [j for j in range(len(group)) if j != main]  # all the fronts it joins
    parents = tuple(dict.fromkeys(tops[j].index for j in order if tops[j].index is not None))
    uid = tree._uid
    tree._uid += 1
    step = "merge" if worst <= tree.win.tol else "merge-outside"
    anc = frozenset().union(*[g.ancestors | {g.id} for g in group])
    merged = tree.new_front(group[main].id, tops[main], ancestors=anc, split_hold=MERGE_SPLIT_HOLD, closed=frozenset(g.id for g in group))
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
