"""The thickness window ``[min_thickness, max_thickness]`` and the paper's correction step.

The local thickness of a point of a new layer's loops is its distance to the
previous plane along the previous normal. When the new loops leave the window, the
paper moves the trial plane: a translation along the previous normal if the spread
of thicknesses fits the window, otherwise a rotation of the direction back towards
the previous normal about the rotation axis ``d x n``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.plane import Plane, rotate
from ..tolerances import AXIS_EPS, DIV_EPS

__all__ = ["Window", "local_thickness", "correct", "within_turn"]


@dataclass(frozen=True)
class Window:
    """The thickness limits of the process.

    Attributes
    ----------
    low, high : float
        ``min_thickness`` and ``max_thickness``.
    tol : float
        Absolute tolerance of the acceptance test.
    """

    low: float
    high: float
    tol: float

    @property
    def width(self) -> float:
        return self.high - self.low

    def holds(self, zmin: float, zmax: float) -> bool:
        """Whether thicknesses in ``[zmin, zmax]`` are acceptable."""
        return zmin >= self.low - self.tol and zmax <= self.high + self.tol


def local_thickness(points: np.ndarray, previous: Plane) -> np.ndarray:
    """(k,) float: distance of ``points`` (k, 3) to ``previous`` along its normal."""
    return previous.signed_distance(points)


def correct(trial: Plane, points: np.ndarray, previous: Plane, window: Window) -> tuple[Plane, str]:
    """One correction of the trial plane (docs/algorithm-notes.md, "The layer loop": the inner loop).

    Parameters
    ----------
    trial : Plane
        The current trial plane (origin ``O_{i+1}``, normal ``d_i``).
    points : (k, 3) float
        Points of the trial plane's kept loops.
    previous : Plane
        Plane ``i`` (origin ``O_i``, normal ``n_i``).
    window : Window
        The thickness limits.

    Returns
    -------
    plane : Plane
        The corrected trial plane.
    action : str
        ``"translate"`` or ``"rotate"``.

    Notes
    -----
    Translation moves the plane along ``n_i`` by the shortfall (``hMax - zMax`` or
    ``hMin - zMin``), which shifts every thickness by that amount where the wall is
    parallel to ``n_i``; a spread wider than the window by less than the tolerance
    is centred in it instead. Rotation turns ``d_i`` towards ``n_i`` by
    ``arctan(((zMax - hMax) - (zMin - hMin) + tol) / (yMax - yMin))`` about
    ``x = d_i x n_i`` (the paper's angle, aimed ``tol`` inside the window so that
    the iteration cannot stall on ever smaller rotations); it never turns past
    ``n_i``. When the axis vanishes
    (``d_i`` parallel to ``n_i``, pitfall 7) the thickness is uniform over the
    loops, so a translation always suffices.
    """
    n = previous.normal
    z = local_thickness(points, previous)
    zmin, zmax = float(z.min()), float(z.max())
    axis = np.cross(trial.normal, n)
    s = float(np.linalg.norm(axis))
    spread = zmax - zmin
    if spread <= window.width + 2 * window.tol or s < AXIS_EPS:
        if spread > window.width:
            # wider than the window by less than its tolerance: centre it
            shift = 0.5 * (window.high + window.low) - 0.5 * (zmax + zmin)
        else:
            shift = window.high - zmax if zmax > window.high else window.low - zmin
        return Plane(trial.origin + shift * n, trial.normal), "translate"
    xa = axis / s
    ya = np.cross(xa, n)
    y = (points - previous.origin) @ ya
    span = float(y.max() - y.min())
    # aim a tolerance inside the window, so that a nearly-right rotation is not
    # followed by ever smaller ones (the response to a rotation is not linear)
    excess = spread - window.width + window.tol
    angle = float(np.arctan2(excess, max(span, DIV_EPS)))
    tilt = float(np.arctan2(s, trial.normal @ n))
    if angle >= tilt:
        d = n.copy()
    else:
        d = rotate(trial.normal, xa, angle)
    return Plane(trial.origin, d), "rotate"


def within_turn(axis: np.ndarray, points: np.ndarray, normal: np.ndarray, window: Window, *, turns: float = 1.0) -> np.ndarray:
    """``axis`` (3,) turned back towards ``normal`` (3,) to the most one layer can turn over loops through ``points`` (k, 3).

    A plane tilted by ``a`` from ``normal`` over loops ``s`` wide along the tilt spans
    ``s tan(a)`` of thickness, so within the window it tilts at most ``atan((max_thickness
    - min_thickness) / s)``. Proposing more makes the trial plane run far beyond the foot
    (distorted_a's leg leaning 44 deg: the trial plane's kept loops lay 90 to 130 mm above
    the plate), and the correction, measured on those loops, turned it back to 1.6 deg.
    """
    side = axis - float(axis @ normal) * normal
    s = float(np.linalg.norm(side))
    if s < AXIS_EPS or len(points) < 2:
        return axis
    span = float(np.ptp(points @ (side / s)))
    most = min(turns * float(np.arctan2(window.width, max(span, DIV_EPS))), 0.5 * np.pi)
    if float(np.arctan2(s, float(axis @ normal))) <= most:
        return axis
    return np.cos(most) * normal + np.sin(most) * side / s
