"""``nuslice demo``: a built-in example part sliced, with its 3-D view, deposition paths and KRL program.

Imported when the command runs (:func:`nuslice.cli.commands.handler`), so that
``nuslice slice`` does not load the examples, the paths planner, the view and the
program writers.
"""

from __future__ import annotations

from pathlib import Path

from .. import examples
from ..io.cad import require_ocp, write_step
from ..io.export import write_export
from ..io.outputs import check_output, file_set
from ..io.toolpaths_file import file_sha256, save_paths
from ..paths import plan_paths
from ..paths.summary import solid_volume
from ..viz.view3d import write_html
from ._common import CliError
from .main import _slice_to_file, print_summary

__all__ = ["cmd_demo"]


def _demo_files(args, folder: Path, fs, out: Path):
    """The demo's files, staged in ``fs``; the STEP file of ``--cad`` is the input, so it goes straight
    into ``folder`` (its path is recorded in the layers file) and is removed again if the demo fails."""
    source, step = f"example:{args.part}", None
    try:
        if args.cad:  # the B-Rep written as STEP, then sliced from that file like any user's part
            step = check_output(folder / "bent_pipe.step", what="the demo's STEP file")
            source = str(write_step(examples.brep("bent_pipe_brep"), step))
        result = _slice_to_file(source, out, quiet=args.quiet, label=args.part, layer_height=2.0, min_thickness=1.0, max_thickness=3.0)
        write_html(result, fs.path(f"{args.part}.view.html"), name=args.part)
        # the default deposition paths and their KRL program, beside the layers file
        tp = plan_paths(result, part_volume=solid_volume(result.mesh.triangles),
                        source={"file": str(fs.final(out.name)), "sha256": file_sha256(out)})
        save_paths(tp, fs.path(f"{args.part}.paths.json"))
        write_export(tp, fs.path(f"{args.part}.src"), "krl", name=args.part)
    except BaseException:
        if step is not None:
            step.unlink(missing_ok=True)
        raise
    return result, tp


def cmd_demo(args) -> int:
    examples.get(args.part)  # a clear error for an unknown part, before anything is written
    if args.cad and args.part != "bent_pipe":
        raise CliError(f"--cad: only the bent pipe exists as a B-Rep, not {args.part}")
    if args.cad:
        require_ocp("nuslice demo --cad")
    folder = Path(args.output_dir)
    if folder.exists() and not folder.is_dir():
        raise CliError(f"-o {folder} is a file, not a folder")
    # every file of the demo is written together, or none (io.outputs.file_set)
    with file_set(folder) as fs:
        out = fs.path(f"{args.part}.layers.json")
        result, tp = _demo_files(args, folder, fs, out)
    if args.cad:
        print(f"B-Rep: {folder / 'bent_pipe.step'}")
    if not args.quiet:
        print_summary(result, title=f"demo: {args.part}, H=2 mm, [1, 3] mm")
    print(f"layers file: {fs.final(out.name)}")
    print(f"view: {fs.final(f'{args.part}.view.html')}")
    if not args.quiet:
        s = tp.summary
        print(f"paths: {s['paths']} printing paths, {s['print_length_mm'] / 1000:.1f} m, est. {s['print_time_s'] / 60:.0f} min, "
              f"deposited volume {100 * s['deposited_over_part']:.1f} % of the part's")
    print(f"toolpaths file: {fs.final(f'{args.part}.paths.json')}")
    print(f"krl: {fs.final(f'{args.part}.src')}")
    return 0
