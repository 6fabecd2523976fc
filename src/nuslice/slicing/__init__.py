"""The slicing engine: the layer loop, connectivity, coverage and the result types."""

from .engine import SliceParams, make_params, slice_prepared
from .result import Layer, SliceResult

__all__ = ["Layer", "SliceParams", "SliceResult", "make_params", "slice_prepared"]
