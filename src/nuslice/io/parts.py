"""Finding the part behind a comparison or a layers file.

``example:NAME`` names a built-in part (:func:`nuslice.examples.get`); anything
else is a mesh file. A layers file records its input as ``input.file`` and
``input.sha256`` (of the file's bytes, or for an in-memory mesh of its vertex and
face arrays); :func:`mesh_for_layers` finds that mesh again and checks it.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from ..defaults import CHORD_TOL
from ..examples import brep
from ..examples import get as get_example
from ..errors import LayersFileError, MeshError
from ..geometry.mesh import Mesh
from ..geometry.exact import ExactMesh
from .cad import require_ocp, shape_to_mesh
from .formats import load_file
from .mesh_io import prepare_mesh

__all__ = ["BREP_EXAMPLES", "EXAMPLE_PREFIX", "as_mesh", "file_sha256", "load_part", "mesh_for_layers", "recorded_mesh_paths"]

EXAMPLE_PREFIX = "example:"
#: Example parts built as B-Reps (need the ``cad`` extra): ``example:bent_pipe_brep``, ``example:collector_brep``.
BREP_EXAMPLES = ("bent_pipe_brep", "collector_brep")


def as_mesh(mesh_or_path, *, allow_open: bool = False, chord_tol: float | None = None, digest: bool = True) -> tuple[Mesh, dict]:
    """Turn a path, a :class:`trimesh.Trimesh` or a :class:`Mesh` into a prepared Mesh and input info.

    A path may name a mesh, a CAD part (STEP, IGES, BREP: read exactly, to
    ``chord_tol``) or a Rhino file (see :func:`nuslice.io.formats.load_file`).
    ``digest=False`` leaves the ``sha256`` of an in-memory mesh out (``None``) for a
    caller that records its own (the command line gives the file's): hashing the
    arrays of a million faces takes 0.05 to 0.07 s.

    Raises
    ------
    MeshError
        An unreadable, empty or non-finite mesh, or an open one without ``allow_open``.
    """
    if isinstance(mesh_or_path, (str, Path)):
        return load_file(mesh_or_path, allow_open=allow_open, chord_tol=chord_tol)
    if isinstance(mesh_or_path, Mesh):
        m = mesh_or_path
        if m.n_faces == 0:
            raise MeshError("the mesh has no triangles")
        if not np.all(np.isfinite(m.vertices)):
            raise MeshError("the mesh has vertices with NaN or infinite coordinates")
        # a Mesh built by hand is checked, not trusted: closed means every edge has two faces
        closed = m.closed and bool(np.all(m.edge_face_count == 2))
        if not closed and not allow_open:
            raise MeshError(
                f"the mesh is not closed ({m.boundary_edge_count} boundary edges); pass allow_open=True "
                "to slice it as an open surface"
            )
        if closed != m.closed:
            exact = getattr(m, "exact", None)
            m = Mesh(m.vertices, m.faces, closed=closed) if exact is None else ExactMesh(m.vertices, m.faces, closed=closed, exact=exact)
    else:
        m = prepare_mesh(mesh_or_path, allow_open=allow_open)
    h = m.content_sha256 if digest else None  # cached on the frozen mesh: re-slicing a loaded mesh does not re-hash it
    return m, {"file": None, "sha256": h, "faces": m.n_faces}


def load_part(spec, *, allow_open: bool = False, chord_tol: float | None = None):
    """Load a mesh or CAD file or build an example part.

    Parameters
    ----------
    spec : str, Path, trimesh.Trimesh or Mesh
        A mesh, CAD or Rhino file (see :func:`nuslice.io.formats.load_file`),
        ``"example:bent_pipe"`` / ``"example:collector"``,
        ``"example:bent_pipe_brep"`` (the bent pipe as a B-Rep, sliced exactly), or
        a mesh already in memory.
    allow_open : bool
        Accept a mesh that is not closed.
    chord_tol : float, optional
        Chord tolerance (mm) of a CAD part (default ``defaults.CHORD_TOL``).

    Returns
    -------
    mesh : Mesh
    info : dict
        ``{"file", "sha256", "faces"}``; ``file`` is ``spec`` for an example.

    Raises
    ------
    MeshError
        Missing or unreadable file, open mesh.
    ParameterError
        Unknown example.
    """
    if not isinstance(spec, (str, Path)):
        return as_mesh(spec, allow_open=allow_open)  # a trimesh.Trimesh or a Mesh
    s = str(spec)
    if s.startswith(EXAMPLE_PREFIX) and s[len(EXAMPLE_PREFIX) :] in BREP_EXAMPLES:
        return _brep_example(s, chord_tol)
    if s.startswith(EXAMPLE_PREFIX):
        mesh, info = as_mesh(get_example(s[len(EXAMPLE_PREFIX) :]), allow_open=allow_open)
        return mesh, {**info, "file": s}
    return load_file(s, allow_open=allow_open, chord_tol=chord_tol)


def _brep_example(spec: str, chord_tol: float | None):
    require_ocp(f"the example {spec}")
    mesh = shape_to_mesh(brep(spec[len(EXAMPLE_PREFIX) :]), chord_tol=chord_tol or CHORD_TOL, name=spec)
    tol = mesh.exact.chord_tol
    return mesh, {"file": spec, "sha256": mesh.content_sha256, "faces": mesh.n_faces, "chord_tol": tol, "tessellation_tol": tol}


def recorded_mesh_paths(result, layers_path=None) -> list[Path]:
    """The existing files :func:`mesh_for_layers` would try for ``result``'s ``input.file``.

    As recorded (relative to where it was sliced from), then beside the layers
    file. Empty for an example part or an in-memory mesh. Commands pass these
    as inputs to :func:`nuslice.io.outputs.check_output`.
    """
    recorded = (result.input or {}).get("file")
    if not isinstance(recorded, str) or not recorded or recorded.startswith(EXAMPLE_PREFIX):
        return []
    p = Path(recorded)
    paths = [p]
    if layers_path is not None:
        here = Path(layers_path).parent
        paths += [here / p.name] if p.is_absolute() else [here / p, here / p.name]
    return [q for q in dict.fromkeys(paths) if q.is_file()]


def mesh_for_layers(result, layers_path=None, *, mesh=None, allow_open: bool = True):
    """The mesh a layers file was sliced from.

    Parameters
    ----------
    result : SliceResult
        As read by :func:`nuslice.load_layers`.
    layers_path : str or Path, optional
        Where the layers file is: a relative ``input.file`` is also looked for
        next to it.
    mesh : str or Path, optional
        Use this mesh file (or ``example:NAME``) instead of ``input.file``; a
        sha256 differing from ``input.sha256`` is then only reported.
    allow_open : bool
        Accept an open mesh (default True: it was sliced already).

    Returns
    -------
    mesh : Mesh
    note : str or None
        A warning to show (an explicitly given mesh that differs from the
        recorded one), else ``None``.

    Raises
    ------
    LayersFileError
        No mesh recorded and none given.
    MeshError
        The recorded file is missing, or its sha256 no longer matches
        ``input.sha256`` (checked before the file is parsed).
    """
    want = result.input.get("sha256")
    tess = result.input.get("tessellation_tol")  # a CAD part: tessellate it as when it was sliced
    if mesh is not None:
        m, info = load_part(mesh, allow_open=allow_open, chord_tol=tess)
        note = None
        if want and info.get("sha256") != want:
            note = f"{mesh} is not the mesh recorded in the layers file (sha256 differs); metrics may be meaningless"
        return m, note
    recorded = result.input.get("file")
    if not recorded:
        raise LayersFileError("the layers file does not name its mesh (it was sliced from an in-memory mesh)", hint="pass mesh=")
    if str(recorded).startswith(EXAMPLE_PREFIX):
        candidates = [str(recorded)]
    else:
        candidates = [str(q) for q in recorded_mesh_paths(result, layers_path)]
        if not candidates:
            raise MeshError(f"the mesh named in the layers file was not found: {recorded}", hint="pass mesh=")
    first = None
    for c in candidates:
        # a file is hashed before it is parsed: a file swapped for another (a zip bomb,
        # say) is never read as a mesh
        sha = None if c.startswith(EXAMPLE_PREFIX) else file_sha256(c)
        if want and sha is not None and sha != want:
            first = first or (c, sha)
            continue
        m, info = load_part(c, allow_open=allow_open, chord_tol=tess)
        if not want or info.get("sha256") == want:
            return m, None
        first = first or (c, info.get("sha256") or "")
    c, sha = first
    raise MeshError(
        f"{c} has changed since it was sliced (sha256 {sha[:12]}... != {str(want)[:12]}... in the layers file)",
        hint="pass the original mesh as mesh=",
    )


def file_sha256(path) -> str:
    """Hex SHA-256 of a file's bytes, read in 1 MiB chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
