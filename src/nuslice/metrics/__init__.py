"""Quality metrics of a layer stack: per layer, per facet and per part, and studies over them.

>>> import nuslice
>>> from nuslice.metrics import part_metrics
>>> r = nuslice.slice_mesh(nuslice.examples.get("bent_pipe"), layer_height=2,
...                        min_thickness=1, max_thickness=3)  # doctest: +SKIP
>>> part_metrics(r).to_dict()["support_area_mm2"]  # doctest: +SKIP

One module per job: :mod:`~nuslice.metrics.kernels` (overhang, cusp height, weighted
percentile), :mod:`~nuslice.metrics.layers` (per layer), :mod:`~nuslice.metrics.facets`
(per facet, with the definitions: slab of a layer, local thickness, overhang, cusp
height), :mod:`~nuslice.metrics.part` (per part), :mod:`~nuslice.metrics.study`
(``compare`` and ``sweep``), :mod:`~nuslice.metrics.plots` (the sweep figure) and
:mod:`~nuslice.metrics.bound` (the turn-rate bound: the support no plane sequence could avoid).
"""

from ..io.parts import load_part, mesh_for_layers
from .facets import FLAT_DEG, FacetMetrics, assign_facets, facet_metrics, local_thickness
from .kernels import cusp_heights, overhang_angles, weighted_percentile
from .layers import layer_metrics
from .part import PartMetrics, part_metrics
from .plots import plot_sweep
from .study import compare, compare_names, parse_windows, strategy_names, sweep

__all__ = [
    "compare",
    "compare_names",
    "load_part",
    "mesh_for_layers",
    "parse_windows",
    "strategy_names",
    "sweep",
    "FLAT_DEG",
    "FacetMetrics",
    "PartMetrics",
    "assign_facets",
    "cusp_heights",
    "facet_metrics",
    "layer_metrics",
    "local_thickness",
    "overhang_angles",
    "part_metrics",
    "plot_sweep",
    "weighted_percentile",
]
