"""The public functional API: :func:`slice_mesh`, :func:`save_layers`, :func:`load_layers`, :func:`plan_paths` and :func:`load_paths`."""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import ParameterError
from .geometry.exact import limit_chord_tol
from .io.layers_file import load_layers, save_layers
from .io.parts import as_mesh
from .slicing.budget import check_memory
from .slicing.frame import slice_in_part_frame
from .slicing.params import make_params
from .slicing.result import SliceResult
from .slicing.split_run import check_closed, parse_splits, slice_split
from .strategies import get_strategy
from .defaults import CHORD_TOL, MAX_ITERATIONS, STRATEGY
from .tolerances import CHORD_OF_LAYER

if TYPE_CHECKING:
    from .io.toolpaths_file import load_paths
    from .paths import plan_paths

__all__ = ["slice_mesh", "load_layers", "save_layers", "as_mesh", "plan_paths", "load_paths"]

#: Names of this facade imported on first use (PEP 562): the deposition paths need shapely, which
#: slicing does not, so ``import nuslice.api`` (and ``slice_mesh``) does not import it.
_LAZY = {"plan_paths": ".paths", "load_paths": ".io.toolpaths_file"}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __package__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _options(strategy, strategy_options, fronts, unreached, order) -> dict:
    """The strategy's keyword options: its own, the tree's, and the judge of a foot's plans."""
    options = dict(strategy_options or {})
    for key, value in (("fronts", fronts), ("unreached", unreached), ("order", order)):
        if value is not None:
            options[key] = value
    if strategy == STRATEGY:
        options["judge"] = _judge  # a foot's first layer: the best of a few plans as measured (nuslice.slicing.plans)
    return options


def _auto_split(run, mesh, params, mode: str, *, info: dict, progress, options: dict) -> SliceResult:
    """``splits="auto"``: the split planes :func:`nuslice.decompose.find_splits` keeps, and the slicing with them."""
    if mode != "auto":
        raise ParameterError(f"splits must be a list of (origin, normal) pairs or 'auto', got {mode!r}")
    check_closed(mesh)

    def slice_with(planes):
        if not planes:
            return slice_in_part_frame(run, mesh, params, input_info=info, **options)
        return slice_split(run, mesh, params, planes, info=info, options=options)

    t0 = time.perf_counter()
    # imported on first use, as the judge's metrics are (``slice`` without it need not load them)
    find_splits = importlib.import_module(".decompose", __package__).find_splits
    _, result, trials = find_splits(slice_with, _judge, mesh, layer_height=params.layer_height, progress=progress)
    # the time is the whole search's, every trial slicing included
    summary = {**result.summary.to_dict(), "auto_splits": trials, "time_s": round(time.perf_counter() - t0, 4)}
    return replace(result, summary=summary)


