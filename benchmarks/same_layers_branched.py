"""Check that a change of speed left the layers files alone: slice parts with two source trees, compare.

Each part is sliced by ``python -m nuslice slice PART -o FILE -H 2 -A 1 -B 3 -q`` (the
branch-wise default of ``gauss-fit``; ``--fronts single`` for the ``*_single`` parts)
with ``PYTHONPATH`` set to each tree's ``src``; the two files must be byte-identical
once the ``time_s`` value is blanked. The reference files are kept in ``--work`` and
reused while the reference tree's sources are the same (a digest of its ``.py`` files is
kept beside them; ``--fresh`` slices them again in any case).

Usage::

    python benchmarks/same_layers_branched.py --ref /tmp/ref/src [--new src] [--parts branches16,distorted_a,collector,pipe]

``--ref`` is a source tree of the reference commit, e.g. made by
``git archive main src | tar -x -C /tmp/ref``. Exit status 1 when a file differs.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("NUSLICE_DATA") or next((p for p in (ROOT.parent / "shared" / "data", ROOT.parents[1] / "shared" / "data") if p.is_dir()), ROOT.parent / "shared" / "data"))
PARTS = {
    "branches16": str(DATA / "branches_16_closed_mid_res.stl"),
    "distorted_a": str(DATA / "distorted_a_closed_mid_res.stl"),
    "ankle": str(DATA / "AnkleBaseV1_original.obj"),
    "branches70": str(DATA / "branches_70_closed_low_res.stl"),
    "collector": "example:collector",
    "pipe": "example:bent_pipe",
    "pipe_single": "example:bent_pipe",
    "branches16_single": str(DATA / "branches_16_closed_mid_res.stl"),
}
_TIME = re.compile(rb'"time_s": *[-0-9.eE+]+')


def run(src: Path, part: str, out: Path) -> float:
    args = [sys.executable, "-m", "nuslice", "slice", PARTS[part], "-o", str(out), "-H", "2", "-A", "1", "-B", "3", "-q"]
    if part.endswith("_single"):
        args += ["--fronts", "single"]
    env = dict(os.environ, PYTHONPATH=str(src))
    t = time.perf_counter()
    subprocess.run(args, env=env, check=True)
    return time.perf_counter() - t


def tree_digest(src: Path) -> str:
    """A digest of every ``.py`` file of a source tree (paths and contents)."""
    h = hashlib.sha256()
    for p in sorted(Path(src).rglob("*.py")):
        h.update(str(p.relative_to(src)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--ref", required=True, type=Path, help="the reference tree's src folder")
    ap.add_argument("--new", default=ROOT / "src", type=Path, help="the tree under test's src folder (this checkout's)")
    ap.add_argument("--parts", default="branches16,distorted_a,collector,pipe")
    ap.add_argument("--work", default=Path("/tmp/nuslice_same_layers"), type=Path)
    ap.add_argument("--fresh", action="store_true", help="slice the reference files again")
    args = ap.parse_args(argv)
    args.work.mkdir(parents=True, exist_ok=True)
    digest = tree_digest(args.ref)
    bad = 0
    for part in args.parts.split(","):
        ref, new = args.work / f"{part}.ref.json", args.work / f"{part}.new.json"
        stamp = args.work / f"{part}.ref.digest"
        fresh = args.fresh or not ref.exists() or not stamp.exists() or stamp.read_text() != digest
        tr = run(args.ref, part, ref) if fresh else float("nan")
        stamp.write_text(digest)
        tn = run(args.new, part, new)
        a, b = (_TIME.sub(b'"time_s": 0', p.read_bytes()) for p in (ref, new))
        same = a == b
        bad += not same
        print(f"{part:18s} {'same' if same else 'DIFFERENT'}  ref {tr:7.2f} s  new {tn:7.2f} s  ({len(b)} bytes)", flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
