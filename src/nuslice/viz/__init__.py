"""Seeing a slicing: the interactive 3-D view, matplotlib plots and the HTML report.

>>> from nuslice import viz
>>> viz.write_html(result, "view.html")           # doctest: +SKIP
>>> fig = viz.plot(result)                        # doctest: +SKIP  (matplotlib)
>>> viz.write_report(result, html_path="report.html", png_dir="plots")  # doctest: +SKIP

plotly and matplotlib are imported only when a function needs them.
"""

from __future__ import annotations

__all__ = ["figure", "write_html", "find_mesh", "plot", "layer_stats", "write_report", "support_facets"]


def __getattr__(name):
    if name in ("figure", "write_html", "find_mesh"):
        from . import view3d

        return getattr(view3d, name)
    if name in ("plot", "layer_stats"):
        from . import plots

        return getattr(plots, name)
    if name == "write_report":
        from .report import write_report

        return write_report
    if name == "support_facets":
        from ._support import support_facets

        return support_facets
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
