"""``plan_paths``: deposition paths for every layer of a slicing, in print order, with process parameters."""

from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Callable

import numpy as np
import shapely

from ..errors import ParameterError
from ..tolerances import PATH_SIMPLIFY_RTOL, SHARE_RTOL
from .beads import critical_centre_distance
from .frames import LayerFrame, from_plane, layer_frames, path_tangents, tool_quaternions
from .infill import INFILL_PATTERNS, gap_lines, zigzag
from .outline import layer_regions, offset_rings, open_polylines
from .process import ProcessParams, apply_process, make_process
from .resample import SEAM_MODES, arc_length, densify, ragged, roll_closed, seam_index
from .summary import summarise
from .thickness import point_thickness
from .toolpaths import KINDS, Toolpaths

__all__ = ["plan_paths", "PathOptions"]

PERIMETER, INFILL, TRAVEL = (KINDS.index(k) for k in ("perimeter", "infill", "travel"))


@dataclass(frozen=True)
class PathOptions:
    """The geometric options of :func:`plan_paths` (see its docstring)."""

    width: float
    perimeters: int
    infill: str
    step_over: float
    infill_angle: float
    seam: str
    point_spacing: float
    lift: float
    lead_angle: float
    work_angle: float
    rear: tuple[float, float, float]

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


@dataclass
class _Piece:
    kind: int
    closed: bool
    xy: np.ndarray  # (k, 2), closed rings repeat their first point
    w_eff: float


def _check(opts: PathOptions) -> None:
    for name in ("width", "step_over", "point_spacing"):
        v = getattr(opts, name)
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be a positive number, got {v!r}")
    if not (math.isfinite(opts.lift) and opts.lift >= 0):
        raise ParameterError(f"lift must be zero or positive, got {opts.lift!r}")
    if opts.step_over > opts.width:
        raise ParameterError(f"step_over ({opts.step_over:g}) must not exceed the bead width ({opts.width:g}): beads would not touch")
    if not (isinstance(opts.perimeters, (int, np.integer)) and 0 <= opts.perimeters <= 1000):
        raise ParameterError(f"perimeters must be a whole number from 0, got {opts.perimeters!r}")
    if opts.infill not in INFILL_PATTERNS:
        raise ParameterError(f"infill must be one of {', '.join(INFILL_PATTERNS)}, got {opts.infill!r}")
    if opts.seam not in SEAM_MODES:
        raise ParameterError(f"seam must be one of {', '.join(SEAM_MODES)}, got {opts.seam!r}")
    if opts.perimeters == 0 and opts.infill == "none":
        raise ParameterError("perimeters=0 with infill='none' leaves nothing to print")
    for name in ("lead_angle", "work_angle"):
        v = getattr(opts, name)
        if not (math.isfinite(v) and -89.0 <= v <= 89.0):
            raise ParameterError(f"{name} must be between -89 and 89 degrees, got {v!r}")


def _ring_length(rings: list[np.ndarray]) -> float:
    return float(sum(np.linalg.norm(np.diff(r, axis=0), axis=1).sum() for r in rings))


def _share(region, a: float, b: float | None, length: float, o: PathOptions) -> float:
    """Section width of beads of total ``length`` filling the band of ``region`` between inward offsets ``a`` and ``b``.

    Each bead deposits the material of the part of the layer it fills: its width share is the
    band's area over the beads' length (``b = None``: the band reaches the region's core), about the
    step-over; kept within ``[s / 2, W]``.
    """
    if length <= 0:
        return o.step_over
    outer = region.area if a <= 0 else region.buffer(-a, quad_segs=4).area
    inner = 0.0 if b is None else region.buffer(-b, quad_segs=4).area
    return float(np.clip((outer - inner) / length, o.step_over / 2, o.width))


