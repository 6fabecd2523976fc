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

import base64
import math
from pathlib import Path
from typing import Any

import numpy as np

from ._support import mesh_arrays, support_summary

__all__ = [
    "COLOUR_MODES",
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

#: The colourings of the loops: name -> (colour bar title, per-point array name).
COLOUR_MODES: dict[str, str] = {
    "thickness": "thickness (mm)",
    "tilt": "tilt (deg)",
    "iterations": "iterations",
}

COLORSCALE = "Viridis"
MAX_SLIDER_STEPS = 400


# ------------------------------------------------------------------ data
def layer_tilts(result) -> np.ndarray:
    """(n,) float: the angle (deg) between each layer's normal and the base normal."""
    if not result.layers:
        return np.zeros(0)
    bn = np.asarray(result.base.normal, dtype=np.float64)
    c = np.clip(result.normals @ bn, -1.0, 1.0)
    return np.degrees(np.arccos(c))


def trace_arrays(result) -> dict[str, np.ndarray]:
    """The arrays behind the ``layers`` trace.

    Returns
    -------
    dict
        ``x, y, z`` (q,) float64: the loop points in build order; after each loop
        a NaN point, and a closed loop repeats its first point before it.
        ``layer, thickness, tilt, iterations`` (q,): the values at each point; a
        NaN separator carries the values of the point before it (so the colour
        arrays never hold NaN). ``ends`` (n,) int: ``ends[k]`` is the trace
        length through layer ``k`` (its last separator included), so layers
        ``0..k`` are the prefix ``[:ends[k]]``.
    """
    tilts = layer_tilts(result)
    xyz, layer, th, tl, it, ends = [], [], [], [], [], []
    total = 0
    nan = np.full((1, 3), np.nan)
    for k, L in enumerate(result.layers):
        for i in range(L.n_loops):
            a, b = int(L.offsets[i]), int(L.offsets[i + 1])
            if b <= a:
                continue
            p = L.points[a:b]
            t = L.thickness[a:b]
            if bool(L.closed[i]) and b - a > 1:
                p = np.vstack([p, p[:1]])
                t = np.concatenate([t, t[:1]])
            p = np.vstack([p, nan])
            t = np.concatenate([t, t[-1:]])
            xyz.append(p)
            th.append(t)
            m = len(p)
            layer.append(np.full(m, k, dtype=np.int64))
            tl.append(np.full(m, tilts[k]))
            it.append(np.full(m, L.iterations, dtype=np.int64))
            total += m
        ends.append(total)
    cat = lambda parts, shape, dt: np.concatenate(parts).astype(dt) if parts else np.zeros(shape, dt)  # noqa: E731
    pts = cat(xyz, (0, 3), np.float64)
    return {
        "x": pts[:, 0].copy(),
        "y": pts[:, 1].copy(),
        "z": pts[:, 2].copy(),
        "layer": cat(layer, (0,), np.int64),
        "thickness": cat(th, (0,), np.float64),
        "tilt": cat(tl, (0,), np.float64),
        "iterations": cat(it, (0,), np.int64),
        "ends": np.asarray(ends, dtype=np.int64),
    }


def find_mesh(result, mesh=None, *, layers_path=None) -> tuple[Any, str | None]:
    """The mesh to draw with ``result``, and a note for the view (or ``None``).

    In order: ``mesh`` as an object (a Mesh or a trimesh), ``result.mesh``, then
    :func:`nuslice.io.parts.mesh_for_layers` with ``mesh`` as a path or
    ``example:NAME`` (a sha256 differing from the layers file's ``input.sha256``
    gives a note), else the layers file's ``input.file`` (tried beside
    ``layers_path`` too; used only if its sha256 matches). When no mesh is
    found, returns ``(None, note)`` saying why: the view then shows the layers alone.
    """
    from ..io.parts import mesh_for_layers

    if mesh is not None and not isinstance(mesh, (str, Path)):
        return mesh, None
    if mesh is None and getattr(result, "mesh", None) is not None:
        return result.mesh, None
    if mesh is not None:  # an explicit file: its errors are the caller's
        return mesh_for_layers(result, layers_path, mesh=mesh)
    try:
        return mesh_for_layers(result, layers_path)
    except ValueError as exc:
        msg = str(exc).split("; give")[0]
        return None, f"part mesh not shown: {msg}; showing the layers alone (pass --mesh PATH or --mesh example:NAME)"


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


def decimate(vertices: np.ndarray, faces: np.ndarray, max_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """Reduce a mesh to at most ``max_faces`` facets by vertex clustering (for display only).

    Vertices are merged on a grid whose cell grows until few enough facets are
    left; collapsed and duplicate facets are dropped. Meshes already small enough
    are returned unchanged.
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    if len(f) <= max_faces or max_faces <= 0:
        return v, f
    t = v[f]
    area = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum()
    cell = math.sqrt(max(area, 1e-12) / max_faces)
    lo = v.min(axis=0)
    for _ in range(60):
        key = np.floor((v - lo) / cell).astype(np.int64)
        _, inv = np.unique(key, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        nv = np.zeros((inv.max() + 1, 3))
        np.add.at(nv, inv, v)
        nv /= np.bincount(inv)[:, None]
        nf = inv[f]
        ok = (nf[:, 0] != nf[:, 1]) & (nf[:, 1] != nf[:, 2]) & (nf[:, 0] != nf[:, 2])
        nf = nf[ok]
        _, first = np.unique(np.sort(nf, axis=1), axis=0, return_index=True)
        nf = nf[np.sort(first)]
        if len(nf) <= max_faces:
            used = np.unique(nf)
            remap = np.full(len(nv), -1, dtype=np.int64)
            remap[used] = np.arange(len(used))
            return nv[used], remap[nf]
        cell *= 1.25
    return v, f  # pragma: no cover - the loop always ends with a coarse enough grid


def _b64(a: np.ndarray, dtype: str) -> dict:
    """A plotly.js typed-array spec (what plotly.py sends for numpy arrays)."""
    arr = np.ascontiguousarray(a, dtype=np.dtype(dtype).newbyteorder("<"))
    code = {"float32": "f4", "float64": "f8", "int32": "i4", "int16": "i2", "uint8": "u1"}[np.dtype(dtype).name]
    return {"dtype": code, "bdata": base64.b64encode(arr.tobytes()).decode("ascii")}


def _range(values: np.ndarray, lo: float | None = None, hi: float | None = None) -> tuple[float, float]:
    v = values[np.isfinite(values)] if len(values) else values
    a = float(v.min()) if len(v) else 0.0
    b = float(v.max()) if len(v) else 1.0
    if lo is not None and math.isfinite(lo):
        a = min(a, lo)
    if hi is not None and math.isfinite(hi):
        b = max(b, hi)
    if b - a < 1e-9:
        b = a + 1.0
    return a, b


def _slider_layers(n: int) -> list[int]:
    if n <= MAX_SLIDER_STEPS:
        return list(range(n))
    return sorted(set(np.linspace(0, n - 1, MAX_SLIDER_STEPS).round().astype(int).tolist()))


# ------------------------------------------------------------------ figure
def figure(
    result,
    mesh=None,
    *,
    note: str | None = None,
    title: str | None = None,
    name: str | None = None,
    support_angle: float = 45.0,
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
    colours = {
        "thickness": (arr["thickness"], _range(arr["thickness"], params.get("min_thickness"), params.get("max_thickness"))),
        "tilt": (arr["tilt"], _range(arr["tilt"], 0.0, 1.0)),
        "iterations": (arr["iterations"].astype(np.float64), _range(arr["iterations"].astype(np.float64), 0.0, 1.0)),
    }
    fig = go.Figure()
    bounds = []
    mesh_idx = support_idx = None
    n_support = 0
    support_area = 0.0
    if mesh is not None:
        v, f = mesh_arrays(mesh)
        bounds.append(v)
        dv, df = decimate(v, f, max_faces)
        fig.add_trace(
            go.Mesh3d(
                x=dv[:, 0].astype(np.float32),
                y=dv[:, 1].astype(np.float32),
                z=dv[:, 2].astype(np.float32),
                i=df[:, 0].astype(np.int32),
                j=df[:, 1].astype(np.int32),
                k=df[:, 2].astype(np.int32),
                color="#9aa5b1",
                opacity=mesh_opacity,
                flatshading=True,
                hoverinfo="skip",
                name=f"part ({len(f):,} facets{', shown ' + format(len(df), ',') if len(df) != len(f) else ''})",
                showlegend=True,
            )
        )
        mesh_idx = len(fig.data) - 1
        need = None
        if n:
            try:
                need, support_area = support_summary(result, mesh, support_angle)
            except ValueError as exc:  # not the sliced mesh
                note = (note + "; " if note else "") + f"no support facets: {exc}"
        if need is not None:
            n_support = int(need.sum())
            sf = f[need]
            used = np.unique(sf)
            remap = np.zeros(len(v), dtype=np.int64)
            remap[used] = np.arange(len(used))
            sv, sf2 = decimate(v[used], remap[sf], max_faces)
            fig.add_trace(
                go.Mesh3d(
                    x=sv[:, 0].astype(np.float32),
                    y=sv[:, 1].astype(np.float32),
                    z=sv[:, 2].astype(np.float32),
                    i=sf2[:, 0].astype(np.int32),
                    j=sf2[:, 1].astype(np.int32),
                    k=sf2[:, 2].astype(np.int32),
                    color="#d62728",
                    opacity=0.85,
                    flatshading=True,
                    hoverinfo="name",
                    name=f"needs support: {n_support:,} facets, {support_area:.0f} mm² (> {support_angle:g}°)",
                    showlegend=True,
                    visible=False,
                )
            )
            support_idx = len(fig.data) - 1
    pts = np.column_stack([arr["x"], arr["y"], arr["z"]])
    if len(pts):
        bounds.append(pts[np.isfinite(pts[:, 0])])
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
    loops_idx = len(fig.data) - 1

    # axes: fixed ranges (the slider must not rescale), equal scale
    allp = np.vstack(bounds) if bounds else np.zeros((1, 3))
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    ext = np.maximum(hi - lo, 1e-9)
    pad = 0.03 * ext.max()
    lo, hi = lo - pad, hi + pad
    ext = hi - lo
    ratio = ext / ext.max()
    scene = dict(
        xaxis=dict(title="x (mm)", range=[float(lo[0]), float(hi[0])], autorange=False),
        yaxis=dict(title="y (mm)", range=[float(lo[1]), float(hi[1])], autorange=False),
        zaxis=dict(title="z (mm)", range=[float(lo[2]), float(hi[2])], autorange=False),
        aspectmode="manual",
        aspectratio=dict(x=float(ratio[0]), y=float(ratio[1]), z=float(ratio[2])),
        camera=dict(eye=dict(x=1.2, y=-1.25, z=0.75)),
    )

    colour_buttons = []
    for mode, label in COLOUR_MODES.items():
        vals, (a, b) = colours[mode]
        colour_buttons.append(
            dict(
                label=mode,
                method="restyle",
                args=[
                    {
                        **({} if compact else {"line.color": [_b64(vals, "float32")]}),
                        "line.cmin": [a],
                        "line.cmax": [b],
                        "line.colorbar.title.text": [label],
                    },
                    [loops_idx],
                ],
            )
        )
    menus = [
        dict(
            type="buttons",
            direction="right",
            buttons=colour_buttons,
            active=0,
            showactive=True,
            x=0.0,
            xanchor="left",
            y=1.0,
            yanchor="bottom",
            pad=dict(r=4, t=4),
        )
    ]
    if support_idx is not None:
        menus.append(
            dict(
                type="buttons",
                direction="right",
                buttons=[
                    dict(
                        label=f"needs support ({n_support:,})",
                        method="restyle",
                        args=[{"visible": [True]}, [support_idx]],
                        args2=[{"visible": [False]}, [support_idx]],
                    )
                ],
                active=-1,
                showactive=True,
                x=0.42,
                xanchor="left",
                y=1.0,
                yanchor="bottom",
                pad=dict(r=4, t=4),
            )
        )
    steps_layers = _slider_layers(n)
    sliders = []
    if n:
        sliders.append(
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
        )
    s = result.summary or {}
    if title is None:
        if name is None:
            name = default_title_name(result)
        title = f"{name}: {n} layers"
        if n:
            title += f", thickness {float(np.nanmin(arr['thickness'])):.3f} .. {float(np.nanmax(arr['thickness'])):.3f} mm"
        if params.get("min_thickness") is not None:
            title += f" (window {params['min_thickness']:g} .. {params['max_thickness']:g} mm, H = {params.get('layer_height', float('nan')):g} mm)"
    unreached = list(getattr(result, "unreached", ()) or ())
    if unreached:
        area = sum(float(u.get("area_mm2", 0.0)) for u in unreached)
        msg = f"{len(unreached)} surface region(s), {area:.0f} mm², not sliced (see 'unreached' in the layers file)"
        note = f"{note}; {msg}" if note else msg
    annotations = []
    if note:
        annotations.append(
            dict(text=note, xref="paper", yref="paper", x=0.0, y=1.0, yshift=36, xanchor="left", yanchor="bottom", showarrow=False, font=dict(size=12, color="#a05a00"))
        )
    fig.update_layout(
        template="plotly_white",
        title=dict(text=title, x=0.01, y=0.98, font=dict(size=15)),
        scene=scene,
        updatemenus=menus,
        sliders=sliders,
        annotations=annotations,
        legend=dict(x=0.0, y=0.92, bgcolor="rgba(255,255,255,0.7)"),
        margin=dict(l=0, r=0, t=100 if note else 80, b=40),
        height=height,
        meta={
            "nuslice": {
                "loops": loops_idx,
                "mesh": mesh_idx,
                "support": support_idx,
                "ends": arr["ends"].tolist(),
                "steps": steps_layers,
                "colours": list(COLOUR_MODES),
                "support_facets": n_support,
                "layers": n,
                "warnings": list(s.get("warnings", [])),
                "compact": bool(compact),
                "tilt": [round(float(x), 6) for x in layer_tilts(result)] if compact else None,
                "iterations": [int(l.iterations) for l in result.layers] if compact else None,
            }
        },
    )
    return fig


# ------------------------------------------------------------------ page script
#: The page script (plotly's ``post_script``; ``{plot_id}`` is the figure's div id).
POST_SCRIPT = r"""
(function () {
  var gd = document.getElementById('{plot_id}');
  var cfg = gd && gd.layout && gd.layout.meta && gd.layout.meta.nuslice;
  if (!cfg) { return; }
  var TYPES = {f4: Float32Array, f8: Float64Array, i4: Int32Array, u4: Uint32Array,
               i2: Int16Array, u2: Uint16Array, i1: Int8Array, u1: Uint8Array};
  function dec(v) {
    if (!v) { return []; }
    if (v._inputArray) { return v._inputArray; }
    if (ArrayBuffer.isView(v) || Array.isArray(v)) { return v; }
    if (v.bdata) {
      var s = atob(v.bdata), u = new Uint8Array(s.length);
      for (var i = 0; i < s.length; i++) { u[i] = s.charCodeAt(i); }
      return new TYPES[v.dtype](u.buffer);
    }
    return [];
  }
  var zfull = Float32Array.from(dec(gd.data[cfg.loops].z));
  var last = cfg.ends.length - 1;
  var N = zfull.length;
  var colourArrays = null;
  function perPoint(vals) {
    var out = new Float32Array(N), s = 0;
    for (var k = 0; k < cfg.ends.length; k++) { out.fill(vals[k], s, cfg.ends[k]); s = cfg.ends[k]; }
    return out;
  }
  var ready = Promise.resolve();
  if (cfg.compact) {
    // rebuild what the file leaves out: per-point colours and the hover data
    var th = Float32Array.from(dec(gd.data[cfg.loops].line.color));
    colourArrays = {thickness: th, tilt: perPoint(cfg.tilt), iterations: perPoint(cfg.iterations)};
    var cd = new Float32Array(4 * N), s0 = 0;
    for (var k = 0; k < cfg.ends.length; k++) {
      for (var i = s0; i < cfg.ends[k]; i++) {
        cd[4 * i] = k; cd[4 * i + 1] = th[i]; cd[4 * i + 2] = cfg.tilt[k]; cd[4 * i + 3] = cfg.iterations[k];
      }
      s0 = cfg.ends[k];
    }
    ready = Plotly.restyle(gd, {customdata: [{dtype: 'f4', bdata: cd.buffer, shape: N + ',4'}]}, [cfg.loops]);
  }
  function setColours(name) {
    if (!colourArrays || !colourArrays[name]) { return Promise.resolve(); }
    return Plotly.restyle(gd, {'line.color': [colourArrays[name]]}, [cfg.loops]);
  }
  var state = {ready: true, ms: Math.round(performance.now()), upto: last, layers: cfg.ends.length, points: zfull.length,
               shown: zfull.length, colour: cfg.colours[0], support: false};
  var el = document.createElement('pre');
  el.id = document.getElementById('nuslice-status') ? 'nuslice-status-{plot_id}' : 'nuslice-status';
  el.style.display = 'none';
  gd.parentNode.appendChild(el);
  function report() { el.textContent = JSON.stringify(state); }
  function showUpTo(k) {
    if (!(k >= 0)) { k = last; }
    k = Math.min(Math.max(0, k | 0), last);
    var end = cfg.ends[k], z = new Float32Array(zfull);
    if (end < z.length) { z.fill(NaN, end); }
    state.upto = k; state.shown = end; report();
    return Plotly.restyle(gd, {z: [z]}, [cfg.loops]);
  }
  function colourBy(name) {
    var menu = gd.layout.updatemenus[0];
    for (var j = 0; j < menu.buttons.length; j++) {
      if (menu.buttons[j].label === name) {
        var b = menu.buttons[j];
        state.colour = name; report();
        return Plotly.restyle(gd, b.args[0], b.args[1]).then(function () { return setColours(name); }).then(function () {
          return Plotly.relayout(gd, {'updatemenus[0].active': j});
        });
      }
    }
  }
  function showSupport(on) {
    if (cfg.support === null || cfg.support === undefined) { return; }
    state.support = !!on; report();
    return Plotly.restyle(gd, {visible: [!!on]}, [cfg.support]).then(function () {
      return Plotly.relayout(gd, {'updatemenus[1].active': on ? 0 : -1});
    });
  }
  gd.on('plotly_sliderchange', function (e) { showUpTo(parseInt(e.step.value, 10)); });
  gd.on('plotly_buttonclicked', function (e) {
    if (e.button && cfg.colours.indexOf(e.button.label) >= 0) { state.colour = e.button.label; setColours(e.button.label); }
    else if (cfg.support !== null && cfg.support !== undefined) { state.support = !state.support; }
    report();
  });
  window.nusliceViews = window.nusliceViews || {};
  window.nusliceViews['{plot_id}'] = window.nusliceView = {showUpTo: showUpTo, colourBy: colourBy, showSupport: showSupport, state: state};
  var p = ready.then(function () {
    var fd = gd._fullData && gd._fullData[cfg.loops];
    state.hover = !!(fd && fd.customdata && fd.customdata.length === N);
  });
  var h = {};
  (window.location.hash || '').replace(/^#/, '').split('&').forEach(function (kv) {
    var i = kv.indexOf('='); if (i > 0) { h[kv.slice(0, i)] = decodeURIComponent(kv.slice(i + 1)); }
  });
  if (h.upto !== undefined) {
    var k = parseInt(h.upto, 10);
    p = p.then(function () { return showUpTo(k); }).then(function () {
      var si = 0;
      for (var i = 0; i < cfg.steps.length; i++) { if (cfg.steps[i] <= state.upto) { si = i; } }
      return Plotly.relayout(gd, {'sliders[0].active': si});
    });
  }
  if (h.colour) { p = p.then(function () { return colourBy(h.colour); }); }
  if (h.support === '1') { p = p.then(function () { return showSupport(true); }); }
  p.then(report, function (err) { state.error = String(err); report(); });
})();
"""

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
    from ..io.atomic import atomic_write_text

    kw.setdefault("compact", True)
    fig = figure(result, mesh=mesh, **kw)
    html = to_html(fig, full_html=True, include_plotlyjs=True)
    return atomic_write_text(path, html)

