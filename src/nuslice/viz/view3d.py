"""The interactive 3-D view of a slicing: one self-contained HTML file (plotly).

The figure holds at most three traces:

``part``
    The sliced mesh, translucent (a :class:`~plotly.graph_objects.Mesh3d`);
    decimated by vertex clustering above ``max_faces`` facets.
``layers``
    Every loop of every layer in ONE :class:`~plotly.graph_objects.Scatter3d`
    line trace, in build order: loop after loop, each followed by a NaN point
    (a gap); a closed loop repeats its first point before the gap. The line is
    coloured by local thickness (mm) with a colour bar; the hover shows layer,
    thickness, tilt and iterations (``customdata``).
``needs support``
    The facets whose overhang against their layer's direction exceeds
    ``support_angle`` (45 deg), in red, hidden until its button is pressed.

Controls: a slider "layers up to N" (a small script blanks the tail of the
``layers`` trace, so the slider costs no extra data), buttons to colour the
loops by thickness, tilt or iterations, and a toggle for the support facets.
The page state can also be set from the URL fragment, e.g.
``view.html#upto=40&colour=tilt&support=1``; the script writes the current state
as JSON into the hidden element ``#nuslice-status``.

Every array is sent as a base64 typed array (float32 coordinates), and
plotly.js is embedded: the file opens offline and makes no network request.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import MeshError, NusliceError
from ..io.atomic import atomic_write_text
from ..io.parts import mesh_for_layers
from ..metrics.facets import resolve
from ..metrics.layers import layer_tilts
from ..slicing.result import register_legacy
from ._support import mesh_arrays, support_summary
from .traces import MAX_SLIDER_STEPS, b64, decimate, slider_layers, trace_arrays, value_range
from ..tolerances import RANGE_EPS
from ..defaults import SUPPORT_ANGLE_DEG

__all__ = [
    "COLOUR_MODES",
    "MAX_SLIDER_STEPS",
    "layer_tilts",
    "trace_arrays",
    "find_mesh",
    "default_title_name",
    "decimate",
    "figure",
    "to_html",
    "write_html",
    "POST_SCRIPT",
]

#: The colourings of the loops: name -> colour bar title.
COLOUR_MODES: dict[str, str] = {
    "thickness": "thickness (mm)",
    "tilt": "tilt (deg)",
    "iterations": "iterations",
    "front": "front",
}

COLORSCALE = "Viridis"

#: The page script (plotly's ``post_script``; ``{plot_id}`` is the figure's div id), in ``view3d.js``.
POST_SCRIPT = resources.files(__package__).joinpath("view3d.js").read_text(encoding="utf-8")

_slider_layers = slider_layers  # the name the tests and older code use


# ------------------------------------------------------------------ the mesh behind the view
def find_mesh(result, mesh=None, *, layers_path=None) -> tuple[Any, str | None]:
    """The mesh to draw with ``result``, and a note for the view (or ``None``).

    In order: ``mesh`` as an object (a Mesh or a trimesh), ``result.mesh``, then
    :func:`nuslice.io.parts.mesh_for_layers` with ``mesh`` as a path or
    ``example:NAME`` (a sha256 differing from the layers file's ``input.sha256``
    gives a note), else the layers file's ``input.file`` (tried beside
    ``layers_path`` too; used only if its sha256 matches). When no mesh is
    found, returns ``(None, note)`` saying why: the view then shows the layers alone.
    """
    if mesh is not None and not isinstance(mesh, (str, Path)):
        return mesh, None
    if mesh is None and getattr(result, "mesh", None) is not None:
        return result.mesh, None
    if mesh is not None:  # an explicit file: its errors are the caller's
        return mesh_for_layers(result, layers_path, mesh=mesh)
    try:
        return mesh_for_layers(result, layers_path)
    except NusliceError as exc:  # no usable mesh: the view shows the layers alone and says why
        return None, f"part mesh not shown: {exc.reason}; showing the layers alone (pass mesh=)"


def default_title_name(result, layers_path=None) -> str:
    """The part's name for titles: the input file's name, else the layers file's stem, else "part"."""
    f = (result.input or {}).get("file")
    if f:
        return Path(str(f)).name
    if layers_path is not None:
        n = Path(layers_path).name
        for suffix in (".layers.json", ".json"):
            if n.endswith(suffix):
                return n[: -len(suffix)]
        return n
    return "part"




