"""The tables of the binary export formats (Rhino .3dm): names, writers' modules, suffixes, descriptions.

Tables only, so that the command line's parser (:mod:`nuslice.cli.commands`)
lists the formats without importing the writers (:mod:`nuslice.io.export`
re-exports them, its users read them there).
"""

from __future__ import annotations

__all__ = ["LAYER_FORMATS", "PATH_FILE_FORMATS"]

#: format name -> (module, function, file suffix, what it writes); the input is a layers file
LAYER_FORMATS: dict[str, tuple[str, str, str, str]] = {
    "3dm": ("nuslice.io.export.rhino", "write_layers_3dm", ".3dm", "Rhino .3dm: each layer's plane and loops on a Rhino layer of its own (of a toolpaths file: its paths and their per-point data)"),
}

#: format name -> (module, function, file suffix, what it writes); the input is a toolpaths file
PATH_FILE_FORMATS: dict[str, tuple[str, str, str, str]] = {
    "3dm": ("nuslice.io.export.rhino_paths", "write_paths_3dm", ".3dm", "Rhino .3dm: each path a polyline with its per-point data, on a Rhino layer per layer and kind"),
}
