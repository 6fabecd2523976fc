"""nuslice: non-uniform planar slicing for robot-based additive manufacturing.

>>> import nuslice
>>> result = nuslice.slice_mesh(nuslice.examples.bent_pipe(), layer_height=2,
...                             min_thickness=1, max_thickness=3)  # doctest: +SKIP
>>> result.save("pipe.layers.json")  # doctest: +SKIP
"""

from __future__ import annotations

import logging

from . import examples
from .api import load_layers, slice_mesh
from .geometry import Mesh, Plane, Section, section
from .io import MeshError, load_mesh
from .slicing import Layer, SliceResult

__version__ = "0.1.0"

__all__ = [
    "Layer",
    "Mesh",
    "MeshError",
    "Plane",
    "Section",
    "SliceResult",
    "examples",
    "load_layers",
    "load_mesh",
    "section",
    "slice_mesh",
    "__version__",
]

logging.getLogger(__name__).addHandler(logging.NullHandler())
