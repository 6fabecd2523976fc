"""Geometry kernels: the frozen mesh, planes, plane sections and 2-D regions."""

from .mesh import Mesh
from .plane import Plane
from .section import Section, section

__all__ = ["Mesh", "Plane", "Section", "section"]