# ------------------------------------------------------------------ figure, stage by stage
def _colours(arr: dict, params: dict) -> dict[str, tuple[np.ndarray, tuple[float, float]]]:
    """Per colouring: the per-point values and their colour range."""
    its = arr["iterations"].astype(np.float64)
    return {
        "thickness": (arr["thickness"], value_range(arr["thickness"], params.get("min_thickness"), params.get("max_thickness"))),
        "tilt": (arr["tilt"], value_range(arr["tilt"], 0.0, 1.0)),
        "iterations": (its, value_range(its, 0.0, 1.0)),
        "front": (arr["front"].astype(np.float64), value_range(arr["front"].astype(np.float64), 0.0, 1.0)),
    }


def _mesh3d(go, v: np.ndarray, f: np.ndarray, **kw):
    """A plotly Mesh3d of float32 vertices and int32 faces."""
    return go.Mesh3d(
        x=v[:, 0].astype(np.float32),
        y=v[:, 1].astype(np.float32),
        z=v[:, 2].astype(np.float32),
        i=f[:, 0].astype(np.int32),
        j=f[:, 1].astype(np.int32),
        k=f[:, 2].astype(np.int32),
        flatshading=True,
        showlegend=True,
        **kw,
    )


def _part_traces(go, fig, result, mesh, *, support_angle: float, max_faces: int, mesh_opacity: float) -> dict[str, Any]:
    """Add the part and its support facets; returns their trace indices, counts, bounds and a note."""
    out: dict[str, Any] = {"mesh": None, "support": None, "n_support": 0, "bounds": [], "note": None}
    if mesh is None:
        return out
    if (result.params or {}).get("splits"):  # a split part: its bodies side by side, the cuts showing where
        try:
            result, mesh = resolve(result, mesh)
        except MeshError as exc:
            out["note"] = f"no support facets: {exc}"
    v, f = mesh_arrays(mesh)
    out["bounds"].append(v)
    dv, df = decimate(v, f, max_faces)
    shown = ", shown " + format(len(df), ",") if len(df) != len(f) else ""
    fig.add_trace(_mesh3d(go, dv, df, color="#9aa5b1", opacity=mesh_opacity, hoverinfo="skip", name=f"part ({len(f):,} facets{shown})"))
    out["mesh"] = len(fig.data) - 1
    if not len(result.layers):
        return out
    try:
        need, support_area = support_summary(result, mesh, support_angle)
    except MeshError as exc:  # not the sliced mesh
        out["note"] = f"no support facets: {exc}"
        return out
    out["n_support"] = n_support = int(need.sum())
    sf = f[need]
    used = np.unique(sf)
    remap = np.zeros(len(v), dtype=np.int64)
    remap[used] = np.arange(len(used))
    sv, sf2 = decimate(v[used], remap[sf], max_faces)
    name = f"needs support: {n_support:,} facets, {support_area:.0f} mm² (> {support_angle:g}°)"
    fig.add_trace(_mesh3d(go, sv, sf2, color="#d62728", opacity=0.85, hoverinfo="name", name=name, visible=False))
    out["support"] = len(fig.data) - 1
    return out


