"""The ``nuslice`` command line: thin argument parsing over the library.

Every expected failure (bad numbers, bad files, open meshes) ends in one line on
stderr and exit status 2, never a traceback and never a partial output file.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from pathlib import Path

import numpy as np

from .progress import surface_bar

__all__ = ["main", "build_parser"]

EXIT_USAGE = 2

# further sub-commands: each module has ``register(subparsers)``, adding its parsers
# with ``set_defaults(func=...)``; a command function takes the parsed args and
# returns the exit status
COMMAND_MODULES: tuple[str, ...] = ("compare", "report", "view")


class CliError(Exception):
    """A user error reported as one line with exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.exit(EXIT_USAGE, f"nuslice: error: {message} (see 'nuslice {self.prog.split()[-1]} --help')\n" if " " in self.prog else f"nuslice: error: {message} (see 'nuslice --help')\n")


def vec3(text: str) -> tuple[float, float, float]:
    """Parse ``X,Y,Z``."""
    parts = text.replace(" ", "").split(",")
    try:
        v = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected three numbers X,Y,Z, got {text!r}") from None
    if len(v) != 3 or not all(np.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected three finite numbers X,Y,Z, got {text!r}")
    return v  # type: ignore[return-value]


def positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def add_limits(p: argparse.ArgumentParser, *, required: bool = True) -> None:
    g = p.add_argument_group("thickness limits (mm)")
    g.add_argument("--layer-height", "-H", type=positive, required=required, help="nominal layer height hLayer")
    g.add_argument("--min-thickness", "-A", type=positive, required=required, help="thinnest bead hMin")
    g.add_argument("--max-thickness", "-B", type=positive, required=required, help="thickest bead hMax")


def add_base(p: argparse.ArgumentParser) -> None:
    p.add_argument("--base-normal", type=vec3, default=(0.0, 0.0, 1.0), metavar="X,Y,Z", help="base plane normal (default 0,0,1)")
    p.add_argument("--base-origin", type=vec3, default=None, metavar="X,Y,Z", help="a point of the base plane (default: the part's lowest point)")
    p.add_argument("--sampling-distance", type=positive, default=None, metavar="S", help="loop sampling spacing for the direction fit (default: layer height)")
    p.add_argument("--allow-open", action="store_true", help="slice a mesh that is not closed; open contours are marked open")


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = _Parser(prog="nuslice", description="Non-uniform planar slicing for robot-based additive manufacturing.")
    parser.add_argument("--version", action="version", version=f"nuslice {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output on stderr")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("slice", help="slice a mesh into a layers file")
    p.add_argument("input", help="mesh file (STL, OBJ, PLY, 3MF, GLB, OFF), in mm, or example:bent_pipe / example:collector")
    p.add_argument("-o", "--output", required=True, help="layers file to write (JSON)")
    add_limits(p)
    add_base(p)
    p.add_argument("--strategy", default="gauss-fit", help="slicing strategy (default gauss-fit)")
    p.set_defaults(func=cmd_slice)

    p = sub.add_parser("demo", help="slice a built-in example part (the bent pipe)")
    p.add_argument("-o", "--output-dir", default="nuslice-demo", help="folder for the results (default ./nuslice-demo)")
    p.add_argument("--part", default="bent_pipe", help="example part: bent_pipe or collector")
    p.set_defaults(func=cmd_demo)
    for mod in COMMAND_MODULES:
        importlib.import_module(f"{__package__}.{mod}").register(sub)
    # -q and -v work after the command too (nuslice slice ... -q)
    for p in sub.choices.values():
        p.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS, help="more log output on stderr")
        p.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help="no progress bar or summary")
    return parser


