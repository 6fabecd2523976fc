"""Slicing strategies behind a registry: a strategy is one function, registered by name.

A strategy takes ``(mesh, params, *, input_info, progress, **options)`` and returns a
:class:`~nuslice.SliceResult`. The paper's method is ``"gauss-fit"``; the baselines
``uniform``, ``adaptive`` and ``crown`` live in modules of their own, imported here
(a new strategy module is added to the imports below).
"""

from __future__ import annotations

from ..defaults import STRATEGY
from ..slicing.engine import slice_prepared
from . import adaptive, crown, uniform
from ._registry import STRATEGIES, get_strategy, no_options, register, strategy_names

__all__ = ["register", "get_strategy", "strategy_names", "STRATEGIES", "adaptive", "crown", "uniform"]


@register(STRATEGY)
def gauss_fit(mesh, params, *, input_info, progress=None, fronts=None, unreached=None, order="height", judge=None, **options):
    """The paper's method: Gauss-map plane fit, translate/rotate into the window.

    ``fronts="branch"`` (default) follows every branch with a front of its own and
    slices what no front reached (``unreached="slice"``, the default with
    branches); ``fronts="single"`` is the paper's single stack (``unreached`` is
    then only reported). ``order`` is the build order of a tree (``"height"`` or
    ``"branch"``). A zero-width window (``min_thickness == max_thickness``) is
    exact uniform planar slicing: one stack unless ``fronts="branch"`` is asked for.
    ``judge(result)`` rates a result so that the better of a few first layers is kept
    where a foot has something to save (:mod:`nuslice.slicing.plans`; the API passes the metrics').
    """
    no_options(STRATEGY, options)
    if fronts is None:
        fronts = "single" if params.uniform else "branch"
    if unreached is None:
        unreached = "slice" if fronts == "branch" else "report"
    return slice_prepared(
        mesh, params, input_info=input_info, progress=progress, strategy=STRATEGY, fronts=fronts, unreached=unreached, order=order, judge=judge
    )

