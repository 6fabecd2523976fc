"""Immutable slicing results: layers as ragged arrays, plain data.

:class:`Layer` and :class:`SliceResult` hold data only. Everything done *with* a
result lives in the layer that does it, as a free function:

* the layers file (schema, format name, version): :mod:`nuslice.io.layers_file`
  (:func:`nuslice.save_layers`, :func:`nuslice.load_layers`);
* the 3-D view and the plots: :func:`nuslice.viz.write_html`, :func:`nuslice.viz.plot`.

The old methods (``save``, ``to_dict``, ``from_dict``, ``plot``, ``to_html``) stay one
release as deprecated shims. They cannot import the layers above (imports point down
only), so each layer registers its implementation here with :func:`register_legacy`
when it is imported; ``import nuslice`` imports all of them, and every import of a
submodule runs ``nuslice/__init__.py`` first, so the shims always find them.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any
from collections.abc import Callable

import numpy as np

from ..geometry.plane import Plane
from .records import Front, ResultParams, ResultSummary, Unreached, as_record

__all__ = ["Front", "Layer", "ResultParams", "ResultSummary", "SliceResult", "Unreached", "freeze", "register_legacy"]

#: name -> (implementation, what to call instead), filled by the layers above
_LEGACY: dict[str, tuple[Callable, str]] = {}


def register_legacy(name: str, fn: Callable, replacement: str) -> None:
    """Register the implementation behind the deprecated method ``name`` (``"SliceResult.save"``...)."""
    _LEGACY[name] = (fn, replacement)


def _legacy(name: str) -> Callable:
    fn, replacement = _LEGACY[name]
    warnings.warn(f"{name}() is deprecated and will be removed; call {replacement} instead", DeprecationWarning, stacklevel=3)
    return fn


def freeze(*arrays: np.ndarray | None) -> None:
    """Make arrays read-only in place (``None`` is skipped)."""
    for a in arrays:
        if isinstance(a, np.ndarray):
            a.setflags(write=False)


@dataclass(frozen=True, eq=False)
class Layer:
    """One planar layer.

    Attributes
    ----------
    index : int
        Position in the build order (0 is deposited on the base plane).
    parent : int or None
        Index of the layer this one is deposited on; ``None`` for the base plane.
    plane : Plane
        The layer's top plane. Its origin is the centroid of the loops, on the plane.
    points : (p, 3) float
        Loop points, loop after loop (ragged, see ``offsets``); each on ``plane``.
    offsets : (l + 1,) int
        Loop ``i`` is ``points[offsets[i]:offsets[i + 1]]``.
    closed, hole : (l,) bool
        Whether each loop is closed, and whether it is a hole.
    region : (l,) int
        Index (into the loops) of the outer loop each loop belongs to.
    thickness : (p,) float
        Local thickness at each point: its distance to the parent plane along the
        parent's normal.
    faces : (p,) int or None
        Mesh face of the segment starting at each point (not stored in the file).
    iterations : int
        Plane corrections (translations and rotations) made to find this layer.
    kind : str
        ``"layer"``, or ``"cap"`` for the last layer of a stack, placed through the
        highest remaining point so that nothing is left above it.
    step : str
        How the plane was found: ``"fit"`` (Gauss-map direction), ``"fit-line"``
        (ill-conditioned fit completed from the previous direction), ``"fit-point"``
        (all normals alike) or ``"fit-empty"`` (too few samples, e.g. a first layer
        grown from a point contact): the previous direction was kept, ``"uniform"``
        (zero-width window), ``"parallel"`` (fallback to the previous direction),
        ``"cap"``, or the name of another strategy.
    front : int
        The front (sequence of layers) this layer belongs to (layers file version 2; 0 in version 1).
    parents : tuple of int
        Every layer this one rests on (a merge has several); default ``(parent,)``, or ``()``
        on the base plane.
    support : bool
        Whether the layer starts on support material (version 2; False in version 1).

    Every array is read-only.
    """

    index: int
    parent: int | None
    plane: Plane
    points: np.ndarray
    offsets: np.ndarray
    closed: np.ndarray
    hole: np.ndarray
    region: np.ndarray
    thickness: np.ndarray
    faces: np.ndarray | None = None
    iterations: int = 0
    kind: str = "layer"
    step: str = "fit"
    front: int = 0
    parents: tuple[int, ...] | None = None
    support: bool = False

    def __post_init__(self) -> None:
        freeze(self.points, self.offsets, self.closed, self.hole, self.region, self.thickness, self.faces)
        if self.parents is None:
            object.__setattr__(self, "parents", () if self.parent is None else (int(self.parent),))
        else:
            object.__setattr__(self, "parents", tuple(int(p) for p in self.parents))

    @property
    def n_loops(self) -> int:
        return int(len(self.offsets) - 1)

    def __repr__(self) -> str:
        o, n = np.round(self.plane.origin, 3).tolist(), np.round(self.plane.normal, 4).tolist()
        return (
            f"Layer(index={self.index}, parent={self.parent}, kind={self.kind!r}, origin={o}, normal={n}, "
            f"loops={self.n_loops}, holes={int(self.hole.sum())}, points={len(self.points)}, "
            f"thickness=[{self.thickness_min:.3f}, {self.thickness_max:.3f}], iterations={self.iterations})"
        )

    def loop(self, i: int) -> np.ndarray:
        """(k, 3) float: the points of loop ``i``."""
        return self.points[self.offsets[i] : self.offsets[i + 1]]

    def loops(self) -> list[np.ndarray]:
        return [self.loop(i) for i in range(self.n_loops)]

    @property
    def thickness_min(self) -> float:
        return float(self.thickness.min()) if len(self.thickness) else float("nan")

    @property
    def thickness_max(self) -> float:
        return float(self.thickness.max()) if len(self.thickness) else float("nan")

    @property
    def thickness_mean(self) -> float:
        return float(self.thickness.mean()) if len(self.thickness) else float("nan")

    # ------------------------------------------------------------ deprecated (one release)
    def to_dict(self, **kw) -> dict[str, Any]:
        """Deprecated: :func:`nuslice.io.layers_file.layer_to_dict`."""
        return _legacy("Layer.to_dict")(self, **kw)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Layer:
        """Deprecated: :func:`nuslice.io.layers_file.layer_from_dict`."""
        return _legacy("Layer.from_dict")(d)


@dataclass(frozen=True, eq=False)
class SliceResult:
    """The result of slicing a part.

    Attributes
    ----------
    layers : tuple of Layer
        In build order; ``layers[k].parent`` is the layer it is deposited on.
    unreached : tuple of Unreached
        One entry per connected surface region the layer stack did not reach
        (``area_mm2``, ``centroid``, ``bounds``, ``faces``, ``reason``).
    params : ResultParams
        The slicing parameters (as given, completed with defaults).
    input : dict
        ``{"file", "sha256", "faces"}`` of the input mesh.
    summary : ResultSummary
        Counts, thickness range, iterations, coverage, time and warnings.
    base : Plane
        The base (support) plane.
    mesh : Mesh or None
        The mesh that was sliced (not serialised; ``None`` after loading a file).
    covered : (m,) bool or None
        Which mesh faces some layer reached (not serialised; read-only).
    fronts : tuple of Front
        The fronts (layers file version 2); one front of every layer by default.
    internal : (m,) bool or None
        For a part split into bodies (``slice_mesh(splits=...)``): the faces of ``mesh``
        made by a cut, the contact between two bodies and not surface of the part (not
        serialised; read-only). ``None``: every face is surface.

    ``params``, ``summary`` and ``unreached`` may be given as mappings (the engine does):
    they are converted to their records. The records also read like the dicts of
    earlier releases (``result.params["layer_height"]``).
    """

    layers: tuple[Layer, ...]
    unreached: tuple[dict, ...]
    params: dict
    input: dict
    summary: dict
    base: Plane
    mesh: Any = field(default=None, repr=False)
    covered: np.ndarray | None = field(default=None, repr=False)
    fronts: tuple[Front, ...] = ()
    internal: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        freeze(self.covered, self.internal)
        set_ = object.__setattr__
        set_(self, "layers", tuple(self.layers))
        set_(self, "params", as_record(ResultParams, self.params))
        set_(self, "summary", as_record(ResultSummary, self.summary))
        set_(self, "unreached", tuple(as_record(Unreached, u) for u in self.unreached))
        fronts = tuple(as_record(Front, f) for f in self.fronts)
        if not fronts and self.layers:
            fronts = (Front(id=0, parent=None, first=0, last=len(self.layers) - 1, layers=len(self.layers)),)
        set_(self, "fronts", fronts)

    def __len__(self) -> int:
        return len(self.layers)

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"SliceResult(strategy={self.params.get('strategy')!r}, layers={len(self.layers)}, "
            f"thickness=[{s.get('thickness_min')}, {s.get('thickness_max')}], "
            f"unreached={len(self.unreached)}, time_s={s.get('time_s')})"
        )

    @property
    def normals(self) -> np.ndarray:
        """(n, 3) float: the normal of every layer."""
        return np.array([l.plane.normal for l in self.layers]).reshape(-1, 3)

    @property
    def iterations(self) -> np.ndarray:
        """(n,) int: plane corrections per layer."""
        return np.array([l.iterations for l in self.layers], dtype=np.int64)

    def parent_plane(self, layer: Layer) -> Plane:
        """The plane ``layer``'s thickness is measured from.

        The main parent's plane; the base plane for a root layer; the start plane of
        its front for the first layer of a front grown from a layer or started on
        support. (A merge layer's points are each measured from the parent under
        them: :meth:`parent_planes`.)
        """
        if self.fronts and 0 <= layer.front < len(self.fronts):
            f = self.fronts[layer.front]
            if getattr(f, "start", None) is not None and f.first == layer.index:
                return f.start
        return self.base if layer.parent is None else self.layers[layer.parent].plane

    def parent_planes(self, layer: Layer) -> list[Plane]:
        """The planes of all of ``layer``'s parents (one, several at a merge, the start or base plane)."""
        if len(layer.parents) <= 1:
            return [self.parent_plane(layer)]
        return [self.layers[p].plane for p in layer.parents]

    # ------------------------------------------------------------ deprecated (one release)
    def to_dict(self) -> dict[str, Any]:
        """Deprecated: :func:`nuslice.io.layers_file.result_to_dict`."""
        return _legacy("SliceResult.to_dict")(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SliceResult:
        """Deprecated: :func:`nuslice.io.layers_file.result_from_dict`."""
        return _legacy("SliceResult.from_dict")(d)

    def save(self, path) -> None:
        """Deprecated: :func:`nuslice.save_layers`."""
        _legacy("SliceResult.save")(self, path)

    def plot(self, **kw):
        """Deprecated: :func:`nuslice.viz.plot`."""
        return _legacy("SliceResult.plot")(self, **kw)

    def to_html(self, path, **kw):
        """Deprecated: :func:`nuslice.viz.write_html`."""
        return _legacy("SliceResult.to_html")(self, path, **kw)
