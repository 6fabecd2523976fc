"""Branch-wise against single-stack slicing time on large parts (issue 8: at most 1.5x).

Parts (``--parts``, comma-separated):

* ``pipe1M``: the bent pipe at about 1M triangles (one front: what the tree bookkeeping costs);
* ``collector1M``: the built-in collector (``example:collector``, four inlets merging into
  one outlet) subdivided three times with trimesh, 882,816 triangles: a real tree with a merge;
* ``branches16``: ``branches_16`` from the shared data folder subdivided twice, 802,432
  triangles (16 branches, 50 fronts and 15 merges branch-wise: the branched 1M-class part);
* ``branches16_50k``: ``branches_16`` as it is (50,152 triangles).

For each part and mode (``--fronts single`` and the branch-wise default) two figures, medians
of ``--repeat`` runs, each as wall time and CPU time (all threads; a loaded machine inflates
the wall time far more than the CPU time):

* **CLI**: ``python -m nuslice slice part.stl -o out.json -H 2 -A 1 -B 3 -q`` as a subprocess,
  process start to file written (the part is written once as a binary STL beforehand; CPU
  from the child's resource usage);
* **slice**: ``nuslice.slice_mesh`` of the prepared mesh in this process (its caches built
  before timing): the slicing step alone.

``--src`` times another source tree (e.g. ``git archive main src | tar -x -C /tmp/ref``) for a
before/after pair. ``uptime`` is printed at the start and the end (the machine is shared: only
medians and ratios taken side by side mean anything). Results go to ``--out`` as JSON too.

Usage::

    python benchmarks/fronts.py [--repeat 3] [--parts pipe1M,collector1M,branches16] [--no-cli] [--src src] [--out benchmarks/results/fronts.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
DATA = Path(os.environ.get("NUSLICE_DATA") or next((p for p in (ROOT.parent / "shared" / "data", ROOT.parents[1] / "shared" / "data") if p.is_dir()), ROOT.parent / "shared" / "data"))
ARGS = ["-H", "2", "-A", "1", "-B", "3", "-q"]


def build_trimesh(name: str):
    import trimesh

    import nuslice

    if name == "pipe1M":
        return nuslice.examples.bent_pipe(path_segments=1000, sides=500)  # as benchmarks/run.py "1M"
    if name == "collector1M":
        return nuslice.examples.collector().subdivide().subdivide().subdivide()
    if name in ("branches16", "branches16_50k"):
        f = DATA / "branches_16_closed_mid_res.stl"
        if not f.exists():
            return None
        tm = trimesh.load(f, force="mesh")
        return tm.subdivide().subdivide() if name == "branches16" else tm
    raise SystemExit(f"unknown part {name!r}")


def uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        a, b, c = os.getloadavg()
        return f"load average: {a:.2f}, {b:.2f}, {c:.2f}"


def cli_run(stl: Path, out: Path, mode: str) -> tuple[float, float]:
    """(wall, CPU) seconds of one command-line run, process start to file written."""
    args = [sys.executable, "-m", "nuslice", "slice", str(stl), "-o", str(out), *ARGS]
    if mode == "single":
        args += ["--fronts", "single"]
    t = time.perf_counter()
    p = subprocess.Popen(args, env=dict(os.environ, PYTHONPATH=str(SRC)))
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    if status != 0:
        raise SystemExit(f"{' '.join(args)} failed ({status})")
    return wall, ru.ru_utime + ru.ru_stime


def median_row(runs: list[tuple[float, float]]) -> dict:
    return {"median_s": statistics.median(w for w, _ in runs), "cpu_median_s": statistics.median(c for _, c in runs),
            "runs_s": [round(w, 3) for w, _ in runs], "cpu_runs_s": [round(c, 3) for _, c in runs]}


def run_part(name: str, repeat: int, cli: bool, tmp: Path) -> dict | None:
    import nuslice
    from nuslice.geometry.index import build_caches

    tm = build_trimesh(name)
    if tm is None:
        print(f"{name}: shared data not found, skipped", flush=True)
        return None
    stl = tmp / f"{name}.stl"
    tm.export(stl)
    m = nuslice.Mesh.from_trimesh(tm)
    del tm
    build_caches(m)
    row = {"part": name, "faces": m.n_faces}
    for mode in ("single", "branch"):
        ts, r = [], None
        for _ in range(repeat):
            t, c = time.perf_counter(), time.process_time()
            r = nuslice.slice_mesh(m, layer_height=2, min_thickness=1, max_thickness=3, fronts=mode)
            ts.append((time.perf_counter() - t, time.process_time() - c))
        row[mode] = {"slice": median_row(ts), "layers": len(r.layers), "fronts": len(r.fronts)}
        if cli:
            row[mode]["cli"] = median_row([cli_run(stl, tmp / f"{name}.{mode}.json", mode) for _ in range(repeat)])
    for how in ("slice", "cli") if cli else ("slice",):
        b, s = row["branch"][how], row["single"][how]
        row[f"{how}_branch_over_single"] = b["median_s"] / s["median_s"]
        row[f"{how}_cpu_branch_over_single"] = b["cpu_median_s"] / s["cpu_median_s"]
    row["uptime"] = uptime()
    return row


def main(argv=None) -> int:
    global SRC
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--parts", default="pipe1M,collector1M")
    ap.add_argument("--no-cli", action="store_true", help="only the slicing step (no command-line runs)")
    ap.add_argument("--src", default=str(SRC), help="the source tree to time (default: this checkout's src)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "fronts.json"))
    args = ap.parse_args(argv)
    SRC = Path(args.src).resolve()
    sys.path.insert(0, str(SRC))
    print("start:", uptime(), "source:", SRC, flush=True)
    rows = []
    with tempfile.TemporaryDirectory(prefix="nuslice-fronts-") as d:
        for name in args.parts.split(","):
            row = run_part(name, args.repeat, not args.no_cli, Path(d))
            if row is None:
                continue
            rows.append(row)
            s, b = row["single"], row["branch"]
            line = f"{name}: {row['faces']:,} faces; single {s['layers']} layers, branch {b['layers']} layers / {b['fronts']} fronts"
            for how in ("slice", "cli"):
                if how in s:
                    line += (f"; {how} wall {s[how]['median_s']:.2f} s vs {b[how]['median_s']:.2f} s ({row[f'{how}_branch_over_single']:.2f}x),"
                             f" CPU {s[how]['cpu_median_s']:.2f} s vs {b[how]['cpu_median_s']:.2f} s ({row[f'{how}_cpu_branch_over_single']:.2f}x)")
            print(line, flush=True)
            print(json.dumps(row), flush=True)
    print("end:", uptime(), flush=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(rows, indent=1))
    tmp.replace(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
