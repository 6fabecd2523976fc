"""Thickness limits: measuring a layer's local thickness and correcting its plane."""

from .window import Window, correct, local_thickness, within_turn

__all__ = ["Window", "correct", "local_thickness", "within_turn"]
