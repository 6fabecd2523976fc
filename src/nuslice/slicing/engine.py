"""The non-uniform planar slicing loop (Lettori et al. 2024; algorithm.md sections 3 and 4).

Each step samples the current layer's loops, fits the next build direction to the
surface normals on the Gauss sphere, steps ``layer_height`` along it and corrects
the trial plane (translate or rotate) until the local thickness of every point of
the new loops lies within ``[min_thickness, max_thickness]``. Only the loops
connected to the previous layer through the surface between the two planes belong
to the new layer. The pitfalls of a literal implementation are handled here:

* a zero-width window gives exact uniform slicing (no fit, no iteration);
* a trial plane that misses is not the end: the previous direction is tried, then
  shorter parallel steps, and only then is the stack closed;
* the stack is closed with a cap through the highest remaining point, so nothing
  thicker than ``max_thickness`` is left above the last layer;
* ill-conditioned Gauss maps and vanishing rotation axes (see
  :func:`nuslice.directions.fit_direction` and :func:`nuslice.limits.correct`);
* planes through vertices and edges (the half-open rule of
  :func:`nuslice.geometry.section`).

Whatever the stack does not reach is reported in ``SliceResult.unreached``.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..directions import fit_direction
from ..geometry.mesh import Mesh
from ..geometry.plane import Plane, unit
from ..geometry.regions import orient_regions
from ..geometry.sampling import sample_loops
from ..geometry.section import Section, section
from ..limits import Window, correct
from ..tolerances import CAP_RTOL, SECTION_EPS, THICKNESS_RTOL, WINDOW_RTOL
from .connectivity import band_faces, flood, section_and_reach
from .coverage import unreached_regions
from .result import Layer, SliceResult

__all__ = ["Candidate", "GaussFitStepper", "SliceParams", "StepContext", "Stepper", "make_params", "slice_prepared"]

log = logging.getLogger(__name__)

Progress = Callable[[float, int], None]


@dataclass(frozen=True)
class SliceParams:
    """Validated slicing parameters (see :func:`nuslice.slice_mesh`)."""

    layer_height: float
    min_thickness: float
    max_thickness: float
    base_origin: np.ndarray
    base_normal: np.ndarray
    sampling_distance: float
    max_iterations: int = 30
    max_layers: int = 100_000

    @property
    def window(self) -> Window:
        return Window(self.min_thickness, self.max_thickness, THICKNESS_RTOL * self.layer_height)

    @property
    def uniform(self) -> bool:
        return self.max_thickness - self.min_thickness <= WINDOW_RTOL * self.layer_height

    def to_dict(self) -> dict:
        return {
            "layer_height": self.layer_height,
            "min_thickness": self.min_thickness,
            "max_thickness": self.max_thickness,
            "base_origin": [float(x) for x in self.base_origin],
            "base_normal": [float(x) for x in self.base_normal],
            "sampling_distance": self.sampling_distance,
            "max_iterations": self.max_iterations,
        }


def _positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return v


def make_params(
    mesh: Mesh,
    *,
    layer_height,
    min_thickness,
    max_thickness,
    base_origin=None,
    base_normal=(0.0, 0.0, 1.0),
    sampling_distance=None,
    max_iterations: int = 30,
) -> SliceParams:
    """Check the parameters against each other and the part; fill in the defaults."""
    h = _positive("layer_height", layer_height)
    a = _positive("min_thickness", min_thickness)
    b = _positive("max_thickness", max_thickness)
    if a > h:
        raise ValueError(f"min_thickness ({a:g}) must not exceed layer_height ({h:g})")
    if b < h:
        raise ValueError(f"max_thickness ({b:g}) must not be below layer_height ({h:g})")
    s = h if sampling_distance is None else _positive("sampling_distance", sampling_distance)
    n = unit(base_normal, name="base normal")
    if base_origin is None:
        d = mesh.vertices @ n
        o = mesh.vertices[int(np.argmin(d))].copy()
    else:
        o = np.asarray(base_origin, dtype=float).reshape(-1)
        if o.shape != (3,) or not np.all(np.isfinite(o)):
            raise ValueError(f"base origin must be three finite numbers, got {base_origin!r}")
    if not isinstance(max_iterations, (int, np.integer)) or max_iterations < 1:
        raise ValueError(f"max_iterations must be a positive integer, got {max_iterations!r}")
    extent = float(np.ptp(mesh.vertices @ n)) if len(mesh.vertices) else 0.0
    if h > 10 * mesh.scale:
        raise ValueError(f"layer_height ({h:g} mm) is larger than the part itself ({mesh.scale:.3g} mm across)")
    if mesh.scale / a > 2e5:
        raise ValueError(
            f"min_thickness ({a:g} mm) is absurdly small for a part {mesh.scale:.3g} mm across "
            "(more than 200000 layers); check the units"
        )
    if mesh.scale / s > 1e6:
        raise ValueError(f"sampling_distance ({s:g} mm) is too small for a part {mesh.scale:.3g} mm across")
    dist = mesh.vertices @ n - float(o @ n)
    eps = SECTION_EPS * mesh.scale
    if not (dist.min() < eps < dist.max()):
        raise ValueError(
            "the base plane does not cut the part: move --base-origin onto the part "
            f"(the part spans {float(dist.min()):.3g} to {float(dist.max()):.3g} mm from it along the base normal)"
        )
    # a stack can wind (helices): allow many times the straight-line count
    max_layers = int(50 * max(extent, mesh.scale) / a) + 100
    return SliceParams(h, a, b, o, n, s, int(max_iterations), max_layers)


# ---------------------------------------------------------------------- one plane
@dataclass
class _Cut:
    """The kept loops of a trial plane."""

    sec: Section
    hole: np.ndarray
    region: np.ndarray
    reached: np.ndarray  # faces between the planes connected to the previous loops


def _cut(mesh: Mesh, plane: Plane, previous: Plane, seeds: np.ndarray, pad: float) -> _Cut | None:
    """Section ``plane`` and keep the regions connected to ``seeds`` (None if nothing is kept)."""
    # from the spatial index (only faces near the planes), section and wedge walk concurrently
    sec, reached = section_and_reach(mesh, plane, previous, seeds, pad=pad)
    if sec.n_loops == 0:
        return None
    if len(reached) == 0:
        return None
    touch = mesh.face_index.isin(sec.faces, reached)  # np.isin without sorting the wedge
    loop_hit = np.maximum.reduceat(touch.astype(np.int8), sec.offsets[:-1]).astype(bool)
    if not loop_hit.any():
        return None
    sec, hole, region = orient_regions(sec)
    keep_region = np.zeros(sec.n_loops, bool)
    keep_region[region[loop_hit]] = True
    keep = keep_region[region]
    idx = np.flatnonzero(keep)
    remap = np.full(sec.n_loops, -1)
    remap[idx] = np.arange(len(idx))
    return _Cut(sec.subset(idx), hole[idx], remap[region[idx]], reached)


def _centroid_on(plane: Plane, pts: np.ndarray) -> Plane:
    """The same plane with its origin moved to the centroid of ``pts`` (kept when there are none)."""
    if len(pts) == 0:
        return plane
    c = pts.mean(axis=0)
    c = c - plane.normal * float((c - plane.origin) @ plane.normal)
    return Plane(c, plane.normal)


# ---------------------------------------------------------------------- the loop
def slice_prepared(
    mesh: Mesh,
    params: SliceParams,
    *,
    input_info: dict,
    progress: Progress | None = None,
    stepper: "Stepper | None" = None,
    strategy: str = "gauss-fit",
) -> SliceResult:
    """Slice ``mesh`` with validated ``params`` (the engine behind :func:`nuslice.slice_mesh`).

    ``stepper`` proposes each next plane and corrects it (see :class:`Stepper`);
    the default is the paper's Gauss-map fit with translate/rotate corrections.
    Whatever the stepper proposes, the engine keeps only connected loops, accepts
    a plane only when its thickness is within the window, falls back to the
    previous direction, closes the stack and reports what was not reached.
    """
    t0 = time.perf_counter()
    eps = SECTION_EPS * mesh.scale
    H = params.layer_height
    win = params.window
    base = Plane(params.base_origin, params.base_normal)
    total_area = float(mesh.face_areas.sum())
    warnings: list[str] = []

    # the footprint on the base plane (empty when the part only touches it at a point:
    # the first layer then grows from the faces near the plate, see base_seeds)
    sec0 = section(mesh, base, bias=-eps)
    sec0, _, _ = orient_regions(sec0)
    covered = np.zeros(mesh.n_faces, bool)
    # faces wholly below the base plane are never sliced
    layers: list[Layer] = []
    front_sec = sec0
    front_plane = base
    # The build plate supports everything within reach of it: the first layer's seeds
    # are all faces that come within max_thickness of the base plane (a foot that
    # starts a hair above the plate is deposited on it), not only the base section's.
    dbase = (mesh.vertices @ base.normal - float(base.origin @ base.normal))[mesh.faces]
    near_base = np.flatnonzero((dbase.max(axis=1) >= -eps) & (dbase.min(axis=1) <= params.max_thickness + eps))
    base_seeds = np.union1d(near_base, sec0.faces[sec0.faces >= 0])
    # the section under each layer with its plane and seed faces, base first
    fronts: list[tuple[Section, Plane, np.ndarray]] = [(sec0, base, base_seeds)]
    parent: int | None = None

    def report():
        if progress is not None:
            progress(float(mesh.face_areas[covered].sum() / total_area) if total_area > 0 else 1.0, len(layers))

    def accept(cut: _Cut, plane: Plane, previous: Plane, iterations: int, kind: str, step: str) -> None:
        nonlocal front_sec, front_plane, parent
        pts, _ = sample_loops(cut.sec, params.sampling_distance)
        top = _centroid_on(plane, pts if len(pts) else cut.sec.points)
        th = previous.signed_distance(cut.sec.points)
        layer = Layer(
            index=len(layers),
            parent=parent,
            plane=top,
            points=cut.sec.points,
            offsets=cut.sec.offsets,
            closed=cut.sec.closed,
            hole=cut.hole,
            region=cut.region,
            thickness=th,
            faces=cut.sec.faces,
            iterations=iterations,
            kind=kind,
            step=step,
        )
        layers.append(layer)
        fronts.append((cut.sec, top, np.unique(cut.sec.faces[cut.sec.faces >= 0])))
        covered[cut.reached] = True
        front_sec, front_plane, parent = cut.sec, top, layer.index
        report()

    stepper = stepper or GaussFitStepper()
    replanned = False  # the end of the stack was re-planned once already
    while True:
        if len(layers) >= params.max_layers:
            warnings.append(f"stopped after {params.max_layers} layers (the limit for this part)")
            log.warning(warnings[-1])
            break
        samples, sfaces = sample_loops(front_sec, params.sampling_distance)
        prev = _centroid_on(front_plane, samples if len(samples) else front_sec.points)
        n_i = prev.normal
        seeds = fronts[-1][2]
        ctx = StepContext(mesh, params, prev, front_sec, samples, mesh.face_normals[sfaces], seeds)
        if params.uniform:
            candidates = [Candidate("uniform", n_i, H, correctable=False)]
        else:
            candidates = list(stepper.propose(ctx))
            candidates.append(Candidate("parallel", n_i, H, correctable=False))
        done = False
        spent = 0
        for cand in candidates:
            trial = Plane(prev.origin + cand.height * cand.direction, cand.direction)
            it = 0
            while True:
                cut = _cut(mesh, trial, prev, seeds, eps)
                if cut is None:
                    break
                z = prev.signed_distance(cut.sec.points)
                if win.holds(float(z.min()), float(z.max())):
                    accept(cut, trial, prev, spent + it, "layer", cand.name)
                    done = True
                    break
                if it >= params.max_iterations or not cand.correctable:
                    break
                trial = stepper.correct(trial, cut.sec.points, ctx)
                it += 1
            spent += it
            if done:
                break
        if done:
            continue
        # nothing within reach along the chosen directions: close the stack or step shorter
        rem = _remainder(mesh, prev, seeds, params.max_thickness + win.tol, eps)
        t_rem = _height(mesh, rem, prev)
        if t_rem <= CAP_RTOL * H:
            covered[rem] = True
            break
        if t_rem <= params.max_thickness + win.tol:
            if t_rem < params.min_thickness - win.tol and layers and layers[-1].kind == "layer":
                # too thin for a cap of its own: merge it with the last layer if the
                # result stays within max_thickness over the last layer's parent
                last = layers[-1]
                below = fronts[-2]
                b_samples, _ = sample_loops(below[0], params.sampling_distance)
                b_prev = _centroid_on(below[1], b_samples if len(b_samples) else below[0].points)
                b_seeds = below[2]
                b_rem = _remainder(mesh, b_prev, b_seeds, 2 * params.max_thickness + win.tol, eps)
                t_b = _height(mesh, b_rem, b_prev)
                half = 0.5 * t_b
                if (
                    not replanned
                    and t_b > params.max_thickness + win.tol
                    and params.min_thickness - win.tol <= half <= params.max_thickness + win.tol
                ):
                    # too thick to merge: share what is left over the last two layers
                    plane = b_prev.offset(half)
                    cut = _cut(mesh, plane, b_prev, b_seeds, eps)
                    if cut is not None:
                        layers.pop()
                        fronts.pop()
                        front_sec, front_plane, parent = below[0], below[1], last.parent
                        accept(cut, plane, b_prev, spent + last.iterations, "layer", "parallel")
                        replanned = True
                        continue
                if params.min_thickness - win.tol <= t_b <= params.max_thickness + win.tol:
                    cap = _cap(mesh, b_prev, t_b, b_seeds, eps, H)
                    if cap is not None:
                        layers.pop()
                        fronts.pop()
                        front_sec, front_plane, parent = below[0], below[1], last.parent
                        cap[0].reached = np.union1d(cap[0].reached, b_rem)
                        accept(cap[0], cap[1], b_prev, spent + last.iterations, "cap", "cap")
                        covered[rem] = True
                        break
            cap = _cap(mesh, prev, t_rem, seeds, eps, H)
            if cap is not None:
                cap[0].reached = np.union1d(cap[0].reached, rem)
                accept(cap[0], cap[1], prev, spent, "cap", "cap")
                if t_rem < params.min_thickness - win.tol:
                    warnings.append(
                        f"layer {len(layers) - 1} (the cap) is {t_rem:.3g} mm thick, below min_thickness"
                    )
                break
        stepped = False
        for t in np.linspace(H, params.min_thickness, 5)[1:]:
            plane = prev.offset(float(t))
            cut = _cut(mesh, plane, prev, seeds, eps)
            if cut is not None:
                accept(cut, plane, prev, spent, "layer", "parallel")
                stepped = True
                break
        if not stepped:
            break

    unreached = unreached_regions(mesh, covered, base=base, layers=layers)
    elapsed = time.perf_counter() - t0
    summary = _summary(layers, unreached, mesh, covered, elapsed, warnings, strategy)
    report()
    return SliceResult(
        layers=tuple(layers),
        unreached=tuple(unreached),
        params={**params.to_dict(), "strategy": strategy},
        input=dict(input_info),
        summary=summary,
        base=base,
        mesh=mesh,
        covered=covered,
    )


@dataclass(frozen=True)
class StepContext:
    """What a stepper may look at to propose the next plane.

    Attributes
    ----------
    mesh : Mesh
    params : SliceParams
    previous : Plane
        The current layer's plane, its origin at the loops' centroid.
    section : Section
        The current layer's loops.
    samples : (k, 3) float
        Points sampled along the loops every ``params.sampling_distance``.
    normals : (k, 3) float
        Unit surface normals at the samples (of the faces they lie on).
    seeds : (s,) int
        Faces the current loops lie on.
    """

    mesh: Mesh
    params: SliceParams
    previous: Plane
    section: Section
    samples: np.ndarray
    normals: np.ndarray
    seeds: np.ndarray


@dataclass(frozen=True)
class Candidate:
    """A proposed next plane: ``previous.origin + height * direction``, normal ``direction``.

    ``correctable`` candidates are corrected by the stepper until the window holds
    (at most ``max_iterations`` times); others are taken or left as they are.
    """

    name: str
    direction: np.ndarray
    height: float
    correctable: bool = True


class Stepper:
    """How a strategy chooses the next plane. Subclass and override both methods.

    ``propose(ctx)`` returns candidates, tried in order; the engine then tries the
    previous direction at ``layer_height`` and shorter parallel steps on its own.
    ``correct(trial, points, ctx)`` returns a corrected trial plane given the points
    of its kept loops.
    """

    def propose(self, ctx: StepContext) -> list[Candidate]:
        raise NotImplementedError

    def correct(self, trial: Plane, points: np.ndarray, ctx: StepContext) -> Plane:
        return correct(trial, points, ctx.previous, ctx.params.window)[0]


class GaussFitStepper(Stepper):
    """The paper's step: Gauss-map plane fit, then translate/rotate into the window."""

    def propose(self, ctx: StepContext) -> list[Candidate]:
        fit = fit_direction(ctx.normals, ctx.previous.normal)
        name = "fit" if fit.condition == "ok" else f"fit-{fit.condition}"
        return [Candidate(name, fit.direction, ctx.params.layer_height)]


