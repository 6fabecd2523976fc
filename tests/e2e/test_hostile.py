"""The reproducers of issue 13 (classes 1, 2, 3, 6, 7) through the real command line.

Each case: the expected exit status, exactly one line on stderr, no traceback, no
partial or stray file, and the victim file byte-identical.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
import trimesh

SRC = Path(__file__).resolve().parents[2] / "src"
ENV = {**os.environ, "PYTHONPATH": str(SRC)}


def nuslice(*args, cwd, stdin=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nuslice", "-q", *map(str, args)], cwd=cwd, env=ENV,
                          capture_output=True, timeout=300, stdin=stdin)


def one_line(r) -> str:
    err = r.stderr.decode()
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def listing(d: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(d.iterdir()) if p.is_file() and not p.is_symlink()}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("hostile")
    trimesh.creation.cylinder(radius=10, height=20, sections=32).apply_translation([0, 0, 10]).export(d / "cyl.stl")
    r = nuslice("slice", "cyl.stl", "-o", "ref.layers.json", "-H", "2", "-A", "1", "-B", "3", cwd=d)
    assert r.returncode == 0, r.stderr
    return d


@pytest.fixture
def work(folder, tmp_path):
    for n in ("cyl.stl", "ref.layers.json"):
        shutil.copy(folder / n, tmp_path / n)
    shutil.copy(folder / "ref.layers.json", tmp_path / "a.layers.json")
    shutil.copy(folder / "cyl.stl", tmp_path / "m.stl")
    return tmp_path


# ------------------------------------------------------------------ class 1: never destroy
@pytest.mark.parametrize("args", [
    ("view", "a.layers.json", "-o", "a.layers.json", "--mesh", "cyl.stl"),
    ("report", "a.layers.json", "--html", "a.layers.json"),
    ("view", "a.layers.json", "-o", "m.stl", "--mesh", "m.stl"),
    ("view", "a.layers.json", "-o", "cyl.stl"),  # the mesh found through the layers file
    ("report", "a.layers.json", "--html", "cyl.stl"),
    ("slice", "cyl.stl", "-o", "cyl.stl", "-H", "2", "-A", "1", "-B", "3"),
    ("sweep", "cyl.stl", "--limits", "1:3", "--plot", "cyl.stl"),
    ("paths", "a.layers.json", "-o", "cyl.stl"),  # the mesh named by the layers file
    ("paths", "a.layers.json", "-o", "a.layers.json"),
])
def test_an_input_is_never_an_output(work, args):
    before = listing(work)
    r = nuslice(*args, cwd=work)
    assert r.returncode == 2 and "itself" in one_line(r)
    assert listing(work) == before


def test_write_through_a_symlink_keeps_link_and_mode(work):
    os.chmod(work / "ref.layers.json", 0o640)
    os.symlink("ref.layers.json", work / "link.json")
    r = nuslice("slice", "cyl.stl", "-o", "link.json", "-H", "2", "-A", "1", "-B", "3", cwd=work)
    assert r.returncode == 0 and r.stderr == b""
    assert (work / "link.json").is_symlink() and os.readlink(work / "link.json") == "ref.layers.json"
    assert (os.stat(work / "ref.layers.json").st_mode & 0o777) == 0o640
    assert sorted(p.name for p in work.iterdir()) == ["a.layers.json", "cyl.stl", "link.json", "m.stl", "ref.layers.json"]


@pytest.mark.parametrize("target", ["/dev/null", "fifo", "readonly"])
def test_devices_fifos_and_read_only_outputs_are_refused(work, target):
    if target == "fifo":
        os.mkfifo(work / "fifo")
    if target == "readonly":
        target = "a.layers.json"
        os.chmod(work / target, 0o444)
    before = listing(work)
    r = nuslice("view", "ref.layers.json", "-o", target, cwd=work)
    assert r.returncode == 2
    assert any(w in one_line(r) for w in ("device", "FIFO", "read-only"))
    assert listing(work) == before and os.path.exists("/dev/null")


@pytest.mark.parametrize("args", [
    ("slice", "cyl.stl", "-o", "-", "-H", "2", "-A", "1", "-B", "3"),
    ("view", "ref.layers.json", "-o", "-"),
    ("view", "ref.layers.json", "-o", "/dev/stdout"),  # a pipe here: never a file beside /proc/self/fd
    ("report", "ref.layers.json", "--html", "-"),
    ("sweep", "cyl.stl", "--limits", "1:3", "--plot", "-", "-j", "1"),
])
def test_dash_is_stdout_and_no_file_named_dash(work, args):
    before = listing(work)
    r = nuslice(*args, cwd=work)
    assert r.returncode == 0, r.stderr
    assert not (work / "-").exists() and listing(work) == before
    head = r.stdout[:16]
    assert head.startswith((b"{", b"<!DOCTYPE", b"<!doctype", b"<html", b"\x89PNG")), head


def test_multi_file_commands_leave_nothing_on_failure(work):
    # compare --out into a new folder, failing on a bad strategy after the folder was named: nothing left
    r = nuslice("compare", "cyl.stl", "-H", "2", "--strategies", "uniform,nope", "--out", "new/out", cwd=work)
    assert r.returncode == 2 and "nope" in one_line(r)
    assert not (work / "new").exists()
    # report --png with --html into a missing folder: no plot is left behind
    r = nuslice("report", "ref.layers.json", "--png", "plots", "--html", "nofolder/r.html", cwd=work)
    assert r.returncode == 2 and one_line(r)
    assert not (work / "plots").exists()
    # demo into a folder holding a read-only layers file: refused, nothing else written
    (work / "demo").mkdir()
    (work / "demo" / "bent_pipe.layers.json").write_text("mine")
    os.chmod(work / "demo" / "bent_pipe.layers.json", 0o444)
    r = nuslice("demo", "-o", "demo", cwd=work)
    assert r.returncode == 2 and "read-only" in one_line(r)
    assert sorted(p.name for p in (work / "demo").iterdir()) == ["bent_pipe.layers.json"]


# ------------------------------------------------------------------ class 2 and 3: resources
def test_a_run_over_the_memory_budget_is_refused_with_the_estimate(work):
    trimesh.creation.box(extents=(100, 100, 100)).apply_translation([0, 0, 50]).export(work / "cube.stl")
    r = nuslice("slice", "cube.stl", "-o", "c.json", "-H", "0.02", "-A", "0.02", "-B", "0.02", "--max-memory", "150M", cwd=work)
    line = one_line(r)
    assert r.returncode == 2 and "MiB of memory" in line and "5000 layers" in line and "--max-memory" in line
    r = nuslice("slice", "cube.stl", "-o", "c.json", "-H", "8.7e-4", "-A", "8.7e-4", "-B", "8.7e-4", "--max-memory", "1G", cwd=work)
    assert r.returncode == 2 and "GiB of memory" in one_line(r)
    assert not (work / "c.json").exists()


def test_a_run_over_the_work_budget_is_refused_at_once(work):
    # it fits in memory (1.9 GiB) but would sample 5.3e10 points: refused before any slicing, in one line
    trimesh.creation.box(extents=(100, 100, 100)).apply_translation([0, 0, 50]).export(work / "cube.stl")
    t0 = time.perf_counter()
    r = nuslice("slice", "cube.stl", "-o", "c.json", "-H", "8.7e-4", "-A", "8.7e-4", "-B", "8.7e-4", "--max-memory", "100G", cwd=work)
    elapsed = time.perf_counter() - t0
    line = one_line(r)
    assert r.returncode == 2 and "5.3e+10 loop points" in line and "114943 layers" in line, line
    assert "--max-work" in line and "max_work" not in line.replace("--max-work", "")
    assert elapsed < 60 and not (work / "c.json").exists()  # at once (the whole run would take hours)
    # the same for compare (each strategy's run) and sweep (each window's run)
    r = nuslice("compare", "cube.stl", "-H", "8.7e-4", "-A", "8.7e-4", "-B", "8.7e-4", "--max-memory", "100G", cwd=work)
    assert r.returncode == 2 and "--max-work" in one_line(r)
    # raised, the budget lets a run through; lowered, it refuses a small one
    r = nuslice("slice", "cube.stl", "-o", "c.json", "-H", "5", "-A", "5", "-B", "5", "--max-work", "1e3", cwd=work)
    assert r.returncode == 2 and "more than --max-work (1e+03)" in one_line(r)
    r = nuslice("slice", "cube.stl", "-o", "c.json", "-H", "5", "-A", "5", "-B", "5", "--max-work", "1e5", cwd=work)
    assert r.returncode == 0 and (work / "c.json").exists(), r.stderr


def test_zip_bomb_3mf(work):
    trimesh.load(work / "cyl.stl").export(work / "cyl.3mf")
    shutil.copy(work / "cyl.3mf", work / "bomb.3mf")
    with zipfile.ZipFile(work / "bomb.3mf", "a", zipfile.ZIP_DEFLATED) as z, z.open("Metadata/junk.bin", "w", force_zip64=True) as f:
        for _ in range(32):
            f.write(b"\0" * (1 << 25))  # an unused 1 GiB member: never read
    t = time.perf_counter()
    r = nuslice("slice", "bomb.3mf", "-o", "b.json", "-H", "2", "-A", "1", "-B", "3", cwd=work)
    assert r.returncode == 0 and time.perf_counter() - t < 60
    with zipfile.ZipFile(work / "cyl.3mf") as z:
        data = {n: z.read(n) for n in z.namelist()}
    with zipfile.ZipFile(work / "bomb2.3mf", "w", zipfile.ZIP_DEFLATED) as z:
        for n, d in data.items():
            z.writestr(n, d.replace(b"</model>", b" " * (200 << 20) + b"</model>") if n.endswith(".model") else d)
    r = nuslice("slice", "bomb2.3mf", "-o", "b2.json", "-H", "2", "-A", "1", "-B", "3", cwd=work)
    assert r.returncode == 2 and "zip bomb" in one_line(r) and not (work / "b2.json").exists()


def test_view_checks_the_sha256_before_parsing_the_recorded_mesh(work):
    (work / "cyl.stl").write_bytes(b"solid x\n garbage that must never be parsed\n")
    r = nuslice("view", "a.layers.json", "-o", "v.html", cwd=work)
    assert r.returncode == 0 and b"Traceback" not in r.stderr  # the view is written without the mesh, saying why
    assert "has changed since it was sliced" in (work / "v.html").read_text()


# ------------------------------------------------------------------ class 6: signals and workers
def _signalled(work, sig, delay, *args):
    p = subprocess.Popen([sys.executable, "-m", "nuslice", "-q", *args], cwd=work, env=ENV,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    time.sleep(delay)
    t = time.perf_counter()
    if sig == signal.SIGINT:
        os.killpg(p.pid, sig)  # Ctrl-C reaches the whole process group
    else:
        p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    return p.returncode, err.decode(), time.perf_counter() - t


@pytest.mark.parametrize("sig,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize("delay", [0.6, 2.5])  # after the interpreter has started (see docs/robustness.md)
def test_signals_during_a_slice(work, sig, status, delay):
    before = listing(work)
    code, err, _ = _signalled(work, sig, delay, "slice", "cyl.stl", "-o", "out.json", "-H", "0.2", "-A", "0.1", "-B", "0.3")
    if code == 0:  # finished before the signal: nothing to check but the file
        assert (work / "out.json").exists()
        return
    assert code == status and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert listing(work) == before, "a temporary or partial file was left"


def test_sweep_cancels_queued_windows_at_once(work):
    windows = ",".join(f"{a}:3" for a in (1, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7))
    # the collector sliced branch-wise takes seconds a window: the queue is far from done after 3 s, however quiet the machine
    code, err, took = _signalled(work, signal.SIGINT, 3.0, "sweep", "example:collector", "--limits", windows, "-j", "2")
    assert code == 130 and err.strip() == "nuslice: interrupted" and took < 5
    time.sleep(0.5)
    assert not [p for p in os.popen(f"pgrep -s {os.getpid()} -f multiprocessing").read().split()], "workers left"


def test_a_dead_worker_is_one_line_naming_its_window():
    code = """
