"""A root front's first layer chosen by looking ahead (branch-wise slicing; docs/algorithm-notes.md, "Fronts").

A foot that starts on a narrow contact and leans (the legs of an A standing on the
plate) overhangs in its first layers, and a plane can turn only so fast: at most
``atan((max_thickness - min_thickness) / w)`` a layer over loops ``w`` wide. The
first layer on the plate is the one that turns fastest (the contact is narrowest
there), yet it is laid parallel to the plate when the foot faces down near the plate
(step ``plate``, :func:`nuslice.slicing.hints.on_plate_foot`). Here that first layer
is chosen between two plans, each grown for a few layers and then undone:

* the plate-parallel layer (the default, kept on a tie);
* a wedge tilted towards the axis of the material just above (the Gauss fit of the
  normals of the surface between ``LOOK_FROM`` and ``LOOK_TO`` times
  ``max_thickness`` above the plate, walked from the foot), corrected into the window.

The plan whose layers leave the smaller area needing support (facets overhanging
their layer's normal by more than the support angle; those of the first layer rest
on the plate) wins when it saves at least ``MIN_GAIN`` of it.
"""

from __future__ import annotations

import numpy as np

from ..defaults import SUPPORT_ANGLE_DEG
from ..geometry.plane import Plane
from ..geometry.section import section
from ..limits import within_turn
from ..tolerances import AXIS_EPS, FIT_RCOND
from .connectivity import band_components
from .fronts import FrontRun, split_groups
from .step import Candidate

__all__ = ["first_layer", "LOOK_LAYERS"]

#: Layers each plan is grown for before they are compared.
LOOK_LAYERS = 15
#: The band whose normals give the axis to lean towards, in ``max_thickness`` above the plate.
LOOK_FROM, LOOK_TO = 2.0, 5.0
#: The tilted plan wins only when it saves at least this fraction of the plate plan's support.
MIN_GAIN = 0.15


def first_layer(tree, front: FrontRun, stepper, candidates: list[Candidate]) -> list[Candidate]:
    """``candidates`` for ``front``'s next layer, the tilted plan put first when it looks better ahead.

    Only for a root front's first layer on the plate when it would be laid parallel
    to the plate (``candidates[0]`` is the ``plate`` hint); otherwise, and while a
    plan is being tried, ``candidates`` as given (the tried plan first).
    """
    forced = tree._first_forced
    if forced is not None:
        return [forced, *candidates[1:]]
    if not candidates or candidates[0].name != "plate" or front.top.index is not None:
        return candidates
    axis = _axis(tree, front)
    if axis is None or float(axis @ tree.base.normal) >= 1 - AXIS_EPS:
        return candidates  # nothing to save, no axis, or straight up: the plate plan
    plate = _try(tree, front, stepper, candidates[0])
    if plate is None or plate[-1] <= 0:
        return candidates
    ahead = _ahead(tree, front, axis)
    tilted = _try(tree, front, stepper, ahead, (1 - MIN_GAIN) * plate[-1])
    if tilted is None or len(tilted) == 0 or tilted[-1] >= (1 - MIN_GAIN) * plate[-1]:
        return candidates  # no tilted layer, or it lost (its score only grows)
    n = min(len(plate), len(tilted))  # the two plans compared over as many layers (either may stop early)
    return [ahead, *candidates] if tilted[n - 1] < (1 - MIN_GAIN) * plate[n - 1] else candidates


def _ahead(tree, front: FrontRun, axis: np.ndarray) -> Candidate:
    """The tilted plan's first plane: towards ``axis`` as far as one layer turns, ``layer_height`` above the foot.

    The plane passes through the centroid of the foot's section ``layer_height`` above
    the plate (the plate layer's loops; a plate top's origin need not lie at its foot
    when several feet stand on the plate), tilted by at most :func:`~nuslice.limits.within_turn` over them.
    """
    top, h = front.top, tree.params.layer_height
    n = top.plane.normal
    pts = section(tree.mesh, Plane(top.plane.origin + h * n, n), faces=np.unique(top.seeds)).points
    if len(pts) < 2:
        return Candidate("ahead", axis, h)
    d = within_turn(axis, pts, n, tree.params.window)
    return Candidate("ahead", d, float((pts.mean(axis=0) - top.plane.origin) @ d))