# ------------------------------------------------------------------ helpers
def print_summary(result, *, title: str = "nuslice") -> None:
    from rich.console import Console
    from rich.table import Table

    s = result.summary
    t = Table(title=title, show_header=False)
    t.add_column("what")
    t.add_column("value", justify="right")
    t.add_row("layers", str(s["layers"]) + (f" (incl. {s['cap_layers']} cap)" if s.get("cap_layers") else ""))
    if s["layers"]:
        t.add_row("thickness (mm)", f"{s['thickness_min']:.3f} .. {s['thickness_max']:.3f}")
    t.add_row("iterations / layer", f"max {s['iterations_max']}, mean {s['iterations_mean']:.2f}")
    t.add_row("unreached regions", f"{s['unreached_regions']} ({s['unreached_area_mm2']:.1f} mm²)")
    t.add_row("surface covered", f"{100 * s['covered_fraction']:.2f} %")
    t.add_row("time", f"{s['time_s']:.2f} s")
    Console().print(t)
    err = Console(stderr=True)
    for w in s.get("warnings", []):
        err.print(f"[yellow]warning:[/] {w}")
    for u in result.unreached[:5]:
        c = ", ".join(f"{x:.1f}" for x in u["centroid"])
        err.print(f"[yellow]not sliced:[/] {u['area_mm2']:.1f} mm² around ({c}): {u['reason']}")
    if len(result.unreached) > 5:
        err.print(f"[yellow]not sliced:[/] {len(result.unreached) - 5} more regions (see 'unreached' in the layers file)")


def _slice_to_file(source, out: Path, *, quiet: bool, label: str, allow_open: bool = False, strategy: str = "gauss-fit", **kw):
    """Load and check everything first, then slice with a progress bar, then write atomically."""
    from ..api import slice_mesh
    from ..io.parts import load_part
    from ..slicing.params import make_params
    from ..strategies import get_strategy

    get_strategy(strategy)
    mesh, info = load_part(source, allow_open=allow_open)
    make_params(mesh, **{k: v for k, v in kw.items() if k != "input_info"})
    with surface_bar(label, quiet=quiet) as cb:
        result = slice_mesh(mesh, progress=cb, allow_open=allow_open, strategy=strategy, input_info=info, **kw)
    result.save(out)
    return result


# ------------------------------------------------------------------ commands
def cmd_slice(args) -> int:
    out = Path(args.output)
    src = Path(args.input)
    if src.exists() and out.exists() and out.resolve() == src.resolve():
        raise CliError(f"-o {out} is the input mesh itself; give the layers file another name")
    if out.is_dir():
        raise CliError(f"-o {out} is a folder; give the layers file's name, e.g. {out / 'part.layers.json'}")
    if not out.parent.exists() and str(out.parent):
        raise CliError(f"output folder does not exist: {out.parent}")
    result = _slice_to_file(
        args.input,
        out,
        quiet=args.quiet,
        label=Path(args.input).name,
        layer_height=args.layer_height,
        min_thickness=args.min_thickness,
        max_thickness=args.max_thickness,
        base_origin=args.base_origin,
        base_normal=args.base_normal,
        sampling_distance=args.sampling_distance,
        allow_open=args.allow_open,
        strategy=args.strategy,
    )
    if not args.quiet:
        print_summary(result, title=f"{Path(args.input).name} -> {out}")
    return 0


def cmd_demo(args) -> int:
    from .. import examples

    examples.get(args.part)  # a clear error for an unknown part, before anything is written
    folder = Path(args.output_dir)
    if folder.exists() and not folder.is_dir():
        raise CliError(f"-o {folder} is a file, not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / f"{args.part}.layers.json"
    result = _slice_to_file(
        f"example:{args.part}", out, quiet=args.quiet, label=args.part, layer_height=2.0, min_thickness=1.0, max_thickness=3.0
    )
    if not args.quiet:
        print_summary(result, title=f"demo: {args.part}, H=2 mm, [1, 3] mm")
    print(f"layers file: {out}")
    from ..viz.view3d import write_html

    view = write_html(result, folder / f"{args.part}.view.html", name=args.part)
    print(f"view: {view}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2),
        format="nuslice: %(levelname)s: %(message)s",
        stream=sys.stderr,
    )
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    try:
        return int(args.func(args) or 0)
    except (CliError, ValueError, OSError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"nuslice: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("nuslice: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