def _judge(result) -> tuple[float, float, int, float]:
    """A result's support area (mm^2, 45 deg), mean cusp, merge layers outside the window and unsliced area.

    What :mod:`nuslice.slicing.plans` compares a part's plans by; the metrics are
    imported on first use, as the facade's lazy names are (``slice`` need not load them).
    """
    pm = importlib.import_module(".metrics.part", __package__).part_metrics(result)
    outside = sum(1 for l in result.layers if l.step == "merge-outside")
    return pm.support_area_mm2, pm.cusp_mean, outside, pm.unsliced_area_mm2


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
    max_iterations: int = MAX_ITERATIONS,
    strategy: str = STRATEGY,
    progress: Callable[[float, int], None] | None = None,
    input_info: dict | None = None,
    strategy_options: dict | None = None,
    chord_tol: float | None = None,
    fronts: str | None = None,
    unreached: str | None = None,
    order: str | None = None,
    max_memory: float | None = None,
    max_work: float | None = None,
    splits=None,
) -> SliceResult:
    """Slice a solid with non-parallel planes whose thickness stays in a window.

    Parameters
    ----------
    mesh_or_path : str, Path, trimesh.Trimesh or Mesh
        The part, in millimetres. It must be closed unless ``allow_open``. A file or a
        ``trimesh.Trimesh`` is prepared (merged, cleaned, wound outward); a
        :class:`~nuslice.geometry.mesh.Mesh` is taken as it is (checked for closedness,
        not re-wound): build it from a prepared mesh (:func:`nuslice.load_mesh`) or wind
        it outward yourself.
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
    chord_tol : float, optional
        For a CAD part (a STEP, IGES or BREP file, or an
        :class:`~nuslice.geometry.exact.ExactMesh`): the largest distance (mm) between
        the exact section curves and the polylines of the loops; default 0.01, and
        never coarser than 1 % of ``layer_height``.
    fronts : str, optional
        ``"gauss-fit"`` only: ``"branch"`` (default) grows a tree of fronts, one per
        branch, merged where branches meet; ``"single"`` is the paper's single stack.
    unreached : str, optional
        ``"gauss-fit"`` with ``fronts="branch"``: ``"slice"`` (default) slices what
        no front reached as fronts of its own (grown from the layer it hangs from,
        or on a support plane); ``"report"`` only lists it in ``.unreached``.
    order : str, optional
        Build order of a tree: ``"height"`` (default, the lowest ready layer
        next) or ``"branch"`` (finish a front before the next one).
    max_memory : float, optional
        Bytes the run may use; its memory is estimated before it starts
        (:func:`nuslice.slicing.budget.estimate_memory`) and a run that would need
        more is refused. Default: the memory the machine has available now.
    max_work : float, optional
        Loop points the run may process (layers x points per layer, from the same
        estimate); a run that would process more is refused at once, before any
        slicing. Default :data:`nuslice.defaults.MAX_WORK` (2e9, about a quarter of an
        hour).
    splits : sequence of (origin, normal), or "auto", optional
        Split planes (:mod:`nuslice.geometry.split`): each cuts off, from the bodies it
        crosses, the pieces on the side its ``normal`` points to that do not reach their
        body's base; each piece is sliced as a body of its own, built along ``normal``
        from the plane, after the body it was cut from (a pipe tee's side outlet, an arm
        sticking out of a post). The result joins the bodies (:mod:`nuslice.slicing.split`).
        ``"auto"``: the planes are searched for (:mod:`nuslice.decompose.auto`: regions that
        need support, cut off along their own axis, kept only when measured better), at
        the cost of several slicings of the part; ``summary["auto_splits"]`` lists every
        plane tried.

    Returns
    -------
    SliceResult
        ``.layers`` (each with plane, loops and local thickness), ``.unreached``
        (surface regions the stack could not reach), ``.summary``;
        :func:`nuslice.save_layers` writes the layers file.

    Raises
    ------
    MeshError
        An unreadable, empty or open mesh.
    ParameterError
        Bad parameters, an unknown strategy or strategy option, or a base plane off the part.
    ResourceError
        The run would need more memory than ``max_memory``, or more work than ``max_work``
        (the message gives the estimate).

    Examples
    --------
    >>> import nuslice, trimesh
    >>> box = trimesh.creation.box(extents=(20, 20, 10))
    >>> r = nuslice.slice_mesh(box, layer_height=2, min_thickness=2, max_thickness=2)
    >>> len(r.layers), r.unreached
    (5, ())
    """
    run = get_strategy(strategy)
    if isinstance(mesh_or_path, (str, Path)) and isinstance(layer_height, (int, float)) and layer_height > 0:
        # a CAD file is tessellated to the tolerance it is sliced at
        chord_tol = min(CHORD_TOL if chord_tol is None else chord_tol, CHORD_OF_LAYER * layer_height)
    # (the input's digest only when the caller does not give its own: the command line gives the file's)
    digest = not (input_info and input_info.get("sha256"))
    mesh, info = as_mesh(mesh_or_path, allow_open=allow_open, chord_tol=chord_tol, digest=digest)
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
    mesh = limit_chord_tol(mesh, params.layer_height, chord_tol)  # a CAD part: at most 1 % of the layer height
    if getattr(mesh, "exact", None) is not None:
        info = {**info, "chord_tol": mesh.exact.chord_tol}
    check_memory(mesh, layer_height=params.layer_height, sampling_distance=params.sampling_distance,
                 base_normal=params.base_normal, max_memory=max_memory, max_work=max_work)
    if input_info is not None:
        info = {**info, **input_info}
    if isinstance(splits, str):
        return _auto_split(run, mesh, params, splits, info=info, progress=progress, options=_options(strategy, strategy_options, fronts, unreached, order))
    if splits is not None and len(splits):
        return slice_split(run, mesh, params, parse_splits(splits), info=info, progress=progress, options=_options(strategy, strategy_options, fronts, unreached, order))
    options = _options(strategy, strategy_options, fronts, unreached, order)
    # sliced in the part's own frame (nuslice.slicing.frame): a rigid motion of the part moves its layers with it
    return slice_in_part_frame(run, mesh, params, input_info=info, progress=progress, **options)
