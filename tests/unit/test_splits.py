"""Split planes (``slice_mesh(splits=...)``, ``nuslice slice --split``): bodies built in their own directions."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import trimesh

import nuslice
from fixtures import parts as P
from invariants import check_result
from nuslice.cli._common import split_plane
from nuslice.errors import ParameterError
from nuslice.geometry.plane import Plane
from nuslice.geometry.split import split_bodies
from nuslice.metrics import part_metrics

H, A, B = 2.0, 1.0, 3.0
PLATE = Plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
TEE_SPLIT = [((12.0, 0.0, 0.0), (1.0, 0.0, 0.0))]
ARM_SPLITS = [((5.5, 0.0, 0.0), (1.0, 0.0, 0.0)), ((0.0, 0.0, 41.5), (0.0, 0.0, -1.0))]


@pytest.fixture(scope="module")
def tee():
    return P.pipe_tee()


@pytest.fixture(scope="module")
def tee_split(tee):
    return nuslice.slice_mesh(tee, layer_height=H, min_thickness=A, max_thickness=B, splits=TEE_SPLIT)


def _volume(v, f) -> float:
    return float(trimesh.Trimesh(v, f, process=False).volume)


# ---------------------------------------------------------------------- the bodies
def test_bodies_add_up_to_the_part_and_meet_on_the_plane(tee):
    bodies = split_bodies(tee.vertices, tee.faces, PLATE, [Plane(*TEE_SPLIT[0])], tol=1e-6)
    assert [(b.parent, b.split) for b in bodies] == [(None, None), (0, 0)]
    vols = [_volume(b.vertices, b.faces) for b in bodies]
    assert min(vols) > 0
    assert sum(vols) == pytest.approx(float(tee.volume), rel=1e-9)
    for b in bodies:
        t = trimesh.Trimesh(b.vertices, b.faces, process=False)
        assert t.is_watertight and t.is_winding_consistent
        # every internal face lies on the split plane, and only there
        tri = b.vertices[b.faces[b.internal]]
        assert b.internal.any()
        assert np.abs(tri[..., 0] - 12.0).max() < 1e-9
    # the outlet lies beyond the plane, the run on its side of it
    assert bodies[1].vertices[:, 0].min() >= 12.0 - 1e-9
    assert bodies[0].vertices[:, 0].max() <= 12.0 + 1e-9
    # the internal faces of both bodies cover the same area (the contact), facing each other
    a = [float(trimesh.Trimesh(b.vertices, b.faces[b.internal], process=False).area) for b in bodies]
    assert a[0] == pytest.approx(a[1], rel=1e-9)


def test_a_split_never_cuts_a_body_off_its_base():
    post = trimesh.creation.box(bounds=((0, 0, 0), (10, 10, 40)))
    # z <= 20 with its normal down: the part below the plane stands on the plate, so it stays
    with pytest.raises(ParameterError, match="cuts nothing off"):
        split_bodies(post.vertices, post.faces, PLATE, [Plane((0, 0, 20), (0, 0, -1))], tol=1e-6)


def test_a_split_that_misses_the_part_is_refused(tee):
    with pytest.raises(ParameterError, match="cuts nothing off"):
        nuslice.slice_mesh(tee, layer_height=H, min_thickness=A, max_thickness=B, splits=[((80, 0, 0), (1, 0, 0))])


@pytest.mark.parametrize("bad", [[((1, 2), (1, 0, 0))], [((0, 0, 0), (0, 0, 0))], [((0, 0, math.nan), (1, 0, 0))], ["x=3"]])
def test_bad_splits_are_refused_with_a_message(tee, bad):
    with pytest.raises(ParameterError, match="split 0"):
        nuslice.slice_mesh(tee, layer_height=H, min_thickness=A, max_thickness=B, splits=bad)


# ---------------------------------------------------------------------- the joined result
def test_tee_split_passes_every_invariant_and_needs_far_less_support(tee, tee_split):
    r = tee_split
    check_result(r, A, B, H, require_all_sliced=True)
    assert r.summary["bodies"] == 2 and len(r.fronts) == 2
    run, outlet = r.fronts
    assert outlet.parent == run.id and outlet.start is not None
    assert np.allclose(outlet.start.normal, (1, 0, 0)) and np.allclose(outlet.start.origin, (12, 0, 0))
    first = r.layers[outlet.first]
    # the outlet rests on the run: a layer of the run's front, deposited before it
    assert first.parents == (first.parent,) and r.layers[first.parent].front == run.id and first.parent < first.index
    assert all(l.index > max(i for i in range(run.first, run.last + 1)) for l in r.layers if l.front == outlet.id)
    # measured from the split plane: every layer of the outlet is a plane x = const
    for l in r.layers[outlet.first : outlet.last + 1]:
        assert abs(abs(l.plane.normal[0]) - 1.0) < 1e-9
    whole = nuslice.slice_mesh(tee, layer_height=H, min_thickness=A, max_thickness=B)
    ms, mw = part_metrics(r), part_metrics(whole)
    # the surface measured is the part's, not the cuts (internal faces are not surface)
    assert ms.surface_area_mm2 == pytest.approx(mw.surface_area_mm2, rel=1e-6)
    assert ms.unsliced_area_mm2 == 0 and ms.unassigned_area_mm2 == pytest.approx(0, abs=1e-6)
    assert ms.support_area_mm2 <= 0.1 * mw.support_area_mm2
    assert ms.cusp_mean <= 0.5 * mw.cusp_mean


def test_hanging_arm_two_splits_out_and_down():
    tm = P.hanging_arm()
    r = nuslice.slice_mesh(tm, layer_height=H, min_thickness=A, max_thickness=B, splits=ARM_SPLITS)
    check_result(r, A, B, H, require_all_sliced=True)
    assert [f.parent for f in r.fronts] == [None, 0, 1]
    assert np.allclose(r.layers[r.fronts[2].first].plane.normal, (0, 0, -1))  # the leg is built downwards
    whole = nuslice.slice_mesh(tm, layer_height=H, min_thickness=A, max_thickness=B)
    assert part_metrics(r).support_area_mm2 <= 0.1 * part_metrics(whole).support_area_mm2


def test_layers_file_round_trip_keeps_the_metrics(tmp_path, tee, tee_split):
    stl = tmp_path / "tee.stl"
    tee.export(stl)
    r = nuslice.slice_mesh(stl, layer_height=H, min_thickness=A, max_thickness=B, splits=TEE_SPLIT)
    out = tmp_path / "tee.json"
    nuslice.save_layers(r, out)
    d = json.loads(out.read_text())
    assert d["params"]["splits"] == [{"origin": [12.0, 0.0, 0.0], "normal": [1.0, 0.0, 0.0]}]
    assert d["fronts"][1]["start"] == {"origin": [12.0, 0.0, 0.0], "normal": [1.0, 0.0, 0.0]}
    back = nuslice.load_layers(out)
    m0, m1 = part_metrics(r), part_metrics(back, stl)
    assert m1.support_area_mm2 == pytest.approx(m0.support_area_mm2, rel=1e-6, abs=1e-6)
    assert m1.cusp_mean == pytest.approx(m0.cusp_mean, rel=1e-6, abs=1e-9)
    assert m1.surface_area_mm2 == pytest.approx(m0.surface_area_mm2, rel=1e-9)
    # the view of the file draws the bodies and the same support facets
    from nuslice.viz._support import support_summary

    mesh = nuslice.metrics.mesh_for_layers(back, out)[0]
    _, area = support_summary(back, mesh)
    assert area == pytest.approx(m0.support_area_mm2, rel=1e-6, abs=1e-6)
    html = tmp_path / "tee.html"
    nuslice.viz.write_html(back, html, mesh=mesh)
    assert html.stat().st_size > 0


def test_no_splits_is_the_plain_slicing(tee):
    a = nuslice.slice_mesh(tee, layer_height=H, min_thickness=A, max_thickness=B, splits=[])
    b = nuslice.slice_mesh(tee, layer_height=H, min_thickness=A, max_thickness=B)
    assert len(a.layers) == len(b.layers) and a.internal is None and "splits" not in a.params
    assert all(np.array_equal(x.points, y.points) for x, y in zip(a.layers, b.layers, strict=True))


# ---------------------------------------------------------------------- the command line
@pytest.mark.parametrize(("text", "want"), [
    ("x=12", ((12.0, 0.0, 0.0), (1.0, 0.0, 0.0))),
    ("-z=41.5", ((0.0, 0.0, 41.5), (0.0, 0.0, -1.0))),
    ("+Y=-3", ((0.0, -3.0, 0.0), (0.0, 1.0, 0.0))),
    ("1,2,3,0,0,2", ((1.0, 2.0, 3.0), (0.0, 0.0, 2.0))),
])
def test_split_plane_parser(text, want):
    assert split_plane(text) == want


@pytest.mark.parametrize("text", ["q=3", "x=", "x=nan", "1,2,3", "1,2,3,0,0,0", "a,b,c,d,e,f", "autox"])
def test_split_plane_parser_refuses(text):
    import argparse

    with pytest.raises(argparse.ArgumentTypeError, match="AXIS=VALUE"):
        split_plane(text)


def test_cli_slice_with_splits_then_report_and_paths(tmp_path, capsys):
    from nuslice.cli.main import main

    stl, out = tmp_path / "arm.stl", tmp_path / "arm.json"
    P.hanging_arm().export(stl)
    assert main(["-q", "slice", str(stl), "-o", str(out), "-H", "2", "-A", "1", "-B", "3", "--split", "x=5.5", "--split=-z=41.5"]) == 0
    d = json.loads(out.read_text())
    assert [f["parent"] for f in d["fronts"]] == [None, 0, 1] and len(d["params"]["splits"]) == 2
    capsys.readouterr()
    assert main(["report", str(out), "--format", "json"]) == 0
    row = json.loads(capsys.readouterr().out)
    whole = part_metrics(nuslice.slice_mesh(stl, layer_height=H, min_thickness=A, max_thickness=B))
    assert row["support_area_mm2"] <= 0.1 * whole.support_area_mm2 and row["unsliced_area_mm2"] == 0
    paths = tmp_path / "arm.paths.json"
    assert main(["-q", "paths", str(out), "-o", str(paths), "--width", "3"]) == 0
    assert json.loads(paths.read_text())["summary"]["layers_with_paths"] == len(d["layers"])
    # a split that cuts nothing: a clear error, exit status 2, no file
    bad = tmp_path / "bad.json"
    assert main(["-q", "slice", str(stl), "-o", str(bad), "-H", "2", "-A", "1", "-B", "3", "--split", "x=80"]) == 2
    assert "cuts nothing off" in capsys.readouterr().err and not bad.exists()


# ---------------------------------------------------------------------- splits="auto"
def test_auto_finds_the_tee_outlet_plane(tee):
    r = nuslice.slice_mesh(tee, layer_height=H, min_thickness=A, max_thickness=B, splits="auto")
    check_result(r, A, B, H, require_all_sliced=True)
    (plane,) = r.params["splits"]
    assert plane["normal"] == [1.0, 0.0, 0.0]
    # the nearest plane that cuts the outlet off: just beyond the run's radius (12 mm)
    assert 12.0 < plane["origin"][0] < 12.0 + 0.2 * H
    kept = [t for t in r.summary["auto_splits"] if t["kept"]]
    assert len(kept) == 1 and kept[0]["origin"] == plane["origin"]
    whole = part_metrics(nuslice.slice_mesh(tee, layer_height=H, min_thickness=A, max_thickness=B))
    assert part_metrics(r).support_area_mm2 <= 0.1 * whole.support_area_mm2


def test_auto_cuts_the_arm_off_then_its_leg_downwards():
    r = nuslice.slice_mesh(P.hanging_arm(), layer_height=H, min_thickness=A, max_thickness=B, splits="auto")
    check_result(r, A, B, H, require_all_sliced=True)
    normals = [p["normal"] for p in r.params["splits"]]
    assert normals == [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]
    assert part_metrics(r).support_area_mm2 <= 0.01 * part_metrics(r).surface_area_mm2


def test_auto_keeps_the_plain_slicing_when_no_split_helps():
    cyl = trimesh.creation.cylinder(radius=10, height=30, sections=48)
    cyl.apply_translation((0, 0, 15))
    a = nuslice.slice_mesh(cyl, layer_height=H, min_thickness=A, max_thickness=B, splits="auto")
    b = nuslice.slice_mesh(cyl, layer_height=H, min_thickness=A, max_thickness=B)
    assert a.summary["auto_splits"] == [] and "splits" not in a.params
    assert len(a.layers) == len(b.layers)
    assert all(np.array_equal(x.points, y.points) for x, y in zip(a.layers, b.layers, strict=True))


def test_auto_is_the_only_word_accepted(tee):
    with pytest.raises(ParameterError, match="'auto'"):
        nuslice.slice_mesh(tee, layer_height=H, min_thickness=A, max_thickness=B, splits="automatic")


def test_cli_auto_alone(tmp_path, capsys):
    from nuslice.cli.main import main

    stl = tmp_path / "tee.stl"
    P.pipe_tee().export(stl)
    assert main(["-q", "slice", str(stl), "-o", str(tmp_path / "a.json"), "-H", "2", "-A", "1", "-B", "3", "--split", "auto", "--split", "x=3"]) == 2
    assert "give it alone" in capsys.readouterr().err
    out = tmp_path / "t.json"
    assert main(["-q", "slice", str(stl), "-o", str(out), "-H", "2", "-A", "1", "-B", "3", "--split", "auto"]) == 0
    d = json.loads(out.read_text())
    assert len(d["params"]["splits"]) == 1 and d["summary"]["auto_splits"]


def _internal_area(b) -> float:
    return float(trimesh.Trimesh(b.vertices, b.faces[b.internal], process=False).area)


def test_a_split_along_a_face_of_the_part_moves_past_it():
    # a deck on two posts, split along the deck's underside: the plane moves just above it, so the
    # span's underside stays surface of body 0 (it needs support whatever the split) and every
    # face on the plane is a cut (the deck's whole section rests on body 0's thin skin)
    m = trimesh.boolean.union([trimesh.creation.box(bounds=((0, 0, 0), (10, 10, 40))), trimesh.creation.box(bounds=((40, 0, 0), (50, 10, 40))),
                               trimesh.creation.box(bounds=((0, 0, 40), (50, 10, 48)))], engine="manifold")
    bodies = split_bodies(m.vertices, m.faces, PLATE, [Plane((0, 0, 40), (0, 0, 1))], tol=1e-6)
    assert len(bodies) == 2
    z0 = float(bodies[1].base.origin[2])
    assert 40.0 < z0 < 40.01
    assert [_internal_area(b) for b in bodies] == [pytest.approx(500.0), pytest.approx(500.0)]
    b0 = bodies[0]
    tri = b0.vertices[b0.faces]
    under = np.all(np.abs(tri[..., 2] - 40.0) < 1e-9, axis=1) & (np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 2] < 0)
    assert not (under & b0.internal).any()
    assert float(trimesh.Trimesh(b0.vertices, b0.faces[under], process=False).area) == pytest.approx(300.0)
    # an arm cut off at the post's face: the cut moves just past the face, its section is the contact
    post = trimesh.creation.box(bounds=((0, 0, 0), (10, 10, 40)))
    arm = trimesh.creation.box(bounds=((5, 0, 30), (40, 10, 40)))
    m = trimesh.boolean.union([post, arm], engine="manifold")
    bodies = split_bodies(m.vertices, m.faces, PLATE, [Plane((10, 0, 0), (1, 0, 0))], tol=1e-6)
    assert [_internal_area(b) for b in bodies] == [pytest.approx(100.0), pytest.approx(100.0)]


def test_a_split_may_not_cut_away_what_an_earlier_body_rests_on():
    post = trimesh.creation.box(bounds=((0, 0, 0), (10, 10, 40)))
    arm = trimesh.creation.box(bounds=((5, 0, 30), (40, 10, 40)))
    m = trimesh.boolean.union([post, arm], engine="manifold")
    # the arm first, then a plane through the post above the arm's root, normal up: the piece above
    # z = 35 of the post holds the arm's contact (x = 10, z 30..40)
    with pytest.raises(ParameterError, match="earlier split's cut"):
        split_bodies(m.vertices, m.faces, PLATE, [Plane((10, 0, 0), (1, 0, 0)), Plane((0, 0, 35), (0, 0, 1))], tol=1e-6)


@pytest.mark.parametrize("kw", [{"strategy": "uniform"}, {"strategy": "adaptive"}, {"strategy": "crown"}, {"fronts": "single"}])
def test_every_strategy_slices_the_bodies(tee, kw):
    r = nuslice.slice_mesh(tee, layer_height=H, min_thickness=A, max_thickness=B, splits=TEE_SPLIT, **kw)
    check_result(r, A, B, H, require_all_sliced=True)
    assert r.summary["bodies"] == 2 and r.fronts[-1].start is not None


@pytest.mark.parametrize("splits", [TEE_SPLIT, "auto"])
def test_an_open_part_cannot_be_split(splits):
    box = trimesh.creation.box(bounds=((0, 0, 0), (20, 20, 20)))
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-1], process=False)
    with pytest.raises(ParameterError, match="closed part"):
        nuslice.slice_mesh(open_box, layer_height=H, min_thickness=A, max_thickness=B, allow_open=True, splits=splits)
