"""The table of docs/splits.md: each part sliced with no split and with ``--split auto``.

Run from the repository root::

    python benchmarks/splits_table.py [PART ...] [-H 2 -A 1 -B 3] [--no-check]

``PART`` is a mesh file, ``example:NAME`` or ``fixture:NAME`` (a part of
``tests/fixtures/parts.py``); default: the split fixtures (pipe tee, hanging arm,
standing ring, flanged pipe), the parts no split helps (arch, inverted Y, two bodies),
and the closed meshes AnkleBaseV1, distorted_v and distorted_a of the shared data
folder (``../shared/data`` or ``$NUSLICE_DATA``; those take minutes with ``auto``).
Per part one markdown row: layers, support at 45 deg (mm² and % of the surface), mean
cusp, the splits kept and the time, for both modes, and whether both results pass
``tests/invariants.py`` (``check_result`` with nothing unsliced; ``--no-check`` skips it).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))
DATA = Path(os.environ.get("NUSLICE_DATA", ROOT.parent / "shared" / "data"))
DEFAULT = ["fixture:pipe_tee", "fixture:hanging_arm", "fixture:standing_ring", "fixture:flanged_pipe", "fixture:arch",
           "fixture:inverted_y", "fixture:two_bodies", *(str(DATA / m) for m in ("AnkleBaseV1_original.obj",
           "distorted_v_closed_mid_res.stl", "distorted_a_closed_mid_res.stl"))]


def main(argv=None) -> int:
    from branch_table import found, load, part_parser

    ap = part_parser(__doc__)
    ap.add_argument("--no-check", action="store_true")
    args = ap.parse_args(argv)
    import nuslice
    from nuslice.metrics import part_metrics

    print(f"H = {args.H:g} mm, window [{args.A:g}, {args.B:g}] mm, support above 45 deg; load {os.getloadavg()[0]:.1f}")
    print("| part | no split: layers, support, cusp | auto: splits, layers, support, cusp | time s (none / auto) | invariants |")
    print("|---|---|---|---|---|")
    for spec in args.parts or DEFAULT:
        if not found(spec):
            print(f"| {spec} | skipped: not found | | | |")
            continue
        part = load(spec)
        cells, times, ok = [], [], "ok"
        for mode in (None, "auto"):
            t = time.perf_counter()
            r = nuslice.slice_mesh(part, layer_height=args.H, min_thickness=args.A, max_thickness=args.B, splits=mode)
            times.append(time.perf_counter() - t)
            m = part_metrics(r)
            n = len(r.params.get("splits") or [])
            cell = f"{len(r.layers)}, {m.support_area_mm2:.1f} mm² ({100 * m.support_area_fraction:.2f} %), {m.cusp_mean:.3f}"
            cells.append(cell if mode is None else f"{n}, {cell}")
            if not args.no_check:
                from invariants import InvariantError, check_result

                try:
                    check_result(r, args.A, args.B, args.H, require_all_sliced=True)
                except InvariantError as e:
                    ok = f"FAIL ({mode or 'none'}): {str(e)[:80]}"
        print(f"| {Path(spec).name} | {cells[0]} | {cells[1]} | {times[0]:.1f} / {times[1]:.1f} | {ok} |", flush=True)
    print(f"load at the end {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
