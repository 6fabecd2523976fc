"""The per-face state of a tree of fronts, with an undo log for trial growth.

Which faces some layer covered, which front and which layer first reached each face:
three arrays of one entry per mesh face. Merge steering and the closing re-plan grow
fronts on trial and go back; copying the arrays for that costs O(mesh) per trial.
Here every write goes through :meth:`FaceMarks.set`; while a trial is open the old
values of the faces written are logged, so going back (or forward again to the
best trial) costs what the trial wrote, never the mesh.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FaceMarks", "OwnerMask", "FreshMask"]


class FaceMarks:
    """``covered`` (m,) bool, ``owner`` and ``owner_layer`` (m,) int64 (-1: nobody), with an undo log.

    ``begin()`` opens a trial and returns a mark; ``undo(mark)`` puts every array back
    as it was at the mark; ``since(mark)`` gives the writes made after it, which
    ``redo`` makes again (after an undo); ``end()`` closes the trial (the log is
    dropped when no trial is open). The arrays are never replaced, only written in place.
    """

    def __init__(self, n_faces: int) -> None:
        self.covered = np.zeros(n_faces, bool)
        self.owner = np.full(n_faces, -1, np.int64)
        self.owner_layer = np.full(n_faces, -1, np.int64)
        self._log: list | None = None
        self._depth = 0

    def set(self, name: str, faces: np.ndarray, value) -> None:
        """``self.<name>[faces] = value`` (a scalar), logged while a trial is open."""
        arr = getattr(self, name)
        if self._log is not None:
            faces = np.array(faces, np.int64, copy=True).reshape(-1)
            self._log.append((name, faces, arr[faces], value))
        arr[faces] = value

    def begin(self) -> int:
        self._depth += 1
        if self._log is None:
            self._log = []
        return len(self._log)

    def undo(self, mark: int) -> None:
        log = self._log
        while len(log) > mark:
            name, faces, old, _ = log.pop()
            getattr(self, name)[faces] = old

    def since(self, mark: int) -> list:
        return list(self._log[mark:])

    def redo(self, writes: list) -> None:
        for name, faces, _, value in writes:
            self.set(name, faces, value)

    @property
    def in_trial(self) -> bool:
        """Whether a trial is open (its writes may still be undone)."""
        return self._depth > 0

    def end(self) -> None:
        self._depth -= 1
        if self._depth == 0:
            self._log = None


class OwnerMask:
    """A face mask ``np.isin(owner, ids)`` read lazily: ``take(faces)`` tests only those faces.

    It reads ``owner`` when asked, so it is only equal to the eager mask while the
    owners do not change (one merge plan).
    """

    def __init__(self, owner: np.ndarray, ids) -> None:
        self.owner = owner
        self.ids = np.asarray(sorted(ids), np.int64)
        # owners are -1 or front ids: a table indexed by owner + 1, with a last False entry for
        # owners above every id (a front started later); np.isin's answer without its sort
        self._table = np.zeros(int(self.ids.max(initial=-1)) + 3, bool)
        self._table[self.ids + 1] = True

    def take(self, faces: np.ndarray) -> np.ndarray:
        o = self.owner.take(faces) + 1
        return self._table.take(np.minimum(o, len(self._table) - 1))

    def __getitem__(self, faces: np.ndarray) -> np.ndarray:
        return self.take(np.asarray(faces, np.int64))


class FreshMask:
    """The faces a layer on ``tops`` may walk: all but those an older layer of ``lineage`` deposited.

    ``take(faces)`` is ``base[faces]`` and not (``covered``, first reached by a front of
    ``lineage`` in a layer other than the tops', and not a loop face of the tops),
    read lazily (valid while the marks do not change). A layer's walk starts on its
    tops' loop faces (``Top.seeds``, which straddle the top planes) and goes on
    through material its own fronts have not deposited (the faces the tops' own
    layers first reached include those touching their planes from above). Faces
    another front reached stay walkable: reaching them is how two fronts meet.
    Without it the front that closed the crown of a standing ring (its plane facing
    the other side) walked on into that side's layers and deposited them a second
    time, and the merge walks there ran down the other side to the ring's foot.

    Parameters
    ----------
    marks : FaceMarks
        The tree's face marks (``covered``, ``owner``, ``owner_layer``), read at each ``take``.
    tops : sequence of Top
        The tops the layer rests on: their ``index`` (a draft id or None) and ``seeds``.
    lineage : iterable of int
        The fronts whose deposited faces are closed: the fronts of a merge (for its own walks
        and for the front it starts, ``FrontRun.closed``).
    base : (m,) bool or OwnerMask, optional
        A further limit (a front's ``mask``, a merge's owners), anded in.
    """

    def __init__(self, marks: FaceMarks, tops, lineage, base=None) -> None:
        self.marks, self.base = marks, base
        self.lineage = OwnerMask(marks.owner, lineage)
        self.uids = np.array(sorted({int(t.index) for t in tops if t.index is not None}) or [-2], np.int64)
        self.seeds = np.unique(np.concatenate([np.asarray(t.seeds, np.int64) for t in tops]))

    def take(self, faces: np.ndarray) -> np.ndarray:
        faces = np.asarray(faces, np.int64)
        closed = self.marks.covered.take(faces)
        if closed.any():
            closed &= self.lineage.take(faces)
            ol = self.marks.owner_layer.take(faces)
            for u in self.uids:
                closed &= ol != u
            bad = np.flatnonzero(closed)
            if len(bad) and len(self.seeds):
                f = faces[bad]
                closed[bad] = self.seeds[np.minimum(np.searchsorted(self.seeds, f), len(self.seeds) - 1)] != f
        ok = ~closed
        if self.base is not None:
            ok &= self.base[faces]
        return ok

    def __getitem__(self, faces: np.ndarray) -> np.ndarray:
        return self.take(np.asarray(faces, np.int64))
