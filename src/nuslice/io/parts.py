"""Finding the part behind a comparison or a layers file.

``example:NAME`` names a built-in part (:func:`nuslice.examples.get`); anything
else is a mesh file. A layers file records its input as ``input.file`` and
``input.sha256`` (of the file's bytes, or for an in-memory mesh of its vertex and
face arrays); :func:`mesh_for_layers` finds that mesh again and checks it.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["EXAMPLE_PREFIX", "load_part", "mesh_for_layers"]

EXAMPLE_PREFIX = "example:"


def load_part(spec, *, allow_open: bool = False):
    """Load a mesh file or build an example part.

    Parameters
    ----------
    spec : str, Path, trimesh.Trimesh or Mesh
        A mesh file, ``"example:bent_pipe"`` / ``"example:collector"``, or a mesh
        already in memory.
    allow_open : bool
        Accept a mesh that is not closed.

    Returns
    -------
    mesh : Mesh
    info : dict
        ``{"file", "sha256", "faces"}``; ``file`` is ``spec`` for an example.

    Raises
    ------
    ValueError
        Unknown example, missing or unreadable file, open mesh.
    """
    from ..api import as_mesh
    from .mesh_io import load_mesh

    if not isinstance(spec, (str, Path)):
        return as_mesh(spec, allow_open=allow_open)  # a trimesh.Trimesh or a Mesh
    s = str(spec)
    if s.startswith(EXAMPLE_PREFIX):
        from .. import examples

        mesh, info = as_mesh(examples.get(s[len(EXAMPLE_PREFIX) :]), allow_open=allow_open)
        return mesh, {**info, "file": s}
    return load_mesh(s, allow_open=allow_open)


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
    ValueError
        No mesh recorded and none given, the recorded file is missing, or its
        sha256 no longer matches ``input.sha256``.
    """
    want = result.input.get("sha256")
    if mesh is not None:
        m, info = load_part(mesh, allow_open=allow_open)
        note = None
        if want and info.get("sha256") != want:
            note = f"{mesh} is not the mesh recorded in the layers file (sha256 differs); metrics may be meaningless"
        return m, note
    recorded = result.input.get("file")
    if not recorded:
        raise ValueError("the layers file does not name its mesh (it was sliced from an in-memory mesh); give it with --mesh")
    if str(recorded).startswith(EXAMPLE_PREFIX):
        candidates = [str(recorded)]
    else:
        # as recorded (relative to where it was sliced from), then beside the layers file
        p = Path(recorded)
        paths = [p]
        if layers_path is not None:
            here = Path(layers_path).parent
            paths += [here / p.name] if p.is_absolute() else [here / p, here / p.name]
        candidates = [str(q) for q in dict.fromkeys(paths) if q.is_file()]
        if not candidates:
            raise ValueError(f"the mesh named in the layers file was not found: {recorded}; give it with --mesh")
    first = None
    for c in candidates:
        m, info = load_part(c, allow_open=allow_open)
        if not want or info.get("sha256") == want:
            return m, None
        first = first or (c, info)
    c, info = first
    raise ValueError(
        f"{c} has changed since it was sliced (sha256 {info.get('sha256', '')[:12]}... "
        f"!= {str(want)[:12]}... in the layers file); give the original mesh with --mesh"
    )
