"""Slicing in a frame attached to the part, so that a rigid motion of the part moves its layers with it.

Every decision of the engine that breaks a near-tie by coordinates (the
lexicographically smallest point among the symmetric images of a loop's start, the
order of loops tied in size, of fronts tied in height) would otherwise depend on
where the part stands in the world: a part and the same part turned and moved would
slice differently, and on an ill-conditioned Gauss fit the difference grows from one
layer to the next. :func:`slice_in_part_frame` therefore slices the part in its own
frame and maps the result back:

* ``z`` along the base normal, measured from the base plane (``n . (p - o)``,
  exact for a base normal along a world axis);
* the in-plane axes from the surface's area moments about its area centroid: the
  angle of the lowest non-vanishing harmonic ``sum a r^k e^{ik phi}`` (``k = 2``, the
  principal axis, for almost every part; 3 to 6 for parts with a symmetric second
  moment, a square or a triangle), and among its ``k`` images the one along which
  the surface's third moment is largest (the skew gives the axis a sign);
* every sum over faces made exact (each term rounded to a grid fine enough for the
  whole sum, then added without rounding), so the frame does not depend on the
  order of the faces either: a renumbered mesh gets the same frame bit for bit.

Limits: a part with a rotational symmetry about the base normal (a cylinder, a
square prism) has no preferred in-plane axis; its frame is then the one of its
symmetry images that the rounding selects, which gives the same layers up to that
symmetry. An exact CAD part (:class:`~nuslice.geometry.exact.ExactMesh`) is sliced in
the world frame (its exact surfaces are not moved).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..geometry.index import FaceIndex, build_caches, face_order
from ..geometry.mesh import Mesh
from ..geometry.plane import Plane, plane_basis
from ..parallel import Background, for_chunks
from ..tolerances import FRAME_RTOL
from .coverage import unreached_regions
from .params import SliceParams
from .result import SliceResult

__all__ = ["PartFrame", "part_frame", "slice_in_part_frame"]

#: the harmonics tried for the in-plane axis, lowest first
HARMONICS = (2, 3, 4, 5, 6)
#: cached arrays of a mesh that depend only on its topology (shared by the moved copy)
_TOPOLOGY = ("_edge_data", "edges", "face_edges", "edge_face_count", "face_neighbors", "boundary_edge_count")


#: Terms per chunk of :func:`exact_sum` (large sums are split over two threads).
_SUM_CHUNK = 1 << 17


def _grid_part(r: np.ndarray, hi: np.ndarray, big: float) -> float:
    """The sum of the multiples of ``g`` nearest ``r`` (``big = 1.5 * 2**52 g``); ``r`` keeps the remainders."""
    np.add(r, big, out=hi)
    hi -= big
    r -= hi  # exact (Sterbenz: |r| <= g / 2)
    return float(hi.sum())  # exact: multiples of g below 2**53 g


def exact_sum(x: np.ndarray, *, passes: int = 2, overwrite: bool = False) -> float:
    """The sum of ``x`` (k,) float, independent of the order of its terms.

    Each term is split into a multiple of the power of two ``g`` for which
    ``k * max|x| < 2**52 * g`` and a remainder (``|r| <= g / 2``, exact): every
    partial sum of the multiples is a multiple of ``g`` representable exactly, so
    their sum is exact whatever the order; the remainders are summed the same way
    on a grid of their own (``passes`` grids in all), and the exact partial sums
    are added once at the end. What is left over after the last grid, at most
    ``k * g_last / 2``, is of the order of ``k**3 * max|x| * 2**-105`` for two passes.

    ``overwrite=True``: ``x``, a (k,) float64 temporary of the caller's, is the work buffer
    (left holding remainders) instead of a copy of it; the same sum.
    """
    own = overwrite and isinstance(x, np.ndarray) and x.dtype == np.float64 and x.ndim == 1 and x.flags.c_contiguous and x.flags.writeable
    r = x if own else np.array(x, dtype=np.float64).ravel()  # (a copy, worked on in place: two buffers in all)
    parts = []
    hi = np.empty_like(r) if len(r) >= 4 else None
    for _ in range(passes):
        # max |r| without an |r| array (a NaN or an infinity anywhere ends the sum as before)
        ends = [v for s in for_chunks(lambda s, e, r=r: (float(r[s:e].max()), -float(r[s:e].min())), len(r), _SUM_CHUNK) for v in s]
        m = max(ends) if ends and all(math.isfinite(v) for v in ends) else math.nan
        if m == 0.0 or not math.isfinite(m):
            break
        g = math.ldexp(1.0, math.frexp(m * len(r))[1] - 52)
        if hi is not None:  # |r| < 2**50 g: adding and taking away 1.5 * 2**52 g rounds to a multiple of g, ties to even
            big = 1.5 * math.ldexp(g, 52)  # (the same multiples as np.round(r / g) * g, in two passes over r)
            # every partial sum of the multiples is exact (the docstring above), so the chunks' sums add up exactly
            parts.extend(for_chunks(lambda s, e, r=r, hi=hi, big=big: _grid_part(r[s:e], hi[s:e], big), len(r), _SUM_CHUNK))
        else:
            hi = np.round(r / g) * g
            parts.append(float(hi.sum()))  # exact: multiples of g below 2**53 g
            r -= hi  # exact (Sterbenz: |r| <= g / 2)
    return float(math.fsum(parts)) if parts else float(np.asarray(x, dtype=np.float64).sum())  # (x unchanged: no grid taken)


#: Rows per chunk of :func:`_turned` (temporaries of a few MB, two threads for a large array).
_TURN_CHUNK = 1 << 16


def _dot_into(d: np.ndarray, axis: tuple[float, float, float], out: np.ndarray) -> None:
    """``out = d . axis`` of (k, 3) rows into ``out`` (k,), as :func:`~nuslice.geometry.index.vertex_dots` computes it."""
    np.multiply(d[:, 0], axis[0], out=out)
    out += d[:, 1] * axis[1]
    out += d[:, 2] * axis[2]


def _turned(p: np.ndarray, axes: np.ndarray, *, centre: np.ndarray | None = None, origin: np.ndarray | None = None) -> np.ndarray:
    """(k, 3) float: ``(X . (p - centre), Y . (p - centre), n . (p - origin))`` of every row of ``p`` (k, 3) float64,
    ``axes`` rows ``(X, Y, n)`` (no shift for a ``None``).

    :func:`~nuslice.geometry.index.vertex_dots` of each shifted copy, the same products and sums bit for
    bit, written in place by chunks of rows (two threads for a large array): no (k, 3) temporary
    of the whole array and no stacking.
    """
    out = np.empty((len(p), 3))
    ax = [tuple(float(x) for x in a) for a in axes]

    def rows(s: int, e: int) -> None:
        q = p[s:e]
        d = q if centre is None else q - centre
        _dot_into(d, ax[0], out[s:e, 0])
        _dot_into(d, ax[1], out[s:e, 1])
        if origin is not None:
            d = q - origin if centre is None else np.subtract(q, origin, out=d)
        _dot_into(d, ax[2], out[s:e, 2])

    for_chunks(rows, len(p), _TURN_CHUNK)
    return out


@dataclass(frozen=True)
class PartFrame:
    """A right-handed frame attached to a part: ``axes`` rows ``(X, Y, n)``, in world coordinates.

    A world point ``p`` has local coordinates ``(X . (p - centre), Y . (p - centre), n . (p - origin))``.
    """

    centre: np.ndarray
    origin: np.ndarray
    axes: np.ndarray

    @property
    def lift(self) -> float:
        """``n . (origin - centre)``: the local ``z`` of the centre is ``-lift``."""
        return float(self.axes[2] @ (self.origin - self.centre))

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """(k, 3) float: local coordinates of world ``points`` (k, 3) (elementwise, reproducible)."""
        return _turned(np.asarray(points, dtype=np.float64).reshape(-1, 3), self.axes, centre=self.centre, origin=self.origin)

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """(k, 3) float: world coordinates of local ``points`` (k, 3)."""
        q = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        X, Y, n = self.axes
        return self.centre + q[:, :1] * X + q[:, 1:2] * Y + (q[:, 2:3] + self.lift) * n

    def direction_to_world(self, d: np.ndarray) -> np.ndarray:
        """(3,) float: a local direction in world coordinates."""
        return np.asarray(d, dtype=np.float64) @ self.axes

    def plane_to_world(self, plane: Plane) -> Plane:
        return Plane(self.to_world(plane.origin)[0], self.direction_to_world(plane.normal))


def _axis_angle(u: np.ndarray, v: np.ndarray, a: np.ndarray) -> float:
    """The in-plane axis angle (radians, from ``u``) of a surface with face coordinates ``(u, v)`` and areas ``a``."""
    z = u + 1j * v  # (complex arithmetic: numpy's complex product rounds as it does; written out in real
    # products it may differ in the last place, and the frame, hence every layer, with it)
    r2 = u * u
    r2 += v * v  # |z|**2 (only a threshold's scale below)
    zk = z.copy()
    w = np.empty_like(z)

    def power(s: int, e: int, k: int) -> None:  # z**k and a z**k, elementwise (chunks on two threads)
        zk[s:e] *= z[s:e]
        if k in HARMONICS:
            np.multiply(a[s:e], zk[s:e], out=w[s:e])

    for k in range(2, max(HARMONICS) + 1):
        for_chunks(lambda s, e, k=k: power(s, e, k), len(z), _SUM_CHUNK)
        if k not in HARMONICS:
            continue
        c, s = exact_sum(w.real), exact_sum(w.imag)
        # (the bound only scales a threshold: its rounding cannot change an exact sum)
        if math.hypot(c, s) <= FRAME_RTOL * float(np.sum(a * (r2 if k == 2 else r2 ** (k / 2)))):
            continue  # this harmonic vanishes: k-fold symmetric so far
        base = math.atan2(s, c) / k
        cands = [base + 2 * math.pi * j / k for j in range(k)]
        # the sign (among the k images): the largest third moment along the axis, from the four
        # exact moments sum a u^i v^(3-i) (one evaluation per image, the same for a renumbered mesh)
        if k == 2:  # the two images are opposite: the skew changes sign
            return cands[0] if _skew_sign(u * math.cos(base) + v * math.sin(base), a) >= 0 else cands[1]
        m30, m21, m12, m03 = (exact_sum(a * u**i * v ** (3 - i)) for i in (3, 2, 1, 0))
        skew = [math.cos(t) ** 3 * m30 + 3 * math.cos(t) ** 2 * math.sin(t) * m21
                + 3 * math.cos(t) * math.sin(t) ** 2 * m12 + math.sin(t) ** 3 * m03 for t in cands]
        return cands[int(np.argmax(skew))]
    return 0.0


def _skew_sign(x: np.ndarray, a: np.ndarray) -> float:
    """``exact_sum(a * x ** 3)`` where its sign is not certain, else a number of the same sign.

    ``x * x * x`` is 50 times faster than ``x ** 3`` (numpy's ``pow``) on a million
    faces. The two terms of a face differ by less than ``3 eps |a x^3|`` (two roundings
    of the products against one unit in the last place of ``pow``, one rounding each
    of the product with ``a``), so the two sums by less than ``3 eps sum |a x^3|`` plus
    both exact sums' remainders (below ``k**3 max|a x^3| 2**-105`` each, :func:`exact_sum`):
    beyond a margin of several times that the cheap sum has the sign of the other,
    the same decision bit for bit; within it the ``pow`` sum is taken.
    """
    t = x * x
    t *= x
    t *= a
    s = exact_sum(t)
    np.abs(t, out=t)
    k = float(len(t))
    margin = 16.0 * np.finfo(np.float64).eps * float(t.sum()) + k**3 * float(t.max(initial=0.0)) * 2.0**-100 + k * 2.0**-1000
    if abs(s) > margin:  # (a NaN fails this: the exact sum below decides, as before)
        return s
    return exact_sum(a * x**3)


def _plane_coords(c: np.ndarray, centre: np.ndarray, e1: np.ndarray, e2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(e1 . (c - centre), e2 . (c - centre))``, (k,) float each, of the rows of ``c`` (k, 3): the values of
    :func:`~nuslice.geometry.index.vertex_dots` of ``c - centre``, in chunks (no (k, 3) temporary)."""
    u, v = np.empty(len(c)), np.empty(len(c))
    a1, a2 = tuple(float(x) for x in e1), tuple(float(x) for x in e2)

    def rows(s: int, e: int) -> None:
        d = c[s:e] - centre
        _dot_into(d, a1, u[s:e])
        _dot_into(d, a2, v[s:e])

    for_chunks(rows, len(c), _TURN_CHUNK)
    return u, v


def part_frame(mesh: Mesh, origin: np.ndarray, normal: np.ndarray) -> PartFrame:
    """The frame of ``mesh`` standing on the base plane ``(origin, normal)`` (module docstring).

    Parameters
    ----------
    mesh : Mesh
    origin, normal : (3,) float
        The base plane (``normal`` unit).

    Returns
    -------
    PartFrame
    """
    n = np.asarray(normal, dtype=np.float64)
    a = np.asarray(mesh.face_areas, dtype=np.float64)
    c = np.asarray(mesh.face_centroids, dtype=np.float64)
    total = exact_sum(a)
    if total <= 0:
        centre = np.asarray(origin, dtype=np.float64).copy()
    else:
        centre = np.array([exact_sum(a * c[:, i], overwrite=True) for i in range(3)]) / total
    e1, e2 = plane_basis(n)
    u, v = _plane_coords(c, centre, e1, e2)
    del c
    theta = _axis_angle(u, v, a) if total > 0 else 0.0
    X = math.cos(theta) * e1 + math.sin(theta) * e2
    X = X - n * (X @ n)
    X /= np.linalg.norm(X)
    Y = np.cross(n, X)
    return PartFrame(centre, np.asarray(origin, dtype=np.float64).copy(), np.array([X, Y, n]))


def _local_mesh(mesh: Mesh, frame: PartFrame, *, order: np.ndarray | None = None,
                centroids: np.ndarray | None = None) -> Mesh:
    """``mesh`` moved into ``frame``, with its topology, areas, turned normals and spatial index
    (not the (m, 3, 3) corners: slicing gathers the corners of the faces it reads, :meth:`Mesh.corners`).

    The index of the moved vertices (its faces in the given ``order``, default
    their Morton order there) is built on a second thread (numpy releases the GIL)
    while the normals are turned on this one.
    """
    local = Mesh(frame.to_local(mesh.vertices), mesh.faces, closed=mesh.closed)
    if centroids is not None:
        local.__dict__["face_centroids"] = centroids
    index = Background(lambda: FaceIndex(local.vertices, local.faces, order=order), mesh.n_faces, name="nuslice-index")
    for name in _TOPOLOGY:  # topology does not move: share it
        if name in mesh.__dict__:
            local.__dict__[name] = mesh.__dict__[name]
    # (the tolerances follow the part's size in its own frame, the diagonal of its bounding box there:
    # the world box's diagonal changes with a rotation, and with it which heights count as level)
    # the face normals turned into the frame (elementwise, so a renumbered mesh gets them bit for bit),
    # not computed again from the moved corners (half the cost of the caches on a million faces)
    n = np.asarray(mesh.face_normals)
    turned = _turned(n, frame.axes)
    turned[(n[:, 0] == 0) & (n[:, 1] == 0) & (n[:, 2] == 0)] = 0.0  # degenerate faces keep a zero normal
    local.__dict__["face_areas"] = mesh.face_areas
    for name, value in (("face_normals", turned),):
        value.setflags(write=False)
        local.__dict__[name] = value
    local.__dict__["face_index"] = index.result()
    return local


#: cached arrays of a mesh that depend on where its corners are and that slicing in the part's frame does not
#: read from the mesh where it stands (the moved copy has its own); dropped once the copy exists, recomputed
#: on first use by whatever needs them later (metrics, paths)
_GEOMETRY = ("triangles", "_cross", "_canonical_cross", "face_centroids", "face_index")


def _drop_geometry_caches(mesh: Mesh, *, keep: tuple[str, ...] = ()) -> None:
    """Free ``mesh``'s corner-dependent caches (but ``keep``) while its moved copy is made and sliced.

    A 4M-face part holds about 0.7 GB of them; with the moved copy's own, the peak
    memory of slicing it from an STL would pass 2 GB.
    """
    for name in _GEOMETRY:
        if name not in keep:
            mesh.__dict__.pop(name, None)


def _framed(mesh: Mesh, params: SliceParams) -> tuple[PartFrame, Mesh]:
    """The part's frame and the part in it, with its caches; kept on ``mesh`` for the next run on the same base plane."""
    key = (np.asarray(params.base_origin, dtype=np.float64).tobytes(), np.asarray(params.base_normal, dtype=np.float64).tobytes())
    cached = mesh.__dict__.get("_part_frame")
    if cached is not None and cached[0] == key:
        return cached[1], cached[2]
    mesh.face_edges, mesh.face_neighbors  # the topology, built once and shared with the part in its frame
    mesh.face_normals, mesh.face_areas, mesh.face_centroids  # what the frame and the moved copy read
    _drop_geometry_caches(mesh, keep=("face_centroids",))
    # the faces' order in the spatial index, from where the part stands (a rigid motion keeps
    # neighbours near), sorted on a second thread while the frame is found on this one
    order = Background(lambda: face_order(mesh.vertices, mesh.faces, mesh.face_centroids), mesh.n_faces, name="nuslice-order")
    frame = part_frame(mesh, params.base_origin, params.base_normal)
    centroids = frame.to_local(mesh.face_centroids)  # moved, not computed again from the moved corners
    centroids.setflags(write=False)
    perm = order.result()
    perm.setflags(write=False)
    mesh.__dict__["_face_order"] = perm  # for the part's own index, if the metrics or paths build it
    _drop_geometry_caches(mesh)
    local = _local_mesh(mesh, frame, order=perm, centroids=centroids)
    build_caches(local)
    mesh.__dict__["_part_frame"] = (key, frame, local)  # like a cached property (compare runs several strategies)
    return frame, local


def _layers_to_world(layers: tuple, frame: PartFrame) -> tuple:
    """The layers' planes and points in world coordinates: every layer's points (and planes' origins)
    moved at once, the same values as one layer at a time (:meth:`PartFrame.to_world` is elementwise)."""
    if not layers:
        return ()
    counts = np.cumsum([len(layer.points) for layer in layers])[:-1]
    points = np.split(frame.to_world(np.concatenate([np.asarray(layer.points, np.float64).reshape(-1, 3) for layer in layers])), counts)
    origins = frame.to_world(np.array([layer.plane.origin for layer in layers], dtype=np.float64))
    return tuple(replace(layer, plane=Plane(o, frame.direction_to_world(layer.plane.normal)), points=p)
                 for layer, o, p in zip(layers, origins, points, strict=True))


def _to_world(result: SliceResult, frame: PartFrame, mesh: Mesh, params: SliceParams) -> SliceResult:
    layers = _layers_to_world(result.layers, frame)
    fronts = tuple(f if f.start is None else replace(f, start=frame.plane_to_world(f.start)) for f in result.fronts)
    base = Plane(params.base_origin, params.base_normal)
    unreached = result.unreached
    if result.covered is not None:
        unreached = tuple(unreached_regions(mesh, result.covered, base=base, layers=layers))
    rp = replace(result.params, base_origin=tuple(float(x) for x in params.base_origin),
                 base_normal=tuple(float(x) for x in params.base_normal))
    return replace(result, layers=layers, fronts=fronts, base=base, unreached=unreached, params=rp, mesh=mesh)


def slice_in_part_frame(run: Callable[..., SliceResult], mesh: Mesh, params: SliceParams, **kwargs) -> SliceResult:
    """``run(mesh, params, **kwargs)`` (a strategy) done in the part's frame, its result in world coordinates.

    The layers, fronts' start planes, base plane, parameters and unreached regions
    of the result are those of ``mesh`` where it stands; ``result.mesh`` is ``mesh``.
    An :class:`~nuslice.geometry.exact.ExactMesh` is sliced where it stands.
    """
    if type(mesh) is not Mesh:
        build_caches(mesh)
        return run(mesh, params, **kwargs)
    frame, local = _framed(mesh, params)
    o = frame.to_local(params.base_origin)[0]
    o[2] = 0.0
    lparams = replace(params, base_origin=o, base_normal=np.array([0.0, 0.0, 1.0]))
    return _to_world(run(local, lparams, **kwargs), frame, mesh, params)
