"""A command's start does not pay for heavy libraries it may not need (issue 9: ``nuslice --help`` fast).

The command line's modules are imported in a fresh interpreter and the libraries that are
imported only where they are used (trimesh for other mesh formats, scipy for merges, the
metrics of trees and rare wedge walks, plotly and matplotlib for pictures) must not be loaded.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

SRC = str(Path(__file__).resolve().parents[2] / "src")
HEAVY = ("trimesh", "scipy", "plotly", "matplotlib", "networkx", "manifold3d", "OCP", "rhino3dm")


def test_the_command_line_starts_without_heavy_libraries():
    code = f"import sys, nuslice, nuslice.cli.main; print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip() == "", f"imported at start: {out.stdout.strip()}"


def test_the_allocator_is_tuned_only_by_the_command_line():
    """``tune_allocator`` works on glibc (in a child process: it changes the process it runs in); the
    library's package does not call it, only the two entry points of the command line do."""
    import platform

    code = "from nuslice.cli._allocator import tune_allocator; print(tune_allocator())"
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    glibc = sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc"
    assert out.stdout.strip() == ("True" if glibc else "False")
    pkg = Path(SRC) / "nuslice"
    assert "tune_allocator" not in (pkg / "__init__.py").read_text()
    for entry in (pkg / "__main__.py", pkg / "cli" / "entry.py"):
        assert "tune_allocator()" in entry.read_text()


#: the modules of the commands other than ``slice`` and what only they read
OTHER_COMMANDS = ("nuslice.cli.compare", "nuslice.cli.report", "nuslice.cli.view", "nuslice.cli.paths", "nuslice.cli.export",
                  "nuslice.cli.export_layers", "nuslice.cli.export_paths_file", "nuslice.cli.demo", "nuslice.io.export",
                  "nuslice.metrics", "nuslice.viz", "nuslice.paths")


def _loaded_after(argv: list[str]) -> set[str]:
    """The nuslice modules loaded by ``main(argv)`` in a fresh interpreter."""
    code = ("import sys\nfrom nuslice.cli.main import main\ntry:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
            "print(' '.join(m for m in sys.modules if m.startswith('nuslice')), file=sys.stderr)")
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, env=env, check=True)
    return set(out.stderr.strip().splitlines()[-1].split())


def test_help_and_slice_do_not_import_the_other_commands(tmp_path):
    """The sub-commands' parsers are built without their handlers' modules (cli.commands.handler)."""
    from nuslice.examples import bent_pipe

    stl = tmp_path / "pipe.stl"
    bent_pipe(path_segments=40, sides=16).export(stl)
    for argv in (["--help"], ["paths", "--help"], ["slice", str(stl), "-o", str(tmp_path / "p.json"), "-H", "2", "-A", "1", "-B", "3", "-q"]):
        loaded = _loaded_after(argv)
        assert "nuslice.cli.main" in loaded
        other = sorted(m for m in loaded if any(m == o or m.startswith(o + ".") for o in OTHER_COMMANDS))
        assert not other, (argv, other)
    assert (tmp_path / "p.json").stat().st_size > 0


def test_every_lazy_handler_names_a_function_of_its_module():
    import importlib

    from nuslice.cli.main import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    targets = {name: getattr(p.get_default("func"), "target", None) for name, p in sub.choices.items()}
    assert targets["slice"] is None and targets["demo"] == ("nuslice.cli.demo", "cmd_demo")
    for name, target in targets.items():
        if target is not None:
            assert callable(getattr(importlib.import_module(target[0]), target[1])), name
    from nuslice.cli.commands import FORMAT_NAMES
    from nuslice.io.export import FORMATS

    assert FORMAT_NAMES == tuple(FORMATS)  # the parser's program formats are the writers' (without importing them)
