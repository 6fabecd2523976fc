"""The two-thread helpers (nuslice.parallel): results in chunk order, errors raised, and the
large-mesh kernels that use them give the same values bit for bit on one thread and on two."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from nuslice import parallel
from nuslice.geometry.index import vertex_dots
from nuslice.geometry.mesh import Mesh
from nuslice.io.merging import group_rows
from nuslice.io.prepare import cross_and_nondegenerate
from nuslice.slicing.frame import exact_sum, part_frame


@pytest.fixture
def two_workers(monkeypatch):
    """Two workers whatever the machine (the split itself is what is tested)."""
    monkeypatch.setattr(parallel, "workers", lambda: 2)


def test_for_chunks_order_and_cover(two_workers):
    n = parallel.MIN_ROWS + 12_345
    seen = np.zeros(n, np.int64)
    threads = set()

    def fn(s, e):
        seen[s:e] += 1
        threads.add(threading.get_ident())
        return (s, e)

    out = parallel.for_chunks(fn, n, 1 << 15)
    starts = list(range(0, n, 1 << 15))
    assert out == [(s, min(n, s + (1 << 15))) for s in starts]
    assert (seen == 1).all()  # every row exactly once
    assert len(threads) == 2  # split over the calling thread and one worker


def test_for_chunks_small_and_empty_stay_on_the_calling_thread(two_workers):
    me = threading.get_ident()
    assert parallel.for_chunks(lambda s, e: threading.get_ident(), 1000, 10) == [me] * 100
    assert parallel.for_chunks(lambda s, e: 1, 0, 10) == []


def test_for_chunks_one_worker(monkeypatch):
    monkeypatch.setenv("NUSLICE_WORKERS", "1")
    assert parallel.workers() == 1
    me = threading.get_ident()
    n = 2 * parallel.MIN_ROWS
    assert set(parallel.for_chunks(lambda s, e: threading.get_ident(), n, 1 << 16)) == {me}


@pytest.mark.parametrize("where", ["first", "last"])
def test_for_chunks_raises_the_chunks_error(two_workers, where):
    n = parallel.MIN_ROWS * 2
    bad = 0 if where == "first" else n - 1

    def fn(s, e):
        if s <= bad < e:
            raise ValueError(f"chunk {s}")
        return s

    with pytest.raises(ValueError, match="chunk"):
        parallel.for_chunks(fn, n, 1 << 16)
    # the pool is still usable afterwards
    assert len(parallel.for_chunks(lambda s, e: s, n, 1 << 16)) == len(range(0, n, 1 << 16))


def test_background_result_error_and_no_nested_split(two_workers):
    n = parallel.MIN_ROWS

    def job():  # inside the job, a split stays on its thread
        return set(parallel.for_chunks(lambda s, e: threading.get_ident(), n, 1 << 15))

    b = parallel.Background(job, n)
    inner = b.result()
    assert len(inner) == 1 and threading.get_ident() not in inner

    def fails():
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        parallel.Background(fails, n).result()
    assert parallel.Background(lambda: 7, 10).result() == 7  # small: at once


def _big_mesh() -> Mesh:
    import trimesh

    tm = trimesh.creation.icosphere(subdivisions=7)  # 327,680 faces: above MIN_ROWS
    rng = np.random.default_rng(3)
    v = tm.vertices * 40.0 + rng.normal(scale=1e-3, size=tm.vertices.shape)
    return Mesh(v, tm.faces)


def test_kernels_bitwise_the_same_on_one_and_two_threads(monkeypatch):
    m = _big_mesh()
    assert m.n_faces >= parallel.MIN_ROWS
    rng = np.random.default_rng(5)
    x = rng.normal(size=m.n_faces) * 10.0 ** rng.uniform(-6, 6, size=m.n_faces)
    rows = np.rint(m.vertices.take(m.faces.ravel(), axis=0) * 1e3).astype(np.int64)

    def compute():
        mm = Mesh(m.vertices, m.faces)
        frame = part_frame(mm, np.zeros(3), np.array([0.0, 0.0, 1.0]))
        return {
            "normals": mm.face_normals, "centroids": mm.face_centroids, "areas": mm.face_areas,
            "dots": vertex_dots(mm.vertices, np.array([0.3, -0.5, 0.81])),
            "cross": cross_and_nondegenerate(mm.vertices, mm.faces)[0],
            "ok": cross_and_nondegenerate(mm.vertices, mm.faces)[1],
            "sum": np.array([exact_sum(x)]), "groups": group_rows(rows),
            "frame": np.concatenate([frame.centre, frame.axes.ravel()]),
        }

    monkeypatch.setattr(parallel, "workers", lambda: 2)
    two = compute()
    monkeypatch.setattr(parallel, "workers", lambda: 1)
    one = compute()
    for k in one:
        assert one[k].tobytes() == two[k].tobytes(), k
    # and the grouping is right: each row's first equal row
    first = one["groups"]
    assert (rows[first] == rows).all() and (first <= np.arange(len(rows))).all()


def test_the_worker_takes_the_callers_numpy_error_state(two_workers):
    import warnings

    n = 2 * parallel.MIN_ROWS
    x = np.full(n, np.nan)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning from any chunk would raise
        states = parallel.for_chunks(lambda s, e: (np.geterr()["invalid"], np.rint(x[s:e]).astype(np.int64)[0]), n, 1 << 16)
    assert {st for st, _ in states} == {"ignore"}
    with np.errstate(all="ignore"):
        assert parallel.Background(lambda: np.geterr()["invalid"], parallel.MIN_ROWS).result() == "ignore"


def _split_in_child(n):
    return len(parallel.for_chunks(lambda s, e: s, n, 1 << 16))


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="needs fork")
def test_a_forked_worker_process_does_not_wait_for_the_parents_thread(two_workers):
    """``sweep``'s worker processes are forked after the parent split some work: the child has no
    worker thread, so it must start its own pool (it hung for ever on the inherited one)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    n = 2 * parallel.MIN_ROWS
    parallel.for_chunks(lambda s, e: s, n, 1 << 16)  # the parent's pool and its thread exist now
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork")) as ex:
        assert list(ex.map(_split_in_child, [n, n], timeout=60)) == [len(range(0, n, 1 << 16))] * 2
