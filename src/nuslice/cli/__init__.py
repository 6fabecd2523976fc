"""The command-line interface (``nuslice``)."""

from .main import main

__all__ = ["main"]
