"""How a strategy proposes and corrects each next plane: the stepper interface.

The engine (:mod:`nuslice.slicing.engine`) asks a :class:`Stepper` for candidate
planes, corrects the correctable ones with it until the thickness window holds,
and does everything else itself (connectivity, fallbacks, closing, coverage).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..directions import fit_direction
from ..geometry.mesh import Mesh
from ..geometry.plane import Plane
from ..geometry.section import Section
from ..limits import correct
from .params import SliceParams

__all__ = ["Candidate", "GaussFitStepper", "StepContext", "Stepper"]


@dataclass(frozen=True)
class StepContext:
    """What a stepper may look at to propose the next plane.

    Attributes
    ----------
    mesh : Mesh
    params : SliceParams
    previous : Plane
        The current layer's plane, its origin at the loops' centroid.
    section : Section
        The current layer's loops.
    samples : (k, 3) float
        Points sampled along the loops every ``params.sampling_distance``.
    normals : (k, 3) float
        Unit surface normals at the samples (of the faces they lie on).
    seeds : (s,) int
        Faces the current loops lie on.
    """

    mesh: Mesh
    params: SliceParams
    previous: Plane
    section: Section
    samples: np.ndarray
    normals: np.ndarray
    seeds: np.ndarray


@dataclass(frozen=True)
class Candidate:
    """A proposed next plane: ``previous.origin + height * direction``, normal ``direction``.

    ``correctable`` candidates are corrected by the stepper until the window holds
    (at most ``max_iterations`` times); others are taken or left as they are.
    """

    name: str
    direction: np.ndarray
    height: float
    correctable: bool = True


class Stepper:
    """How a strategy chooses the next plane. Subclass and override both methods.

    ``propose(ctx)`` returns candidates, tried in order; the engine then tries the
    previous direction at ``layer_height`` and shorter parallel steps on its own.
    ``correct(trial, points, ctx)`` returns a corrected trial plane given the points
    of its kept loops.
    """

    def propose(self, ctx: StepContext) -> list[Candidate]:
        raise NotImplementedError

    def correct(self, trial: Plane, points: np.ndarray, ctx: StepContext) -> Plane:
        return correct(trial, points, ctx.previous, ctx.params.window)[0]


class GaussFitStepper(Stepper):
    """The paper's step: Gauss-map plane fit, then translate/rotate into the window."""

    def propose(self, ctx: StepContext) -> list[Candidate]:
        fit = fit_direction(ctx.normals, ctx.previous.normal)
        name = "fit" if fit.condition == "ok" else f"fit-{fit.condition}"
        return [Candidate(name, fit.direction, ctx.params.layer_height)]