import os, signal, sys
import multiprocessing as mp
mp.set_start_method("fork")
from nuslice.metrics import sweep
from nuslice.strategies import _registry
from nuslice.strategies import get_strategy
real = get_strategy("uniform")
@_registry.register("killed")
def killed(mesh, params, **kw):
    if params.min_thickness == 1.5:
        os.kill(os.getpid(), signal.SIGKILL)  # as the OOM killer would
    return real(mesh, params, **kw)
try:
    sweep("example:bent_pipe", [(1, 3), (1.5, 3)], strategy="killed", jobs=2)
except Exception as exc:
    print(type(exc).__name__, exc)
"""
    r = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True, timeout=300)
    assert r.stdout.startswith("ResourceError a worker process died while slicing the window "), r.stdout + r.stderr
    assert "[1.5, 3]" in r.stdout and len(r.stdout.strip().splitlines()) == 1


def test_stale_temp_file_of_a_killed_run_is_removed_by_the_next(work):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True).stdout.strip()
    (work / f".out.json.nuslice-{dead}-x1y2.tmp").write_text("half a file")
    r = nuslice("slice", "cyl.stl", "-o", "out.json", "-H", "2", "-A", "1", "-B", "3", cwd=work)
    assert r.returncode == 0
    assert not [p for p in work.iterdir() if p.name.endswith(".tmp")]


# ------------------------------------------------------------------ class 7: order
def test_shuffled_faces_give_the_same_layers_file(work):
    import numpy as np

    m = trimesh.load(work / "cyl.stl", process=False)
    rng = np.random.default_rng(7)
    pv = rng.permutation(len(m.vertices))
    f = np.argsort(pv)[m.faces][rng.permutation(len(m.faces))]
    trimesh.Trimesh(m.vertices[pv], f, process=False).export(work / "shuffled.stl")
    for n in ("cyl.stl", "shuffled.stl"):
        r = nuslice("slice", n, "-o", f"{n}.json", "-H", "0.5", "-A", "0.3", "-B", "0.8", cwd=work)
        assert r.returncode == 0, r.stderr
    import json

    a, b = (json.loads((work / f"{n}.json").read_text())["layers"] for n in ("cyl.stl", "shuffled.stl"))
    assert [(x["origin"], x["normal"]) for x in a] == [(x["origin"], x["normal"]) for x in b]
    for x, y in zip(a, b, strict=True):
        assert [len(lp["points"]) for lp in x["loops"]] == [len(lp["points"]) for lp in y["loops"]]
        for lp in x["loops"]:
            p = np.asarray(lp["points"])
            assert np.linalg.norm(np.roll(p, -1, 0) - p, axis=1).min() > 0


def test_a_large_mesh_with_a_nan_is_one_line_and_no_warning(work):
    """Above ``nuslice.parallel.MIN_ROWS`` corners the merge runs on two threads (the NaN here in the
    worker's half): the NaN is reported once, as an error, with nothing else on stderr."""
    import struct

    import numpy as np

    tri = (trimesh.creation.icosphere(subdivisions=6).triangles * 20).astype(np.float32)  # 81,920 faces
    tri[len(tri) - 5, 1, 2] = np.nan  # in the worker's half of the corners
    rec = np.zeros(len(tri), dtype=[("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["v"] = tri
    (work / "nan.stl").write_bytes(b"\0" * 80 + struct.pack("<I", len(tri)) + rec.tobytes())
    r = nuslice("slice", "nan.stl", "-o", "nan.json", "-H", "2", "-A", "1", "-B", "3", cwd=work)
    assert r.returncode == 2 and "NaN" in one_line(r) and not (work / "nan.json").exists()
    assert len(r.stderr.decode().strip().splitlines()) == 1, r.stderr.decode()
