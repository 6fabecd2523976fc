#!/usr/bin/env python
"""This checkout against a git ref on real parts, alternated: CPU time of ``slice_mesh`` (branch-wise default).

Each round runs, for every part, the ref and then this checkout in a child process each:
the part is loaded (not timed), then ``slice_mesh(part, layer_height=2, min_thickness=1,
max_thickness=3)`` is timed with ``time.process_time``. Prints the medians, every run and
the load average (a loaded machine spreads wall times; CPU time moves far less).

Usage::

    NUSLICE_DATA=../shared/data python benchmarks/ab_parts_cpu.py [--ref main] [--rounds 3] [PART ...]

``PART`` as in ``benchmarks/branch_table.py``; default AnkleBaseV1, distorted_a,
distorted_v, the collector and the bent pipe.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("NUSLICE_DATA", ROOT.parent / "shared" / "data"))
DEFAULT = [str(DATA / "AnkleBaseV1_original.obj"), str(DATA / "distorted_a_closed_mid_res.stl"),
           str(DATA / "distorted_v_closed_mid_res.stl"), "example:collector", "example:bent_pipe"]
CHILD = r"""
import json, sys, time
sys.path.insert(0, sys.argv[2])
import nuslice
from branch_table import load
m = load(sys.argv[1])
t = time.process_time()
nuslice.slice_mesh(m, layer_height=2, min_thickness=1, max_thickness=3)
print(json.dumps(time.process_time() - t))
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("parts", nargs="*")
    ap.add_argument("--ref", default="main")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args(argv)
    parts = a.parts or DEFAULT
    with tempfile.TemporaryDirectory() as tmp:
        arch = Path(tmp) / "ref.tar"
        subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(arch), a.ref, "src"], check=True)
        with tarfile.open(arch) as t:
            t.extractall(tmp, filter="data")
        srcs = {a.ref: str(Path(tmp) / "src"), "this": str(ROOT / "src")}
        runs = {(p, s): [] for p in parts for s in srcs}
        print(f"load at start {os.getloadavg()[0]:.1f}")
        for _ in range(a.rounds):
            for p in parts:
                for s, path in srcs.items():
                    env = {**os.environ, "PYTHONPATH": path}
                    out = subprocess.run([sys.executable, "-c", CHILD, p, str(ROOT / "benchmarks")], capture_output=True, text=True, env=env, check=True)
                    runs[(p, s)].append(json.loads(out.stdout.strip().splitlines()[-1]))
            print(f"round done, load {os.getloadavg()[0]:.1f}", flush=True)
    print(f"| part | {a.ref} s | this s | | runs {a.ref} / this |")
    print("|---|---:|---:|---:|---|")
    for p in parts:
        x, y = statistics.median(runs[(p, a.ref)]), statistics.median(runs[(p, "this")])
        fmt = lambda v: " ".join(f"{t:.2f}" for t in v)
        print(f"| {p.split('/')[-1]} | {x:.2f} | {y:.2f} | {y / x:.2f}x | {fmt(runs[(p, a.ref)])} / {fmt(runs[(p, 'this')])} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
