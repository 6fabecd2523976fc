"""The fast layers-file writer gives the very bytes of the plain one (``json.dumps`` of the cleaned dict)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import nuslice
from nuslice.io import layers_file as lf


def _plain(result) -> str:
    return json.dumps(lf._clean(lf.result_to_dict(result)), separators=(",", ":"), allow_nan=False)


@pytest.mark.parametrize("part", ["bent_pipe", "collector"])
@pytest.mark.parametrize("strategy,window", [("gauss-fit", (1.0, 3.0)), ("uniform", (2.0, 2.0)), ("adaptive", (1.0, 3.0))])
def test_same_bytes_as_the_plain_writer(part, strategy, window, tmp_path):
    r = nuslice.slice_mesh(nuslice.examples.get(part), layer_height=2.0, min_thickness=window[0], max_thickness=window[1], strategy=strategy)
    text = lf.dumps(r)
    assert text == _plain(r)
    p = tmp_path / "r.layers.json"
    nuslice.save_layers(r, p)
    assert p.read_bytes() == _plain(r).encode("utf-8")


def test_non_finite_values_and_numpy_scalars_take_the_general_path():
    import trimesh

    r = nuslice.slice_mesh(trimesh.creation.cylinder(radius=10, height=12, sections=32), layer_height=2, min_thickness=1, max_thickness=3)
    first = r.layers[0]
    th = np.array(first.thickness, dtype=float)
    th[0] = np.nan
    pts = np.array(first.points)
    pts[1, 0] = -0.0
    bad = dataclasses.replace(first, thickness=th, points=pts)
    summary = {**r.summary, "extra": np.float64(np.inf), "count": np.int64(3), "flag": np.bool_(True)}
    r2 = dataclasses.replace(r, layers=(bad, *r.layers[1:]), summary=summary)
    text = lf.dumps(r2)
    assert text == _plain(r2)
    d = json.loads(text)
    assert d["layers"][0]["loops"][0]["thickness"][0] is None and d["summary"]["extra"] is None


# ---------------------------------------------------------------- the bulk number formatter
def _reference_arrays(values, groups, row):
    shaped = values.reshape(-1, 3) if row == 3 else values
    return [json.dumps(shaped[a:b].tolist(), separators=(",", ":")) for a, b in zip(groups[:-1], groups[1:], strict=True)]


_SPECIAL = [0.0, -0.0, 1e-7, -1e-7, 5e-7, -5e-7, 1e-6, -1e-6, 1.2e-5, 9.9e-5, -9.99999e-5, 1e-4, 0.0001004, 0.5, 1.0, -3.0,
            999.9999995, 1000.0, 123456.1234565, 999999.9999994, 1e6, 12345678.5, 999999999.4, -999999999.4]


@pytest.mark.parametrize("seed", range(40))
def test_bulk_numbers_are_the_encoders_text(seed, monkeypatch):
    import nuslice.io.floattext as floattext
    from nuslice.io.floattext import json_arrays

    if seed % 5 == 4:  # values made in chunks (two threads for many values): chunk boundaries anywhere
        monkeypatch.setattr(floattext, "_CHUNK", int(np.random.default_rng(seed).integers(1, 9)))
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 80))
    kind = seed % 4
    if kind == 0:
        x = rng.normal(scale=10.0 ** rng.uniform(-8, 8), size=3 * n)
    elif kind == 1:
        x = rng.integers(-30, 30, size=3 * n) * 10.0 ** float(rng.integers(-7, 4))
    elif kind == 2:
        x = rng.choice(_SPECIAL, size=3 * n) * rng.choice([1.0, -1.0], size=3 * n)
    else:
        x = rng.uniform(-1, 1, size=3 * n) * 10.0 ** rng.integers(-7, 9, size=3 * n)
    values = np.round(x, 6)
    cuts = np.sort(rng.integers(0, n + 1, size=int(rng.integers(0, 6))))
    groups = np.concatenate([[0], cuts, [n]])
    assert json_arrays(values, groups, 3) == _reference_arrays(values, groups, 3)
    assert json_arrays(values[:n], groups, 1) == _reference_arrays(values[:n], groups, 1)


def test_bulk_numbers_refuse_what_they_cannot_write():
    from nuslice.io.floattext import json_arrays

    g = np.array([0, 2])
    assert json_arrays(np.array([1.0, np.nan]), g, 1) is None
    assert json_arrays(np.array([1.0, 1e9]), g, 1) is None
    assert json_arrays(np.array([1.0, -np.inf]), g, 1) is None


def test_far_coordinates_and_a_marker_in_the_input_take_the_encoders_path():
    """Coordinates of 1e9 mm or more, or a NUL string among the recorded values: the same bytes all the same."""
    import trimesh

    r = nuslice.slice_mesh(trimesh.creation.cylinder(radius=10, height=12, sections=32), layer_height=2, min_thickness=1, max_thickness=3)
    first = r.layers[0]
    far = dataclasses.replace(first, points=np.array(first.points) + [2e9, 0.0, 0.0])
    r2 = dataclasses.replace(r, layers=(far, *r.layers[1:]))
    assert lf.dumps(r2) == _plain(r2)
    r3 = dataclasses.replace(r, input={**r.input, "file": "a\x00b", "note": "\x00"})
    assert lf.dumps(r3) == _plain(r3)