def _axis(tree, front: FrontRun) -> np.ndarray | None:
    """The unit axis of the material ``LOOK_FROM .. LOOK_TO`` max_thickness above the top.

    None when there are too few faces, or when no face between ``layer_height`` and
    ``LOOK_TO`` max_thickness above the plate overhangs the base normal by more than the
    support angle (nothing for a tilted first layer to save: no plans are tried). When
    some face does, ``tree.foot_tried`` is set (the part's plans, :mod:`nuslice.slicing.plans`).
    """
    p, top, mesh = tree.params, front.top, tree.mesh
    faces = band_components(mesh, top.plane, -tree.eps, LOOK_TO * p.max_thickness, np.unique(top.seeds), front.mask)[0]
    h = top.plane.signed_distance(mesh.face_centroids[faces]) if len(faces) else np.zeros(0)
    if not (-(mesh.face_normals[faces[h > p.layer_height]] @ tree.base.normal) > np.sin(np.radians(SUPPORT_ANGLE_DEG))).any():
        return None
    tree.foot_tried = True  # something to save at a foot: the part's other plate layers are tried too (slicing.plans)
    if len(faces):
        faces = faces[h >= LOOK_FROM * p.max_thickness]
    if len(faces) < 6:
        return None
    f, a = mesh.face_normals[faces], mesh.face_areas[faces]
    mu = (a[:, None] * f).sum(axis=0) / max(float(a.sum()), 1e-300)
    _, s, vt = np.linalg.svd((f - mu) * np.sqrt(a)[:, None], full_matrices=False)
    if len(s) < 3 or s[1] < FIT_RCOND * s[0]:
        return None  # the normals do not span a circle: no axis
    d = vt[-1]
    return d if float(d @ top.plane.normal) >= 0 else -d


def _try(tree, front: FrontRun, stepper, cand: Candidate, stop: float = np.inf) -> list[float] | None:
    """Grow ``front`` for up to ``LOOK_LAYERS`` layers starting with ``cand``, score them, undo everything.

    Returns the score after each layer grown (cumulative; the first layer's, on the
    plate, is 0), or None when ``cand`` gives no first layer. The score is the area
    (mm^2) of the faces those layers reached first that overhang their layer's normal
    by more than the support angle. Growth stops early where the front would split or
    stops, and once the score reaches ``stop`` (it only grows: the plan has lost).
    The tree is left as it was, also when a step raises; the trial layers are not
    reported to the run's progress callback.
    """
    saved = (list(front.drafts), list(front.tops), front.status, set(front.partners), tree._uid)
    progress, tree.progress = tree.progress, None
    mark = tree.marks.begin()
    sin = np.sin(np.radians(SUPPORT_ANGLE_DEG))
    scores = None
    try:
        tree._first_forced = cand
        try:
            added, _ = tree.step(front, stepper)
        finally:
            tree._first_forced = None
        if added and front.drafts and tree.drafts[front.drafts[-1]].step == cand.name:
            scores = [0.0]  # the first layer rests on the plate
            for _ in range(LOOK_LAYERS - 1):
                if scores[-1] >= stop or front.status != "active" or len(split_groups(tree.mesh, front.top, tree.params.max_thickness, tree.eps, front.mask)) > 1:
                    break
                if not tree.step(front, stepper)[0]:
                    break
                scores.append(scores[-1] + _overhanging(tree, front.drafts[-1], sin))
    finally:
        for u in front.drafts[len(saved[0]):]:
            tree.drafts.pop(u, None)
            tree.claimed.pop(u, None)
        front.drafts[:], front.tops[:], front.status, front.partners, tree._uid = saved[0], saved[1], saved[2], saved[3], saved[4]
        tree.marks.undo(mark)
        tree.marks.end()
        tree.progress = progress
    return scores


def _overhanging(tree, uid: int, sin: float) -> float:
    """Area (mm^2) of the faces layer ``uid`` reached first that overhang its normal by more than ``asin(sin)``."""
    got = tree.claimed.get(uid)
    if not got:
        return 0.0
    faces = np.concatenate(got)
    over = -(tree.mesh.face_normals[faces] @ tree.drafts[uid].plane.normal) > sin
    return float(tree.mesh.face_areas[faces][over].sum())
