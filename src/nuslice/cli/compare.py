"""``nuslice compare`` and ``nuslice sweep``: strategies side by side, and the influence of the limits.

The work is in :mod:`nuslice.metrics` (:func:`~nuslice.metrics.compare`,
:func:`~nuslice.metrics.sweep`); this module parses arguments and prints rows
as a table, CSV, JSON or Markdown.
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
from pathlib import Path

from ..io.layers_file import save_layers
from ..io.outputs import check_output, file_set
from ..metrics import compare, compare_names, load_part, parse_windows, plot_sweep, sweep
from ._common import CliError
from .progress import count_bar

__all__ = ["emit_rows", "COMPARE_COLUMNS", "SWEEP_COLUMNS"]

#: (key, header, format) of the columns printed by ``compare`` (json prints every key)
COMPARE_COLUMNS = (
    ("strategy", "strategy", "{}"),
    ("layers", "layers", "{}"),
    ("fronts", "fronts", "{}"),
    ("iterations_max", "max it.", "{}"),
    ("support_area_mm2", "support mm²", "{:.0f}"),
    ("support_area_fraction", "support %", "{:.2%}"),
    ("max_overhang_deg", "max overhang °", "{:.1f}"),
    ("cusp_mean", "cusp mean", "{:.3f}"),
    ("cusp_p95", "cusp p95", "{:.3f}"),
    ("unsliced_area_mm2", "unsliced mm²", "{:.0f}"),
    ("time_s", "time s", "{:.2f}"),
)

SWEEP_COLUMNS = (
    ("window", "window", "{}"),
    ("layers", "layers", "{}"),
    ("iterations_max", "max it.", "{}"),
    ("iterations_mean", "mean it.", "{:.2f}"),
    ("tilt_max_deg", "max tilt °", "{:.1f}"),
    ("support_area_mm2", "support mm²", "{:.0f}"),
    ("max_overhang_deg", "max overhang °", "{:.1f}"),
    ("cusp_mean", "cusp mean", "{:.3f}"),
    ("cusp_p95", "cusp p95", "{:.3f}"),
    ("unsliced_area_mm2", "unsliced mm²", "{:.0f}"),
    ("time_s", "time s", "{:.2f}"),
)


def _cell(v, fmt: str) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    try:
        return fmt.format(v)
    except (ValueError, TypeError):
        return str(v)


def emit_rows(rows: list[dict], columns, fmt: str, *, title: str | None = None, out=None) -> None:
    """Print ``rows`` (dicts) as ``table`` (rich), ``csv``, ``json`` (every key) or ``md``."""
    out = out or sys.stdout
    if fmt == "json":
        out.write(json.dumps(rows, indent=2, allow_nan=False) + "\n")
        return
    if fmt == "csv":
        keys = [k for k, _, _ in columns] + sorted({k for r in rows for k in r} - {k for k, _, _ in columns})
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=keys, extrasaction="ignore", lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in keys})
        out.write(buf.getvalue())
        return
    if fmt == "md":
        if title:
            out.write(f"**{title}**\n\n")
        out.write("| " + " | ".join(h for _, h, _ in columns) + " |\n")
        out.write("|" + "|".join("---" if i == 0 else "---:" for i in range(len(columns))) + "|\n")
        for r in rows:
            out.write("| " + " | ".join(_cell(r.get(k), f) for k, _, f in columns) + " |\n")
        return
    from rich.console import Console
    from rich.table import Table

    t = Table(title=title)
    for i, (_, h, _) in enumerate(columns):
        t.add_column(h, justify="left" if i == 0 else "right")
    for r in rows:
        t.add_row(*(_cell(r.get(k), f) for k, _, f in columns))
    Console(file=out, width=200).print(t)


def _base_kw(args) -> dict:
    kw = {"base_normal": args.base_normal, "base_origin": args.base_origin, "max_memory": args.max_memory, "max_work": args.max_work}
    if args.sampling_distance is not None:
        kw["sampling_distance"] = args.sampling_distance
    return kw


def _options(args) -> dict:
    if args.cusp is None:
        return {}
    if not (args.cusp > 0 and args.cusp == args.cusp):
        raise CliError(f"--cusp must be a positive number of mm, got {args.cusp}")
    return {"adaptive": {"cusp": args.cusp}}


def _stem(spec: str) -> str:
    return spec.split(":", 1)[1] if spec.startswith("example:") else Path(spec).stem


def cmd_compare(args) -> int:
    names = args.strategies.split(",") if args.strategies else None
    out_dir = Path(args.out) if args.out else None
    if out_dir is not None and out_dir.exists() and not out_dir.is_dir():
        raise CliError(f"--out is not a folder: {out_dir}")
    _options(args)
    if out_dir is None:
        return _compare(args, names, None)
    # every strategy's layers file, all together or none (staged until the last one is written)
    with file_set(out_dir, inputs=[args.input]) as fs:
        return _compare(args, names, fs)


def _compare(args, names, fs) -> int:
    part = load_part(args.input, allow_open=args.allow_open)
    with count_bar(f"compare {_stem(args.input)}", len(names or compare_names()), quiet=args.quiet) as cb:
        runs = compare(
            part,
            names,
            layer_height=args.layer_height,
            min_thickness=args.min_thickness,
            max_thickness=args.max_thickness,
            threshold_deg=args.threshold,
            options=_options(args),
            progress=cb,
            **_base_kw(args),
        )
    rows = []
    for result, pm in runs:
        row = pm.to_dict()
        row.update({k: result.params[k] for k in ("layer_height", "min_thickness", "max_thickness")})
        if fs is not None:
            name = f"{_stem(args.input)}.{pm.strategy.replace(':', '-')}.layers.json"
            save_layers(result, fs.path(name))
            row["layers_file"] = str(fs.final(name))
        rows.append(row)
    p = runs[0][0].params
    title = f"{args.input}: H={p['layer_height']:g} mm, [{p['min_thickness']:g}, {p['max_thickness']:g}] mm, support above {args.threshold:g}°"
    emit_rows(rows, COMPARE_COLUMNS, args.format, title=title)
    return 0


def cmd_sweep(args) -> int:
    windows = parse_windows(args.limits)
    if args.jobs is not None and args.jobs < 1:
        raise CliError(f"--jobs must be a positive integer, got {args.jobs}")
    if args.plot:
        check_output(args.plot, inputs=[args.input], what="--plot")
        plot = Path(args.plot)
        if args.plot != "-" and plot.suffix.lower() not in (".png", ".pdf", ".svg"):
            raise CliError(f"--plot must end in .png, .pdf or .svg (or be - for a PNG on stdout), got {plot.name}")
    _options(args)
    with count_bar(f"sweep {_stem(args.input)}", len(windows), quiet=args.quiet) as cb:
        rows = sweep(
            args.input,
            windows,
            layer_height=args.layer_height,
            strategy=args.strategy,
            threshold_deg=args.threshold,
            jobs=args.jobs,
            options=_options(args).get(args.strategy),
            allow_open=args.allow_open,
            progress=cb,
            **_base_kw(args),
        )
    for r in rows:
        r["window"] = f"[{r['min_thickness']:g}, {r['max_thickness']:g}]"
    title = f"{args.input}: {args.strategy}, H={args.layer_height:g} mm"
    emit_rows(rows, SWEEP_COLUMNS, args.format, title=title, out=sys.stderr if args.plot == "-" else None)
    if args.plot:
        plot_sweep(rows, args.plot, title=title)
    return 0