def _loops_trace(go, fig, arr: dict, colours: dict, *, n: int, colorscale: str, line_width: float, compact: bool) -> int:
    """Add every loop of every layer as one line trace; returns its index."""
    c0, (lo0, hi0) = colours["thickness"]
    custom = np.column_stack([arr["layer"], arr["thickness"], arr["tilt"], arr["iterations"]]).astype(np.float32)
    fig.add_trace(
        go.Scatter3d(
            x=arr["x"].astype(np.float32),
            y=arr["y"].astype(np.float32),
            z=arr["z"].astype(np.float32),
            mode="lines",
            connectgaps=False,
            name=f"layers ({n})",
            line=dict(
                color=c0.astype(np.float32),
                colorscale=colorscale,
                cmin=lo0,
                cmax=hi0,
                width=line_width,
                showscale=True,
                colorbar=dict(title=dict(text=COLOUR_MODES["thickness"]), len=0.75, thickness=22, x=1.0),
            ),
            customdata=None if compact else custom,
            hovertemplate=(
                "layer %{customdata[0]:.0f}<br>thickness %{customdata[1]:.3f} mm<br>"
                "tilt %{customdata[2]:.2f}°<br>iterations %{customdata[3]:.0f}<extra></extra>"
            ),
        )
    )
    return len(fig.data) - 1


def _support_start_trace(go, fig, result, *, line_width: float) -> int | None:
    """The loops of the layers that start on support material, drawn over the others (None when there are none)."""
    sup = [l for l in result.layers if getattr(l, "support", False)]
    if not sup:
        return None
    parts = []
    for L in sup:
        for i in range(L.n_loops):
            p = L.loop(i)
            parts += [p, p[:1], np.full((1, 3), np.nan)]
    pts = np.concatenate(parts).astype(np.float32)
    area = sum(float(f.support_area_mm2) for f in (getattr(result, "fronts", ()) or ()) if f.support)
    fig.add_trace(
        go.Scatter3d(
            x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], mode="lines", connectgaps=False,
            line=dict(color="#ff7f0e", width=line_width * 2.5),
            name=f"starts on support: {len(sup)} layer(s), {area:.0f} mm²", hoverinfo="name",
        )
    )
    return len(fig.data) - 1


def _scene(bounds: list[np.ndarray]) -> dict:
    """Fixed axis ranges (the slider must not rescale) at equal scale."""
    allp = np.vstack(bounds) if bounds else np.zeros((1, 3))
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    ext = np.maximum(hi - lo, RANGE_EPS)
    pad = 0.03 * ext.max()
    lo, hi = lo - pad, hi + pad
    ext = hi - lo
    ratio = ext / ext.max()
    return dict(
        xaxis=dict(title="x (mm)", range=[float(lo[0]), float(hi[0])], autorange=False),
        yaxis=dict(title="y (mm)", range=[float(lo[1]), float(hi[1])], autorange=False),
        zaxis=dict(title="z (mm)", range=[float(lo[2]), float(hi[2])], autorange=False),
        aspectmode="manual",
        aspectratio=dict(x=float(ratio[0]), y=float(ratio[1]), z=float(ratio[2])),
        camera=dict(eye=dict(x=1.2, y=-1.25, z=0.75)),
    )


def _menus(colours: dict, loops_idx: int, support_idx: int | None, n_support: int, *, compact: bool) -> list[dict]:
    """The colouring buttons and the support toggle."""
    buttons = []
    for mode, label in COLOUR_MODES.items():
        vals, (a, b) = colours[mode]
        style = {**({} if compact else {"line.color": [b64(vals, "float32")]}), "line.cmin": [a], "line.cmax": [b], "line.colorbar.title.text": [label]}
        buttons.append(dict(label=mode, method="restyle", args=[style, [loops_idx]]))
    place = dict(type="buttons", direction="right", showactive=True, xanchor="left", y=1.0, yanchor="bottom", pad=dict(r=4, t=4))
    menus = [dict(buttons=buttons, active=0, x=0.0, **place)]
    if support_idx is not None:
        toggle = dict(
            label=f"needs support ({n_support:,})",
            method="restyle",
            args=[{"visible": [True]}, [support_idx]],
            args2=[{"visible": [False]}, [support_idx]],
        )
        menus.append(dict(buttons=[toggle], active=-1, x=0.52, **place))
    return menus


