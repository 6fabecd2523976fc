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
    if mesh.n_faces >= 1000:  # a prefilter: far fewer than all faces (tiny meshes: blocks span several sides)
        assert total < len(dirs) * mesh.n_faces / 2
