"""The command line's handling of signals and of running out of memory (in-process)."""

from __future__ import annotations

import contextlib
import os
import signal

import pytest

from nuslice.cli import main as cli
from nuslice.io.outputs import atomic_write_text


def _run_with(monkeypatch, func, argv=("-q", "demo", "-o", "x")):
    monkeypatch.setattr(cli, "cmd_demo", func)
    return cli.main(list(argv))


def test_memory_error_is_one_line_exit_2(monkeypatch, capsys):
    def boom(args):
        raise MemoryError

    assert _run_with(monkeypatch, boom) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("nuslice: error: out of memory")


@pytest.mark.parametrize("sig,status,word", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")])
def test_a_signal_is_one_line_and_its_status(monkeypatch, capsys, sig, status, word):
    def work(args):
        os.kill(os.getpid(), sig)
        raise AssertionError("the handler raises before this line")

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    assert _run_with(monkeypatch, work) == status
    assert capsys.readouterr().err == f"nuslice: {word}\n"
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before  # the runner's handlers back


def test_a_swallowed_interrupt_still_stops_the_writes(monkeypatch, capsys, tmp_path):
    out = tmp_path / "out.json"

    def work(args):
        with contextlib.suppress(BaseException):  # a library that swallows everything (trimesh's optional imports do)
            os.kill(os.getpid(), signal.SIGTERM)
        atomic_write_text(out, "must not appear")
        return 0

    assert _run_with(monkeypatch, work) == 143
    assert not out.exists() and list(tmp_path.iterdir()) == []
    assert capsys.readouterr().err == "nuslice: terminated\n"
    atomic_write_text(out, "after the run, writes work again")  # no cancellation left pending
    assert out.read_text().startswith("after")



@pytest.mark.parametrize("status", [130, 143])
def test_an_interrupted_run_ends_with_its_status_and_flushed_streams(status):
    """``_early.end`` ends an interrupted run at once with the status it chose (CPython 3.11 may
    otherwise end it by SIGINT after its shutdown, status -2, when the interrupt came inside an
    import that runs ``exec``: seen in ``tests/e2e/test_hostile.py``), its streams flushed."""
    import subprocess
    import sys

    code = ("import sys\nfrom nuslice.cli._early import end\n"
            "print('partial output', end='')\nprint('one line', file=sys.stderr, end='')\n"
            f"sys.exit(end({status}))\nprint('never')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == status and r.stdout == "partial output" and r.stderr == "one line"
    r = subprocess.run([sys.executable, "-c", "import sys; from nuslice.cli._early import end; sys.exit(end(3))"], timeout=60)
    assert r.returncode == 3  # any other status too


def test_a_finished_run_ends_without_the_teardown_unless_a_stream_cannot_be_flushed():
    """``_early.end`` ends a finished run with ``os._exit`` once its streams are flushed (the
    interpreter's teardown, here an ``atexit`` handler, is skipped); a stream that cannot be flushed
    (standard output closed) returns the status to the interpreter, which exits as it always has."""
    import subprocess
    import sys

    code = ("import atexit, sys\nfrom nuslice.cli._early import end\natexit.register(print, 'teardown')\n"
            "print('output', end='')\nsys.exit(end(0))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert (r.returncode, r.stdout, r.stderr) == (0, "output", "")
    code = ("import atexit, sys\nfrom nuslice.cli._early import end\natexit.register(print, 'teardown', file=sys.stderr)\n"
            "sys.stdout.close()\nsys.exit(end(4))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 4 and "teardown" in r.stderr
