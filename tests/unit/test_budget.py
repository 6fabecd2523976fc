"""The memory estimate of a run, and the refusal of a run over its budget."""

from __future__ import annotations

import pytest
import trimesh

import nuslice
from nuslice.errors import ResourceError
from nuslice.geometry import Mesh
from nuslice.defaults import MAX_WORK
from nuslice.slicing.budget import FRONT_FACTOR, PER_LAYER, PER_SAMPLE, check_memory, check_work, estimate_memory


@pytest.fixture(scope="module")
def cube():
    return Mesh.from_trimesh(trimesh.creation.box(extents=(100, 100, 100)))


def test_estimate_follows_the_coarea_formula(cube):
    e = estimate_memory(cube, layer_height=0.1, sampling_distance=0.2, base_normal=(0, 0, 1))
    # four walls of 100 x 100 mm: 1000 layers, each loop 400 mm long, sampled every 0.2 mm; the fronts
    # kept at once hold FRONT_FACTOR layers' samples
    assert e["layers"] == pytest.approx(1000)
    assert e["samples"] == pytest.approx(FRONT_FACTOR * 400 / 0.2)
    tilted = estimate_memory(cube, layer_height=0.1, sampling_distance=0.2, base_normal=(1, 1, 0))
    assert tilted["layers"] == pytest.approx(1000 * 2**0.5)
    # memory grows as 1/H: twice the layers, twice the samples per front
    fine = estimate_memory(cube, layer_height=0.05, sampling_distance=0.1, base_normal=(0, 0, 1))
    assert fine["samples"] == pytest.approx(2 * e["samples"]) and fine["layers"] == pytest.approx(2 * e["layers"])
    assert fine["bytes"] - e["bytes"] == pytest.approx(1000 * PER_LAYER + e["samples"] * PER_SAMPLE)


def test_over_budget_is_refused_with_the_figure(cube):
    with pytest.raises(ResourceError, match=r"about 20\d\.\d MiB .*5000 layers.*more than max_memory \(150\.0 MiB\)"):
        check_memory(cube, layer_height=0.02, sampling_distance=0.02, base_normal=(0, 0, 1), max_memory=150 * 2**20)
    assert check_memory(cube, layer_height=2, sampling_distance=2, base_normal=(0, 0, 1), max_memory=2**30)["layers"] == 50


def test_slice_mesh_refuses_before_slicing(cube):
    calls = []
    with pytest.raises(ResourceError, match="max_memory"):
        nuslice.slice_mesh(cube, layer_height=0.02, min_thickness=0.02, max_thickness=0.02, max_memory=1.5e8,
                           progress=lambda f, n: calls.append(n))
    assert calls == []
    with pytest.raises(ResourceError, match="positive"):
        nuslice.slice_mesh(cube, layer_height=2, min_thickness=2, max_thickness=2, max_memory=-1)


def test_work_is_layers_times_points_per_layer(cube):
    e = estimate_memory(cube, layer_height=0.1, sampling_distance=0.2, base_normal=(0, 0, 1))
    # a mean layer: its loop samples (400 mm / 0.2 mm) plus the faces its plane crosses (the eight
    # wall triangles span the whole height; the top and bottom ones none of it)
    assert e["points_per_layer"] == pytest.approx(400 / 0.2 + 8)
    assert e["work"] == pytest.approx(1000 * (400 / 0.2 + 8))
    # the work grows as 1/(H s): the absurd run of issue 13, refused by default, a normal one not
    absurd = estimate_memory(cube, layer_height=8.7e-4, sampling_distance=8.7e-4, base_normal=(0, 0, 1))
    assert absurd["work"] == pytest.approx((100 / 8.7e-4) * (400 / 8.7e-4 + 8)) and absurd["work"] > 10 * MAX_WORK
    with pytest.raises(ResourceError, match=r"about 5\.3e\+10 loop points \(114943 layers x 4\.6e\+05 points per layer\), more than max_work \(2e\+09\); .*raise max_work"):
        check_work(absurd)
    check_work(absurd, max_work=1e11)  # raised: it passes
    with pytest.raises(ResourceError, match="positive"):
        check_work(e, max_work=0)


def test_a_million_face_part_at_half_a_millimetre_is_within_the_default_work():
    pipe = Mesh.from_trimesh(nuslice.examples.bent_pipe(path_segments=1000, sides=500))
    assert pipe.n_faces > 1_000_000
    e = estimate_memory(pipe, layer_height=0.5, sampling_distance=0.5, base_normal=(0, 0, 1))
    assert e["work"] < MAX_WORK / 100  # 5.8e5 points: far inside the budget


def test_slice_mesh_refuses_an_absurd_run_before_slicing(cube):
    calls = []
    with pytest.raises(ResourceError, match="max_work"):
        nuslice.slice_mesh(cube, layer_height=8.7e-4, min_thickness=8.7e-4, max_thickness=8.7e-4, max_memory=1e11,
                           progress=lambda f, n: calls.append(n))
    assert calls == []
    with pytest.raises(ResourceError, match=r"more than max_work \(10\)"):
        nuslice.slice_mesh(cube, layer_height=10, min_thickness=10, max_thickness=10, max_work=10)
    assert len(nuslice.slice_mesh(cube, layer_height=10, min_thickness=10, max_thickness=10, max_work=1e5).layers) == 10



def test_the_sums_are_the_whole_array_formula():
    """The estimate's height, lateral area and height spans are the formula over all faces, and are kept
    on the mesh for the next estimate along the same direction (the command line's, then the run's)."""
    import numpy as np

    import nuslice.slicing.budget as budget

    pipe = Mesh.from_trimesh(nuslice.examples.bent_pipe())
    for n in (np.array([0.0, 0.0, 1.0]), np.array([0.48, -0.6, 0.64])):
        h = pipe.vertices @ n
        cos = np.clip(pipe.face_normals @ n, -1.0, 1.0)
        lateral = float(pipe.face_areas @ np.sqrt(1.0 - cos * cos))
        hf = h[pipe.faces]
        spans = float((hf.max(axis=1) - hf.min(axis=1)).sum())
        extent, lat, crossed = budget._mesh_sums(pipe, n)
        assert extent == pytest.approx(float(h.max() - h.min()), rel=1e-14)
        assert lat == pytest.approx(lateral, rel=1e-12) and lat > 0
        assert crossed == pytest.approx(spans / extent, rel=1e-12)
        assert budget._mesh_sums(pipe, n) == (extent, lat, crossed) and pipe.__dict__["_budget_sums"][0] == n.tobytes()
