"""The ``nuslice`` command line: thin argument parsing over the library.

Every expected failure (bad numbers, bad files, open meshes: a :class:`NusliceError`,
an ``OSError`` or a :class:`CliError`) ends in one line on stderr and exit status 2,
never a traceback and never a partial output file. Library messages name Python
parameters (``allow_open=True``); :func:`flags_for` turns them into this command
line's options. Anything else is a bug: one line "internal error, please report"
naming the exception type, exit status 70 (the traceback only with ``-v``).
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import traceback
from pathlib import Path


from .. import __version__
from ..api import save_layers, slice_mesh
from ..defaults import CHORD_TOL, STRATEGY
from ..tolerances import CHORD_OF_LAYER
from ..errors import NusliceError
from ..io.outputs import cancel, check_output, is_stdout
from ..io.parts import load_part
from ..slicing.budget import check_memory
from ..slicing.params import make_params
from ..strategies import get_strategy
from .commands import handler, register as register_commands
from ._common import EXIT_USAGE, PARAMETER_FLAGS, CliError, _Parser, add_base, add_limits, flags_for, positive, split_plane, vec3
from .progress import surface_bar
from .signals import Terminated, exit_status, handled, received

__all__ = ["main", "build_parser", "flags_for", "PARAMETER_FLAGS", "CliError", "EXIT_USAGE", "EXIT_INTERNAL", "add_base", "add_limits", "positive", "vec3"]

#: exit status of an internal error (a bug), ``EX_SOFTWARE`` of sysexits.h
EXIT_INTERNAL = 70



def add_fronts(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("branch-wise slicing (gauss-fit)")
    g.add_argument("--fronts", choices=("branch", "single"), default=None, help="a front per branch (default) or the paper's single stack")
    g.add_argument("--unreached", choices=("slice", "report"), default=None, help="slice what no front reached as fronts of its own (default) or only report it")
    g.add_argument("--order", choices=("height", "branch"), default=None, help="build order of the fronts: lowest layer next (default) or finish a front first")
    g.add_argument("--split", action="append", type=split_plane, default=None, dest="splits", metavar="PLANE",
                   help="cut off what lies beyond PLANE (x=12, or --split=-z=41.5 for a normal pointing down, or OX,OY,OZ,NX,NY,NZ) and build it along the "
                        "plane's normal, after the rest (repeatable, applied in order); 'auto': search for such planes, "
                        "keeping those that measure better (several slicings; docs/splits.md)")


def front_options(args) -> dict:
    """The --fronts/--unreached/--order/--split given on the command line, as slice_mesh keywords."""
    out = {k: getattr(args, k) for k in ("fronts", "unreached", "order", "splits") if getattr(args, k, None) is not None}
    if "auto" in out.get("splits", ()):
        if len(out["splits"]) > 1:
            raise CliError("--split auto finds the planes itself: give it alone, or give the planes")
        out["splits"] = "auto"
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="nuslice", description="Non-uniform planar slicing for robot-based additive manufacturing.")
    parser.add_argument("--version", action="version", version=f"nuslice {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output on stderr")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("slice", help="slice a mesh or CAD part into a layers file")
    p.add_argument(
        "input",
        help="mesh file (STL, OBJ, PLY, 3MF, GLB, OFF) in mm, CAD part (STEP, IGES, BREP: sliced on its exact surface), "
        "Rhino file (3DM), or example:bent_pipe / example:collector / example:bent_pipe_brep / example:collector_brep",
    )
    p.add_argument("-o", "--output", required=True, help="layers file to write (JSON)")
    add_limits(p)
    add_base(p)
    p.add_argument("--strategy", default=STRATEGY, help=f"slicing strategy (default {STRATEGY})")
    p.add_argument(
        "--chord-tol",
        type=positive,
        default=None,
        metavar="MM",
        help=f"CAD parts: largest distance of the loop polylines from the exact curves (default {CHORD_TOL} mm, at most 1%% of the layer height)",
    )
    add_fronts(p)
    p.set_defaults(func=cmd_slice)

    p = sub.add_parser("demo", help="slice a built-in example part (the bent pipe)")
    p.add_argument("-o", "--output-dir", default="nuslice-demo", help="folder for the results (default ./nuslice-demo)")
    p.add_argument("--part", default="bent_pipe", help="example part: bent_pipe or collector")
    p.add_argument("--cad", action="store_true", help="slice the bent pipe from its B-Rep (written as bent_pipe.step; needs nuslice[cad])")
    p.set_defaults(func=cmd_demo)
    register_commands(sub)  # their handlers' modules are imported when they run (cli.commands)
    # -q and -v work after the command too (nuslice slice ... -q)
    for p in sub.choices.values():
        p.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS, help="more log output on stderr")
        p.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help="no progress bar or summary")
    return parser


# ------------------------------------------------------------------ helpers
def print_summary(result, *, title: str = "nuslice", stderr: bool = False) -> None:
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
    if "fronts" in s:
        t.add_row("fronts", f"{s['fronts']} ({s.get('merges', 0)} merges, {s.get('support_fronts', 0)} started on support)")
    t.add_row("unreached regions", f"{s['unreached_regions']} ({s['unreached_area_mm2']:.1f} mm²)")
    t.add_row("surface covered", f"{100 * s['covered_fraction']:.2f} %")
    t.add_row("time", f"{s['time_s']:.2f} s")
    Console(stderr=stderr).print(t)
    err = Console(stderr=True)
    for w in s.get("warnings", []):
        err.print(f"[yellow]warning:[/] {w}")
    for u in result.unreached[:5]:
        c = ", ".join(f"{x:.1f}" for x in u["centroid"])
        err.print(f"[yellow]not sliced:[/] {u['area_mm2']:.1f} mm² around ({c}): {u['reason']}")
    if len(result.unreached) > 5:
        err.print(f"[yellow]not sliced:[/] {len(result.unreached) - 5} more regions (see 'unreached' in the layers file)")


def _slice_to_file(source, out: Path, *, quiet: bool, label: str, allow_open: bool = False, strategy: str = STRATEGY, chord_tol=None, options: dict | None = None, **kw):
    """Load and check everything first, then slice with a progress bar, then write atomically."""
    get_strategy(strategy)
    # a CAD part is tessellated and sectioned at the chord tolerance, at most 1 % of the layer height
    chord_tol = min(CHORD_TOL if chord_tol is None else chord_tol, CHORD_OF_LAYER * kw["layer_height"])
    mesh, info = load_part(source, allow_open=allow_open, chord_tol=chord_tol)
    p = make_params(mesh, **{k: v for k, v in kw.items() if k not in ("input_info", "max_memory", "max_work")})
    # the memory estimate before the bar starts: a refusal is one line alone
    check_memory(mesh, layer_height=p.layer_height, sampling_distance=p.sampling_distance, base_normal=p.base_normal,
                 max_memory=kw.get("max_memory"), max_work=kw.get("max_work"))
    with surface_bar(label, quiet=quiet) as cb:
        result = slice_mesh(mesh, progress=cb, allow_open=allow_open, strategy=strategy, input_info=info, chord_tol=chord_tol, **kw, **(options or {}))
    save_layers(result, out)
    return result


# ------------------------------------------------------------------ commands
#: ``nuslice demo`` (:mod:`nuslice.cli.demo`, imported when it runs: the examples, paths, view and program writers)
cmd_demo = handler("demo", "cmd_demo")


def cmd_slice(args) -> int:
    out = check_output(args.output, inputs=[args.input], what="-o")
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
        chord_tol=args.chord_tol,
        options=front_options(args),
        max_memory=args.max_memory,
        max_work=args.max_work,
    )
    if not args.quiet:
        # with -o - the layers file is standard output: the summary goes to stderr
        print_summary(result, title=f"{Path(args.input).name} -> {out}", stderr=is_stdout(out))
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
    cancel(None)
    try:
        with handled(cancel):
            status = int(args.func(args) or 0)
        if received() is not None:  # the interrupt was swallowed by a library: still an interruption
            raise Terminated() if received() == signal.SIGTERM else KeyboardInterrupt()
        return status
    except (CliError, NusliceError, OSError) as exc:
        flags = None if isinstance(exc, CliError) else getattr(args, "flags", {})
        print(f"nuslice: error: {_one_line(exc, flags=flags)}", file=sys.stderr)
        return EXIT_USAGE
    except MemoryError:
        print("nuslice: error: out of memory; use a larger layer height or sampling distance, or a smaller part", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as exc:  # Terminated too; a write stopped after a swallowed signal raises it as well
        term = isinstance(exc, Terminated) or received() == signal.SIGTERM
        print("nuslice: terminated" if term else "nuslice: interrupted", file=sys.stderr)
        return exit_status(signal.SIGTERM if term else signal.SIGINT)
    except Exception as exc:  # a bug: say so, and how to report it
        if args.verbose:
            traceback.print_exc(file=sys.stderr)
        print(f"nuslice: internal error, please report ({type(exc).__name__}: {_one_line(exc, flags=None)})", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        cancel(None)  # the run is over (a command run inside a test leaves no pending cancellation)


def _one_line(exc: BaseException, *, flags: dict[str, str] | None) -> str:
    """The first line of an exception's message (its type when empty); parameters as options unless ``flags is None``."""
    text = str(exc).strip()
    if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}"
    msg = text.splitlines()[0] if text else type(exc).__name__
    return msg if flags is None else flags_for(msg, flags)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
