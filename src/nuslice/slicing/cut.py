"""One trial plane of a front: its kept loops, the cap through the top, what is left above.

The engine (:mod:`nuslice.slicing.engine`) asks these for every trial plane. A
plane's loops are kept only when connected to the front's seeds through the
surface between the two planes (:mod:`nuslice.slicing.connectivity`); a front may
also be limited to a set of faces (``mask``: a front grown for one region).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.exact import exact_loops
from ..geometry.mesh import Mesh
from ..geometry.plane import Plane
from ..geometry.regions import nesting_closure, orient_regions, signed_areas
from ..geometry.scratch import FaceScratch, unique_ids
from ..geometry.section import Section, section
from ..tolerances import CAP_FALLBACK_RTOL, CAP_RTOL
from .connectivity import band_components, band_faces, between_faces, flood, reachable_faces, section_and_reach
from .wedge import wedge_walk

__all__ = ["Cut", "cap_cut", "cut_plane", "height_above", "keep_connected", "remainder"]


@dataclass
class Cut:
    """The kept loops of a trial plane."""

    sec: Section
    hole: np.ndarray
    region: np.ndarray
    reached: np.ndarray  # faces between the planes connected to the previous loops


def _reach(mesh: Mesh, plane: Plane, previous: Plane, seeds: np.ndarray, pad: float, mask: np.ndarray | None, opposite: bool, scratch: FaceScratch, near: bool):
    if mask is None:
        return section_and_reach(mesh, plane, previous, seeds, pad=pad, opposite=opposite, scratch=scratch, near=near)
    index = mesh.face_index
    if opposite:
        allowed = between_faces(mesh, previous, plane, faces=index.between(previous, plane, pad=pad), pad=pad, opposite=opposite)
        reached = flood(mesh, allowed[mask[allowed]], seeds, sort=False, scratch=scratch)
    else:
        reached = wedge_walk(mesh, previous, plane, seeds, pad=pad, scratch=scratch, mask=mask)
    return section(mesh, plane, faces=index.near_plane(plane)), reached


def cut_plane(
    mesh: Mesh,
    plane: Plane,
    previous: Plane,
    seeds: np.ndarray,
    pad: float,
    scratch: FaceScratch,
    mask: np.ndarray | None = None,
    opposite: bool = True,
    near: bool = False,
) -> Cut | None:
    """Section ``plane`` and keep the regions connected to ``seeds`` (None if nothing is kept).

    ``scratch`` is the run's scratch arrays; ``mask`` (m,) bool limits the wedge
    walk to some faces; ``opposite`` see :func:`~nuslice.slicing.connectivity.between_faces`;
    ``near`` see :func:`~nuslice.slicing.connectivity.section_and_reach`.
    """
    # from the spatial index (only faces near the planes), section and wedge walk concurrently
    sec, reached = _reach(mesh, plane, previous, seeds, pad, mask, opposite, scratch, near)
    kept = keep_connected(sec, reached, scratch)
    if kept is None:
        return None
    cut, sec, keep, loop_hit = kept
    extra = keep & ~loop_hit
    if extra.any():
        # holes kept with their region but not reached from below: a cavity that starts
        # between the planes. Its surface there belongs to this layer too.
        more = np.concatenate([sec.loop_faces(i) for i in np.flatnonzero(extra)])
        more = more[more >= 0]
        if opposite:
            allowed = mesh.face_index.between(previous, plane, pad=pad)
            if mask is not None:
                allowed = allowed[mask[allowed]]
            also = reachable_faces(mesh, previous, plane, more, faces=allowed, pad=pad, scratch=scratch)
        else:
            also = wedge_walk(mesh, previous, plane, more, pad=pad, scratch=scratch, mask=mask)
        cut.reached = unique_ids(np.concatenate([reached, also]))
    # the hook for exact geometry (a B-Rep behind the tessellation): the kept loops become
    # the exact section's, so the window is checked on them; a plain mesh keeps its loops
    cut.sec = exact_loops(mesh, plane, cut.sec)
    return cut


def keep_connected(sec: Section, reached: np.ndarray, scratch: FaceScratch):
    """The regions of ``sec`` with a loop on a ``reached`` face (holes kept with their region).

    Returns ``(cut, oriented section, keep mask, loop_hit mask)`` or None when no
    loop is reached.
    """
    if sec.n_loops == 0 or len(reached) == 0:
        return None
    touch = scratch.isin(sec.faces, reached)  # np.isin without sorting the wedge
    loop_hit = np.maximum.reduceat(touch.astype(np.int8), sec.offsets[:-1]).astype(bool)
    if not loop_hit.any():
        return None
    # only the loops that may nest with a reached one are classified (the others are never kept)
    sec, hole, region = orient_regions(sec, nesting_closure(sec, loop_hit))
    keep_region = np.zeros(sec.n_loops, bool)
    keep_region[region[loop_hit]] = True
    keep = keep_region[region]
    idx = np.flatnonzero(keep)
    remap = np.full(sec.n_loops, -1)
    remap[idx] = np.arange(len(idx))
    return Cut(sec.subset(idx), hole[idx], remap[region[idx]], reached), sec, keep, loop_hit


def height_above(mesh: Mesh, faces: np.ndarray, plane: Plane) -> float:
    """Highest vertex of ``faces`` above ``plane`` (0 when there are none)."""
    if len(faces) == 0:
        return 0.0
    v = mesh.vertices[unique_ids(mesh.faces[faces])]
    return max(0.0, float(plane.signed_distance(v).max()))


def cap_cut(
    mesh: Mesh, prev: Plane, t: float, seeds: np.ndarray, pad: float, H: float, scratch: FaceScratch, mask: np.ndarray | None = None, opposite: bool = True
):
    """The cap plane parallel to ``prev`` at the highest remaining point, and its cut.

    Exactly at that point the plane may only touch the part (a sliver round one
    vertex, decided by rounding) where half the cap tolerance lower it cuts the real
    outline of the top. The exact plane is kept when its loops enclose at least half
    the area of the lower one (a flat top parallel to the layers: the top face
    itself), the lower one otherwise.
    """

    def area(cut):
        return float(np.abs(signed_areas(cut.sec)).sum())

    exact = prev.offset(t)
    lower = prev.offset(t - 0.5 * CAP_RTOL * H)
    c_exact = cut_plane(mesh, exact, prev, seeds, pad, scratch, mask, opposite)
    c_lower = cut_plane(mesh, lower, prev, seeds, pad, scratch, mask, opposite)
    if c_exact is not None and (c_lower is None or area(c_exact) >= 0.5 * area(c_lower)):
        return c_exact, exact
    if c_lower is not None:
        return c_lower, lower
    plane = prev.offset(t - CAP_FALLBACK_RTOL * t)
    cut = cut_plane(mesh, plane, prev, seeds, pad, scratch, mask, opposite)
    return None if cut is None else (cut, plane)


def remainder(
    mesh: Mesh, prev: Plane, seeds: np.ndarray, reach: float, pad: float, scratch: FaceScratch, mask: np.ndarray | None = None, opposite: bool = True
) -> np.ndarray:
    """Faces above ``prev`` within ``reach`` of it, connected to the seeds through such faces.

    With ``opposite=False`` (branch-wise slicing) faces are linked only through edges
    that meet the band (:func:`~nuslice.slicing.fronts.band_components`).
    """
    if not opposite:
        return band_components(mesh, prev, -pad, reach, np.asarray(seeds, np.int64)[mask[seeds]] if mask is not None else seeds, mask)[0]
    near = band_faces(mesh, prev, -pad, reach, faces=mesh.face_index.band(prev, -pad, reach))
    if mask is not None:
        near = near[mask[near]]
    return flood(mesh, near, seeds, scratch=scratch)
