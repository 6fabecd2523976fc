"""The table of docs/results.md, "Branch-wise slicing": uniform, single stack and branch-wise per part.

Run from the repository root::

    python benchmarks/branch_table.py [PART ...] [-H 2 -A 1 -B 3]

``PART`` is a mesh file, ``example:NAME`` or ``fixture:NAME`` (a part of
``tests/fixtures/parts.py``); default: the closed meshes of the shared data folder
(``../shared/data`` or ``$NUSLICE_DATA``), the two examples and the branched
fixtures. Per part and mode it prints one markdown row: layers, fronts, support
% at 45 deg, mean cusp, unsliced area, merge layers outside the window, time.
Metrics: :func:`nuslice.metrics.part_metrics`, as ``nuslice compare`` computes them.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "tests"))
DATA = Path(os.environ.get("NUSLICE_DATA", ROOT.parent / "shared" / "data"))
MESHES = ["branches_16_closed_mid_res.stl", "branches_70_closed_low_res.stl", "AnkleBaseV1_original.obj",
          "distorted_v_closed_mid_res.stl", "distorted_a_closed_mid_res.stl"]
DEFAULT = [*(str(DATA / m) for m in MESHES), "example:collector", "example:bent_pipe",
           "fixture:y_branch", "fixture:arch", "fixture:inverted_y", "fixture:u_tube", "fixture:hanging_arm", "fixture:two_bodies",
           "fixture:standing_ring", "fixture:beaded_coil"]
MODES = (("uniform", {"strategy": "uniform"}), ("single", {"fronts": "single"}), ("branch-wise", {}))


def load(spec: str):
    if spec.startswith("fixture:"):
        from fixtures import parts

        return getattr(parts, spec.split(":", 1)[1])()
    from nuslice.io.parts import load_part

    return load_part(spec)[0]


def part_parser(description: str | None) -> argparse.ArgumentParser:
    """The tables' arguments: parts, and the layer height and window (-H -A -B)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("parts", nargs="*")
    ap.add_argument("-H", type=float, default=2.0)
    ap.add_argument("-A", type=float, default=1.0)
    ap.add_argument("-B", type=float, default=3.0)
    return ap


def found(spec: str) -> bool:
    """Whether a part spec names a built-in part or an existing file."""
    return spec.startswith(("example:", "fixture:")) or Path(spec).exists()


def main(argv=None) -> int:
    args = part_parser(__doc__).parse_args(argv)
    import nuslice
    from nuslice.metrics import part_metrics

    print(f"H = {args.H:g} mm, window [{args.A:g}, {args.B:g}] mm, support above 45 deg; load {os.getloadavg()[0]:.1f}")
    print("| part | mode | layers | fronts | support % | cusp mean mm | unsliced mm² | merges outside | time s |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for spec in args.parts or DEFAULT:
        if not found(spec):
            print(f"| {spec} | skipped: not found | | | | | | | |")
            continue
        mesh = load(spec)
        name = spec.split("/")[-1]
        for mode, kw in MODES:
            t = time.perf_counter()
            r = nuslice.slice_mesh(mesh, layer_height=args.H, min_thickness=args.A, max_thickness=args.B, **kw)
            el = time.perf_counter() - t
            pm = part_metrics(r)
            outside = sum(1 for l in r.layers if l.step == "merge-outside")
            print(f"| {name} | {mode} | {pm.layers} | {pm.fronts} | {100 * pm.support_area_fraction:.2f} | {pm.cusp_mean:.3f} | "
                  f"{pm.unsliced_area_mm2:.0f} | {outside} | {el:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
