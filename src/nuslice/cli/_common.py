"""What every sub-command module shares: the error of a bad command line, number parsers, option groups."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import numpy as np

from ..io.outputs import check_output

__all__ = ["CliError", "EXIT_USAGE", "PARAMETER_FLAGS", "add_base", "add_limits", "flags_for", "positive", "refuse_overwriting", "size", "vec3"]

EXIT_USAGE = 2


#: library parameter (as messages name it) -> this command line's option
PARAMETER_FLAGS: dict[str, str] = {
    "allow_open=True": "--allow-open",
    "chord_tol": "--chord-tol",
    "mesh=": "--mesh PATH (or --mesh example:NAME)",
    "layer_height": "--layer-height",
    "min_thickness": "--min-thickness",
    "max_thickness": "--max-thickness",
    "base_origin": "--base-origin",
    "base_normal": "--base-normal",
    "sampling_distance": "--sampling-distance",
    "threshold_deg": "--threshold",
    "support_angle": "--support-angle",
    "unreached='slice'": "--unreached slice",
    "fronts='branch'": "--fronts branch",
    "max_memory": "--max-memory",
    "max_work": "--max-work",
}


def flags_for(message: str, flags: dict[str, str] | None = None) -> str:
    """``message`` with the library's parameter names replaced by the command line's options.

    ``flags`` adds to (or overrides) :data:`PARAMETER_FLAGS` for one sub-command
    (``sweep`` gives the window's bounds with ``--limits``, not ``-A``/``-B``).

    >>> flags_for("the mesh is not closed; pass allow_open=True to slice it as an open surface")
    'the mesh is not closed; pass --allow-open to slice it as an open surface'
    """
    table = {**PARAMETER_FLAGS, **(flags or {})}
    pattern = "|".join(rf"(?<![\w-]){re.escape(k)}(?![\w])" for k in sorted(table, key=len, reverse=True))
    return re.sub(pattern, lambda m: table[m.group(0)], message)


class CliError(Exception):
    """A user error of the command line (a bad option), reported as one line with exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2
        self.exit(EXIT_USAGE, f"nuslice: error: {message} (see 'nuslice {self.prog.split()[-1]} --help')\n" if " " in self.prog else f"nuslice: error: {message} (see 'nuslice --help')\n")


def vec3(text: str) -> tuple[float, float, float]:
    """Parse ``X,Y,Z``."""
    parts = text.replace(" ", "").split(",")
    try:
        v = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected three numbers X,Y,Z, got {text!r}") from None
    if len(v) != 3 or not all(np.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected three finite numbers X,Y,Z, got {text!r}")
    return v  # type: ignore[return-value]


_AXES = {"x": 0, "y": 1, "z": 2}


def split_plane(text: str) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Parse a split plane: ``AXIS=VALUE`` (``x=12``: the plane x = 12, normal +x; ``-z=41.5``:
    normal -z), ``OX,OY,OZ,NX,NY,NZ`` (a point of the plane and its normal), or ``auto``."""
    t = text.replace(" ", "").lower()
    if t == "auto":
        return "auto"  # type: ignore[return-value]
    if "=" in t:
        axis, _, value = t.partition("=")
        sign = -1.0 if axis.startswith("-") else 1.0
        axis = axis.lstrip("+-")
        try:
            v = float(value)
        except ValueError:
            v = float("nan")
        if axis not in _AXES or not np.isfinite(v):
            raise argparse.ArgumentTypeError(f"expected AXIS=VALUE (x=12, -z=41.5) or OX,OY,OZ,NX,NY,NZ, got {text!r}")
        o, n = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        o[_AXES[axis]], n[_AXES[axis]] = v, sign
        return tuple(o), tuple(n)  # type: ignore[return-value]
    try:
        v = tuple(float(p) for p in t.split(","))
    except ValueError:
        v = ()
    if len(v) != 6 or not all(np.isfinite(v)) or not any(v[3:]):
        raise argparse.ArgumentTypeError(f"expected AXIS=VALUE (x=12, -z=41.5) or OX,OY,OZ,NX,NY,NZ with a non-zero normal, got {text!r}")
    return v[:3], v[3:]  # type: ignore[return-value]


def positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def add_limits(p: argparse.ArgumentParser, *, required: bool = True) -> None:
    g = p.add_argument_group("thickness limits (mm)")
    g.add_argument("--layer-height", "-H", type=positive, required=required, help="nominal layer height hLayer")
    g.add_argument("--min-thickness", "-A", type=positive, required=required, help="thinnest bead hMin")
    g.add_argument("--max-thickness", "-B", type=positive, required=required, help="thickest bead hMax")


def add_base(p: argparse.ArgumentParser) -> None:
    p.add_argument("--base-normal", type=vec3, default=(0.0, 0.0, 1.0), metavar="X,Y,Z", help="base plane normal (default 0,0,1)")
    p.add_argument("--base-origin", type=vec3, default=None, metavar="X,Y,Z", help="a point of the base plane (default: the part's lowest point)")
    p.add_argument("--sampling-distance", type=positive, default=None, metavar="S", help="loop sampling spacing for the direction fit (default: layer height)")
    p.add_argument("--allow-open", action="store_true", help="slice a mesh that is not closed; open contours are marked open")
    p.add_argument("--max-memory", type=size, default=None, metavar="SIZE",
                   help="refuse a run whose estimated memory exceeds SIZE (e.g. 500M, 4G; default: the memory available now)")
    p.add_argument("--max-work", type=positive, default=None, metavar="POINTS",
                   help="refuse a run that would process more loop points than POINTS (layers x points per layer; default 2e9)")


_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def size(text: str) -> float:
    """Parse a memory size: bytes, or a number with K, M, G or T (binary units; a trailing B or iB is allowed)."""
    t = text.strip().upper().removesuffix("IB").removesuffix("B")
    unit = t[-1:] if t[-1:] in _UNITS and t[-1:] else ""
    try:
        v = float(t[: len(t) - len(unit)]) * _UNITS[unit]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a size such as 500M or 4G, got {text!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive size, got {text!r}")
    return v


def refuse_overwriting(out, inputs, option: str = "-o") -> None:
    """Refuse an output file ``out`` that is one of the ``inputs`` (a layers, toolpaths or mesh file).

    ``nuslice view part.paths.json -o part.paths.json`` replaced the toolpaths file by its HTML view.
    The check is :func:`nuslice.io.outputs.check_output` (also devices, FIFOs, read-only files).
    """
    check_output(out, inputs=inputs, what=option)


def beside(layers_path, ending: str) -> Path:
    """``part.layers.json`` (or ``part.json``) -> ``part<ending>`` beside it, e.g. ``part.view.html``."""
    p = Path(layers_path)
    name = p.name
    for suffix in (".layers.json", ".json"):
        if name.endswith(suffix):
            name = name[: -len(suffix)]
            break
    return p.with_name(f"{name}{ending}")
