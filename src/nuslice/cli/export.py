"""``nuslice export PATHS.json --format krl|rapid|gcode|csv|printpoints -o OUT``: a robot or machine program.

``nuslice export LAYERS.json --format 3dm -o OUT.3dm``: the layers for Rhino (the formats of
:data:`nuslice.io.export.LAYER_FORMATS`, written by :mod:`nuslice.cli.export_layers`);
``nuslice export PATHS.json --format 3dm``: the toolpaths for Rhino (:mod:`nuslice.cli.export_paths_file`).
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..io.atomic import atomic_write_text
from ..io.outputs import check_output
from ..io.export import FORMATS, KRL_RESERVED, LAYER_FORMATS, export_text, program_name
from ..io.toolpaths_file import is_toolpaths_file, load_paths
from ._common import CliError
from .export_layers import export_layers
from .export_paths_file import export_path_file

__all__ = ["cmd_export", "default_export_path"]


def default_export_path(paths_file, fmt: str) -> Path:
    """``part.paths.json`` -> ``part.src`` (krl), ``part.mod`` (rapid), ``part.gcode``, ``part.csv``, ``part.printpoints.json``."""
    p = Path(paths_file)
    name = p.name
    for suffix in (".paths.json", ".json"):
        if name.endswith(suffix):
            name = name[: -len(suffix)]
            break
    suffix = ".printpoints.json" if fmt == "printpoints" else FORMATS[fmt][1]
    return p.with_name(name + suffix)


#: format -> {option dest: its default}; an option of one format given to another is an error
_OPTIONS: dict[str, dict] = {
    "krl": {"name": None, "base": 1, "tool": 1, "arc_on": "$OUT[1]=TRUE", "arc_off": "$OUT[1]=FALSE"},
    "rapid": {"name": None, "tool_name": "tool0", "wobj": "wobj0", "arc_signal": "doArcOn"},
    "gcode": {"rotary": None, "pivot": (0.0, 0.0, 0.0), "filament_diameter": None, "on_command": "", "off_command": ""},
}
_FLAGS = {"name": "--name", "base": "--base", "tool": "--tool", "arc_on": "--arc-on", "arc_off": "--arc-off",
          "tool_name": "--tool-name", "wobj": "--wobj", "arc_signal": "--arc-signal", "rotary": "--rotary",
          "pivot": "--pivot", "filament_diameter": "--filament-diameter", "on_command": "--on-command",
          "off_command": "--off-command"}


def _check_options(args) -> None:
    """Refuse an option that the chosen format does not take (it would be silently ignored)."""
    takes = _OPTIONS.get(args.format, {})
    foreign = [flag for dest, flag in _FLAGS.items() if getattr(args, dest, None) is not None and dest not in takes]
    if foreign:
        raise CliError(f"--format {args.format} takes no {', '.join(foreign)} (see 'nuslice export --help' for each format's options)")
    if args.format == "gcode" and args.pivot is not None and args.rotary is None:
        raise CliError("--pivot is the rotary table's pivot: give it with --rotary ac")
    if args.format == "krl" and any(v is not None and v < 1 for v in (args.base, args.tool)):
        raise CliError("--base and --tool must be 1 or more")


def _options(args, out: Path | None) -> dict:
    opts = {dest: default if getattr(args, dest) is None else getattr(args, dest) for dest, default in _OPTIONS.get(args.format, {}).items()}
    if "name" in opts and opts["name"] is None and out is not None:
        opts["name"] = out.name.split(".")[0]
    if "tool_name" in opts:
        opts["tool"] = opts.pop("tool_name")
    return opts


def cmd_export(args) -> int:
    _check_options(args)
    if args.format in LAYER_FORMATS:  # a binary file of a layers file or (3dm) of a toolpaths file
        if args.output == "-":
            raise CliError(f"--format {args.format} writes a binary file; give its name with -o")
        if is_toolpaths_file(args.paths):  # the toolpaths' paths (nuslice.cli.export_paths_file)
            return export_path_file(args, Path(args.paths))
        return export_layers(args, Path(args.paths))
    to_stdout = args.output == "-"
    out = None if to_stdout else Path(args.output) if args.output else default_export_path(args.paths, args.format)
    if out is not None:  # never one of its inputs, a device, a FIFO or a read-only file (io.outputs)
        check_output(out, inputs=[args.paths], what="-o")
    tp = load_paths(args.paths)
    text = export_text(tp, args.format, **_options(args, out))
    if to_stdout:
        sys.stdout.write(text)
        return 0
    atomic_write_text(out, text)
    print(f"{args.format}: {out}")
    if args.format == "krl" and not args.quiet:
        name = program_name(_options(args, out)["name"], reserved=KRL_RESERVED)
        if name != out.name.split(".")[0]:
            print(f"nuslice: warning: the KRL program is named {name}; the controller expects it in a file {name}.src", file=sys.stderr)
    return 0
