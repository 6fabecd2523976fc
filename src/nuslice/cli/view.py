"""``nuslice view LAYERS.json [-o view.html] [--open] [--mesh PATH]``: the interactive 3-D view."""

from __future__ import annotations

import argparse
import sys
import webbrowser
from pathlib import Path

from ..io.layers_file import load_layers
from ..io.toolpaths_file import is_toolpaths_file, load_paths
from ..viz.paths_view import write_paths_html
from ..io.outputs import check_output, is_stdout
from ..io.parts import recorded_mesh_paths
from ..viz.view3d import default_title_name, find_mesh, write_html
from ._common import CliError, beside, flags_for

__all__ = ["cmd_view", "default_view_path"]


def default_view_path(layers_path) -> Path:
    """``part.layers.json`` -> ``part.view.html`` (beside it); ``x.json`` -> ``x.view.html``."""
    return beside(layers_path, ".view.html")



def cmd_view(args: argparse.Namespace) -> int:
    out = args.output if args.output else default_view_path(args.layers)
    check_output(out, inputs=[args.layers, args.mesh], what="-o")
    if is_toolpaths_file(args.layers):  # dispatch: a toolpaths file gets the paths view
        if not args.output:  # part.paths.json -> part.paths.view.html
            out = Path(args.layers).with_name(Path(args.layers).name.removesuffix(".json") + ".view.html")
            check_output(out, inputs=[args.layers], what="-o")
        write_paths_html(load_paths(args.layers), out, colour=args.colour, title=Path(args.layers).name)
        if not is_stdout(out):
            print(f"view: {out}")
        return 0
    if args.mesh is not None and not str(args.mesh).startswith("example:") and not Path(args.mesh).is_file():
        raise CliError(f"mesh file not found: {args.mesh}")
    if not (0.0 < args.support_angle < 90.0):
        raise CliError(f"--support-angle must be between 0 and 90 degrees, got {args.support_angle:g}")
    result = load_layers(args.layers)
    # the mesh found through the layers file is an input too: never overwritten by the view
    check_output(out, inputs=[args.layers, args.mesh, *recorded_mesh_paths(result, args.layers)], what="-o")
    mesh, note = find_mesh(result, args.mesh, layers_path=args.layers)
    note = flags_for(note) if note else note  # the library names mesh=; this command has --mesh
    if note and not args.quiet:
        print(f"nuslice: {note}", file=sys.stderr)
    write_html(result, out, mesh=mesh, note=note, name=default_title_name(result, args.layers), support_angle=args.support_angle)
    if is_stdout(out):
        return 0
    print(f"view: {out}")
    if args.open:
        webbrowser.open(Path(out).resolve().as_uri())
    return 0
