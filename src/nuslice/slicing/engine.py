"""The non-uniform planar slicing loop (Lettori et al. 2024; docs/algorithm-notes.md), on a tree of fronts.

Each step samples a front's current loops, fits the next build direction to the
surface normals on the Gauss sphere, steps ``layer_height`` along it and corrects
the trial plane (translate or rotate) until the local thickness of every point of
the new loops lies within ``[min_thickness, max_thickness]``. Only the loops
connected to the previous layer through the surface between the two planes belong
to the new layer. The pitfalls of a literal implementation are handled here:

* a zero-width window gives exact uniform slicing (no fit, no iteration);
* a trial plane that misses is not the end: the previous direction is tried, then
  shorter parallel steps, and only then is the front closed;
* a front is closed with a cap through the highest remaining point, so nothing
  thicker than ``max_thickness`` is left above its last layer;
* ill-conditioned Gauss maps and vanishing rotation axes (see
  :func:`nuslice.directions.fit_direction` and :func:`nuslice.limits.correct`);
* planes through vertices and edges (the half-open rule of
  :func:`nuslice.geometry.section`).

``fronts="single"`` is the paper's single stack. ``fronts="branch"`` grows a tree
(:mod:`nuslice.slicing.fronts`): a front whose material falls apart continues as
one child front per piece, fronts that meet again are joined by a merge layer
(:mod:`nuslice.slicing.merge`), and with ``unreached="slice"`` whatever no front
reached is sliced as fronts of its own (:mod:`nuslice.slicing.growth`).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import numpy as np

from ..errors import ParameterError
from ..geometry.exact import sample_normals
from ..geometry.mesh import Mesh
from ..geometry.plane import Plane
from ..geometry.regions import orient_regions
from ..geometry.scratch import FaceScratch, unique_ids
from ..geometry.section import section
from ..tolerances import CAP_RTOL, SECTION_EPS
from .cut import Cut, cap_cut, cut_plane, height_above, remainder
from .finish import finish
from .fronts import Draft, FrontRun, Top, make_top, next_front, split_groups, subset_top
from .growth import slice_unreached
from .hints import tree_hints
from .lookahead import first_layer
from .marks import FaceMarks, FreshMask
from .rings import came_round
from .merge import resolve_waiting, try_merge
from .params import SliceParams, make_params
from .plans import best_result, first_progress, trial_direction
from .step import Candidate, GaussFitStepper, StepContext, Stepper

__all__ = ["slice_prepared", "Candidate", "GaussFitStepper", "SliceParams", "StepContext", "Stepper", "make_params", "FRONTS", "UNREACHED"]

log = logging.getLogger(__name__)

Progress = Callable[[float, int], None]

#: ``fronts=``: one stack (the paper) or a tree of fronts.
FRONTS = ("branch", "single")
#: ``unreached=``: slice what the fronts did not reach as fronts of its own, or only report it.
UNREACHED = ("slice", "report")
#: Pieces of a layer split into fronts of their own only when the material within this
#: many ``max_thickness`` above it does not join them (a tilted next plane reaches
#: higher than ``max_thickness`` on one side: a saddle just above would join them there).
SPLIT_REACH = 1.0
#: A front started by a merge does not split again for this many layers (the pieces it
#: joined were just found connected: splitting them at once would repeat the merge).
MERGE_SPLIT_HOLD = 3
#: Seconds between two calls of the progress callback (its covered area is a sum over the mesh).
REPORT_EVERY = 0.1
class Tree:
    """The layers being built: fronts, their drafts, covered faces, warnings."""

    def __init__(self, mesh: Mesh, params: SliceParams, progress: Progress | None, *, branch: bool):
        self.mesh, self.params, self.progress, self.branch = mesh, params, progress, branch
        self.eps = SECTION_EPS * mesh.scale
        self.scratch = FaceScratch(mesh.n_faces)  # the run's scratch arrays, not the frozen mesh's
        self._first_forced = None  # the candidate a look-ahead trial forces (slicing.lookahead)
        self.plate_height, self.turn_limited, self.foot_tried, self.check = params.layer_height, False, False, None  # a plan's (slicing.plans)
        self.win = params.window
        self.base = Plane(params.base_origin, params.base_normal)
        self.total_area = float(mesh.face_areas.sum())
        self.drafts: dict[int, Draft] = {}
        self._uid = 0
        # covered faces, the front that first reached each face and its layer (draft id); every
        # write goes through self.marks.set (trial growth is undone from its log, not from copies)
        self.marks = FaceMarks(mesh.n_faces)
        self.covered, self.owner, self.owner_layer = self.marks.covered, self.marks.owner, self.marks.owner_layer
        self.claimed: dict[int, list[np.ndarray]] = {}  # draft id -> the faces it was the first to reach
        self._reported = -np.inf
        self.warnings: list[str] = []
        self.fronts: list[FrontRun] = []
        self.merges = 0
        # The footprint on the base plane, taken a hair above it (empty when the part only
        # touches the plate at a point). The build plate supports everything within reach
        # of it: the first layer's seeds are all faces that come within max_thickness of
        # the base plane (a foot that starts a hair above the plate is deposited on it).
        # (both from the spatial index's candidates: the same faces as over the whole mesh)
        sec0, hole0, region0 = orient_regions(section(mesh, self.base, faces=mesh.face_index.near_plane(self.base, bias=-self.eps), bias=-self.eps))
        cand = np.sort(mesh.face_index.band(self.base, -self.eps, params.max_thickness + self.eps))
        dv = mesh.vertices @ self.base.normal - float(self.base.origin @ self.base.normal)
        d0, d1, d2 = (dv.take(mesh.faces[cand, k]) for k in range(3))  # each face's corner heights, elementwise max / min
        near = cand[(np.maximum(np.maximum(d0, d1), d2) >= -self.eps) & (np.minimum(np.minimum(d0, d1), d2) <= params.max_thickness + self.eps)]
        seeds = np.union1d(near, sec0.faces[sec0.faces >= 0])
        top = make_top(sec0, hole0, region0, self.base, seeds, None, params.sampling_distance)
        groups = split_groups(mesh, top, SPLIT_REACH * params.max_thickness, self.eps) if branch else []
        if len(groups) > 1:  # separate feet or bodies on the plate: one front each
            for loops, s in groups:
                self.new_front(None, subset_top(top, loops, s, params.sampling_distance))
        else:
            self.new_front(None, top)

    # -- bookkeeping
    def new_front(self, parent: int | None, top: Top, **kw) -> FrontRun:
        anc = frozenset() if parent is None else self.fronts[parent].ancestors | {parent}
        kw.setdefault("ancestors", anc)
        f = FrontRun(len(self.fronts), parent, [top], **kw)
        self.fronts.append(f)
        if len(self.fronts) == 2:  # a real tree: its walks and merge plans gather the corners of a few faces
            self.mesh.triangles  # thousands of times, one take each from the (m, 3, 3) array (Mesh.corners), not
            # two; 72 bytes a face, not paid by a single tube (one front) nor by the single stack
        return f

    def report(self, *, final: bool = False) -> None:
        """Call ``check`` (a watched plan's, :mod:`nuslice.slicing.plans`), then ``progress`` (at most every ``REPORT_EVERY`` seconds, and at the end)."""
        if self.check is not None:
            self.check(self)
        if self.progress is not None:
            now = time.perf_counter()
            if not final and now - self._reported < REPORT_EVERY:
                return
            self._reported = now
            a = self.mesh.face_areas[self.covered].sum()
            self.progress(float(a / self.total_area) if self.total_area > 0 else 1.0, len(self.drafts))

    def claim(self, front: FrontRun, faces: np.ndarray, uid: int) -> None:
        """Mark ``faces`` covered; the ones nobody reached before belong to ``front``'s layer ``uid``."""
        faces = np.asarray(faces, np.int64)
        self.marks.set("covered", faces, True)
        new = faces[self.owner[faces] < 0]
        self.marks.set("owner", new, front.id)
        self.marks.set("owner_layer", new, uid)
        self.claimed.setdefault(uid, []).append(new)

    def foreign(self, front: FrontRun, faces: np.ndarray) -> set[int]:
        """Fronts other than ``front`` and its ancestors that already reached some of ``faces``."""
        if not self.branch or front.no_merge:
            return set()
        o = self.owner[faces]
        o = o[(o >= 0) & (o != front.id)]
        if len(o) == 0:
            return set()
        return {int(x) for x in unique_ids(o) if x not in front.ancestors}

    def cycled(self, front: FrontRun, faces: np.ndarray) -> bool:
        """Whether ``faces`` hold material ``front`` finished in an older layer (:func:`~nuslice.slicing.rings.came_round`)."""
        return self.branch and came_round(self, front, faces)

    def accept(self, front: FrontRun, cut: Cut, plane: Plane, below: Top, iterations: int, kind: str, step: str) -> bool:
        """Add the layer of ``cut`` (on ``plane``) deposited on ``below``, the top of ``front``.

        In a tree, a layer that would reach material another front already reached is
        not added: ``front`` waits there for a merge (False is returned).
        """
        seeds = unique_ids(cut.sec.faces[cut.sec.faces >= 0])
        faces = np.concatenate([cut.reached, seeds])
        other = self.foreign(front, faces)
        if other:
            front.status = "waiting"
            front.partners |= other
            return False
        if self.cycled(front, faces):
            front.status = "cycled"
            return False
        uid = self._uid
        self._uid += 1
        top = make_top(cut.sec, cut.hole, cut.region, plane, seeds, uid, self.params.sampling_distance)
        self.drafts[uid] = Draft(
            uid=uid,
            front=front.id,
            parents=() if below.index is None else (below.index,),
            plane=top.plane,
            sec=cut.sec, hole=cut.hole, region=cut.region,
            thickness=below.plane.signed_distance(cut.sec.points),
            iterations=iterations,
            kind=kind,
            step=step,
            support=front.support and below.index is None,
            below=below.plane,
        )
        front.push(top, uid)
        self.claim(front, cut.reached, uid)
        self.claim(front, seeds, uid)
        self.report()
        return True

    def pop(self, front: FrontRun) -> Draft:
        """Remove ``front``'s last layer and the marks of the faces only it reached (they are free again)."""
        front.tops.pop()
        d = self.drafts.pop(front.drafts.pop())
        mine = self.claimed.get(d.uid)  # the faces it was the first to reach (some may have been undone)
        gone = unique_ids(np.concatenate(mine)) if mine else np.zeros(0, np.int64)
        gone = gone[self.owner_layer[gone] == d.uid]
        for name, value in (("owner", -1), ("owner_layer", -1), ("covered", False)):
            self.marks.set(name, gone, value)
        return d

    def cut(self, plane: Plane, below: Top, front: FrontRun) -> Cut | None:
        # with several fronts a plane crosses other branches too: section only near this front's walk
        near = self.branch and len(self.fronts) > 1
        return cut_plane(self.mesh, plane, below.plane, below.seeds, self.eps, self.scratch, self.walkable(front, below), not self.branch, near)

    def walkable(self, front: FrontRun, top: Top):  # front.mask, and for a front a merge started, not what the merged fronts deposited
        return FreshMask(self.marks, [top], front.closed, front.mask) if front.closed else front.mask

    # -- one step
    def step(self, front: FrontRun, stepper: Stepper) -> tuple[bool, int]:
        """Try to add the next layer on ``front``: ``(added, corrections spent)``.

        Candidates are tried in order: the stepper's (corrected until the window
        holds, at most ``max_iterations`` times), then the previous direction at
        ``layer_height``; with a zero-width window only the latter (exact uniform).
        """
        p, top = self.params, front.top
        n_i = top.plane.normal
        normals = sample_normals(self.mesh, top.samples, top.sample_faces)  # exact normals on a B-Rep, else facet normals
        ctx = StepContext(self.mesh, p, top.plane, top.sec, top.samples, normals, top.seeds)
        uniform = Candidate("uniform", n_i, p.layer_height, correctable=False)
        parallel = Candidate("parallel", n_i, p.layer_height, correctable=False)
        flat = p.uniform or front.flat  # (a flat front: the last resort for what no other front reached)
        candidates = [uniform] if flat else [*stepper.propose(ctx), parallel]
        if front.steer is not None and not flat:  # steered towards a merge
            candidates.insert(0, Candidate("steer", front.steer, p.layer_height))
        if self.branch and not flat:  # a foot on the plate, a flat underside within reach
            candidates[:0] = tree_hints(self, front)
            candidates = first_layer(self, front, stepper, candidates)  # a foot's first layer: the better plan ahead
        spent = 0
        for cand in candidates:
            d = trial_direction(self, cand, top)  # (a plan may limit its turn: slicing.plans)
            trial = Plane(top.plane.origin + cand.height * d, d)
            it = 0
            while (cut := self.cut(trial, top, front)) is not None:
                z = top.plane.signed_distance(cut.sec.points)
                if self.win.holds(float(z.min()), float(z.max())):
                    return self.accept(front, cut, trial, top, spent + it, "layer", cand.name), spent + it
                if it >= p.max_iterations or not cand.correctable:
                    break
                trial = stepper.correct(trial, cut.sec.points, ctx)
                it += 1
            spent += it
        return False, spent

    def maybe_split(self, front: FrontRun) -> None:
        """Continue ``front`` as one child front per piece its top falls apart into."""
        if not self.branch or len(front.drafts) < front.split_hold:
            return
        groups = split_groups(self.mesh, front.top, SPLIT_REACH * self.params.max_thickness, self.eps, self.walkable(front, front.top))
        if len(groups) <= 1:
            return
        front.status = "split"
        for loops, seeds in groups:
            child = self.new_front(front.id, subset_top(front.top, loops, seeds, self.params.sampling_distance), mask=front.mask, closed=front.closed, flat=front.flat)
            child.no_merge = front.no_merge
            front.children.append(child.id)
            # each piece's own faces are its child's: a sibling whose tilted plane reaches
            # them meets it there (a merge) instead of slicing that piece a second time
            self.marks.set("owner", seeds, child.id)

    # -- the end of a front
    def remainder(self, front: FrontRun, top: Top, reach: float) -> tuple[np.ndarray, float]:
        """Faces above ``top`` within ``reach`` connected to it, and their highest point above it."""
        rem = remainder(self.mesh, top.plane, top.seeds, reach, self.eps, self.scratch, self.walkable(front, top), not self.branch)
        return rem, height_above(self.mesh, rem, top.plane)

    def cap(self, front: FrontRun, t: float, rem: np.ndarray, iterations: int) -> bool:
        """Close ``front`` with a plane parallel to its top at height ``t``; False if it cuts nothing."""
        top = front.top
        found = cap_cut(self.mesh, top.plane, t, top.seeds, self.eps, self.params.layer_height, self.scratch, self.walkable(front, top), not self.branch)
        if found is None:
            return False
        cut, plane = found
        cut.reached = unique_ids(np.concatenate([cut.reached, rem]))
        return self.accept(front, cut, plane, top, iterations, "cap", "cap")

    def replan_top(self, front: FrontRun, spent: int, *, max_back: int = 4) -> bool:
        """Re-plan the top of ``front`` when what is left is too thin for a cap of its own.

        For ``k = 1 .. max_back`` layers back, the material above that layer, of
        height ``T``, is shared over the fewest equal parallel layers ``m`` whose
        thickness ``T / m`` fits the window; the ``k`` layers are replaced by them,
        the last one a cap. ``m = 1`` merges the thin remainder into the layer
        below; ``m = k + 1`` shares it over one layer more. Returns False (nothing
        changed) when no ``k`` works: exact uniform slicing of a height that is not
        a multiple of the layer height, for example.
        """
        p, win = self.params, self.win
        if p.uniform:
            return False  # uniform slicing stays exact: every layer H apart, a thin cap if need be
        lo, hi = p.min_thickness - win.tol, p.max_thickness + win.tol
        for k in range(1, min(max_back, len(front.drafts), len(front.tops) - 1) + 1):
            if any(self.drafts[u].kind != "layer" for u in front.drafts[-k:]):
                break
            below = front.tops[-k - 1]
            rem, T = self.remainder(front, below, (k + 1) * p.max_thickness + win.tol)
            m = max(1, int(np.ceil(T / hi)))
            if not lo <= T / m <= hi or m > k + 1:
                continue
            planes = [below.plane.offset(j * T / m) for j in range(1, m)]  # the plan's regular layers
            spent += sum(self.drafts[u].iterations for u in front.drafts[-k:])
            saved = (list(front.drafts), list(front.tops), self.marks.begin(), front.status)
            popped = [self.pop(front) for _ in range(k)]
            if self._replay(front, planes, spent, lo, hi, rem):
                self.marks.end()
                return True
            for u in front.drafts:
                if u not in saved[0]:
                    self.drafts.pop(u, None)
            for d in popped:
                self.drafts[d.uid] = d
            front.drafts[:], front.tops[:] = saved[0], saved[1]
            self.marks.undo(saved[2])
            self.marks.end()
            front.status = saved[3]
        return False

    def _replay(self, front: FrontRun, planes: list[Plane], spent: int, lo: float, hi: float, rem: np.ndarray) -> bool:
        """Add the re-planned layers and the cap (False, leaving a partial state, when one fails)."""
        for plane in planes:
            top = front.top
            cut = self.cut(plane, top, front)
            if cut is None or not self.accept(front, cut, plane, top, spent, "layer", "parallel"):
                return False
            spent = 0
        top_rem, t_top = self.remainder(front, front.top, hi)
        if lo <= t_top <= hi and self.cap(front, t_top, top_rem, spent):
            self.claim(front, rem, front.drafts[-1])
            return True
        return False

    def close(self, front: FrontRun, spent: int) -> str:
        """Nothing within reach along the proposed directions: close ``front`` or step shorter.

        Returns ``"done"``, ``"stepped"`` (a shorter parallel layer was added: go on)
        or ``"waiting"`` (what is left is reached by another front too: a merge).
        """
        p, win, top = self.params, self.win, front.top
        lo, hi = p.min_thickness - win.tol, p.max_thickness + win.tol
        rem, t = self.remainder(front, top, hi)
        other = self.foreign(front, rem)
        if other:
            front.status = "waiting"
            front.partners |= other
            return "waiting"
        if self.cycled(front, rem):
            front.status = "cycled"
            return "done"
        # a merge that closed the gap between fronts facing each other: its loop faces reach
        # beyond it only into what those fronts deposited (FreshMask), and nothing else is left
        first = self.drafts[front.drafts[0]] if len(front.drafts) == 1 and front.closed else None
        closed = first is not None and any(float(self.drafts[u].plane.normal @ first.plane.normal) < 0 for u in first.parents) and bool(np.isin(rem, top.seeds).all())
        if t <= CAP_RTOL * p.layer_height or closed:
            self.marks.set("covered", rem, True)
            return "done"
        if t <= hi:
            if t < lo and self.replan_top(front, spent):
                return "done"
            if self.cap(front, t, rem, spent):
                if t < lo:
                    self.warnings.append(f"front {front.id}: its cap is {t:.3g} mm thick, below min_thickness")
                return "done"
            if front.status in ("waiting", "cycled"):
                return front.status
        for h in np.linspace(p.layer_height, p.min_thickness, 5)[1:]:
            plane = top.plane.offset(float(h))
            cut = self.cut(plane, top, front)
            if cut is not None:
                if self.accept(front, cut, plane, top, spent, "layer", "parallel"):
                    return "stepped"
                return front.status
        return "done"


def grow(tree: Tree, stepper: Stepper) -> None:
    """Step the active fronts (the lowest first) until every front is closed, split or merged."""
    p = tree.params
    while True:
        front = next_front(tree)
        if front is None:
            if not resolve_waiting(tree):
                return
            continue
        if len(tree.drafts) >= p.max_layers:
            tree.warnings.append(f"stopped after {p.max_layers} layers (the limit for this part)")
            log.warning(tree.warnings[-1])
            return
        added, spent = tree.step(front, stepper)
        if added:
            tree.maybe_split(front)
            continue
        if front.status != "waiting" and front.status != "cycled":
            r = tree.close(front, spent)
            if r == "done" and front.status != "cycled":
                front.status = "done"
                continue
            if r == "stepped":
                tree.maybe_split(front)
                continue
        if front.status == "cycled":
            tree.warnings.append(f"front {front.id} came round to its own earlier layers (a ring): it ends there")
            front.status = "done"
            continue
        try_merge(tree, front)


def slice_prepared(
    mesh: Mesh,
    params: SliceParams,
    *,
    input_info: dict,
    progress: Progress | None = None,
    stepper: Stepper | None = None,
    strategy: str = "gauss-fit",
    fronts: str = "single",
    unreached: str = "report",
    order: str = "height",
    judge: Callable | None = None,
):
    """Slice ``mesh`` with validated ``params`` (the engine behind :func:`nuslice.slice_mesh`).

    ``stepper`` proposes each next plane and corrects it (see :class:`Stepper`);
    the default is the paper's Gauss-map fit with translate/rotate corrections.
    Whatever the stepper proposes, the engine keeps only connected loops, accepts
    a plane only when its thickness is within the window, falls back to the
    previous direction, closes each front and reports what was not reached.

    ``fronts`` is ``"single"`` (one stack) or ``"branch"`` (a tree of fronts);
    ``unreached`` is ``"report"`` or ``"slice"`` (only with ``fronts="branch"``:
    what no front reached becomes fronts of its own); ``order`` is the build order
    of a tree, ``"height"`` or ``"branch"`` (:func:`nuslice.slicing.fronts.build_order`).
    ``judge(result)`` rates a result: with it, a part whose foot has something to save is sliced with other first layers too, the best kept (:mod:`nuslice.slicing.plans`).
    """
    if fronts not in FRONTS:
        raise ParameterError(f"fronts must be one of {', '.join(FRONTS)}, got {fronts!r}")
    if unreached not in UNREACHED:
        raise ParameterError(f"unreached must be one of {', '.join(UNREACHED)}, got {unreached!r}")
    if unreached == "slice" and fronts == "single":
        raise ParameterError("unreached='slice' needs fronts='branch' (a single stack can only report what it did not reach)")
    t0 = time.perf_counter()
    stepper = stepper or GaussFitStepper()

    def build(plan: tuple[float, bool] | None = None, watch=None) -> Tree:
        tree = Tree(mesh, params, progress, branch=fronts == "branch")
        tree.unreached_mode, tree.stepper, tree.progress = unreached, stepper, first_progress(tree, progress, judge)
        if plan is not None:  # an other plan's plate layer and turns, its growth watched (slicing.plans)
            (tree.plate_height, tree.turn_limited), (tree.check, tree.progress) = plan, watch(tree)
        grow(tree, stepper)
        if fronts == "branch" and unreached == "slice":
            slice_unreached(tree, lambda: grow(tree, stepper))
        return tree

    done = lambda tree: finish(tree, input_info=input_info, strategy=strategy, order=order, elapsed=time.perf_counter() - t0)
    tree = build()
    if tree.foot_tried and judge is not None:  # a foot had something to save: other plans sliced, the best kept
        return best_result(tree, build, done, judge, progress)
    return done(tree)