def _height(mesh: Mesh, faces: np.ndarray, plane: Plane) -> float:
    """Highest vertex of ``faces`` above ``plane`` (0 when there are none)."""
    if len(faces) == 0:
        return 0.0
    v = mesh.vertices[np.unique(mesh.faces[faces])]
    return max(0.0, float(plane.signed_distance(v).max()))


def _cap(mesh: Mesh, prev: Plane, t: float, seeds: np.ndarray, pad: float, H: float):
    """The cap plane parallel to ``prev`` through the highest remaining point, and its cut."""
    for back in (0.0, CAP_RTOL * H * 0.5, 1e-3 * t):
        plane = prev.offset(t - back)
        cut = _cut(mesh, plane, prev, seeds, pad)
        if cut is not None:
            return cut, plane
    return None


def _remainder(mesh: Mesh, prev: Plane, seeds: np.ndarray, reach: float, pad: float) -> np.ndarray:
    """Faces above ``prev`` within ``reach`` of it, connected to the seeds through such faces."""
    near = band_faces(mesh, prev, -pad, reach, faces=mesh.face_index.band(prev, -pad, reach))
    return flood(mesh, near, seeds)


def _summary(layers, unreached, mesh: Mesh, covered, elapsed, warnings, strategy) -> dict:
    th_min = min((l.thickness_min for l in layers), default=float("nan"))
    th_max = max((l.thickness_max for l in layers), default=float("nan"))
    its = np.array([l.iterations for l in layers]) if layers else np.zeros(0)
    total = float(mesh.face_areas.sum())
    un_area = float(sum(u["area_mm2"] for u in unreached))
    return {
        "strategy": strategy,
        "layers": len(layers),
        "cap_layers": sum(1 for l in layers if l.kind == "cap"),
        "thickness_min": round(th_min, 6) if layers else None,
        "thickness_max": round(th_max, 6) if layers else None,
        "iterations_max": int(its.max()) if len(its) else 0,
        "iterations_mean": round(float(its.mean()), 4) if len(its) else 0.0,
        "iterations_total": int(its.sum()),
        "unreached_regions": len(unreached),
        "unreached_area_mm2": round(un_area, 6),
        "surface_area_mm2": round(total, 6),
        "covered_fraction": round(float(mesh.face_areas[covered].sum() / total), 6) if total > 0 else 1.0,
        "time_s": round(elapsed, 4),
        "warnings": list(warnings),
    }
