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
    """``tune_allocator`` works on glibc and is harmless elsewhere; importing the library does not call it."""
    from nuslice.cli._allocator import tune_allocator

    assert tune_allocator() in (True, False)
    src = (Path(SRC) / "nuslice" / "__init__.py").read_text()
    assert "tune_allocator" not in src
