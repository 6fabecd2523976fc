"""The part's frame (nuslice.slicing.frame): attached to the part, independent of the face order."""

from __future__ import annotations

import numpy as np
import trimesh

from nuslice.geometry import Mesh
from nuslice.slicing.frame import exact_sum, part_frame


def _part() -> Mesh:
    # an L-shaped prism: no symmetry, distinct principal axes, a non-zero skew
    a = trimesh.creation.box(extents=(40, 10, 8))
    b = trimesh.creation.box(extents=(10, 30, 8))
    b.apply_translation((15, 10, 0))
    return Mesh.from_trimesh(trimesh.boolean.union([a, b], engine="manifold"))


def _rotation(seed: int) -> np.ndarray:
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def test_exact_sum_is_independent_of_the_order_of_its_terms():
    x = np.random.default_rng(0).normal(size=10_001) * np.logspace(-8, 8, 10_001)
    s = exact_sum(x)
    for seed in range(5):
        assert exact_sum(np.random.default_rng(seed).permutation(x)) == s  # bit for bit
    assert abs(s - float(np.sum(x.astype(np.longdouble)))) <= 1e-15 * np.abs(x).sum()


def test_frame_moves_with_the_part_and_ignores_the_face_order():
    m = _part()
    o, n = m.vertices[np.argmin(m.vertices[:, 2])], np.array([0.0, 0.0, 1.0])
    f0 = part_frame(m, o, n)
    assert np.allclose(f0.axes @ f0.axes.T, np.eye(3), atol=1e-15) and np.linalg.det(f0.axes) > 0
    local = f0.to_local(m.vertices)
    assert np.abs(f0.to_world(local) - m.vertices).max() < 1e-12
    assert np.array_equal(local[:, 2], m.vertices[:, 2] - o[2])  # z exact for a base normal along a world axis
    # renumbered faces and vertices: the same frame, bit for bit
    rng = np.random.default_rng(1)
    pv = rng.permutation(len(m.vertices))
    f2 = np.argsort(pv)[m.faces][rng.permutation(m.n_faces)]
    fr = part_frame(Mesh(m.vertices[pv], f2), o, n)
    assert np.array_equal(fr.axes, f0.axes) and np.array_equal(fr.centre, f0.centre)
    # a rigid motion moves the frame with the part: the same local coordinates to rounding
    for seed in range(3):
        R, t = _rotation(seed), np.random.default_rng(seed).normal(size=3) * 50
        mm = Mesh(m.vertices @ R.T + t, m.faces)
        fm = part_frame(mm, R @ o + t, R @ n)
        assert np.abs(fm.axes - f0.axes @ R.T).max() < 1e-12
        assert np.abs(fm.to_local(mm.vertices) - local).max() < 1e-11 * m.scale


def test_the_cheap_skew_has_the_sign_of_the_pow_sum():
    """``_skew_sign`` (``x * x * x``, the ``pow`` sum only near zero) decides as ``exact_sum(a * x ** 3)``,
    also on mirror-symmetric terms whose sum is rounding noise or exactly zero."""
    from nuslice.slicing.frame import _skew_sign

    rng = np.random.default_rng(9)
    for trial in range(300):
        x = rng.normal(size=int(rng.integers(1, 3000))) * 10 ** rng.uniform(-3, 3)
        a = rng.uniform(0.1, 1, size=len(x))
        if trial % 3 == 1:  # mirror images within rounding: a sum of rounding noise
            x, a = np.concatenate([x, -x * (1 + rng.normal(size=len(x)) * 1e-15)]), np.concatenate([a, a])
        elif trial % 3 == 2:  # exact mirror images: the sum is zero, the pow sum decides
            x, a = np.concatenate([x, -x]), np.concatenate([a, a])
        ref = exact_sum(a * x**3)
        got = _skew_sign(x, a)
        assert (got >= 0) == (ref >= 0), trial
        if trial % 3 == 2:
            assert got == ref  # (the pow sum itself: near zero, within its remainders)


def test_local_coordinates_in_chunks_are_the_elementwise_definition(monkeypatch):
    """``to_local`` (chunked, written in place) gives the bits of ``vertex_dots`` of the shifted points,
    and ``exact_sum`` working in the caller's buffer gives the sum of a copy."""
    import nuslice.slicing.frame as frame
    from nuslice.geometry.index import vertex_dots

    m = _part()
    f = part_frame(m, m.vertices[0], np.array([0.0, 0.6, 0.8]))
    p = np.random.default_rng(4).normal(size=(1001, 3)) * 50
    d = p - f.centre
    want = np.stack([vertex_dots(d, f.axes[0]), vertex_dots(d, f.axes[1]), vertex_dots(p - f.origin, f.axes[2])], axis=1)
    turned = np.stack([vertex_dots(p, f.axes[i]) for i in range(3)], axis=1)
    for chunk in (frame._TURN_CHUNK, 7):
        monkeypatch.setattr(frame, "_TURN_CHUNK", chunk)
        assert np.array_equal(f.to_local(p).view(np.uint64), want.view(np.uint64))
        assert np.array_equal(frame._turned(p, f.axes).view(np.uint64), turned.view(np.uint64))
    x = p[:, 0] * np.logspace(-6, 6, len(p))
    s = exact_sum(x)
    y = x.copy()
    assert exact_sum(y, overwrite=True) == s and not np.array_equal(y, x)  # the buffer took the remainders
    assert exact_sum(x[::2], overwrite=True) == exact_sum(x[::2].copy())  # (a strided view is copied)


def test_layers_move_to_the_world_as_one_at_a_time():
    """The layers' points and planes moved all at once are those moved layer by layer, bit for bit."""
    import nuslice
    from nuslice.slicing.frame import _layers_to_world

    m = _part()
    r = nuslice.slice_mesh(m, layer_height=2, min_thickness=1, max_thickness=3, base_normal=(0.1, 0.0, 1.0))
    f = part_frame(m, m.vertices[0], np.array([0.0, 0.6, 0.8]))
    moved = _layers_to_world(r.layers, f)
    assert len(moved) == len(r.layers) > 3 and _layers_to_world((), f) == ()
    for a, b in zip(moved, r.layers, strict=True):
        assert np.array_equal(a.points, f.to_world(b.points)) and a.points.shape == b.points.shape
        want = f.plane_to_world(b.plane)
        assert np.array_equal(a.plane.origin, want.origin) and np.array_equal(a.plane.normal, want.normal)
        assert np.array_equal(a.offsets, b.offsets) and a.index == b.index