def _sliders(steps_layers: list[int]) -> list[dict]:
    """The "layers up to N" slider (its steps do nothing by themselves: the page script listens)."""
    if not steps_layers:
        return []
    return [
        dict(
            active=len(steps_layers) - 1,
            currentvalue=dict(prefix="layers up to ", font=dict(size=13, color="#333")),
            font=dict(color="rgba(0,0,0,0)", size=1),
            ticklen=0,
            tickwidth=0,
            minorticklen=0,
            len=0.9,
            x=0.05,
            y=0.0,
            pad=dict(t=10, b=6),
            steps=[dict(method="skip", label=str(k), value=str(k), args=[]) for k in steps_layers],
        )
    ]


def _title(result, arr: dict, params: dict, name: str | None) -> str:
    """``name: n layers, thickness a .. b mm (window ...)``."""
    n = len(result.layers)
    title = f"{name if name is not None else default_title_name(result)}: {n} layers"
    if n:
        title += f", thickness {float(np.nanmin(arr['thickness'])):.3f} .. {float(np.nanmax(arr['thickness'])):.3f} mm"
    a, b, h = (params.get(k) for k in ("min_thickness", "max_thickness", "layer_height"))
    if a is not None and b is not None:
        title += f" (window {a:g} .. {b:g} mm" + (f", H = {h:g} mm)" if h is not None else ")")
    return title


def _note(result, *notes: str | None) -> str | None:
    """The line above the plot: the given notes, and the regions not sliced."""
    parts = [x for x in notes if x]
    unreached = list(getattr(result, "unreached", ()) or ())
    if unreached:
        area = sum(float(u.get("area_mm2", 0.0)) for u in unreached)
        parts.append(f"{len(unreached)} surface region(s), {area:.0f} mm², not sliced (see 'unreached' in the layers file)")
    return "; ".join(parts) or None


def _meta(result, arr: dict, idx: dict, steps_layers: list[int], *, compact: bool) -> dict:
    """What the page script needs, in ``layout.meta["nuslice"]``."""
    return {
        "loops": idx["loops"],
        "mesh": idx["mesh"],
        "support": idx["support"],
        "ends": arr["ends"].tolist(),
        "steps": steps_layers,
        "colours": list(COLOUR_MODES),
        "support_facets": idx["n_support"],
        "layers": len(result.layers),
        "warnings": list((result.summary or {}).get("warnings", [])),
        "compact": bool(compact),
        "tilt": [round(float(x), 6) for x in layer_tilts(result)] if compact else None,
        "iterations": [int(l.iterations) for l in result.layers] if compact else None,
        "front": [int(getattr(l, "front", 0)) for l in result.layers] if compact else None,
        "fronts": len(getattr(result, "fronts", ()) or ()) or 1,
        "support_layers": [int(l.index) for l in result.layers if getattr(l, "support", False)],
    }


