"""``nuslice report``: the quality metrics of one or several layers files.

The mesh is the one recorded in each file (``input.file``, checked against
``input.sha256``) or the one given with ``--mesh``. The metrics are computed by
:func:`nuslice.metrics.part_metrics` and :func:`nuslice.metrics.layer_metrics`;
``--html`` and ``--png`` write the report of :func:`nuslice.viz.write_report`
(several files are compared side by side).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from ..io.layers_file import load_layers
from ..io.toolpaths_file import is_toolpaths_file
from ..io.outputs import check_output, file_set, is_stdout
from ..io.parts import recorded_mesh_paths
from ..metrics import layer_metrics, mesh_for_layers, part_metrics
from ..viz import write_report
from ._common import CliError, flags_for
from .compare import COMPARE_COLUMNS, emit_rows
from .paths import report_paths

__all__ = ["cmd_report"]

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


def _layer_rows(result) -> list[dict]:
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


#: the part-summary columns beyond those of ``compare``
PART_COLUMNS = COMPARE_COLUMNS + (
    ("cap_layers", "cap layers", "{}"),
    ("thickness_min", "t min", "{:.3f}"),
    ("thickness_max", "t max", "{:.3f}"),
    ("tilt_max_deg", "max tilt °", "{:.1f}"),
    ("unassigned_area_mm2", "unassigned mm²", "{:.0f}"),
)


def _check_outputs(args, inputs) -> None:
    """Refuse bad ``--html`` and ``--png`` paths before any work (an input is never an output)."""
    if args.html:
        check_output(args.html, inputs=inputs, what="--html")
    if args.png and Path(args.png).exists() and not Path(args.png).is_dir():
        raise CliError(f"--png {args.png} is a file; give a folder for the plots")


def _load_all(args) -> tuple[list, list]:
    """Every layers file through the one validated reader, and its mesh when one is needed."""
    results, meshes = [], []
    need_mesh = not args.per_layer or args.html or args.png
    for path in args.layers:
        result = load_layers(path)
        args.inputs += recorded_mesh_paths(result, path)
        _check_outputs(args, args.inputs)  # the mesh found through the layers file is an input too
        mesh = None
        if need_mesh:
            mesh, note = mesh_for_layers(result, path, mesh=args.mesh)
            if note:
                print(f"nuslice: warning: {note}", file=sys.stderr)
        results.append(result)
        meshes.append(mesh)
    return results, meshes


def _emit_tables(args, results, meshes) -> None:
    """The per-layer rows or the part summaries, in ``--format``."""
    several = len(args.layers) > 1
    title = f"{len(args.layers)} layers files" if several else args.layers[0]
    file_col = (("file", "file", "{}"),) if several else ()
    # with --html - the report is standard output: the tables go to stderr
    out = sys.stderr if args.html and is_stdout(args.html) else sys.stdout
    if args.per_layer:
        rows = [{"file": path, **r} for path, result in zip(args.layers, results, strict=True) for r in _layer_rows(result)]
        emit_rows(rows, file_col + LAYER_COLUMNS, args.format, title=title, out=out)
        return
    rows = [
        {"file": path, **part_metrics(result, mesh, threshold_deg=args.threshold).to_dict()}
        for path, result, mesh in zip(args.layers, results, meshes, strict=True)
    ]
    if args.format == "json":
        print(json.dumps(rows[0] if len(rows) == 1 else rows, indent=2, allow_nan=False), file=out)
    else:
        emit_rows(rows, file_col + PART_COLUMNS, args.format, title=f"{title} (support above {args.threshold:g}°)", out=out)


def _write_report(args, results, meshes) -> None:
    """``--html`` and ``--png``: the report of :func:`nuslice.viz.write_report`.

    The plots are one set (:func:`nuslice.io.outputs.file_set`), moved into place only
    once the HTML is written too: after an error nothing of them is left.
    """
    labels = [Path(p).name.removesuffix(".json").removesuffix(".layers") for p in args.layers]
    kw = {
        "mesh": meshes if len(meshes) > 1 else meshes[0],
        "labels": labels,
        "layers_paths": list(args.layers),
        "support_angle": args.threshold,
    }
    res = results if len(results) > 1 else results[0]
    if not args.png:
        out = write_report(res, html_path=args.html, **kw)
    else:
        with file_set(args.png, inputs=args.inputs) as fs:
            staged = write_report(res, png_dir=fs.stage, **kw)
            html = write_report(res, html_path=args.html, **kw) if args.html else {}
        out = {**staged, **html, "pngs": [fs.final(Path(p).name) for p in staged.get("pngs", [])]}
    if out.get("html"):
        print(f"report: {out['html']}", file=sys.stderr)
    for png in out.get("pngs", []):
        print(f"plot: {png}", file=sys.stderr)
    for n in filter(None, out.get("notes", [])):
        print(f"nuslice: note: {flags_for(n)}", file=sys.stderr)


def cmd_report(args) -> int:
    """Check the outputs, load every file, print the tables, write the report."""
    args.inputs = [*args.layers, args.mesh]
    _check_outputs(args, args.inputs)
    if any(is_toolpaths_file(p) for p in args.layers):  # toolpaths files: their path metrics
        return report_paths(args)
    results, meshes = _load_all(args)
    _emit_tables(args, results, meshes)
    if args.html or args.png:
        _write_report(args, results, meshes)
    return 0
