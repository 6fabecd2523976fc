"""The normal cones of the index blocks never lose a face facing down (the flat-underside hint's prefilter)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from nuslice import examples
from nuslice.defaults import FLAT_DEG
from nuslice.geometry import Mesh
from nuslice.slicing.hints import _facing_down


@pytest.mark.parametrize("name", ["sphere", "collector", "box"])
def test_every_face_facing_down_is_a_candidate(name):
    tm = {"sphere": trimesh.creation.icosphere(subdivisions=3), "collector": examples.collector(),
          "box": trimesh.creation.box(extents=(8.0, 6.0, 4.0)).subdivide().subdivide()}[name]
    mesh = Mesh.from_trimesh(tm)
    rng = np.random.default_rng(3)
    dirs = rng.normal(size=(40, 3))
    # directions exactly opposite to some faces' normals (flat faces under a plane), and random ones
    dirs = np.concatenate([dirs / np.linalg.norm(dirs, axis=1)[:, None], -mesh.face_normals[rng.integers(0, mesh.n_faces, 20)]])
    lim = -np.cos(np.radians(FLAT_DEG))
    total = 0
    for n in dirs:
        want = np.flatnonzero(mesh.face_normals @ n <= lim)
        got = _facing_down(mesh, n)
        assert np.isin(want, got).all()
        assert len(np.unique(got)) == len(got) and (got >= 0).all()
        total += len(got)
    assert total > 0
    if mesh.n_faces >= 1000:  # a prefilter: far fewer than all faces (tiny meshes: blocks span several sides)
        assert total < len(dirs) * mesh.n_faces / 2


def test_degenerate_faces_and_cancelling_normals():
    """Zero normals stay out of a cone; a block whose normals cancel reaches every direction."""
    # a flat square in two opposite windings (normals cancel in its block), a sliver with a zero
    # normal, and a face facing down
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0], [0, 0, -1], [1, 0, -1], [0, 1, -1.0]])
    f = np.array([[0, 1, 2], [0, 2, 1], [4, 5, 6], [7, 9, 8]])
    mesh = Mesh(v, f, closed=False)
    assert np.all(mesh.face_normals[2] == 0)
    lim = -np.cos(np.radians(FLAT_DEG))
    for n in (np.array([0, 0, 1.0]), np.array([0, 0, -1.0]), np.array([1.0, 0, 0])):
        want = np.flatnonzero(mesh.face_normals @ n <= lim)
        assert np.isin(want, _facing_down(mesh, n)).all()


def test_the_band_keeps_every_face_facing_down_inside_it():
    """With many blocks facing down (a large flat underside), the candidates are limited to the
    window's band, and still hold every face facing down whose centroid lies in the band."""
    from nuslice.geometry import Plane

    tm = trimesh.creation.box(extents=(8.0, 6.0, 4.0))
    for _ in range(4):
        tm = tm.subdivide()
    mesh = Mesh.from_trimesh(tm)
    n = np.array([0.0, 0.0, 1.0])
    lim = -np.cos(np.radians(FLAT_DEG))
    for z0 in (-3.0, -2.5, -1.0, 1.5):  # the bottom (z = -2) in the band [z0 + 1, z0 + 3] or not
        lower, upper = Plane(np.array([0, 0, z0 + 1.0]), n), Plane(np.array([0, 0, z0 + 3.0]), n)
        got = _facing_down(mesh, n, band=(lower, upper, 1e-9))
        h = mesh.face_centroids[:, 2]
        want = np.flatnonzero((mesh.face_normals @ n <= lim) & (h >= z0 + 1.0 - 1e-9) & (h <= z0 + 3.0 + 1e-9))
        assert np.isin(want, got).all()
        assert len(got) <= len(_facing_down(mesh, n))
    assert len(_facing_down(mesh, n, band=(Plane(np.array([0, 0, 1.0]), n), Plane(np.array([0, 0, 1.5]), n), 1e-9))) == 0


def test_the_band_is_the_cones_blocks_within_the_band(monkeypatch):
    """With a band, the candidates are the faces of the blocks both tests pass (the band tested first),
    and the cones built in chunks of blocks are those built in one chunk, bit for bit."""
    import nuslice.slicing.hints as hints
    from nuslice.geometry import Plane
    from nuslice.geometry.index import vertex_dots

    mesh = Mesh.from_trimesh(examples.collector())
    index = mesh.face_index
    axis, reach = hints._normal_cones(mesh)
    for chunk in (1, 5):
        index.__dict__.pop("_normal_cones")
        monkeypatch.setattr(hints, "_CONE_CHUNK", chunk)
        a2, r2 = hints._normal_cones(mesh)
        assert np.array_equal(a2, axis) and np.array_equal(r2, reach)
    assert not axis.flags.writeable and not reach.flags.writeable
    rng = np.random.default_rng(5)
    lo, hi = mesh.bounds
    for _ in range(30):
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        o = lo + rng.random(3) * (hi - lo)
        lower, upper = Plane(o, n), Plane(o + 2.0 * n, n)
        band = index.between_blocks(lower, upper, pad=1e-9)
        cone = np.flatnonzero(vertex_dots(axis, -n) >= reach)
        want = index.faces_of(np.intersect1d(cone, band))
        assert np.array_equal(hints._facing_down(mesh, n, band=(lower, upper, 1e-9)), want)
