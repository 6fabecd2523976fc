"""Join the slicings of a split part's bodies into one result (``nuslice.geometry.split``).

Each body is sliced on its own, from its own base plane. The joined result holds:

* the layers of body 0, then of each further body in the order the splits made them
  (a body after its parent: a valid print order), renumbered;
* the fronts, renumbered; a root front of a body built on a split plane gets that plane
  as its ``start`` and, as its parent, the front of the layer it rests on;
* the first layer of such a front rests on the parent body's layers whose slabs hold
  the contact (the body's internal faces on its base under the layer's loops); its
  ``parent`` (and only parent: it is measured from its start plane, not a merge) is the
  last of them in the print order, and every body comes after all of its parent's layers;
* the mesh: the bodies' meshes side by side (closed shells touching at the cuts); the
  internal faces (the cuts) are not surface: :attr:`SliceResult.internal`.
"""

from __future__ import annotations

from dataclasses import replace
from collections.abc import Sequence

import numpy as np

from ..geometry.mesh import Mesh
from ..geometry.plane import Plane
from .records import Front
from .result import Layer, SliceResult

__all__ = ["join_bodies", "joined_mesh"]


def joined_mesh(bodies) -> tuple[Mesh, np.ndarray, np.ndarray]:
    """The bodies side by side: ``(mesh, internal (m,) bool, face_offsets (b + 1,) int)``."""
    v_off = np.cumsum([0] + [len(b.vertices) for b in bodies])
    f_off = np.cumsum([0] + [len(b.faces) for b in bodies])
    V = np.concatenate([b.vertices for b in bodies]).astype(np.float64)
    F = np.concatenate([np.asarray(b.faces, np.int64) + v_off[i] for i, b in enumerate(bodies)])
    internal = np.concatenate([b.internal for b in bodies])
    return Mesh(V, F, closed=True), internal, f_off


def _contact(body, r_parent: SliceResult, first: Layer, tol: float) -> list[int]:
    """Layers of the parent body's result whose slabs hold the contact under ``first``'s loops."""
    tris = body.vertices[body.faces[body.internal]]
    if len(tris) == 0:
        return []
    c = np.concatenate([tris.mean(axis=1), tris.reshape(-1, 3)])
    on = np.abs(body.base.signed_distance(c)) <= tol
    c = c[on]
    if len(first.points):
        grow = float(np.nanmax(first.thickness, initial=0.0)) + tol
        lo, hi = first.points.min(axis=0) - grow, first.points.max(axis=0) + grow
        near = np.all((c >= lo) & (c <= hi), axis=1)
        c = c[near] if near.any() else c
    out = []
    for k, L in enumerate(r_parent.layers):
        if len(L.points) == 0:
            continue
        P = r_parent.parent_plane(L)
        inside = (P.signed_distance(c) >= -tol) & (L.plane.signed_distance(c) <= tol)
        if not inside.any():
            continue
        grow = float(np.nanmax(L.thickness, initial=0.0)) + tol
        lo, hi = L.points.min(axis=0) - grow, L.points.max(axis=0) + grow
        if np.any(np.all((c[inside] >= lo) & (c[inside] <= hi), axis=1)):
            out.append(k)
    return out


