"""The tree's face marks: undo and redo give back exactly the arrays a copy would have kept."""

from __future__ import annotations

import numpy as np

from nuslice.slicing.marks import FaceMarks, OwnerMask


def _state(m: FaceMarks):
    return m.covered.copy(), m.owner.copy(), m.owner_layer.copy()


def _same(a, b) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_undo_and_redo_match_copies():
    rng = np.random.default_rng(0)
    m = FaceMarks(50)
    m.set("covered", rng.integers(0, 50, 10), True)  # before any trial: not logged
    assert m._log is None
    start = _state(m)
    mark = m.begin()
    for k in range(20):
        faces = rng.integers(0, 50, rng.integers(0, 8))  # repeats allowed
        m.set(("covered", "owner", "owner_layer")[k % 3], faces, k % 2 == 0 if k % 3 == 0 else k)
    middle, writes = _state(m), m.since(mark)
    for _ in range(10):
        m.set("owner", rng.integers(0, 50, 5), -1)
    m.undo(mark)
    assert _same(_state(m), start)
    m.redo(writes)
    assert _same(_state(m), middle)
    inner = m.begin()  # a nested trial undoes only its own writes
    m.set("owner_layer", np.arange(50), 7)
    m.undo(inner)
    m.end()
    assert _same(_state(m), middle)
    m.end()
    assert m._log is None


def test_owner_mask_is_the_eager_mask():
    owner = np.array([-1, 0, 3, 2, -1, 5, 3])
    mask = OwnerMask(owner, [3, -1, 0])
    faces = np.array([6, 0, 2, 5, 1])
    assert np.array_equal(mask.take(faces), np.isin(owner, [-1, 0, 3])[faces])
    assert np.array_equal(mask[faces], mask.take(faces))


def test_owner_mask_is_isin_for_every_owner():
    # owners from -1 to beyond every id (fronts started after the mask was made)
    rng = np.random.default_rng(5)
    for _ in range(50):
        owner = rng.integers(-1, 30, size=200)
        ids = [-1, *rng.choice(20, size=int(rng.integers(0, 6)), replace=False).tolist()]
        faces = rng.integers(0, 200, size=90)
        assert np.array_equal(OwnerMask(owner, ids).take(faces), np.isin(owner[faces], ids))