def _ring_pieces(region, dists: np.ndarray, kind: int, last_to_core: bool, from_outline: bool, o: PathOptions) -> list[_Piece]:
    """Closed rings at the inward offsets ``dists``; the first level's share starts at the outline if ``from_outline``."""
    s = o.step_over
    out: list[_Piece] = []
    levels = offset_rings(region, dists)
    for k, rings in enumerate(levels):
        a = 0.0 if (k == 0 and from_outline) else dists[k] - s / 2
        core = last_to_core and (k == len(levels) - 1 or not levels[k + 1])
        w = _share(region, a, None if core else dists[k] + s / 2, _ring_length(rings), o)
        out += [_Piece(kind, True, r, w) for r in rings]
    return out


def _region_pieces(region, pos: int, o: PathOptions) -> list[_Piece]:
    """One region's beads in the layer's plane frame: perimeters from the outline inwards, then the infill."""
    W, s, N = o.width, o.step_over, o.perimeters
    start = W / 2 + N * s  # distance of the first infill bead centre from the outline
    centres = None if o.infill == "none" else region.buffer(-start, quad_segs=4)
    no_infill = centres is None or centres.is_empty
    pieces = _ring_pieces(region, W / 2 + s * np.arange(N), PERIMETER, no_infill, True, o)
    if no_infill:  # no room for infill: the middle the perimeters miss, if any, gets gap beads
        return pieces if centres is None else pieces + [_Piece(INFILL, False, ln, s) for ln in _gaps(region, centres, o)]
    if o.infill == "zigzag":
        angle = o.infill_angle + 90.0 * (pos % 2)
        lines = [ln for ln in zigzag(centres, s, angle, tol=PATH_SIMPLIFY_RTOL * W) if len(ln) >= 2]
        if pos % 2:
            lines = [ln[::-1] for ln in lines[::-1]]
        lines += _gaps(region, centres, o)
        w = _share(region, 0.0 if N == 0 else start - s / 2, None, _ring_length(lines), o)
        return pieces + [_Piece(INFILL, False, ln, w) for ln in lines]
    k = int(np.ceil(_depth(centres) / s)) + 1
    gaps = [_Piece(INFILL, False, ln, s) for ln in _gaps(region, centres, o)]
    return pieces + _ring_pieces(region, start + s * np.arange(k), INFILL, True, N == 0, o) + gaps


def _gaps(region, centres, o: PathOptions) -> list[np.ndarray]:
    """Centre lines for the middle of a region the perimeters and the infill both miss (:func:`~nuslice.paths.infill.gap_lines`)."""
    W, s, N = o.width, o.step_over, o.perimeters
    if N == 0:
        return []
    reach = W + (N - 1) * s  # the perimeters' beads cover this far from the outline
    covered = centres.buffer(W / 2, quad_segs=4) if not centres.is_empty else None
    return gap_lines(region, reach - 1e-6 * W, covered, W, min_area=0.25 * W * W)


def _balance(pieces: list[_Piece], area: float, o: PathOptions) -> float:
    """Make the beads of one region carry its whole area: sum(share x length) = area.

    The band shares already do to a fraction of a per cent on ordinary regions; where a band is
    left without beads (a sliver of infill region beside a hole, say) its area goes to the other
    beads, evenly per length, each share staying within ``[s / 2, W]``. Returns the area no bead
    could take (0 unless every share is at its bound).
    """
    lengths = np.array([_ring_length([p.xy]) for p in pieces])
    w = np.array([p.w_eff for p in pieces])
    lo, hi = o.step_over / 2, o.width
    for _ in range(4):
        gap = area - float(w @ lengths)
        free = (w < hi) if gap > 0 else (w > lo)
        if abs(gap) <= SHARE_RTOL * area or not free.any():
            break
        w = np.where(free, np.clip(w + gap / lengths[free].sum(), lo, hi), w)
    for p, x in zip(pieces, w, strict=True):
        p.w_eff = float(x)
    return max(0.0, area - float(w @ lengths))


