"""The slicing engine: the layer loop, connectivity, coverage and the result types."""

from .engine import Candidate, GaussFitStepper, SliceParams, StepContext, Stepper, make_params, slice_prepared
from .result import Layer, SliceResult

__all__ = [
    "Candidate",
    "GaussFitStepper",
    "Layer",
    "SliceParams",
    "SliceResult",
    "StepContext",
    "Stepper",
    "make_params",
    "slice_prepared",
]
