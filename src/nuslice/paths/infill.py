"""Zigzag (boustrophedon) infill of the region inside the perimeters (contour infill is offsets: ``plan``).

All in a layer's plane frame (2-D). The region given is the locus of bead centres: every infill
point lies in it.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Polygon

from ..tolerances import DIRECTION_EPS

__all__ = ["zigzag", "gap_lines", "INFILL_PATTERNS"]

INFILL_PATTERNS = ("zigzag", "contour", "none")


def _rot(xy: np.ndarray, c: float, s: float) -> np.ndarray:
    return np.column_stack([c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]])


def _hatch_segments(centres: Polygon, step: float, c: float, s: float) -> list[tuple[int, np.ndarray]]:
    """Hatch segments ``(line index, (2, 2) ends in rotated coordinates, left to right)``."""
    rot = shapely.affinity.rotate(centres, -math.atan2(s, c), origin=(0, 0), use_radians=True)
    x0, y0, x1, y1 = rot.bounds
    n = int(math.floor((y1 - y0) / step)) + 1
    ys = y0 + ((y1 - y0) - (n - 1) * step) / 2 + step * np.arange(n)
    lines = MultiLineString([[(x0 - 1, y), (x1 + 1, y)] for y in ys])
    cut = rot.intersection(lines)
    segs: list[tuple[int, np.ndarray]] = []
    for g in getattr(cut, "geoms", [cut]):
        if not isinstance(g, LineString) or g.is_empty or g.length <= DIRECTION_EPS * step:
            continue
        a = np.asarray(g.coords, float)[[0, -1]]
        if a[0, 0] > a[1, 0]:
            a = a[::-1]
        j = int(np.argmin(np.abs(ys - a[0, 1])))
        segs.append((j, a))
    segs.sort(key=lambda t: (t[0], t[1][0, 0]))
    return segs


def zigzag(centres: Polygon, step: float, angle_deg: float, *, max_link: float | None = None, tol: float = 0.0) -> list[np.ndarray]:
    """Boustrophedon paths (k, 2) over ``centres`` with lines ``step`` apart at ``angle_deg`` from the frame's ``u`` axis.

    Consecutive lines are joined end to end when the link is at most ``max_link`` long (default
    ``2 step``) and stays inside ``centres`` (within ``tol``); otherwise a new path starts.
    """
    if centres.is_empty or step <= 0:
        return []
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    segs = _hatch_segments(centres, step, c, s)
    if not segs:
        return []
    max_link = 2.0 * step if max_link is None else max_link
    region = centres.buffer(tol)
    rot_region = shapely.affinity.rotate(region, -math.atan2(s, c), origin=(0, 0), use_radians=True)
    used = np.zeros(len(segs), bool)
    by_line: dict[int, list[int]] = {}
    for k, (j, _) in enumerate(segs):
        by_line.setdefault(j, []).append(k)
    paths: list[np.ndarray] = []
    for k0 in range(len(segs)):
        if used[k0]:
            continue
        used[k0] = True
        chain = [segs[k0][1]]
        j = segs[k0][0]
        while True:
            end = chain[-1][-1]
            best, best_d, best_seg = None, max_link, None
            for k in by_line.get(j + 1, []):
                if used[k]:
                    continue
                a = segs[k][1]
                for cand in (a, a[::-1]):
                    d = float(np.hypot(*(cand[0] - end)))
                    if d <= best_d:
                        best, best_d, best_seg = k, d, cand
            if best is None or not rot_region.covers(LineString([end, best_seg[0]])):
                break
            used[best] = True
            chain.append(best_seg)
            j += 1
        pts = np.concatenate(chain)
        paths.append(_rot(pts, c, s))
    return paths


def gap_lines(region, reach: float, covered, width: float, min_area: float) -> list[np.ndarray]:
    """Centre lines for the gaps the perimeters and the infill leave in the middle of ``region``.

    Where a region is a little wider than its perimeters but narrower than the first
    infill bead needs (between a hole's perimeters and the outline's, say), neither
    reaches its middle. ``reach`` is the distance from the outline the perimeters cover;
    ``covered`` (a polygon or None) the area the infill beads cover. Each gap left,
    ``region`` beyond ``reach`` less ``covered``, of area at least ``min_area``, gets
    one straight bead centre line along its long axis (the long side of its minimum
    rotated rectangle, through its centre), clipped to the gap grown by a quarter of
    ``width``. Returns (k, 2) polylines in the region's frame; none when nothing is left.
    """
    band = region.buffer(-reach, quad_segs=4)
    if band.is_empty:
        return []
    gaps = band if covered is None or covered.is_empty else band.difference(covered)
    out = []
    for g in getattr(gaps, "geoms", [gaps]):
        if g.geom_type != "Polygon" or g.area < min_area:
            continue
        r = np.asarray(g.minimum_rotated_rectangle.exterior.coords)[:4]
        e = np.diff(np.vstack([r, r[:1]]), axis=0)
        k = int(np.argmax(np.hypot(e[:, 0], e[:, 1])))
        c, d = r.mean(axis=0), e[k]
        piece = LineString([c - d, c + d]).intersection(g.buffer(width / 4, quad_segs=4))
        parts = [q for q in getattr(piece, "geoms", [piece]) if q.geom_type == "LineString" and q.length > 0]
        if parts:
            out.append(np.asarray(max(parts, key=lambda q: q.length).coords))
    return out
