"""Robot and machine programs from toolpaths: one small text writer per format.

=============  =========  ===========================================================
format         suffix     writer
=============  =========  ===========================================================
``krl``        ``.src``   KUKA KRL (:func:`.krl.write_krl`)
``rapid``      ``.mod``   ABB RAPID (:func:`.rapid.write_rapid`)
``gcode``      ``.gcode`` 5-axis G-code, I J K or table-table A C (:func:`.gcode.write_gcode`)
``csv``        ``.csv``   every per-point column (:func:`.csv.write_csv`)
``printpoints`` ``.json`` compas_slicer-style printpoints (:func:`.printpoints.write_printpoints`)
=============  =========  ===========================================================

Layers files to Rhino (:data:`LAYER_FORMATS`; the input is a layers file, not toolpaths):

=============  =========  ===========================================================
``3dm``        ``.3dm``   Rhino: each layer's plane and loops on a Rhino layer of its own
                          (:func:`.rhino.write_layers_3dm`, the ``rhino`` extra)
=============  =========  ===========================================================

Toolpaths to Rhino (:data:`PATH_FILE_FORMATS`; binary files, not program text):

=============  =========  ===========================================================
``3dm``        ``.3dm``   Rhino: each path a polyline with its per-point data as user text, on
                          ``paths 000::perimeter|infill|travel`` (:func:`.rhino_paths.write_paths_3dm`)
=============  =========  ===========================================================

A layers writer is ``writer(result, path, *, progress=None) -> Path``, a toolpaths file
writer ``writer(tp, path, *, progress=None) -> Path``; both write atomically and are
imported when used (their extra may be missing).
"""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

from ...errors import ParameterError
from ...paths.toolpaths import Toolpaths
from ..atomic import atomic_write_text
from ..export_tables import LAYER_FORMATS, PATH_FILE_FORMATS
from ._fmt import KRL_RESERVED, RAPID_RESERVED, program_name
from .csv import write_csv
from .gcode import write_gcode
from .krl import write_krl
from .printpoints import write_printpoints
from .rapid import write_rapid

__all__ = [
    "FORMATS",
    "LAYER_FORMATS",
    "PATH_FILE_FORMATS",
    "layer_writer",
    "path_file_writer",
    "export_text",
    "write_export",
    "program_name",
    "KRL_RESERVED",
    "RAPID_RESERVED",
    "write_krl",
    "write_rapid",
    "write_gcode",
    "write_csv",
    "write_printpoints",
]

#: format name -> (writer, file suffix)
FORMATS = {
    "krl": (write_krl, ".src"),
    "rapid": (write_rapid, ".mod"),
    "gcode": (write_gcode, ".gcode"),
    "csv": (write_csv, ".csv"),
    "printpoints": (write_printpoints, ".json"),
}


def export_text(tp: Toolpaths, fmt: str, **options) -> str:
    """The program text of ``tp`` in format ``fmt``; ``options`` are the writer's keyword options."""
    if fmt not in FORMATS:
        raise ParameterError(f"fmt must be one of {', '.join(FORMATS)}, got {fmt!r}")
    writer = FORMATS[fmt][0]
    known = set(inspect.signature(writer).parameters) - {"tp"}
    bad = sorted(k for k, v in options.items() if k not in known and v is not None)
    if bad:
        raise ParameterError(f"format {fmt!r} takes no option(s) {', '.join(bad)} (it takes: {', '.join(sorted(known)) or 'none'})")
    return writer(tp, **{k: v for k, v in options.items() if k in known and v is not None})


def write_export(tp: Toolpaths, path, fmt: str, **options) -> Path:
    """Write the program of ``tp`` in format ``fmt`` to ``path``, atomically."""
    return atomic_write_text(path, export_text(tp, fmt, **options))


def layer_writer(fmt: str):
    """The writer function of the layers format ``fmt``.

    Raises
    ------
    ParameterError
        Unknown format (the message lists the known ones).
    """
    if fmt not in LAYER_FORMATS:
        raise ParameterError(f"fmt must be one of {', '.join(LAYER_FORMATS)}, got {fmt!r}")
    module, func, _, _ = LAYER_FORMATS[fmt]
    return getattr(importlib.import_module(module), func)


def path_file_writer(fmt: str):
    """The writer function of the toolpaths file format ``fmt`` (``ParameterError`` if unknown)."""
    if fmt not in PATH_FILE_FORMATS:
        raise ParameterError(f"fmt must be one of {', '.join(PATH_FILE_FORMATS)}, got {fmt!r}")
    module, func, _, _ = PATH_FILE_FORMATS[fmt]
    return getattr(importlib.import_module(module), func)
