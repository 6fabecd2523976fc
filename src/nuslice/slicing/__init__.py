"""The slicing engine: parameters, the stepper interface, the layer loop, connectivity, coverage, results."""

from .engine import slice_prepared
from .params import SliceParams, make_params
from .step import Candidate, GaussFitStepper, StepContext, Stepper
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
