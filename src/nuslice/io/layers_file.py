"""The layers file (``docs/layers-format.md``): JSON, written atomically."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .atomic import atomic_write_text

__all__ = ["save_layers", "load_layers", "dumps"]


def _clean(o):
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, (np.floating, float)):
        f = float(o)
        return f if math.isfinite(f) else None
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return _clean(o.tolist())
    return o


def dumps(result) -> str:
    """The layers file text of a :class:`~nuslice.SliceResult`."""
    return json.dumps(_clean(result.to_dict()), separators=(",", ":"), allow_nan=False)


def save_layers(result, path) -> Path:
    """Write ``result`` to ``path`` as a layers file, atomically."""
    return atomic_write_text(path, dumps(result))


def load_layers(path):
    """Read a layers file back into a :class:`~nuslice.SliceResult` (without the mesh).

    Raises
    ------
    ValueError
        If the file is missing, not JSON, or not a nuslice layers file of a
        version this nuslice reads.
    """
    from ..slicing.result import SliceResult

    p = Path(path)
    if not p.is_file():
        raise ValueError(f"layers file not found: {p}")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"{p} is not a JSON layers file: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{p} is not a nuslice layers file")
    try:
        return SliceResult.from_dict(data)
    except ValueError as exc:
        msg = str(exc)
        if msg.startswith(("not a nuslice layers file", "unsupported layers file version")):
            raise ValueError(f"{p}: {msg}") from None
        raise ValueError(f"{p} is a damaged layers file: {msg}") from None
    except (KeyError, TypeError, IndexError, AttributeError, RecursionError) as exc:
        raise ValueError(f"{p} is a damaged layers file: missing or wrong field {exc!r}") from None
