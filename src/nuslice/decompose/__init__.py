"""Decomposition of a part into bodies built in their own directions: finding split planes.

:mod:`nuslice.geometry.split` cuts a part by given planes and :mod:`nuslice.slicing.split`
slices the bodies; :func:`~nuslice.decompose.auto.find_splits` chooses the planes
itself (``slice_mesh(splits="auto")``, ``nuslice slice --split auto``).
"""

from .auto import find_splits

__all__ = ["find_splits"]
