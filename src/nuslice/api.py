"""The public functional API: :func:`slice_mesh` and :func:`load_layers`."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from .geometry.index import build_caches
from .geometry.mesh import Mesh
from .io.layers_file import load_layers
from .io.mesh_io import load_mesh, prepare_mesh
from .slicing.params import make_params
from .slicing.result import SliceResult

__all__ = ["slice_mesh", "load_layers", "as_mesh"]


def as_mesh(mesh_or_path, *, allow_open: bool = False) -> tuple[Mesh, dict]:
    """Turn a path, a :class:`trimesh.Trimesh` or a :class:`Mesh` into a prepared Mesh and input info."""
    if isinstance(mesh_or_path, (str, Path)):
        return load_mesh(mesh_or_path, allow_open=allow_open)
    if isinstance(mesh_or_path, Mesh):
        m = mesh_or_path
        if m.n_faces == 0:
            raise ValueError("the mesh has no triangles")
        if not np.all(np.isfinite(m.vertices)):
            raise ValueError("the mesh has vertices with NaN or infinite coordinates")
        # a Mesh built by hand is checked, not trusted: closed means every edge has two faces
        closed = m.closed and bool(np.all(m.edge_face_count == 2))
        if not closed and not allow_open:
            raise ValueError(
                f"the mesh is not closed ({m.boundary_edge_count} boundary edges); pass allow_open=True "
                "to slice it as an open surface"
            )
        if closed != m.closed:
            m = Mesh(m.vertices, m.faces, closed=closed)
    else:
        m = prepare_mesh(mesh_or_path, allow_open=allow_open)
    h = m.content_sha256  # cached on the frozen mesh: re-slicing a loaded mesh does not re-hash it
    return m, {"file": None, "sha256": h, "faces": m.n_faces}


def slice_mesh(
    mesh_or_path,
    *,
    layer_height: float,
    min_thickness: float,
    max_thickness: float,
    base_origin=None,
    base_normal=(0.0, 0.0, 1.0),
    sampling_distance: float | None = None,
    allow_open: bool = False,
    max_iterations: int = 30,
    strategy: str = "gauss-fit",
    progress: Callable[[float, int], None] | None = None,
    input_info: dict | None = None,
    strategy_options: dict | None = None,
) -> SliceResult:
    """Slice a solid with non-parallel planes whose thickness stays in a window.

    Parameters
    ----------
    mesh_or_path : str, Path, trimesh.Trimesh or Mesh
        The part, in millimetres. It must be closed unless ``allow_open``.
    layer_height : float
        Nominal layer height ``hLayer`` (mm): the step along each new direction.
    min_thickness, max_thickness : float
        The thinnest and thickest bead the process can deposit, ``hMin`` and
        ``hMax`` (mm); ``min_thickness <= layer_height <= max_thickness``. Equal
        values give exact uniform planar slicing.
    base_origin : (3,) float, optional
        A point of the base (support) plane; default the part's lowest point along
        ``base_normal``.
    base_normal : (3,) float
        Normal of the base plane, pointing into the part. Default +Z.
    sampling_distance : float, optional
        Spacing of the samples along each loop for the direction fit (default
        ``layer_height``).
    allow_open : bool
        Slice a mesh that is not closed; its open contours are kept, marked open.
    max_iterations : int
        Most plane corrections per layer before falling back to the previous
        direction.
    strategy : str
        ``"gauss-fit"`` (the paper's method, default), ``"uniform"`` (parallel
        planes), ``"adaptive"`` (parallel planes, cusp-height rule) or ``"crown"``
        (Zhang and Liou 2004); see :mod:`nuslice.strategies`.
    progress : callable, optional
        Called as ``progress(fraction, layers)`` after each layer, ``fraction``
        being the share of the surface area the layers have reached (0 to 1).
    input_info : dict, optional
        Overrides the ``input`` record of the layers file (``file``, ``sha256``).
    strategy_options : dict, optional
        Keyword options of the strategy (``{"cusp": 0.3}`` for ``"adaptive"``).

    Returns
    -------
    SliceResult
        ``.layers`` (each with plane, loops and local thickness), ``.unreached``
        (surface regions the stack could not reach), ``.summary``; ``.save(path)``
        writes the layers file.

    Raises
    ------
    ValueError
        Bad parameters, an unreadable or open mesh, or a base plane off the part.

    Examples
    --------
    >>> import nuslice, trimesh
    >>> box = trimesh.creation.box(extents=(20, 20, 10))
    >>> r = nuslice.slice_mesh(box, layer_height=2, min_thickness=2, max_thickness=2)
    >>> len(r.layers), r.unreached
    (5, ())
    """
    from .strategies import get_strategy

    run = get_strategy(strategy)
    mesh, info = as_mesh(mesh_or_path, allow_open=allow_open)
    build_caches(mesh)  # topology, normals and spatial index up front (the index on a second thread)
    params = make_params(
        mesh,
        layer_height=layer_height,
        min_thickness=min_thickness,
        max_thickness=max_thickness,
        base_origin=base_origin,
        base_normal=base_normal,
        sampling_distance=sampling_distance,
        max_iterations=max_iterations,
    )
    if input_info is not None:
        info = {**info, **input_info}
    return run(mesh, params, input_info=info, progress=progress, **(strategy_options or {}))