def _summary(results: Sequence[SliceResult], mesh: Mesh, internal: np.ndarray, covered, time_s: float, warnings: Sequence[str]) -> dict:
    n = sum(len(r.layers) for r in results)
    s = [r.summary for r in results]

    def total(key):
        return sum((x.get(key) or 0) for x in s)

    area = mesh.face_areas[~internal]
    surface = float(area.sum())
    out = {
        "strategy": s[0].get("strategy"),
        "layers": n,
        "cap_layers": total("cap_layers"),
        "thickness_min": min(x.get("thickness_min") for x in s if x.get("thickness_min") is not None),
        "thickness_max": max(x.get("thickness_max") for x in s if x.get("thickness_max") is not None),
        "iterations_max": max((x.get("iterations_max") or 0) for x in s),
        "iterations_mean": round(total("iterations_total") / n, 6) if n else 0.0,
        "iterations_total": total("iterations_total"),
        "unreached_regions": total("unreached_regions"),
        "unreached_area_mm2": round(float(total("unreached_area_mm2")), 6),
        "surface_area_mm2": round(surface, 6),
        "covered_fraction": round(float(mesh.face_areas[covered & ~internal].sum() / surface), 6) if covered is not None and surface > 0 else None,
        "time_s": round(float(time_s), 4),
        "warnings": [*warnings, *(f"body {i}: {w}" for i, x in enumerate(s) for w in x.get("warnings") or ())],
    }
    for key in ("fronts", "merges", "support_fronts", "support_start_area_mm2"):
        if all(x.get(key) is not None for x in s):
            out[key] = total(key)
    out["bodies"] = len(results)
    if s[0].get("order") is not None:
        out["order"] = s[0].get("order")
    return out


def join_bodies(results: Sequence[SliceResult], bodies, *, params: dict, input_info: dict, tol: float, time_s: float,
                warnings: Sequence[str] = ()) -> SliceResult:
    """One :class:`SliceResult` of the bodies' results (module docstring).

    Parameters
    ----------
    results : sequence of SliceResult
        Body ``i``'s slicing, from its own base plane, on ``Mesh(bodies[i].vertices, bodies[i].faces)``.
    bodies : sequence of nuslice.geometry.split.Body
    params : dict
        The joined result's parameters (body 0's, with the splits).
    input_info : dict
        The input record (the part before the split: its file, hash and face count).
    tol : float
        Distance (mm) within which a contact point lies on a split plane or in a slab.
    time_s : float
        The whole run's time.
    warnings : sequence of str
        Warnings of the whole run, before the bodies' own.
    """
    mesh, internal, f_off = joined_mesh(bodies)
    l_off = np.cumsum([0] + [len(r.layers) for r in results])
    fr_off = np.cumsum([0] + [len(r.fronts) for r in results])
    layers: list[Layer] = []
    fronts: list[Front] = []
    for i, (r, body) in enumerate(zip(results, bodies, strict=True)):
        lo, fo = int(l_off[i]), int(fr_off[i])
        start_of: dict[int, int] = {}
        if body.parent is not None:
            rp, po = results[body.parent], int(l_off[body.parent])
            for f in r.fronts:
                if f.parent is None and f.start is None and not f.support:
                    under = _contact(body, rp, r.layers[f.first], tol) or [len(rp.layers) - 1]
                    start_of[f.id] = po + under[-1]
        for L in r.layers:
            parent = None if L.parent is None else lo + L.parent
            parents = tuple(lo + p for p in L.parents)
            if L.front in start_of and r.fronts[L.front].first == L.index:
                parent = start_of[L.front]
                parents = (parent,)
            faces = None if L.faces is None else np.where(L.faces >= 0, L.faces + f_off[i], L.faces)
            layers.append(replace(L, index=lo + L.index, parent=parent, parents=parents, front=fo + L.front, faces=faces))
        for f in r.fronts:
            fp = None if f.parent is None else fo + f.parent
            start = f.start
            if f.id in start_of:
                start = Plane(body.base.origin, body.base.normal)
                fp = layers[start_of[f.id]].front
            fronts.append(replace(f, id=fo + f.id, parent=fp, first=lo + f.first, last=lo + f.last, start=start))
    covered = None
    if all(r.covered is not None for r in results):
        covered = np.concatenate([np.asarray(r.covered, bool) for r in results])
    unreached = [u for r in results for u in r.unreached]
    return SliceResult(
        layers=tuple(layers),
        unreached=tuple(unreached),
        params=params,
        input=input_info,
        summary=_summary(results, mesh, internal, covered, time_s, warnings),
        base=results[0].base,
        mesh=mesh,
        covered=covered,
        fronts=tuple(fronts),
        internal=internal,
    )
