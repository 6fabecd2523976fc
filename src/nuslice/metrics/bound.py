"""The turn-rate bound: how much of a stack's support no plane sequence with its layers could avoid.

``r`` below is a :class:`~nuslice.slicing.result.SliceResult` (its layers in print order), ``fm``
its :func:`~nuslice.metrics.facets.facet_metrics`, ``A`` and ``B`` the thickness window. A
layer's plane can turn from its parent's by at most
``atan((B - A) / w)``, ``w`` the narrowest width of its loops (a wider turn puts one
side of the loops below ``A`` or the other above ``B``), so layer ``k``'s normal lies
within ``theta_k = theta_parent + atan((B - A) / w_k)`` of the base normal (a first
layer on the plate: ``atan((B - A) / w_0)``; a merge: its parents' largest; a front
grown from a start plane or on support: unbounded). A facet of layer ``k`` that
overhangs the base normal by more than ``45 + theta_k`` degrees overhangs every
direction that layer could have had (the angle between two directions obeys the
triangle inequality on the sphere). Tighter: one direction serves all of a layer's
facets, so the support of layer ``k`` is at least the least support of its facets over
the directions of that cone (searched on a grid); the sum over the layers is a lower
bound for these layers' facets. The third figure is not a bound: the same least support
with each layer's cone one turn round its parent's normal *as sliced*, i.e. what a better
choice of each direction alone, layer by layer, could save on these layers' facets (the
Gauss fit is near it when the two figures are close). It is an estimate for the layers as sliced: other
plans have other layers, widths and counts. What it counts needs either support or
more than one plane per layer region (pieces of one section deposited with different
planes), which the layer model does not have.

Used by ``benchmarks/where_support.py`` (where a part's support lies) and by the tests
that say why a support target is out of reach on a part.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cone_support", "layer_widths", "one_turn", "turn_bound"]


def layer_widths(r, azimuths: int = 36) -> np.ndarray:
    """(n,) float: the narrowest width of each layer's loops over ``azimuths`` directions in its plane (0: none)."""
    phis = np.linspace(0, np.pi, azimuths, endpoint=False)
    out = np.zeros(len(r.layers))
    for k, l in enumerate(r.layers):
        if len(l.points) >= 3:
            u, v = l.plane.basis()
            out[k] = min(float(np.ptp(l.points @ (np.cos(a) * u + np.sin(a) * v))) for a in phis)
    return out


def turn_bound(r, A: float, B: float, azimuths: int = 36) -> np.ndarray:
    """(n,) float: the largest angle (deg) layer k's normal can make with the base normal (see the module notes)."""
    w = layer_widths(r, azimuths)
    theta = np.full(len(r.layers), np.inf)
    for k, l in enumerate(r.layers):  # layers are in print order: parents first
        f = r.fronts[l.front] if r.fronts else None
        if w[k] <= 0:
            continue
        step = float(np.degrees(np.arctan2(B - A, w[k])))
        if l.parents:
            theta[k] = max(theta[p] for p in l.parents) + step
        elif not l.support and (f is None or f.start is None):
            theta[k] = step  # deposited on the plate: turned from the base normal
    return theta


def one_turn(r, A: float, B: float, azimuths: int = 36) -> tuple[np.ndarray, np.ndarray]:
    """Per layer, the cone of one turn from its (main) parent's normal as sliced: centres (n, 3) and angles (n,) deg."""
    w = layer_widths(r, azimuths)
    n0 = r.base.normal
    centres = np.array([r.normals[l.parent] if l.parent is not None else n0 for l in r.layers]).reshape(-1, 3)
    angles = np.where(w > 0, np.degrees(np.arctan2(B - A, np.maximum(w, 1e-300))), np.inf)
    for k, l in enumerate(r.layers):
        f = r.fronts[l.front] if r.fronts else None
        if l.parent is None and (l.support or (f is not None and f.start is not None)):
            angles[k] = np.inf  # started on a support or a start plane: any direction
    return centres, angles


def cone_support(r, m, fm, theta: np.ndarray, n0: np.ndarray, tilts: int = 10, azimuths: int = 36) -> float:
    """Sum over the layers of the least support area (45 deg) of a layer's facets over the directions within its cone.

    The cone of layer ``k`` is ``theta[k]`` degrees round ``n0`` ((3,): one axis for all)
    or round ``n0[k]`` ((n, 3)). A closed mesh's facets (an open one's overhang either
    way: not handled). Facets resting on the plate (``fm.on_base``) need none, as in the
    metrics; layers with an unbounded cone count 0.
    """
    sin45 = np.sin(np.radians(45))
    axes = np.broadcast_to(np.asarray(n0, float), (len(r.layers), 3))
    total = 0.0
    order = np.argsort(fm.layer, kind="stable")
    lay = fm.layer[order]
    cuts = np.searchsorted(lay, np.arange(len(r.layers) + 1))
    for k in range(len(r.layers)):
        ids = order[cuts[k]:cuts[k + 1]]
        if len(ids) == 0 or not np.isfinite(theta[k]):
            continue  # no facets, or unbounded: it could have had any direction
        a, f, c = fm.area[ids], m.face_normals[ids], axes[k]
        u, v = np.linalg.svd(c[None, :])[2][1:]
        t = np.radians(np.linspace(0, min(theta[k], 180.0), tilts))
        ph = np.linspace(0, 2 * np.pi, azimuths, endpoint=False)
        tt, pp = (x.ravel() for x in np.meshgrid(t, ph))
        d = np.cos(tt)[:, None] * c + np.sin(tt)[:, None] * (np.cos(pp)[:, None] * u + np.sin(pp)[:, None] * v)
        own = r.normals[k]
        if np.degrees(np.arccos(np.clip(float(own @ c), -1, 1))) <= theta[k]:
            d = np.vstack([d, own])  # the layer's own direction, when inside its cone: the bound never exceeds the run
        need = (-(f @ d.T) > sin45) & ~fm.on_base[ids, None]
        total += float((a[:, None] * need).sum(axis=0).min())
    return total
