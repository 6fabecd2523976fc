"""The memory a slicing run will need, estimated before it starts, and the budget it must fit in.

The estimate is ``base + faces * PER_FACE + layers * PER_LAYER + samples * PER_SAMPLE``:

* ``layers`` = the part's extent along the base normal / ``layer_height``;
* ``samples`` = the loop samples the engine keeps at once: those of its current
  fronts (the tree-of-fronts engine drops a layer's samples once the next layer
  stands on it), taken as ``FRONT_FACTOR`` times a mean layer's. A mean layer's
  loop length is, by the coarea formula, ``sum(area_f * sqrt(1 - (n_f . b)^2)) /
  extent`` (faces parallel to the build direction count fully, faces facing it
  not at all), so ``samples ~ FRONT_FACTOR * lateral_area / (extent * sampling_distance)``.

The constants were measured (the 100 mm cube, peak RSS with ``/usr/bin/time -f %M``;
see ``docs/robustness.md``): 36 bytes per sample (point, face id and the array
overhead), 16 kB per layer (its loops, planes, seeds and Python objects), and the
interpreter with numpy, trimesh and the mesh caches as the base.

The default budget is the memory the machine has available now
(``MemAvailable`` of ``/proc/meminfo``); pass ``max_memory=`` (bytes) to set it.

The same estimate bounds the run's *work*: ``layers * points per layer``, a mean
layer's points being its loop samples (``samples / FRONT_FACTOR``) plus the faces its
plane crosses (``sum over faces of their extent along the base normal / extent``, the
coarea formula again). A run whose work exceeds ``max_work`` (default
:data:`nuslice.defaults.MAX_WORK`) is refused before it starts: memory alone does not
bound the time (a 100 mm cube at ``H = 8.7e-4`` fits in 1.9 GiB but would sample
5.3e10 points, hours of work).
"""

from __future__ import annotations

import os

import numpy as np

from ..defaults import MAX_WORK
from ..errors import ResourceError
from ..geometry.index import vertex_dots
from ..geometry.mesh import Mesh

__all__ = ["BASE_BYTES", "FRONT_FACTOR", "PER_FACE", "PER_LAYER", "PER_SAMPLE", "available_memory", "check_memory", "check_work", "estimate_memory", "format_bytes"]

BASE_BYTES = 120 * 2**20
PER_FACE = 600
PER_LAYER = 16 * 1024
PER_SAMPLE = 36
FRONT_FACTOR = 4


def format_bytes(n: float) -> str:
    """``1536 -> '1.5 KiB'``, binary units."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024 or unit == "TiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} TiB"  # pragma: no cover


def available_memory() -> int | None:
    """Bytes of memory available to a new run (``MemAvailable``), ``None`` when unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def _mesh_sums(mesh: Mesh, n: np.ndarray) -> tuple[float, float, float]:
    """The part's height along ``n`` (3,) unit, its lateral area and its faces' summed height spans
    over that height (the faces a mean layer's plane crosses); kept on ``mesh`` for the next
    estimate along the same direction (the command line checks before it slices, the run again)."""
    key = n.tobytes()
    cached = mesh.__dict__.get("_budget_sums")
    if cached is not None and cached[0] == key:
        return cached[1]
    if mesh.n_faces == 0 or len(mesh.vertices) == 0:
        sums = (0.0, 0.0, 0.0)
    else:
        heights = vertex_dots(mesh.vertices, n)
        extent = float(heights.max() - heights.min())
        cos = np.clip(vertex_dots(mesh.face_normals, n), -1.0, 1.0)
        cos *= cos
        np.subtract(1.0, cos, out=cos)
        lateral = float(mesh.face_areas @ np.sqrt(cos, out=cos))
        f = mesh.faces
        h0, h1, h2 = heights.take(f[:, 0]), heights.take(f[:, 1]), heights.take(f[:, 2])
        span = np.maximum(np.maximum(h0, h1), h2)  # (per column: a reduction along a length-3 axis is slow)
        span -= np.minimum(np.minimum(h0, h1), h2)
        sums = (extent, lateral, float(span.sum()) / max(extent, 1e-300))
    mesh.__dict__["_budget_sums"] = (key, sums)
    return sums


def estimate_memory(mesh: Mesh, *, layer_height: float, sampling_distance: float, base_normal) -> dict:
    """The estimate of a run's peak memory and of its work, and their parts.

    Returns
    -------
    dict
        ``bytes`` (the memory estimate), ``layers``, ``samples`` (kept at once),
        ``faces``, ``points_per_layer`` (a mean layer's loop samples plus the faces
        its plane crosses) and ``work`` (``layers * points_per_layer``).
    """
    n = np.asarray(base_normal, dtype=float)
    n = n / np.linalg.norm(n)
    h, s = float(layer_height), float(sampling_distance)
    extent, lateral, crossed = _mesh_sums(mesh, n)
    layers = extent / h
    per_layer = lateral / (max(extent, 1e-300) * s)  # a mean layer's loop samples (coarea formula)
    samples = FRONT_FACTOR * per_layer
    est = BASE_BYTES + mesh.n_faces * PER_FACE + layers * PER_LAYER + samples * PER_SAMPLE
    points = per_layer + crossed
    return {"bytes": float(est), "layers": layers, "samples": samples, "faces": int(mesh.n_faces),
            "points_per_layer": points, "work": layers * points}


def check_work(est: dict, max_work: float | None = None) -> None:
    """Refuse a run whose work ``est["work"]`` (:func:`estimate_memory`) exceeds ``max_work`` points.

    Raises
    ------
    ResourceError
        With the estimate (layers x points per layer), the budget and what to change.
    """
    if max_work is not None and not (float(max_work) > 0):
        raise ResourceError(f"max_work must be a positive number of points, got {max_work!r}")
    budget = MAX_WORK if max_work is None else float(max_work)
    if est["work"] > budget:
        raise ResourceError(
            f"this run would process about {est['work']:.2g} loop points ({est['layers']:.0f} layers x "
            f"{est['points_per_layer']:.2g} points per layer), more than max_work ({budget:.2g})",
            hint="use a larger layer_height or sampling_distance, or raise max_work",
        )


def check_memory(mesh: Mesh, *, layer_height: float, sampling_distance: float, base_normal, max_memory: float | None = None,
                 max_work: float | None = None) -> dict:
    """Refuse a run whose estimate exceeds ``max_memory`` bytes (default: :func:`available_memory`)
    or ``max_work`` points (default :data:`nuslice.defaults.MAX_WORK`, :func:`check_work`).

    Raises
    ------
    ResourceError
        With the estimate, its parts and the budget, and what to change.
    """
    est = estimate_memory(mesh, layer_height=layer_height, sampling_distance=sampling_distance, base_normal=base_normal)
    if max_memory is not None and not (float(max_memory) > 0):
        raise ResourceError(f"max_memory must be a positive number of bytes, got {max_memory!r}")
    budget = available_memory() if max_memory is None else float(max_memory)
    if budget is not None and est["bytes"] > budget:
        where = "max_memory" if max_memory is not None else "the memory available now"
        raise ResourceError(
            f"this run would need about {format_bytes(est['bytes'])} of memory ({est['layers']:.0f} layers, "
            f"{est['samples']:.3g} loop samples), more than {where} ({format_bytes(budget)})",
            hint="use a larger layer_height or sampling_distance, or raise max_memory",
        )
    check_work(est, max_work)
    return est
