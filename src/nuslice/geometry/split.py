"""Split a solid into bodies by planes, each built in its own direction (multi-directional slicing).

A side outlet of a pipe tee, an arm sticking out of a post, a leg hanging under an arm:
no stack of planes resting on the plate builds such a region without support, but the
region printed on its own, in the direction of its own axis (the positioner turns the
part), needs none. A *split* is a plane with a normal. It cuts off, from every body
it crosses, the pieces on the side its normal points to that do not reach that body's
own base plane; each such piece becomes a body of its own, built along the split's
normal from the split plane, after the body it was cut from (its parent).

The rule, in order of the splits (split ``k`` sees the bodies splits ``0 .. k-1`` made):

* a piece on the positive side that reaches its body's base plane (within ``tol``)
  stays with the body: a split never cuts a body off its own foundation;
* a piece no thicker than ``tol`` along the split's normal (the plane lies on a flat
  face of the part) is no body, and a piece that does not touch the plane (a shell of
  the body wholly beyond it) is not cut off: both stay where they are;
* a split that cuts nothing off any body is an error (the plane misses the part, or
  its normal points the wrong way);
* the faces a cut creates (on the split plane) are *internal*: they are the contact
  between a body and the one built on it, not surface of the part. A split plane in
  which a face of the part lies (an arm cut off at the post's face, a deck along its
  underside) is first moved ``SPLIT_SHIFT_RTOL`` times the part's size along its
  normal, past that face (:func:`off_faces`): every face on a split plane is then a cut;
* a split may not cut off a piece holding an earlier split's cut: the body cut off then
  would rest on a body built after it.

Every body is a closed, outward-wound manifold (manifold3d computes the cuts, in float64).
"""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Sequence

import numpy as np

from ..errors import ParameterError
from .booleans import from_manifold, to_manifold
from .plane import Plane
from ..tolerances import SPLIT_SHIFT_RTOL

__all__ = ["Body", "off_faces", "split_bodies"]


@dataclass(frozen=True, eq=False)
class Body:
    """One body of a split part.

    Attributes
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        A closed, outward-wound triangle mesh.
    base : Plane
        The plane the body is built from (normal into the body): the part's base plane
        for body 0, the split plane for the others.
    parent : int or None
        The body it was cut from (built before it); ``None`` for body 0.
    split : int or None
        The split that made it; ``None`` for body 0.
    internal : (m,) bool
        Faces on a split plane made by a cut: contact with another body, not surface.
    """

    vertices: np.ndarray
    faces: np.ndarray
    base: Plane
    parent: int | None
    split: int | None
    internal: np.ndarray


def _on_plane(v: np.ndarray, f: np.ndarray, plane: Plane, tol: float) -> np.ndarray:
    """(m,) bool: faces whose three corners lie within ``tol`` of ``plane``."""
    d = np.abs((v - plane.origin) @ plane.normal)
    return np.all(d[f] <= tol, axis=1)


def _cut_faces(v: np.ndarray, f: np.ndarray, planes: Sequence[Plane], tol: float) -> np.ndarray:
    """(m,) bool: faces made by a cut, those on a split plane (no face of the part lies in one: :func:`off_faces`)."""
    out = np.zeros(len(f), bool)
    for plane in planes:
        out |= _on_plane(v, f, plane, tol)
    return out


def off_faces(vertices: np.ndarray, faces: np.ndarray, plane: Plane, *, tol: float, shift: float) -> Plane:
    """``plane``, moved ``shift`` along its normal (again, up to 8 times) while a face of the part lies in it.

    A cut along a flat face of the part (an arm cut off at the post's face, a deck along its
    underside) would merge that face with the cut: the plane is moved just beyond the face,
    into the piece it cuts off, so that every face on a split plane is a cut.
    """
    for _ in range(8):
        if not _on_plane(vertices, faces, plane, tol).any():
            return plane
        plane = Plane(plane.origin + shift * plane.normal, plane.normal)
    raise ParameterError(f"split plane {plane} lies in flat faces of the part however it is moved: move it")


def _reaches(solid, base: Plane, tol: float) -> bool:
    v, _ = from_manifold(solid)
    return bool(len(v)) and float(((v - base.origin) @ base.normal).min()) <= tol


def _flat(solid, normal: np.ndarray, tol: float) -> bool:
    """A piece no thicker than ``tol`` along ``normal`` (a plane through a face of the part cuts off a sliver of it)."""
    v, _ = from_manifold(solid)
    t = v @ normal
    return len(v) == 0 or float(t.max() - t.min()) <= tol


