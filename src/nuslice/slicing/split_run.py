"""Slice a part split into bodies: parse the splits, cut the bodies, slice each, join.

:func:`slice_split` is what ``slice_mesh(splits=...)`` runs: the bodies of
:func:`nuslice.geometry.split.split_bodies`, each sliced by the same strategy with the
same window from its own base plane (body 0 from the part's base plane), in the
part's own frame (:func:`nuslice.slicing.frame.slice_in_part_frame`), then joined by
:func:`nuslice.slicing.split.join_bodies`.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence

import numpy as np

from ..errors import ParameterError
from ..geometry.mesh import Mesh
from ..geometry.plane import Plane
from ..geometry.split import split_bodies
from ..tolerances import SPLIT_RTOL
from .frame import slice_in_part_frame
from .params import SliceParams, make_params
from .result import SliceResult
from .split import join_bodies

__all__ = ["check_closed", "parse_splits", "slice_split", "split_tol"]

log = logging.getLogger(__name__)


def parse_splits(splits) -> list[Plane]:
    """Split planes from ``[(origin, normal), ...]`` (or :class:`Plane` objects).

    Raises
    ------
    ParameterError
        A split that is not an origin and a normal of three finite numbers each, or a zero normal.

    Examples
    --------
    >>> [p.normal.tolist() for p in parse_splits([((12, 0, 0), (2, 0, 0))])]
    [[1.0, 0.0, 0.0]]
    >>> parse_splits([])
    []
    """
    out = []
    for k, s in enumerate(splits or ()):
        if isinstance(s, Plane):
            out.append(s)
            continue
        try:
            o, n = s
            o = np.asarray(o, dtype=float).reshape(-1)
            n = np.asarray(n, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ParameterError(f"split {k} must be an (origin, normal) pair of three numbers each, got {s!r}") from None
        if o.shape != (3,) or n.shape != (3,) or not (np.all(np.isfinite(o)) and np.all(np.isfinite(n))):
            raise ParameterError(f"split {k} must be an (origin, normal) pair of three finite numbers each, got {s!r}")
        if float(np.linalg.norm(n)) <= 1e-12:
            raise ParameterError(f"split {k} has a zero normal")
        out.append(Plane(o, n / np.linalg.norm(n)))
    return out


def check_closed(mesh: Mesh) -> None:
    """Refuse an open part: a split cuts solids into bodies (``ParameterError``)."""
    if not mesh.closed:
        raise ParameterError("splits need a closed part: an open surface cannot be cut into bodies")


def split_tol(mesh: Mesh) -> float:
    """Distance (mm) within which a point lies on a split plane (``SPLIT_RTOL`` times the part's size)."""
    return SPLIT_RTOL * float(mesh.scale)


def _body_params(body, mesh: Mesh, params: SliceParams, first: bool) -> SliceParams:
    origin = params.base_origin if first else body.base.origin
    normal = params.base_normal if first else body.base.normal
    return make_params(
        mesh,
        layer_height=params.layer_height,
        min_thickness=params.min_thickness,
        max_thickness=params.max_thickness,
        base_origin=origin,
        base_normal=normal,
        sampling_distance=params.sampling_distance,
        max_iterations=params.max_iterations,
    )


def slice_split(run: Callable, mesh: Mesh, params: SliceParams, splits: Sequence[Plane], *, info: dict,
                progress: Callable[[float, int], None] | None = None, options: dict | None = None) -> SliceResult:
    """Slice ``mesh`` split by ``splits`` (module docstring); the joined result.

    Parameters
    ----------
    run : callable
        The strategy (``nuslice.strategies.get_strategy(name)``).
    mesh : Mesh
        The prepared part (closed).
    params : SliceParams
        The checked parameters of the whole part (its base plane is body 0's).
    splits : sequence of Plane
    info : dict
        The input record of the part.
    progress : callable, optional
        ``progress(fraction, layers)``: the fraction of the part's surface area reached, over all bodies.
    options : dict, optional
        The strategy's keyword options.
    """
    check_closed(mesh)
    t0 = time.perf_counter()
    tol = split_tol(mesh)
    base = Plane(params.base_origin, params.base_normal)
    bodies = split_bodies(mesh.vertices, mesh.faces, base, splits, tol=tol)
    log.info("split into %d bodies", len(bodies))
    meshes = [Mesh(b.vertices, b.faces, closed=True) for b in bodies]
    areas = np.array([float(m.face_areas[~b.internal].sum()) for m, b in zip(meshes, bodies, strict=True)])
    share = areas / max(float(areas.sum()), 1e-300)
    done, made = 0.0, 0
    results = []
    for i, (body, m) in enumerate(zip(bodies, meshes, strict=True)):
        tick = None
        if progress is not None:
            def tick(f, n, _d=done, _s=share[i], _m=made):
                progress(min(1.0, _d + _s * f), _m + n)
        # the body's own record while it is sliced (its plans are measured on its own mesh); the joined result has the part's
        r = slice_in_part_frame(run, m, _body_params(body, m, params, i == 0), input_info={**info, "faces": m.n_faces}, progress=tick, **dict(options or {}))
        results.append(r)
        done += float(share[i])
        made += len(r.layers)
    p = dict(results[0].params.to_dict())
    p["splits"] = [s.to_dict() for s in splits]
    notes = []
    if getattr(mesh, "exact", None) is not None:  # a CAD part: the cuts are made on its tessellation
        notes.append(f"the bodies of the split part were sliced on its tessellation (deflection {mesh.exact.chord_tol:g} mm), not on the exact B-Rep")
        log.warning(notes[-1])
    return join_bodies(results, bodies, params=p, input_info=dict(info), tol=tol, time_s=time.perf_counter() - t0, warnings=notes)
