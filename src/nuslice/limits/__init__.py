"""Thickness limits: measuring a layer's local thickness and correcting its plane."""

from .window import Window, correct, local_thickness

__all__ = ["Window", "correct", "local_thickness"]
