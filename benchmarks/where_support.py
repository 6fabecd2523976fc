"""Where a branch-wise stack's remaining support and cusp lie (an analysis aid for issue 8).

    python benchmarks/where_support.py PART [-H 2 -A 1 -B 3]

Per part: support area (45 deg) and cusp (area x cusp) of the branch-wise default,
split by the kind of layer the facets are in (first layer of a front, merge, grown,
support-started, ordinary), and how much of it flat slicing would need too
("intrinsic": facets overhanging more than 45 deg against the base normal as well).

It also prints the *turn-rate bound* (:mod:`nuslice.metrics.bound`): how much of the support no
plane sequence with these layers could avoid.
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))
from branch_table import load  # noqa: E402

from nuslice.metrics.bound import cone_support, one_turn, turn_bound  # noqa: E402


def kind(r, k):
    l = r.layers[k]
    f = r.fronts[l.front] if r.fronts else None
    if len(l.parents) > 1:
        return l.step  # merge / merge-outside
    if l.support:
        return "support-start"
    if f is not None and f.first == k:
        return "front-first" + ("(grown)" if f.start is not None else "")
    if f is not None and f.start is not None:
        return "grown"
    if l.parent is None:
        return "on-plate"
    return "layer"


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("parts", nargs="+")
    ap.add_argument("-H", type=float, default=2.0)
    ap.add_argument("-A", type=float, default=1.0)
    ap.add_argument("-B", type=float, default=3.0)
    ap.add_argument("--kw", default="")
    a = ap.parse_args(argv)
    import nuslice
    from nuslice.metrics import facet_metrics

    kw = dict(x.split("=") for x in a.kw.split(",") if x)
    for spec in a.parts:
        mesh = load(spec)
        r = nuslice.slice_mesh(mesh, layer_height=a.H, min_thickness=a.A, max_thickness=a.B, **kw)
        m = r.mesh
        fm = facet_metrics(r)
        n0 = r.base.normal
        flat_need = np.degrees(np.arcsin(np.clip(-(m.face_normals @ n0), 0, 1))) > 45
        sup = fm.overhang_deg > 45
        A = fm.area
        tot = A.sum()
        by = defaultdict(lambda: [0.0, 0.0, 0.0, 0.0])
        for i in np.flatnonzero(fm.layer >= 0):
            kd = kind(r, int(fm.layer[i]))
            e = by[kd]
            e[2] += A[i]
            e[3] += A[i] * fm.cusp[i]
            if sup[i]:
                e[0] += A[i]
                e[1] += A[i] * flat_need[i]
        print(f"## {spec}: {len(r.layers)} layers, {len(r.fronts)} fronts, support {100*A[sup].sum()/tot:.2f} % "
              f"(flat would need {100*A[flat_need].sum()/tot:.2f} %), cusp mean {np.nansum(A*fm.cusp)/A[fm.layer>=0].sum():.3f}")
        print("| layer kind | area % | support % of part | of it flat-needed % | cusp contribution mm |")
        for kd, (s, sf, ar, cu) in sorted(by.items(), key=lambda x: -x[1][0]):
            print(f"| {kd} | {100*ar/tot:.1f} | {100*s/tot:.2f} | {100*sf/tot:.2f} | {cu/tot:.3f} |")
        # support by front and layer position
        fr = defaultdict(float)
        for i in np.flatnonzero(sup):
            k = int(fm.layer[i])
            l = r.layers[k]
            f = r.fronts[l.front]
            pos = k - f.first
            fr[(l.front, min(pos, 99) // 5 * 5)] += A[i]
        top = sorted(fr.items(), key=lambda x: -x[1])[:12]
        print("support by (front, layers since its first//5*5):", ", ".join(f"{k}: {100*v/tot:.2f}" for k, v in top))
        theta = turn_bound(r, a.A, a.B)
        lay = np.maximum(fm.layer, 0)
        oh0 = np.degrees(np.arcsin(np.clip(-(m.face_normals @ n0), 0, 1)))
        beyond = sup & (fm.layer >= 0) & (oh0 > 45 + theta[lay])
        best = cone_support(r, m, fm, theta, n0)
        centres, angles = one_turn(r, a.A, a.B)
        local = cone_support(r, m, fm, angles, centres)
        print(f"turn-rate bound: {100 * A[beyond].sum() / tot:.2f} % of the part overhangs every direction its layer could have had; "
              f"the best direction in each layer's cone still leaves {100 * best / tot:.2f} %; the best within one turn of each "
              f"layer's parent as sliced {100 * local / tot:.2f} % (of the {100 * A[sup].sum() / tot:.2f} % needing support)")
        print("warnings:", [w[:100] for w in r.summary.warnings][:6])


if __name__ == "__main__":
    main()
