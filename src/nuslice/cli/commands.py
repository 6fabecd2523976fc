"""The parsers of the commands other than ``slice`` and ``demo``; their handlers are imported when they run.

``nuslice --help`` and ``nuslice slice`` build every sub-command's parser but
import none of the other commands' modules (:mod:`.compare`, :mod:`.report`,
:mod:`.view`, :mod:`.paths`, :mod:`.export` and what they read: the metrics, the
3-D view, the program writers): a handler (:func:`handler`) imports its module
when its command runs. About 0.1 s of the command line's start-up.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable

from ..defaults import STRATEGY, STUDY_LAYER_HEIGHT, STUDY_MAX_FACTOR, STUDY_MIN_FACTOR, SUPPORT_ANGLE_DEG
from ..io.export_tables import LAYER_FORMATS
from ._common import add_base, add_limits, positive, vec3

__all__ = ["handler", "register", "FORMATS", "FORMAT_NAMES", "PATHS_FLAGS"]

#: output formats of ``compare``, ``sweep`` and ``report``
FORMATS = ("table", "csv", "json", "md")

#: the program formats of ``nuslice export`` (:data:`nuslice.io.export.FORMATS`)
FORMAT_NAMES = ("krl", "rapid", "gcode", "csv", "printpoints")


def handler(module: str, name: str) -> Callable[[argparse.Namespace], int]:
    """The command handler ``nuslice.cli.<module>.<name>``, its module imported on the first call."""

    def run(args: argparse.Namespace) -> int:
        return getattr(importlib.import_module(f"nuslice.cli.{module}"), name)(args)

    run.__name__ = run.__qualname__ = name
    run.target = (f"nuslice.cli.{module}", name)  # type: ignore[attr-defined]
    return run


def register(subparsers) -> None:
    """Add the parsers of ``compare``, ``sweep``, ``report``, ``view``, ``paths`` and ``export``."""
    for add in (_register_compare, _register_report, _register_view, _register_paths, _register_export):
        add(subparsers)


def _threshold(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an angle in degrees, got {text!r}") from None
    if not (0.0 <= v <= 90.0):
        raise argparse.ArgumentTypeError(f"the threshold is an angle between 0 and 90 degrees, got {text!r}")
    return v


def _common(p) -> None:
    add_base(p)
    p.add_argument("--format", choices=FORMATS, default="table", help="output format (default table)")
    p.add_argument("--threshold", type=_threshold, default=SUPPORT_ANGLE_DEG, metavar="DEG", help=f"overhang needing support (default {SUPPORT_ANGLE_DEG:g})")
    p.add_argument("--cusp", type=float, default=None, metavar="MM", help="cusp bound of the adaptive strategy (default half the layer height)")


def _register_compare(subparsers) -> None:
    """Add the ``compare`` and ``sweep`` sub-commands."""
    p = subparsers.add_parser("compare", help="slice a part with every strategy and compare the quality metrics")
    p.add_argument("input", help="mesh file, or example:bent_pipe / example:collector")
    add_limits(p, required=False)
    _common(p)
    p.add_argument("--strategies", default=None, metavar="A,B", help="strategies to run (default: all)")
    p.add_argument("--out", default=None, metavar="DIR", help="also write each strategy's layers file into DIR")
    p.epilog = f"Limits default to --layer-height {STUDY_LAYER_HEIGHT:g} and [{STUDY_MIN_FACTOR:g}, {STUDY_MAX_FACTOR:g}] x the layer height."
    p.set_defaults(func=handler("compare", "cmd_compare"))

    p = subparsers.add_parser("sweep", help="slice a part under several thickness windows (the paper's Figure 11)")
    p.add_argument("input", help="mesh file, or example:bent_pipe / example:collector")
    p.add_argument("--limits", required=True, metavar="A:B,...", help="windows MIN:MAX, comma separated, e.g. 1:3,1.4:3,1.8:2.2")
    p.add_argument("--layer-height", "-H", type=positive, default=STUDY_LAYER_HEIGHT, help=f"nominal layer height (default {STUDY_LAYER_HEIGHT:g})")
    p.add_argument("--strategy", default=STRATEGY, help=f"strategy (default {STRATEGY})")
    p.add_argument("--jobs", "-j", type=int, default=None, metavar="N", help="worker processes (default: CPUs)")
    p.add_argument("--plot", default=None, metavar="PNG", help="also plot layers and mean cusp against the window")
    _common(p)
    # the window's bounds come from --limits here, not from -A/-B
    p.set_defaults(func=handler("compare", "cmd_sweep"), flags={"min_thickness": "the window's MIN", "max_thickness": "the window's MAX"})


def _register_report(subparsers) -> None:
    p = subparsers.add_parser("report", help="print the quality metrics of a layers file (or the path metrics of a toolpaths file)")
    p.add_argument("layers", metavar="LAYERS.json", nargs="+", help="layers file(s) written by nuslice slice/compare, or toolpaths files written by nuslice paths")
    p.add_argument("--mesh", default=None, metavar="PATH", help="the sliced mesh (default: the file named in the layers file)")
    p.add_argument("--format", choices=FORMATS, default="table", help="output format (default table)")
    p.add_argument("--threshold", type=_threshold, default=SUPPORT_ANGLE_DEG, metavar="DEG", help=f"overhang needing support (default {SUPPORT_ANGLE_DEG:g})")
    p.add_argument("--per-layer", action="store_true", help="print one row per layer instead of the part summary")
    p.add_argument("--html", default=None, metavar="PATH", help="also write the HTML report (3-D view, metrics, plots)")
    p.add_argument("--png", default=None, metavar="DIR", help="also write the plots as PNG files into DIR")
    p.set_defaults(func=handler("report", "cmd_report"))


def _register_view(subparsers) -> None:
    p = subparsers.add_parser(
        "view",
        help="write an interactive 3-D view of a layers file (one offline HTML file)",
        description=(
            "Write one self-contained HTML file (no network needed) showing the part and every "
            "layer's loops, coloured by local thickness, with a slider for the layers shown, "
            "buttons to colour by tilt or iterations, and the facets needing support."
        ),
    )
    p.add_argument("layers", help="layers file (JSON) written by 'nuslice slice'")
    p.add_argument("-o", "--output", default=None, help="HTML file to write (default: LAYERS with .view.html)")
    p.add_argument("--mesh", default=None, metavar="PATH", help="the part's mesh, or example:NAME (default: the layers file's input file, if unchanged)")
    p.add_argument("--open", action="store_true", help="open the view in the web browser")
    p.add_argument("--support-angle", type=float, default=SUPPORT_ANGLE_DEG, metavar="DEG", help=f"overhang above which facets need support (default {SUPPORT_ANGLE_DEG:g})")
    p.add_argument("--colour", choices=("speed", "thickness", "feed"), default="speed", help="toolpaths files: colour the paths by (default speed)")
    p.set_defaults(func=handler("view", "cmd_view"))


def _nonneg(text: str) -> float:
    if text.strip() in ("0", "0.0"):
        return 0.0
    return positive(text)


def _add_geometry(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("paths")
    g.add_argument("--width", "-W", type=positive, default=6.0, metavar="MM", help="bead width W (default 6)")
    g.add_argument("--perimeters", type=int, default=2, metavar="N", help="contour-parallel beads per region (default 2)")
    g.add_argument("--infill", choices=("zigzag", "contour", "none"), default="zigzag", help="infill pattern (default zigzag)")
    g.add_argument("--step-over", type=positive, default=None, metavar="MM", help="bead centre distance (default 0.738 W, the critical distance of Ding et al.'s tangent overlapping model; the flat-top model gives 2W/3)")
    g.add_argument("--infill-angle", type=float, default=0.0, metavar="DEG", help="zigzag direction on even layers (default 0; odd layers +90)")
    g.add_argument("--seam", choices=("aligned", "nearest", "rear"), default="aligned", help="where closed loops start (default aligned)")
    g.add_argument("--point-spacing", type=positive, default=2.0, metavar="MM", help="largest distance between path points (default 2)")
    g.add_argument("--lift", type=_nonneg, default=5.0, metavar="MM", help="travel lift along the layer normal (default 5)")
    g.add_argument("--lead-angle", type=float, default=0.0, metavar="DEG", help="lead (+) / lag (-) tilt of the tool (default 0)")
    g.add_argument("--work-angle", type=float, default=0.0, metavar="DEG", help="side tilt of the tool (default 0)")


def _add_process(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("process")
    g.add_argument("--model", choices=("continuity", "constant-speed", "linear"), default="continuity", help="process model (default continuity: v = v_nom h_nom / t)")
    g.add_argument("--speed", type=positive, default=8.0, metavar="MM/S", help="nominal travel speed v_nom (default 8)")
    g.add_argument("--height-nom", type=positive, default=None, metavar="MM", help="nominal layer height h_nom (default: the layers file's layer height)")
    g.add_argument("--speed-min", type=positive, default=2.0, metavar="MM/S", help="slowest printing speed (default 2)")
    g.add_argument("--speed-max", type=positive, default=20.0, metavar="MM/S", help="fastest printing speed (default 20)")
    g.add_argument("--slope", type=float, default=None, metavar="MM/S/MM", help="linear model: speed change per mm of thickness (default -v_nom/h_nom)")
    g.add_argument("--smooth", type=_nonneg, default=0.0, metavar="MM", help="moving-average window of the speed along paths (default 0: exact law)")
    g.add_argument("--wire-diameter", type=positive, default=1.2, metavar="MM", help="wire or filament diameter (default 1.2)")
    g.add_argument("--feed-unit", choices=("wire", "volume"), default="wire", help="feed as wire speed mm/s (default) or volume rate mm^3/s")
    g.add_argument("--travel-speed", type=positive, default=50.0, metavar="MM/S", help="speed of travel moves (default 50)")
    g.add_argument("--dwell-start", type=_nonneg, default=0.0, metavar="S", help="wait after arc on (default 0)")
    g.add_argument("--dwell-end", type=_nonneg, default=0.0, metavar="S", help="wait before arc off (default 0)")
    g.add_argument("--blend", type=_nonneg, default=1.0, metavar="MM", help="blend radius of printing points (default 1)")


#: library parameter -> option of ``nuslice paths`` (for the one-line error messages)
PATHS_FLAGS: dict[str, str] = {
    "step_over": "--step-over",
    "point_spacing": "--point-spacing",
    "infill_angle": "--infill-angle",
    "lead_angle": "--lead-angle",
    "work_angle": "--work-angle",
    "speed_nom": "--speed",
    "height_nom": "--height-nom",
    "speed_min": "--speed-min",
    "speed_max": "--speed-max",
    "wire_diameter": "--wire-diameter",
    "feed_unit": "--feed-unit",
    "travel_speed": "--travel-speed",
    "dwell_start": "--dwell-start",
    "dwell_end": "--dwell-end",
    "perimeters=0": "--perimeters 0",
    "infill='none'": "--infill none",
    "mesh=": "--mesh",
}


def _register_paths(subparsers) -> None:
    p = subparsers.add_parser(
        "paths",
        help="plan deposition paths and process parameters from a layers file",
        description="Perimeters, infill, seams and travel moves for every layer, with per-point tool orientation, "
        "thickness, speed and feed; written as a toolpaths file (docs/toolpaths-format.md).",
    )
    p.add_argument("layers", metavar="LAYERS.json", help="layers file written by 'nuslice slice'")
    p.add_argument("-o", "--output", default=None, help="toolpaths file to write (default LAYERS with .paths.json; '-' for stdout)")
    p.add_argument("--mesh", default=None, metavar="PATH", help="the part's mesh for the volume check (default: the layers file's input, if found)")
    _add_geometry(p)
    _add_process(p)
    p.set_defaults(func=handler("paths", "cmd_paths"), flags=PATHS_FLAGS)


def _register_export(subparsers) -> None:
    p = subparsers.add_parser(
        "export",
        help="write a robot program (KUKA KRL, ABB RAPID), 5-axis G-code, CSV or printpoints JSON from a toolpaths file, "
        "or the layers of a layers file for Rhino (.3dm)",
    )
    p.add_argument("paths", metavar="PATHS.json", help="toolpaths file written by 'nuslice paths' (for --format 3dm: a toolpaths or a layers file)")
    p.add_argument(
        "--format",
        "-f",
        choices=(*FORMAT_NAMES, *LAYER_FORMATS),
        required=True,
        help="program format; 3dm: " + LAYER_FORMATS["3dm"][3],
    )
    p.add_argument("-o", "--output", default=None, help="file to write (default beside PATHS with the format's suffix; '-' for stdout)")
    p.add_argument("--name", default=None, help="program / module name (default: the output file's stem)")
    k = p.add_argument_group("KUKA KRL")
    # format options default to None so that one given to another format is refused (see _OPTIONS)
    k.add_argument("--base", type=int, default=None, metavar="N", help="BASE_DATA number (default 1)")
    k.add_argument("--tool", type=int, default=None, metavar="N", help="TOOL_DATA number (default 1)")
    k.add_argument("--arc-on", default=None, metavar="STMT", help="statement switching the arc on (default $OUT[1]=TRUE)")
    k.add_argument("--arc-off", default=None, metavar="STMT", help="statement switching the arc off (default $OUT[1]=FALSE)")
    r = p.add_argument_group("ABB RAPID")
    r.add_argument("--tool-name", default=None, help="tooldata name (default tool0)")
    r.add_argument("--wobj", default=None, help="work object name (default wobj0)")
    r.add_argument("--arc-signal", default=None, help="digital output switched by SetDO (default doArcOn)")
    g = p.add_argument_group("G-code")
    g.add_argument("--rotary", choices=("ac",), default=None, help="write A C rotary axes of a table-table machine instead of I J K")
    g.add_argument("--pivot", type=vec3, default=None, metavar="X,Y,Z", help="rotary table pivot in part coordinates (default 0,0,0; with --rotary)")
    g.add_argument("--filament-diameter", type=positive, default=None, metavar="MM", help="for E (default: the wire diameter of the paths)")
    g.add_argument("--on-command", default=None, metavar="CODE", help="code switching the arc/extruder on (e.g. M3)")
    g.add_argument("--off-command", default=None, metavar="CODE", help="code switching it off (e.g. M5)")
    p.set_defaults(func=handler("export", "cmd_export"), flags={"filament_diameter": "--filament-diameter", "rotary": "--rotary", "fmt": "--format"})
