"""``nuslice report``: the quality metrics of an existing layers file.

The mesh is the one recorded in the file (``input.file``, checked against
``input.sha256``) or the one given with ``--mesh``. The metrics are computed by
:func:`nuslice.metrics.part_metrics` and :func:`nuslice.metrics.layer_metrics`.
"""

from __future__ import annotations

import sys

__all__ = ["register"]

LAYER_COLUMNS = (
    ("index", "layer", "{}"),
    ("parent", "parent", "{}"),
    ("thickness_min", "t min", "{:.3f}"),
    ("thickness_max", "t max", "{:.3f}"),
    ("thickness_mean", "t mean", "{:.3f}"),
    ("tilt_base_deg", "tilt °", "{:.2f}"),
    ("tilt_parent_deg", "tilt/parent °", "{:.2f}"),
    ("iterations", "it.", "{}"),
)


def register(subparsers) -> None:
    from .compare import FORMATS, _threshold

    p = subparsers.add_parser("report", help="print the quality metrics of a layers file")
    p.add_argument("layers", metavar="LAYERS.json", help="layers file written by nuslice slice/compare")
    p.add_argument("--mesh", default=None, metavar="PATH", help="the sliced mesh (default: the file named in the layers file)")
    p.add_argument("--format", choices=FORMATS, default="table", help="output format (default table)")
    p.add_argument("--threshold", type=_threshold, default=45.0, metavar="DEG", help="overhang needing support (default 45)")
    p.add_argument("--per-layer", action="store_true", help="print one row per layer instead of the part summary")
    p.set_defaults(func=cmd_report)


def _layer_rows(result) -> list[dict]:
    import math

    from ..metrics import layer_metrics

    lm = layer_metrics(result)
    rows = []
    for i in range(len(result.layers)):
        r = {}
        for k, v in lm.items():
            x = v[i].item()
            r[k] = None if isinstance(x, float) and not math.isfinite(x) else x
        r["parent"] = None if r["parent"] < 0 else r["parent"]
        rows.append(r)
    return rows


def cmd_report(args) -> int:
    from ..api import load_layers
    from ..metrics import mesh_for_layers, part_metrics
    from .compare import COMPARE_COLUMNS, emit_rows

    result = load_layers(args.layers)
    mesh, note = mesh_for_layers(result, args.layers, mesh=args.mesh)
    if note:
        print(f"nuslice: warning: {note}", file=sys.stderr)
    if args.per_layer:
        emit_rows(_layer_rows(result), LAYER_COLUMNS, args.format, title=args.layers)
        return 0
    pm = part_metrics(result, mesh, threshold_deg=args.threshold)
    row = pm.to_dict()
    if args.format == "json":
        import json

        print(json.dumps(row, indent=2, allow_nan=False))
        return 0
    cols = COMPARE_COLUMNS + (
        ("cap_layers", "cap layers", "{}"),
        ("thickness_min", "t min", "{:.3f}"),
        ("thickness_max", "t max", "{:.3f}"),
        ("tilt_max_deg", "max tilt °", "{:.1f}"),
        ("unassigned_area_mm2", "unassigned mm²", "{:.0f}"),
    )
    emit_rows([row], cols, args.format, title=f"{args.layers} (support above {args.threshold:g}°)")
    return 0
