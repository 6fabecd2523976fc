"""Oriented planes."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ..errors import ParameterError

__all__ = ["Plane", "unit", "plane_basis", "rotate"]


def unit(v, *, name: str = "vector") -> np.ndarray:
    """Return ``v`` normalised to unit length.

    Raises
    ------
    ValueError
        If ``v`` is not three finite numbers or has zero length.
    """
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ParameterError(f"{name} must be three finite numbers, got {v!r}")
    big = float(np.abs(a).max())
    if big == 0.0:
        raise ParameterError(f"{name} must not be the zero vector")
    a = a / big  # scale first: no overflow for huge components
    return a / float(np.linalg.norm(a))


def plane_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors ``(u, v)`` such that ``(u, v, normal)`` is right-handed.

    The choice is deterministic: ``u`` is the world axis least aligned with the
    normal, made orthogonal to it.
    """
    n = np.asarray(normal, dtype=np.float64)
    a = np.zeros(3)
    a[int(np.argmin(np.abs(n)))] = 1.0
    u = a - n * (a @ n)
    u /= np.linalg.norm(u)
    # n x u written out (the products and differences of np.cross, in its order: the same bits)
    n0, n1, n2 = float(n[0]), float(n[1]), float(n[2])
    u0, u1, u2 = float(u[0]), float(u[1]), float(u[2])
    v = np.array([n1 * u2 - n2 * u1, n2 * u0 - n0 * u2, n0 * u1 - n1 * u0])
    return u, v


def rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotate ``v`` about the unit ``axis`` by ``angle`` radians (right-hand rule)."""
    k = np.asarray(axis, dtype=np.float64)
    c, s = np.cos(angle), np.sin(angle)
    return v * c + np.cross(k, v) * s + k * (k @ v) * (1.0 - c)


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(k,) float: the angle (deg) between unit vectors ``a`` (k, 3) and ``b`` (k, 3 or 3), row by row (k: layers).

    The one home of a layer's tilt (to the base normal, to its parent's normal): the
    layers file, the metrics, the plots and the view all read it from here.

    >>> angle_deg(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]), np.array([0.0, 0.0, 1.0])).round(6).tolist()
    [0.0, 90.0]
    """
    a = np.asarray(a, dtype=np.float64).reshape(-1, 3)
    b = np.broadcast_to(np.asarray(b, dtype=np.float64), a.shape)
    # one row at a time with np.dot and math.acos: acos is ill-conditioned near 0 deg, and
    # this is how the layers file has always computed it (the last digit stays the same)
    return np.array([math.degrees(math.acos(float(np.clip(np.dot(x, y), -1.0, 1.0)))) for x, y in zip(a, b, strict=True)], dtype=np.float64)


@dataclass(frozen=True)
class Plane:
    """An oriented plane through ``origin`` with unit ``normal``.

    The positive side (``signed_distance > 0``) is where the normal points: for a
    layer plane it is the side of the material still to be deposited.
    """

    origin: np.ndarray
    normal: np.ndarray

    def __post_init__(self) -> None:
        o = np.asarray(self.origin, dtype=np.float64).reshape(-1)
        if o.shape != (3,) or not np.all(np.isfinite(o)):
            raise ParameterError(f"plane origin must be three finite numbers, got {self.origin!r}")
        object.__setattr__(self, "origin", o)
        object.__setattr__(self, "normal", unit(self.normal, name="plane normal"))

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """(k,) float: signed distance of ``points`` (k, 3) to the plane."""
        return (np.asarray(points) - self.origin) @ self.normal

    def offset(self, distance: float) -> Plane:
        """The parallel plane moved by ``distance`` along the normal."""
        return Plane(self.origin + distance * self.normal, self.normal)

    def basis(self) -> tuple[np.ndarray, np.ndarray]:
        """In-plane unit axes ``(u, v)`` with ``u x v = normal``."""
        return plane_basis(self.normal)

    def to_2d(self, points: np.ndarray) -> np.ndarray:
        """(k, 2) float: coordinates of ``points`` in the plane's ``(u, v)`` axes."""
        u, v = self.basis()
        d = np.asarray(points) - self.origin
        return np.column_stack([d @ u, d @ v])

    def to_dict(self) -> dict:
        return {"origin": self.origin.tolist(), "normal": self.normal.tolist()}
