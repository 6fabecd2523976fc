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