def _layer_pieces(layer, frame: LayerFrame, pos: int, o: PathOptions) -> tuple[list[_Piece], list, list[float], float]:
    """The layer's paths in its plane frame, its regions, the areas of the regions too narrow for a bead
    of width ``W`` (they get no path) and the area the beads cannot carry (see :func:`_balance`)."""
    regions = layer_regions(layer, frame, simplify=PATH_SIMPLIFY_RTOL * o.width)
    pieces: list[_Piece] = []
    skipped: list[float] = []
    unfilled = 0.0
    for region in regions:
        ps = _region_pieces(region, pos, o)
        if not ps:
            skipped.append(region.area)
            continue
        unfilled += _balance(ps, region.area, o)
        pieces += ps
    pieces += [_Piece(PERIMETER, False, xy, o.width) for xy in open_polylines(layer, frame)]
    return pieces, regions, skipped, unfilled


def _depth(poly) -> float:
    """An upper bound of the largest inscribed radius of ``poly``."""
    minx, miny, maxx, maxy = poly.bounds
    return 0.5 * min(maxx - minx, maxy - miny)


def _to_3d(pieces: list[_Piece], frame: LayerFrame, pos: int, o: PathOptions, prev_end) -> list[np.ndarray]:
    """Resampled 3-D points of each piece, closed rings restarted at their seam."""
    xy, off = ragged([p.xy for p in pieces], 2)
    xy, off = densify(xy, off, o.point_spacing)
    pts = from_plane(xy, frame)
    out = []
    rear = np.asarray(o.rear, float)
    for i, p in enumerate(pieces):
        q = pts[off[i] : off[i + 1]]
        if p.closed:
            j = seam_index(q, mode=o.seam, layer_pos=pos, stagger=o.width, u=frame.u, previous_end=prev_end, rear=rear)
            q = roll_closed(q, j)
        out.append(q)
        if len(q):
            prev_end = q[-1]
    return out


def _layer_volume(result, layer, frame: LayerFrame, regions, frames) -> float:
    """Volume of the layer's slab: region area x thickness at the region's centroid (exact for one parent)."""
    vol = 0.0
    for r in regions:
        c = from_plane(np.asarray(r.centroid.coords, float), frame)
        vol += r.area * float(point_thickness(result, layer, c, frames)[0])
    return vol


def _travel(a: np.ndarray, na: np.ndarray, b: np.ndarray, nb: np.ndarray, lift: float) -> np.ndarray:
    return np.array([a + lift * na, b + lift * nb])


@dataclass
class _Collected:
    paths: list  # (kind, closed, layer, points (k, 3), normal (3,), w_eff, thickness (k,) or None)
    layer_volume: float = 0.0
    skipped: list = None  # (layer index, area) of regions without a path
    unfilled: float = 0.0  # area (mm^2, summed over layers) the beads' shares cannot carry


def _collect(result, o: PathOptions, progress) -> _Collected:
    frames = layer_frames(result)
    col = _Collected([], skipped=[])
    prev_end, prev_n = None, None
    n = len(result.layers)
    for pos, layer in enumerate(result.layers):
        frame = frames[pos]
        pieces, regions, skipped, unfilled = _layer_pieces(layer, frame, pos, o)
        col.skipped += [(layer.index, a) for a in skipped]
        col.unfilled += unfilled
        col.layer_volume += _layer_volume(result, layer, frame, regions, frames)
        pts3 = _to_3d(pieces, frame, pos, o, prev_end)
        thick = point_thickness(result, layer, np.concatenate(pts3), frames) if pts3 else np.zeros(0)
        k0 = 0
        for p, q in zip(pieces, pts3, strict=True):
            if len(q) < 2:
                k0 += len(q)
                continue
            if prev_end is None:
                col.paths.append((TRAVEL, False, layer.index, (q[0] + o.lift * frame.n)[None], frame.n, 0.0, None))
            else:
                col.paths.append((TRAVEL, False, layer.index, _travel(prev_end, prev_n, q[0], frame.n, o.lift), frame.n, 0.0, None))
            col.paths.append((p.kind, p.closed, layer.index, q, frame.n, p.w_eff, thick[k0 : k0 + len(q)]))
            k0 += len(q)
            prev_end, prev_n = q[-1], frame.n
        if progress is not None:
            progress((pos + 1) / n, len(col.paths))
    if prev_end is not None:
        col.paths.append((TRAVEL, False, result.layers[-1].index, (prev_end + o.lift * prev_n)[None], prev_n, 0.0, None))
    return col


