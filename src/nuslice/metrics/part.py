"""The quality of a layer stack in one record: :class:`PartMetrics`."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import ParameterError
from .facets import FacetMetrics, facet_metrics, resolve
from .kernels import weighted_percentile
from .layers import layer_metrics
from ..defaults import SUPPORT_ANGLE_DEG

__all__ = ["PartMetrics", "part_metrics", "strategy_label"]


@dataclass(frozen=True)
class PartMetrics:
    """The quality of a layer stack in one record (``to_dict`` for tables and JSON).

    Attributes
    ----------
    strategy : str
    layers, cap_layers : int
    iterations_max : int
    iterations_mean : float
    thickness_min, thickness_max : float
        Over all loop points (mm).
    tilt_max_deg : float
        Largest angle of a layer normal to the base normal.
    threshold_deg : float
        Overhang angle above which a facet needs support.
    surface_area_mm2 : float
    support_area_mm2 : float
        Area of the facets whose overhang exceeds ``threshold_deg``.
    support_area_fraction : float
        ``support_area_mm2 / surface_area_mm2``.
    max_overhang_deg : float
    cusp_mean, cusp_p95, cusp_max : float
        Area-weighted mean, area-weighted 95th percentile and maximum cusp
        height over the assigned facets (mm).
    unsliced_area_mm2 : float
        Sum of the areas of ``result.unreached``.
    unassigned_area_mm2 : float
        Area of the facets in no layer's slab.
    time_s : float
        Slicing time (``summary["time_s"]``).
    fronts : int
        Number of fronts (1 for a single stack).
    """

    strategy: str
    layers: int
    cap_layers: int
    iterations_max: int
    iterations_mean: float
    thickness_min: float
    thickness_max: float
    tilt_max_deg: float
    threshold_deg: float
    surface_area_mm2: float
    support_area_mm2: float
    support_area_fraction: float
    max_overhang_deg: float
    cusp_mean: float
    cusp_p95: float
    cusp_max: float
    unsliced_area_mm2: float
    unassigned_area_mm2: float
    time_s: float
    fronts: int = 1

    def to_dict(self) -> dict:
        """Plain-Python dict (floats rounded to 6 digits, ``nan`` as ``None``)."""
        out = {}
        for k, v in asdict(self).items():
            if isinstance(v, float):
                v = None if not math.isfinite(v) else round(v, 6)
            out[k] = v
        return out


def part_metrics(
    result,
    mesh=None,
    *,
    threshold_deg: float = SUPPORT_ANGLE_DEG,
    tol: float | None = None,
    facets: FacetMetrics | None = None,
) -> PartMetrics:
    """Summarise a layer stack: layers, support area, overhang, cusp, unsliced area, time.

    Parameters
    ----------
    result : SliceResult
    mesh : Mesh, optional
        Default ``result.mesh``.
    threshold_deg : float
        Facets with an overhang above this angle need support (default 45).
    tol : float, optional
        Distance tolerance in mm (see :func:`facet_metrics`).
    facets : FacetMetrics, optional
        Precomputed :func:`facet_metrics` of ``result`` (to avoid recomputing).

    Returns
    -------
    PartMetrics
    """
    if not (0.0 <= float(threshold_deg) <= 90.0):
        raise ParameterError(f"threshold must be an angle between 0 and 90 degrees, got {threshold_deg!r}")
    result, mesh = resolve(result, mesh)
    fm = facets if facets is not None else facet_metrics(result, mesh, tol=tol)
    lm = layer_metrics(result)
    area = fm.area
    ok = fm.layer >= 0
    total = float(area.sum())
    support = float(area[ok & (fm.overhang_deg > threshold_deg)].sum())
    wa = area[ok]
    cusp = fm.cusp[ok]
    cusp_mean = float((cusp * wa).sum() / wa.sum()) if wa.sum() > 0 else math.nan
    n = len(result.layers)
    s = result.summary
    nanmax = lambda a: float(np.nanmax(a)) if len(a) and np.isfinite(a).any() else math.nan  # noqa: E731
    nanmin = lambda a: float(np.nanmin(a)) if len(a) and np.isfinite(a).any() else math.nan  # noqa: E731
    return PartMetrics(
        strategy=strategy_label(result.params, s),
        layers=n,
        cap_layers=sum(1 for l in result.layers if l.kind == "cap"),
        iterations_max=int(lm["iterations"].max()) if n else 0,
        iterations_mean=float(lm["iterations"].mean()) if n else 0.0,
        thickness_min=nanmin(lm["thickness_min"]),
        thickness_max=nanmax(lm["thickness_max"]),
        tilt_max_deg=nanmax(lm["tilt_base_deg"]),
        threshold_deg=float(threshold_deg),
        surface_area_mm2=total,
        support_area_mm2=support,
        support_area_fraction=support / total if total > 0 else math.nan,
        max_overhang_deg=nanmax(fm.overhang_deg[ok]),
        cusp_mean=cusp_mean,
        cusp_p95=weighted_percentile(cusp, wa, 95.0),
        cusp_max=nanmax(cusp),
        unsliced_area_mm2=float(sum(float(u.get("area_mm2", 0.0)) for u in result.unreached)),
        unassigned_area_mm2=float(area[~ok].sum()),
        time_s=math.nan if s.time_s is None else float(s.time_s),
        fronts=len(getattr(result, "fronts", ()) or ()) or 1,
    )


def strategy_label(params: dict, summary: dict | None = None) -> str:
    """The strategy's name; ``gauss-fit:single`` for the paper's single stack (no ``fronts`` in ``params``)."""
    name = str(params.get("strategy", (summary or {}).get("strategy", "?")))
    if name == "gauss-fit" and params.get("fronts") != "branch":
        return "gauss-fit:single"
    return name