def split_bodies(vertices: np.ndarray, faces: np.ndarray, base: Plane, splits: Sequence[Plane], *, tol: float) -> list[Body]:
    """The bodies of a part cut by ``splits`` (module docstring: the rule).

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        The part: closed and wound outward.
    base : Plane
        The part's base plane (normal into the part).
    splits : sequence of Plane
        The split planes in order; each normal points into the piece it cuts off.
    tol : float
        Distance (mm) within which a piece reaches a base plane.

    Returns
    -------
    list of Body
        Body 0 (what stays on ``base``) first; every body after its parent. With no
        splits, the part itself as body 0.

    Raises
    ------
    ParameterError
        A split that cuts nothing off any body.

    Examples
    --------
    A post with an arm sticking out sideways, the arm cut off 2 mm from the post:

    >>> import trimesh
    >>> from nuslice.geometry.plane import Plane
    >>> post = trimesh.creation.box(bounds=((0, 0, 0), (10, 10, 40)))
    >>> arm = trimesh.creation.box(bounds=((5, 0, 30), (40, 10, 40)))
    >>> part = trimesh.boolean.union([post, arm], engine="manifold")
    >>> plate = Plane((0, 0, 0), (0, 0, 1))
    >>> bodies = split_bodies(part.vertices, part.faces, plate, [Plane((12, 0, 0), (1, 0, 0))], tol=1e-6)
    >>> [(b.parent, b.split, b.base.normal.tolist()) for b in bodies]
    [(None, None, [0.0, 0.0, 1.0]), (0, 0, [1.0, 0.0, 0.0])]
    >>> [round(float(trimesh.Trimesh(b.vertices, b.faces).volume)) for b in bodies]
    [4200, 2800]
    >>> len(split_bodies(post.vertices, post.faces, plate, [], tol=1e-6))  # no splits: the part itself
    1
    """
    import manifold3d

    vertices = np.asarray(vertices, float)
    faces = np.asarray(faces, np.int64)
    solid = to_manifold(vertices, faces)
    span = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0))) if len(vertices) else 0.0
    splits = [off_faces(vertices, faces, Plane(p.origin, p.normal), tol=tol, shift=SPLIT_SHIFT_RTOL * span) for p in splits]
    solids, bases, parents, made = [solid], [base], [None], [None]
    for k, plane in enumerate(splits):
        n = np.asarray(plane.normal, float)
        offset = float(n @ np.asarray(plane.origin, float))
        took = False
        for i in range(len(solids)):
            pos, neg = solids[i].split_by_plane(tuple(n), offset)
            if pos.is_empty():
                continue
            pieces = [p for p in pos.decompose() if not _flat(p, n, tol)]
            cut_off = [not _reaches(p, bases[i], tol) and _reaches(p, plane, tol) for p in pieces]
            taken = [p for p, c in zip(pieces, cut_off, strict=True) if c]
            if not taken:
                continue
            for p in taken:
                pv, pf = from_manifold(p)
                if k and _cut_faces(pv, pf, splits[:k], tol).any():
                    raise ParameterError(
                        f"split {k} cuts off a piece holding an earlier split's cut (what a body already cut off rests on, "
                        "or where its own body rests): give the splits in another order, or move the plane"
                    )
            took = True
            kept = [p for p, c in zip(pieces, cut_off, strict=True) if not c]
            # what stays: the negative side and the pieces kept, joined again across the plane
            # (not the body minus the pieces taken: coincident faces would leave slivers)
            solids[i] = manifold3d.Manifold.batch_boolean([neg, *kept], manifold3d.OpType.Add) if kept else neg
            for p in taken:
                solids.append(p)
                bases.append(Plane(plane.origin, plane.normal))
                parents.append(i)
                made.append(k)
        if not took:
            raise ParameterError(
                f"split {k} (origin {np.round(plane.origin, 3).tolist()}, normal {np.round(n, 4).tolist()}) cuts nothing off the part: "
                "the plane misses it, or its normal points back towards the body's base"
            )
    out = []
    for s_, b, p, k in zip(solids, bases, parents, made, strict=True):
        v, f = from_manifold(s_)
        if len(f) == 0:
            raise ParameterError("a split leaves nothing of the body it was cut from: move the plane")
        out.append(Body(v, f, b, p, k, _cut_faces(v, f, splits, tol)))
    return out
