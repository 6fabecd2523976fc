"""Immutable slicing results: layers as ragged arrays, serialised with ``to_dict``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..geometry.plane import Plane

__all__ = ["Layer", "SliceResult", "FORMAT", "VERSION"]

FORMAT = "nuslice.layers"
VERSION = 1


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    c = float(np.clip(np.dot(a, b), -1.0, 1.0))
    return math.degrees(math.acos(c))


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

    def to_dict(self, *, base_normal: np.ndarray | None = None, parent_normal: np.ndarray | None = None, digits: int = 6) -> dict[str, Any]:
        """The layer as the JSON object of the layers file (``docs/layers-format.md``)."""
        r = lambda a: np.round(np.asarray(a, dtype=float), digits).tolist()  # noqa: E731
        loops = []
        for i in range(self.n_loops):
            loops.append(
                {
                    "points": r(self.loop(i)),
                    "hole": bool(self.hole[i]),
                    "closed": bool(self.closed[i]),
                    "region": int(self.region[i]),
                    "thickness": r(self.thickness[self.offsets[i] : self.offsets[i + 1]]),
                }
            )
        d: dict[str, Any] = {
            "index": self.index,
            "parent": self.parent,
            "kind": self.kind,
            "origin": r(self.plane.origin),
            "normal": np.asarray(self.plane.normal, dtype=float).tolist(),
            "loops": loops,
            "thickness": {
                "min": round(self.thickness_min, digits),
                "max": round(self.thickness_max, digits),
                "mean": round(float(self.thickness.mean()), digits) if len(self.thickness) else None,
            },
            "iterations": int(self.iterations),
            "step": self.step,
        }
        if base_normal is not None:
            d["tilt_deg"] = round(_angle_deg(self.plane.normal, base_normal), 6)
        if parent_normal is not None:
            d["tilt_parent_deg"] = round(_angle_deg(self.plane.normal, parent_normal), 6)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Layer":
        """Read one layer object of the layers file (``ValueError`` when it is malformed)."""
        if not isinstance(d, dict):
            raise ValueError(f"a layer must be an object, got {type(d).__name__}")
        loops = d.get("loops", [])
        if not isinstance(loops, list) or not all(isinstance(lp, dict) for lp in loops):
            raise ValueError(f"layer {d.get('index')}: 'loops' must be a list of objects")
        pts = []
        for lp in loops:
            a = np.asarray(lp["points"], dtype=float)
            if a.ndim != 2 or a.shape[1] != 3 or not np.all(np.isfinite(a)):
                raise ValueError(f"layer {d.get('index')}: loop points must be finite [x, y, z] triples")
            pts.append(a)
        counts = [len(p) for p in pts]
        th = [np.asarray(lp.get("thickness", [np.nan] * len(p)), dtype=float).reshape(-1) for lp, p in zip(loops, pts)]
        if any(len(t) != len(p) for t, p in zip(th, pts)):
            raise ValueError(f"layer {d.get('index')}: a loop has {sum(map(len, th))} thickness values for {sum(counts)} points")
        return cls(
            index=int(d["index"]),
            parent=None if d.get("parent") is None else int(d["parent"]),
            plane=Plane(d["origin"], d["normal"]),
            points=np.concatenate(pts) if pts else np.zeros((0, 3)),
            offsets=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
            closed=np.array([bool(lp.get("closed", True)) for lp in loops], bool),
            hole=np.array([bool(lp.get("hole", False)) for lp in loops], bool),
            region=np.array([int(lp.get("region", i)) for i, lp in enumerate(loops)], np.int64),
            thickness=np.concatenate(th) if th else np.zeros(0),
            faces=None,
            iterations=int(d.get("iterations", 0)),
            kind=str(d.get("kind", "layer")),
            step=str(d.get("step", "fit")),
        )


@dataclass(frozen=True, eq=False)
class SliceResult:
    """The result of slicing a part.

    Attributes
    ----------
    layers : tuple of Layer
        In build order; ``layers[k].parent`` is the layer it is deposited on.
    unreached : tuple of dict
        One entry per connected surface region the layer stack did not reach:
        ``{"area_mm2", "centroid", "bounds", "faces", "reason"}``.
    params : dict
        The slicing parameters (as given, completed with defaults).
    input : dict
        ``{"file", "sha256", "faces"}`` of the input mesh.
    summary : dict
        Counts, thickness range, iterations, coverage, time and warnings.
    base : Plane
        The base (support) plane.
    mesh : Mesh or None
        The mesh that was sliced (not serialised; ``None`` after loading a file).
    covered : (m,) bool or None
        Which mesh faces some layer reached (not serialised).
    """

    layers: tuple[Layer, ...]
    unreached: tuple[dict, ...]
    params: dict
    input: dict
    summary: dict
    base: Plane
    mesh: Any = field(default=None, repr=False)
    covered: np.ndarray | None = field(default=None, repr=False)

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
        """The plane ``layer`` is deposited on (the base plane for a root layer)."""
        return self.base if layer.parent is None else self.layers[layer.parent].plane

    def to_dict(self) -> dict[str, Any]:
        """The layers file as a JSON-ready dict (``docs/layers-format.md``)."""
        bn = self.base.normal
        return {
            "format": FORMAT,
            "version": VERSION,
            "units": "mm",
            "input": dict(self.input),
            "params": dict(self.params),
            "base": self.base.to_dict(),
            "layers": [
                l.to_dict(base_normal=bn, parent_normal=self.parent_plane(l).normal) for l in self.layers
            ],
            "unreached": [dict(u) for u in self.unreached],
            "summary": dict(self.summary),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "SliceResult":
        if d.get("format") != FORMAT:
            raise ValueError(f"not a nuslice layers file (format is {d.get('format')!r}, expected {FORMAT!r})")
        if int(d.get("version", -1)) != VERSION:
            raise ValueError(f"unsupported layers file version {d.get('version')!r} (this nuslice reads version {VERSION})")
        params = d.get("params", {})
        base = d.get("base") or {"origin": params.get("base_origin"), "normal": params.get("base_normal")}
        raw = d.get("layers", [])
        if not isinstance(raw, list):
            raise ValueError("'layers' must be a list")
        layers = tuple(Layer.from_dict(l) for l in raw)
        for i, l in enumerate(layers):
            if l.index != i:
                raise ValueError(f"layer {i} has index {l.index}; layers must be in build order")
            if l.parent is not None and not 0 <= l.parent < i:
                raise ValueError(f"layer {i} names parent {l.parent}, which is not an earlier layer")
        return cls(
            layers=layers,
            unreached=tuple(d.get("unreached", [])),
            params=dict(params),
            input=dict(d.get("input", {})),
            summary=dict(d.get("summary", {})),
            base=Plane(base["origin"], base["normal"]),
        )

    def save(self, path) -> None:
        """Write the layers file to ``path`` atomically (JSON)."""
        from ..io.layers_file import save_layers

        save_layers(self, path)

    def plot(self, **kw):
        """Per-layer thickness range, tilt and iterations as a matplotlib Figure (:func:`nuslice.viz.plots.plot`)."""
        from ..viz.plots import plot

        return plot(self, **kw)

    def to_html(self, path, **kw):
        """Write the interactive 3-D view to ``path`` (:func:`nuslice.viz.view3d.write_html`); returns the path."""
        from ..viz.view3d import write_html

        return write_html(self, path, **kw)
