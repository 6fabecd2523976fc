"""``nuslice paths LAYERS.json -o PATHS.json [options]``: deposition paths and process parameters for every layer."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from rich.console import Console
from rich.table import Table

from ..io.layers_file import load_layers
from ..errors import NusliceError
from ..io.outputs import check_output
from ..io.parts import mesh_for_layers, recorded_mesh_paths
from ..io.toolpaths_file import dumps_paths, file_sha256, is_toolpaths_file, load_paths, save_paths
from ..paths import plan_paths
from ..paths.summary import solid_volume
from ._common import CliError, beside
from .progress import count_bar

__all__ = ["cmd_paths", "default_paths_path", "plan_from_file", "print_paths_summary", "report_paths"]


def default_paths_path(layers_path) -> Path:
    """``part.layers.json`` -> ``part.paths.json`` beside it."""
    return beside(layers_path, ".paths.json")


def _process(args) -> dict:
    keys = ("model", "speed_min", "speed_max", "slope", "smooth", "wire_diameter", "feed_unit", "travel_speed", "dwell_start", "dwell_end", "blend")
    d = {k: getattr(args, k) for k in keys}
    d["speed_nom"] = args.speed
    if args.height_nom is not None:
        d["height_nom"] = args.height_nom
    return d


def _part_volume(result, layers_path, mesh_arg, quiet: bool) -> float | None:
    try:
        mesh, note = mesh_for_layers(result, layers_path, mesh=mesh_arg)
    except ValueError as exc:
        if mesh_arg is not None:
            raise
        if not quiet:
            print(f"nuslice: note: no part volume check ({str(exc).splitlines()[0]})", file=sys.stderr)
        return None
    if note and not quiet:
        print(f"nuslice: warning: {note}", file=sys.stderr)
    return solid_volume(mesh.triangles)


def plan_from_file(layers_path, args, *, quiet: bool):
    """Load the layers file, plan its paths with a progress bar; returns the Toolpaths."""
    result = load_layers(layers_path)
    volume = _part_volume(result, layers_path, getattr(args, "mesh", None), quiet)
    source = {"file": str(layers_path), "sha256": file_sha256(layers_path), "mesh_sha256": result.input.get("sha256")}
    n = len(result.layers)
    with count_bar(Path(layers_path).name, n, quiet=quiet) as bar:
        cb = None if bar is None else (lambda f, c: bar(round(f * n), n, f"{c} paths"))
        return plan_paths(
            result, width=args.width, perimeters=args.perimeters, infill=args.infill, step_over=args.step_over,
            infill_angle=args.infill_angle, seam=args.seam, point_spacing=args.point_spacing, lift=args.lift,
            lead_angle=args.lead_angle, work_angle=args.work_angle, process=_process(args), part_volume=volume,
            source=source, progress=cb,
        )


def print_paths_summary(tp, *, title: str, stderr: bool = False) -> None:
    s = tp.summary
    t = Table(title=title, show_header=False)
    t.add_column("what")
    t.add_column("value", justify="right")
    t.add_row("layers with paths", f"{s['layers_with_paths']} of {s['layers']}")
    t.add_row("printing paths", f"{s['paths']} ({s['perimeter_paths']} perimeter, {s['infill_paths']} infill)")
    t.add_row("arc starts", str(s["arc_starts"]))
    t.add_row("points", str(s["points"]))
    t.add_row("print length", f"{s['print_length_mm'] / 1000:.2f} m (+ {s['travel_length_mm'] / 1000:.2f} m travel)")
    t.add_row("print time", f"{s['print_time_s'] / 60:.1f} min")
    if s.get("speed_min") is not None:
        t.add_row("speed (mm/s)", f"{s['speed_min']:.2f} .. {s['speed_max']:.2f}")
    t.add_row("deposited volume", f"{s['deposited_volume_mm3'] / 1000:.1f} cm³")
    if s.get("part_volume_mm3"):
        t.add_row("part volume", f"{s['part_volume_mm3'] / 1000:.1f} cm³ (deposited {100 * s['deposited_over_part']:.1f} %)")
    t.add_row("clamped", f"{s['clamped_points']} points, {100 * s['clamped_length_share']:.2f} % of the length")
    if s.get("skipped_regions"):
        t.add_row("regions without a path", f"{s['skipped_regions']} ({s['skipped_area_mm2']:.3g} mm²)")
    Console(stderr=stderr).print(t)
    for w in s.get("warnings", []):
        Console(stderr=True).print(f"[yellow]warning:[/] {w}")


def _recorded(layers_path) -> list:
    """The mesh files a layers file names (inputs too); none when it cannot be read (the planner says why)."""
    try:
        return recorded_mesh_paths(load_layers(layers_path), layers_path)
    except (NusliceError, OSError):
        return []


def cmd_paths(args) -> int:
    to_stdout = args.output == "-"
    out = None if to_stdout else Path(args.output) if args.output else default_paths_path(args.layers)
    if out is not None:
        if out.is_dir():
            raise CliError(f"-o {out} is a folder; give the toolpaths file's name, e.g. {out / 'part.paths.json'}")
        # never one of its inputs (the layers file, the mesh it names), a device, a FIFO or a read-only file
        check_output(out, inputs=[args.layers, *_recorded(args.layers)], what="-o")
    if args.perimeters < 0:
        raise CliError(f"--perimeters must be 0 or more, got {args.perimeters}")
    tp = plan_from_file(args.layers, args, quiet=args.quiet or to_stdout)
    if to_stdout:
        sys.stdout.write(dumps_paths(tp))
        return 0
    save_paths(tp, out)
    if not args.quiet:
        print_paths_summary(tp, title=f"{Path(args.layers).name} -> {out}")
    print(f"toolpaths file: {out}")
    return 0


def report_paths(args) -> int:
    """``nuslice report PATHS.json ...``: the path metrics (length, time, arc starts, volume, clamping) of toolpaths files."""
    bad = [p for p in args.layers if not is_toolpaths_file(p)]
    if bad:
        raise CliError(f"{bad[0]} is not a toolpaths file; report layers files and toolpaths files separately")
    docs = []
    for path in args.layers:
        tp = load_paths(path)
        if args.format == "json":
            docs.append({"file": path, **{k: v for k, v in tp.summary.items() if k != "clamp_per_layer"}})
        else:
            print_paths_summary(tp, title=path)
    if docs:
        print(json.dumps(docs[0] if len(docs) == 1 else docs, indent=2, allow_nan=False))
    return 0