def _assemble(col: _Collected, o: PathOptions, p: ProcessParams) -> dict[str, np.ndarray]:
    """Per-point arrays of all paths (vectorised over the points)."""
    kinds = np.array([c[0] for c in col.paths], np.int8)
    pts, off = ragged([c[3] for c in col.paths], 3)
    counts = np.diff(off)
    normals = np.repeat(np.array([c[4] for c in col.paths]).reshape(-1, 3), counts, axis=0)
    printing = np.repeat(kinds != TRAVEL, counts)
    w_eff = np.repeat(np.array([c[5] for c in col.paths]), counts)
    thick = np.zeros(len(pts))
    if printing.any():
        thick[printing] = np.concatenate([c[6] for c in col.paths if c[0] != TRAVEL])
    tang = path_tangents(pts, off)
    first, last = off[:-1], off[1:] - 1
    # travel points keep the orientation of the printing point they lead to (or come from)
    quat = tool_quaternions(tang, normals, lead_deg=o.lead_angle, work_deg=o.work_angle)
    trav_paths = np.flatnonzero(kinds == TRAVEL)
    for i in trav_paths:  # per path (a few per layer), not per point
        j = off[i + 1] if off[i + 1] < len(pts) else off[i] - 1
        quat[off[i] : off[i + 1]] = quat[max(j, 0)]
    pr_off = np.concatenate([[0], np.cumsum(counts[kinds != TRAVEL])])
    arc = np.concatenate([arc_length(c[3]) for c in col.paths if c[0] != TRAVEL]) if printing.any() else np.zeros(0)
    proc = apply_process(thick[printing], w_eff[printing], arc, pr_off, p)
    speed = np.full(len(pts), p.travel_speed)
    feed, area = np.zeros(len(pts)), np.zeros(len(pts))
    clamped = np.zeros(len(pts), bool)
    speed[printing], feed[printing], area[printing], clamped[printing] = proc["speed"], proc["feed"], proc["area"], proc["clamped"]
    on = printing.copy()
    pf, pl = first[kinds != TRAVEL], last[kinds != TRAVEL]
    on[pf] = False
    dwell, blend = np.zeros(len(pts)), np.where(printing, p.blend, 0.0)
    dwell[pf] += p.dwell_start
    dwell[pl] += p.dwell_end
    blend[pf] = blend[pl] = 0.0
    width = np.where(printing, o.width, 0.0)
    return dict(points=pts, quaternion=quat, thickness=thick, width=width, area=area, speed=speed, feed=feed, on=on,
                dwell=dwell, blend=blend, clamped=clamped, offsets=off, kind=kinds,
                layer=np.array([c[2] for c in col.paths], np.int64), closed=np.array([c[1] for c in col.paths], bool))


