"""Quality metrics of a layer stack: per layer, per facet and per part.

>>> import nuslice
>>> from nuslice.metrics import part_metrics
>>> r = nuslice.slice_mesh(nuslice.examples.get("bent_pipe"), layer_height=2,
...                        min_thickness=1, max_thickness=3)  # doctest: +SKIP
>>> part_metrics(r).to_dict()["support_area_mm2"]  # doctest: +SKIP

See :mod:`nuslice.metrics.core` for the definitions (slab of a layer, local
thickness, overhang, cusp height) and :mod:`nuslice.metrics.plots` for figures.
"""

from .core import (
    FLAT_DEG,
    FacetMetrics,
    PartMetrics,
    assign_facets,
    cusp_heights,
    facet_metrics,
    layer_metrics,
    local_thickness,
    overhang_angles,
    part_metrics,
    weighted_percentile,
)
from ..io.parts import load_part, mesh_for_layers
from .study import compare, parse_windows, strategy_names, sweep

__all__ = [
    "compare",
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


def plot_sweep(rows, path, **kw):
    """Plot a limits sweep (see :func:`nuslice.metrics.plots.plot_sweep`)."""
    from .plots import plot_sweep as _plot

    return _plot(rows, path, **kw)
