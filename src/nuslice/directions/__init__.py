"""Build directions: where the next layer's plane should point."""

from .gauss import GaussFit, fit_direction

__all__ = ["GaussFit", "fit_direction"]