def plan_paths(
    result,
    *,
    width: float = 6.0,
    perimeters: int = 2,
    infill: str = "zigzag",
    step_over: float | None = None,
    infill_angle: float = 0.0,
    seam: str = "aligned",
    point_spacing: float = 2.0,
    lift: float = 5.0,
    lead_angle: float = 0.0,
    work_angle: float = 0.0,
    rear=(0.0, 1.0, 0.0),
    process: ProcessParams | dict | None = None,
    part_volume: float | None = None,
    source: dict | None = None,
    progress: Callable[[float, int], None] | None = None,
) -> Toolpaths:
    """Deposition paths and process parameters for every layer of ``result``, in print order.

    Parameters
    ----------
    result : SliceResult
        A slicing (``nuslice.slice_mesh`` or ``nuslice.load_layers``). Layer order is print order.
    width : float
        Bead width ``W`` (mm).
    perimeters : int
        Contour-parallel beads per region: the first at ``W/2`` inside the outline (outside the
        holes), the next ``step_over`` further in each.
    infill : str
        ``"zigzag"`` (direction turned 90 degrees every layer), ``"contour"`` or ``"none"``.
    step_over : float, optional
        Centre distance of neighbouring beads; default the critical centre distance of the
        parabolic bead in Ding et al.'s tangent overlapping model, ``0.738 W`` as the paper reports
        it (:func:`nuslice.paths.beads.critical_centre_distance`; ``2 W / 3`` is the flat-top one).
    infill_angle : float
        Zigzag direction on even layers, degrees from the layer frame's ``u`` axis.
    seam : str
        Start of closed loops: ``"aligned"``, ``"nearest"`` (to the previous path's end) or
        ``"rear"`` (furthest along ``rear``); moved by ``W`` of arc length per layer (cycle of 3).
    point_spacing : float
        Largest distance between consecutive path points (mm); corners are kept.
    lift : float
        Travel moves rise this far along the layer normal above the path ends (mm).
    lead_angle, work_angle : float
        Tool tilts about the tool's ``y`` and ``x`` axes (degrees).
    rear : (3,) float
        The "rear" direction for ``seam="rear"``.
    process : ProcessParams or dict, optional
        The process model and its parameters (:mod:`nuslice.paths.process`); ``height_nom``
        defaults to the slicing's ``layer_height`` and ``step_over`` to the one above.
    part_volume : float, optional
        The part's volume (mm^3), compared with the deposited volume in the summary.
    source : dict, optional
        ``{"file", "sha256"}`` of the layers file, stored in the result.
    progress : callable, optional
        ``progress(fraction, paths)`` after each layer.

    Returns
    -------
    Toolpaths
    """
    s = critical_centre_distance(width) if step_over is None else float(step_over)
    o = PathOptions(float(width), perimeters, infill, s, float(infill_angle), seam, float(point_spacing), float(lift),
                    float(lead_angle), float(work_angle), tuple(float(x) for x in rear))
    _check(o)
    pdict = process.to_dict() if isinstance(process, ProcessParams) else dict(process or {})
    pdict.setdefault("height_nom", float(result.params.get("layer_height") or 2.0))
    pdict["step_over"] = s
    p = make_process(**pdict)
    col = _collect(result, o, progress)
    if not col.paths:
        raise ParameterError("no layer has a closed region wide enough for a path")
    arrays = _assemble(col, o, p)
    shapely_version = shapely.__version__
    tp_kwargs = dict(arrays, process={**o.to_dict(), **p.to_dict(), "shapely": shapely_version}, source=dict(source or {}))
    tmp = Toolpaths(**tp_kwargs)
    summary = summarise(tmp, layers=len(result.layers), layers_volume=col.layer_volume, part_volume=part_volume)
    summary["skipped_regions"] = len(col.skipped)
    summary["skipped_area_mm2"] = round(float(sum(a for _, a in col.skipped)), 3)
    summary["unfilled_area_mm2"] = round(col.unfilled, 3)
    summary["warnings"] = [] if not col.skipped else [
        f"{len(col.skipped)} region(s) of {len({k for k, _ in col.skipped})} layer(s) are narrower than the bead "
        f"width {o.width:g} mm and get no path ({summary['skipped_area_mm2']:.3g} mm^2; first: layer {col.skipped[0][0]}); "
        "a narrower width would reach them"
    ]
    return Toolpaths(**{**tp_kwargs, "summary": summary})