def figure(
    result,
    mesh=None,
    *,
    note: str | None = None,
    title: str | None = None,
    name: str | None = None,
    support_angle: float = SUPPORT_ANGLE_DEG,
    max_faces: int = 150_000,
    mesh_opacity: float = 0.18,
    line_width: float = 4.0,
    colorscale: str = COLORSCALE,
    height: int | None = None,
    compact: bool = False,
):
    """Build the plotly figure of ``result`` (see the module docstring).

    Parameters
    ----------
    result : SliceResult
    mesh : Mesh, trimesh.Trimesh or None
        The part; default ``result.mesh``. Without a mesh the view shows the
        layers alone (and ``note``, if given, explains why).
    note : str, optional
        A line shown above the plot.
    title : str, optional
        Default: ``name``, layer count and thickness range.
    name : str, optional
        The part's name for the title; default the input file's name, or "part".
    support_angle : float
        Facets overhanging their layer's direction by more than this (deg) are
        drawn in the "needs support" trace.
    max_faces : int
        The part is decimated for display above this many facets.
    compact : bool
        Leave out what the page script can rebuild: the hover data
        (``customdata``) and the tilt / iterations colour arrays, rebuilt in the
        browser from the per-layer values in ``layout.meta``. About 40 % smaller
        for large stacks; :func:`write_html` uses it. Keep the default ``False``
        for a figure shown without the page script (``fig.show()``).

    Returns
    -------
    plotly.graph_objects.Figure
        ``fig.layout.meta["nuslice"]`` holds what the page script needs (trace
        indices, per-layer trace ends, slider layers).
    """
    import plotly.graph_objects as go

    if mesh is None:
        mesh = getattr(result, "mesh", None)
    n = len(result.layers)
    arr = trace_arrays(result)
    params = result.params or {}
    colours = _colours(arr, params)
    fig = go.Figure()
    idx = _part_traces(go, fig, result, mesh, support_angle=support_angle, max_faces=max_faces, mesh_opacity=mesh_opacity)
    idx["loops"] = _loops_trace(go, fig, arr, colours, n=n, colorscale=colorscale, line_width=line_width, compact=compact)
    _support_start_trace(go, fig, result, line_width=line_width)
    pts = np.column_stack([arr["x"], arr["y"], arr["z"]])
    bounds = idx["bounds"] + ([pts[np.isfinite(pts[:, 0])]] if len(pts) else [])
    steps_layers = slider_layers(n)
    note = _note(result, note, idx["note"])
    annotations = []
    if note:
        annotations.append(
            dict(text=note, xref="paper", yref="paper", x=0.0, y=1.0, yshift=36, xanchor="left", yanchor="bottom", showarrow=False, font=dict(size=12, color="#a05a00"))
        )
    fig.update_layout(
        template="plotly_white",
        title=dict(text=title if title is not None else _title(result, arr, params, name), x=0.01, y=0.98, font=dict(size=15)),
        scene=_scene(bounds),
        updatemenus=_menus(colours, idx["loops"], idx["support"], idx["n_support"], compact=compact),
        sliders=_sliders(steps_layers),
        annotations=annotations,
        legend=dict(x=0.0, y=0.92, bgcolor="rgba(255,255,255,0.7)"),
        margin=dict(l=0, r=0, t=100 if note else 80, b=40),
        height=height,
        meta={"nuslice": _meta(result, arr, idx, steps_layers, compact=compact)},
    )
    return fig


# ------------------------------------------------------------------ HTML
_CONFIG = {"displaylogo": False, "responsive": True, "scrollZoom": True}


def to_html(fig, *, full_html: bool = True, include_plotlyjs: bool | str = True, div_id: str | None = None) -> str:
    """The figure as HTML with the page script; plotly.js embedded unless ``include_plotlyjs=False``."""
    import plotly.io as pio

    return pio.to_html(
        fig,
        full_html=full_html,
        include_plotlyjs=include_plotlyjs,
        include_mathjax=False,
        post_script=POST_SCRIPT,
        config=_CONFIG,
        div_id=div_id,
        default_width="100%",
        default_height="100vh" if full_html else "80vh",
    )


def write_html(result, path, mesh=None, **kw) -> Path:
    """Write the self-contained 3-D view of ``result`` to ``path`` (atomically).

    ``mesh`` and the keywords are those of :func:`figure` (``note`` for instance).
    Returns the path written.
    """
    kw.setdefault("compact", True)
    fig = figure(result, mesh=mesh, **kw)
    html = to_html(fig, full_html=True, include_plotlyjs=True)
    return atomic_write_text(path, html)



register_legacy("SliceResult.to_html", write_html, "nuslice.viz.write_html(result, path)")
