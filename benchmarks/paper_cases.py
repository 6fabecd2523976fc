"""The paper's two test cases on nuslice's example parts: layer counts, iterations, time.

Usage::

    python benchmarks/paper_cases.py [--repeat 5] [--json out.json]

Prints, for the bent pipe and the collector, the uniform 2 mm layer count and the
non-uniform counts at ``H = 2`` with windows ``[1, 3]`` and ``[1.4, 3]``, the maximum
and mean iterations per layer, and the median slicing time over ``--repeat`` runs
(mesh already loaded). The paper (Lettori et al. 2024) reports 87 -> 147 layers for
its bent pipe and 106 -> 130 for its collector, with at most 2 iterations a layer on
the collector; our parts are built to the paper's bounding boxes, not its CAD.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import nuslice
from nuslice.api import as_mesh

CASES = [("uniform 2 mm", 2.0, 2.0), ("[1, 3]", 1.0, 3.0), ("[1.4, 3]", 1.4, 3.0)]
PAPER = {"bent_pipe": {"uniform 2 mm": 87, "[1, 3]": 147}, "collector": {"uniform 2 mm": 106, "[1.4, 3]": 130}}


def run(repeat: int) -> list[dict]:
    rows = []
    for part in ("bent_pipe", "collector"):
        mesh, _ = as_mesh(nuslice.examples.get(part))
        for label, a, b in CASES:
            times = []
            for _ in range(repeat):
                t = time.perf_counter()
                r = nuslice.slice_mesh(mesh, layer_height=2.0, min_thickness=a, max_thickness=b)
                times.append(time.perf_counter() - t)
            s = r.summary
            rows.append(
                {
                    "part": part,
                    "faces": mesh.n_faces,
                    "window": label,
                    "layers": s["layers"],
                    "paper_layers": PAPER[part].get(label),
                    "thickness": [s["thickness_min"], s["thickness_max"]],
                    "iterations_max": s["iterations_max"],
                    "iterations_mean": s["iterations_mean"],
                    "unreached": s["unreached_regions"],
                    "warnings": s["warnings"],
                    "time_s_median": round(statistics.median(times), 4),
                }
            )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    rows = run(args.repeat)
    head = f"{'part':10} {'faces':>6} {'window':13} {'layers':>6} {'paper':>5} {'thickness':>15} {'it max':>6} {'it mean':>7} {'unreached':>9} {'time s':>7}"
    print(head)
    for r in rows:
        th = f"{r['thickness'][0]:.3f}..{r['thickness'][1]:.3f}"
        print(
            f"{r['part']:10} {r['faces']:6d} {r['window']:13} {r['layers']:6d} {str(r['paper_layers'] or '-'):>5} {th:>15} "
            f"{r['iterations_max']:6d} {r['iterations_mean']:7.2f} {r['unreached']:9d} {r['time_s_median']:7.3f}"
        )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
