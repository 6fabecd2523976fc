"""A foot's first layer chosen over the whole part (branch-wise slicing; docs/algorithm-notes.md, "Feet on the plate").

A root front whose foot faces down near the plate starts with a layer parallel to
the plate (:func:`nuslice.slicing.hints.on_plate_foot`), ``layer_height`` thick.
A thicker first layer, up to ``max_thickness``, puts more of a flaring foot on the
plate (its facets rest on it), but it also moves every plane above: on a part whose
tree of fronts is sensitive to its first planes (which fronts merge, where a ring
closes), what a short look-ahead saves at the foot can be lost many layers higher.
So the part is sliced once per plan and the plans are compared as sliced, by the
caller's ``judge`` (the metrics; slicing does not import them):

* the default plan (plate layers ``layer_height`` thick) first; only when some root
  front's foot had something to save (:func:`nuslice.slicing.lookahead.first_layer`
  tried its plans there) are the others tried, each a whole tree grown again;
* plate layers ``(layer_height + max_thickness) / 2`` and ``max_thickness`` thick;
* the same three plate layers with each trial plane turned back to at most one
  layer's turn over the loops it is laid on (:func:`nuslice.limits.within_turn`)
  before it is corrected. A Gauss fit or a steering target far from a front's normal
  otherwise makes the trial plane cut the part far from the front (distorted_a: loops
  up to 38 mm above their top in its legs' first layers), and the paper's rotation,
  measured on those loops, is not the one the window needs: the front turns slower than
  it could. Neither is better everywhere: the tree above changes.

A plan replaces the best one only when ``judge`` finds it no worse in anything
(:func:`beats`): less support (by at least ``MIN_GAIN`` of it), no higher mean cusp,
no more merge layers outside the window, no more surface unsliced. A plan's growth
is abandoned as soon as the area its layers leave overhanging (each face counted
in the layer that first reached it, as the look-ahead counts it; scaled by the
default plan's ratio of the metrics' support to it) reaches the best plan's support.
The abandon rule only saves time: what is kept is always the judge's choice. The cost is one growth per plan on
such parts, none on the others.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..defaults import SUPPORT_ANGLE_DEG
from ..limits import within_turn
from ..tolerances import CAP_RTOL

__all__ = ["beats", "best_result", "first_progress", "other_plans", "plate_heights", "trial_direction", "MIN_GAIN"]

#: An other plan wins only when it saves at least this fraction of the best one's support.
MIN_GAIN = 0.02
#: A judge's verdict: (support area mm^2, mean cusp mm, merge layers outside the window, unsliced mm^2).
Verdict = tuple[float, float, int, float]


def beats(a: Verdict, b: Verdict) -> bool:
    """Whether plan ``a`` is better than ``b``: less support, nothing else worse."""
    return a[0] < (1 - MIN_GAIN) * b[0] and a[1] <= b[1] + 1e-9 and a[2] <= b[2] and a[3] <= b[3] + 1e-9


class _OverBudget(Exception):
    """Raised from inside a plan's growth once it has lost."""


def plate_heights(params) -> list[float]:
    """The plate layer thicknesses of the other plans (none when the window has no room above ``layer_height``)."""
    h, b = params.layer_height, params.max_thickness - params.window.tol
    if b <= h * (1 + CAP_RTOL):
        return []
    return [0.5 * (h + b), b]


def other_plans(params) -> list[tuple[float, bool]]:
    """The other plans, tried in this order: ``(plate layer thickness, trial turns limited)``.

    The thicker plate layers first, then all three plate layers with the turns limited
    (none when the window has no width: nothing to limit, nothing thicker).
    """
    heights = plate_heights(params)
    if not heights:
        return []
    return [(h, False) for h in heights] + [(h, True) for h in (params.layer_height, *heights)]


def trial_direction(tree, cand, top) -> np.ndarray:
    """(3,) float: the direction of ``cand``'s trial plane on ``top``, limited to one layer's turn in a limited plan."""
    if tree.turn_limited and cand.correctable and len(top.samples) > 1:
        return within_turn(cand.direction, top.samples, top.plane.normal, tree.win)
    return cand.direction


def overhanging(tree) -> float:
    """Area (mm^2) of the faces the tree's layers reached first that overhang their layer (those on the plate: 0)."""
    sin = np.sin(np.radians(SUPPORT_ANGLE_DEG))
    total = 0.0
    for uid, d in tree.drafts.items():
        got = tree.claimed.get(uid)
        if not got or (not d.parents and not d.support):
            continue  # nothing, or deposited on the plate: its facets rest on it
        faces = np.concatenate(got)
        total += float(tree.mesh.face_areas[faces][-(tree.mesh.face_normals[faces] @ d.plane.normal) > sin].sum())
    return total


def first_progress(tree, progress: Callable | None, judge: Callable | None) -> Callable | None:
    """The default plan's progress callback: the caller's ``progress(fraction, count)``, its
    fraction divided by the number of plans once ``tree`` knows that the others follow (a foot
    had something to save: set at its first layer), so that the bar runs once over all plans."""
    if progress is None or judge is None:
        return progress
    n = 1 + len(other_plans(tree.params))
    return lambda fraction, count: progress(fraction / n if tree.foot_tried else fraction, count)


#: Accepted layers between two checks of a watched plan's overhanging area (:func:`_watch`).
WATCH_EVERY = 16


def _watch(limit: float, progress: Callable | None, i: int, n: int) -> Callable:
    """For plan ``i`` of ``n``: ``(check, progress)`` callbacks of a tree; ``check`` stops its growth
    once it leaves ``limit`` mm^2 overhanging, ``progress`` reports ``(i + fraction) / n`` to the caller's.

    ``check(tree)`` runs at every report of the tree but looks only every :data:`WATCH_EVERY`
    layers and never inside a trial (steering, a re-plan, a look-ahead: their layers may be
    undone), so where a plan is abandoned depends on its layers alone, never on the clock:
    outside trials a tree's overhanging area only grows. (Checking from the progress
    callback, which runs every ``REPORT_EVERY`` seconds, made the choice of plan depend on
    the machine's speed: the inverted Y gave 42, 44 or 45 layers from run to run.)
    """
    state = {"next": WATCH_EVERY}

    def check(tree) -> None:
        if tree.marks.in_trial or len(tree.drafts) < state["next"]:
            return
        state["next"] = len(tree.drafts) + WATCH_EVERY
        if overhanging(tree) >= limit:
            raise _OverBudget

    def watch(tree) -> tuple[Callable, Callable | None]:
        if progress is None:
            return check, None
        # a plan's own end is not the run's: best_result reports 1.0 once, after the last plan
        return check, lambda fraction, count: progress((i + fraction) / n, count) if fraction < 1.0 else None

    return watch


def best_result(first, build: Callable, finish: Callable, judge: Callable, progress: Callable | None = None):
    """The result of the best plan: ``first`` (the default plan's grown tree) or another one.

    ``build(plan, watch)`` grows a new tree with ``plan`` (:func:`other_plans`: its plate layers'
    thickness and whether its turns are limited), ``watch(tree)`` giving its ``(check, progress)`` callbacks;
    ``finish(tree)`` makes its result; ``judge(result)`` its :data:`Verdict`.
    ``progress(fraction, count)``, the caller's: plan ``i`` of ``n`` runs from
    ``i / n`` to ``(i + 1) / n`` (an abandoned one jumps to its end), and 1.0 ends it.
    """
    best = finish(first)
    verdict = judge(best)
    # the tree's own count is below the metrics' (a face's layer differs, the plate's slab): scaled by the first plan's
    ratio = overhanging(first) / verdict[0] if verdict[0] > 0 else 1.0
    others = other_plans(first.params)
    for i, plan in enumerate(others, start=1):
        try:
            tree = build(plan, _watch(ratio * (1 - MIN_GAIN) * verdict[0], progress, i, 1 + len(others)))
        except _OverBudget:
            continue
        tree.progress = None  # (finish would report this plan's end as the whole run's)
        result = finish(tree)
        v = judge(result)
        if beats(v, verdict):
            best, verdict = result, v
    if progress is not None:
        progress(1.0, len(getattr(best, "layers", ())))
    return best
