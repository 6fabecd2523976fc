"""The one place for nuslice's numerical tolerances.

All tolerances that compare lengths are *relative to the part's size* (the diagonal
of its bounding box, ``scale``) or to the nominal layer height, so that a part in
millimetres and the same part in metres behave alike.

Attributes
----------
SECTION_EPS : float
    Relative offset (times ``scale``) by which the base plane is moved into the part
    before its section is taken (so a flat bottom lying on the plate gives its
    outline), and the padding of the "between two planes" face test. Layer planes
    themselves are sectioned exactly: the half-open tie rule already puts a face
    lying in a layer plane with the material below it.
THICKNESS_RTOL : float
    A layer is accepted when its local thickness lies in
    ``[min_thickness - THICKNESS_RTOL * layer_height, max_thickness + THICKNESS_RTOL * layer_height]``.
WINDOW_RTOL : float
    A thickness window narrower than ``WINDOW_RTOL * layer_height`` is treated as
    zero width: slicing is then exactly uniform (no fit, no iteration).
FIT_RCOND : float
    A singular value of the Gauss-map fit smaller than ``FIT_RCOND`` times the largest
    is treated as zero (the fit is ill-conditioned in that direction).
AXIS_EPS : float
    A rotation axis ``|d x n|`` shorter than this (a sine, so radians) is treated as
    vanishing: the planes are parallel and only a translation is applied.
TINY_LOOP : float
    A closed section loop whose mean width (area / perimeter) is below
    ``TINY_LOOP * scale`` is a plane touching the mesh at a vertex or along an
    edge, not a contour: it is dropped.
CAP_RTOL : float
    Material thinner than ``CAP_RTOL * layer_height`` above the last layer is
    considered already covered (no cap layer is added for it).
CULL_RTOL : float
    Relative widening (times the part's size plus its distance from the origin) of
    the bounding-volume tests of the spatial face index, so that rounding never
    drops a face a plane query must return. It only makes candidate sets larger.
"""

SECTION_EPS: float = 1e-9
THICKNESS_RTOL: float = 1e-3
WINDOW_RTOL: float = 1e-9
FIT_RCOND: float = 1e-3
AXIS_EPS: float = 1e-9
CAP_RTOL: float = 1e-3
CULL_RTOL: float = 1e-9
TINY_LOOP: float = 1e-7
CANON_RTOL: float = 1e-9
SNAP_RTOL: float = 1e-12
#: A vertex within ``PLANE_SNAP_RTOL * scale`` of a section plane lies on it (the tie rule of
#: :mod:`nuslice.geometry.section`): a face lying in a layer plane stays in it after the rounding
#: of a rigid motion (about 1e-16 of the coordinates), instead of being cut through.
PLANE_SNAP_RTOL: float = 1e-11
#: The part's frame (:mod:`nuslice.slicing.frame`): an area harmonic smaller than ``FRAME_RTOL`` times
#: its bound ``sum a r^k`` vanishes (the part is k-fold symmetric so far; the next harmonic decides).
FRAME_RTOL: float = 1e-6
#: Fronts and layers whose heights along the base normal differ by less than ``HEIGHT_TIE_RTOL`` times
#: the part's size are level: the build order takes the earlier one (not the rounding of the motion).
HEIGHT_TIE_RTOL: float = 1e-9

#: Split bodies (:mod:`nuslice.geometry.split`): a point within ``SPLIT_RTOL`` times the part's size of a
#: split plane lies on it, and a piece that comes that close to its body's base plane reaches it.
SPLIT_RTOL: float = 1e-7
#: A split plane in which a face of the part lies is moved this much (times the part's size) along its normal.
SPLIT_SHIFT_RTOL: float = 1e-4

# ---------------------------------------------------------------------- absolute guards
#: A norm, span, area or denominator at most this (in its own unit) is treated as zero:
#: the guard against a division by zero (not a geometric tolerance).
DIV_EPS: float = 1e-12
#: A direction (a sum or difference of unit vectors) shorter than this is treated as vanishing.
UNIT_EPS: float = 1e-9
#: The normal cones of the index blocks (the flat-underside hint's prefilter) are widened by this
#: angle (radians) so that rounding in their axes and half-angles never leaves a face out.
CONE_SLACK_RAD: float = 1e-9
#: The smallest span of the Morton-code grid of the spatial index (a flat part's zero extent).
TINY_SPAN: float = 1e-300
#: A colour or axis range of the 3-D view narrower than this is widened (display only).
RANGE_EPS: float = 1e-9

# ---------------------------------------------------------------------- metrics and strategies
#: Default distance tolerance of the metrics' facet assignment, times the part's size.
METRICS_RTOL: float = 1e-6
#: A weighted percentile's target share is lowered by this relative amount (rounding of the cumulative sum).
PERCENTILE_RTOL: float = 1e-12
#: The last fallback of a cap plane: this fraction of the cap height lower than the highest point.
CAP_FALLBACK_RTOL: float = 1e-3
#: The crown strategy: optimiser tolerance of the minimal spherical cap, and the cosine below which
#: a direction counts as perpendicular to the previous one.
CROWN_FTOL: float = 1e-12
CROWN_PERP_EPS: float = 1e-6

#: Deposition paths (``nuslice.paths``). Outlines are simplified before offsetting by
#: ``PATH_SIMPLIFY_RTOL * width`` (the resampling tolerance: every path point lies within it of
#: the exact offset curve). A stored quaternion whose norm differs from 1 by more than
#: ``QUATERNION_ATOL`` is refused by the toolpaths reader. Speeds that differ from the process
#: law by more than ``PROCESS_RTOL`` (relative) count as clamped.
PATH_SIMPLIFY_RTOL: float = 5e-3
QUATERNION_ATOL: float = 1e-5
PROCESS_RTOL: float = 1e-9
#: A direction (a unit-vector difference, a tangent, a projected axis) shorter than
#: ``DIRECTION_EPS`` is degenerate: the paths kernels then fall back to a neighbour's or
#: the layer frame's direction, and the G-code writer holds the free C axis.
DIRECTION_EPS: float = 1e-9
#: Relative slack when a length is divided into pieces of at most a given spacing (so a
#: segment exactly ``k`` spacings long is cut into ``k`` pieces, not ``k + 1``).
SPACING_RTOL: float = 1e-9
#: The beads of a region carry its area (``sum(share x length)``) to within ``SHARE_RTOL``
#: of it after balancing (``nuslice.paths.plan``).
SHARE_RTOL: float = 1e-6

# ---------------------------------------------------------------------- CAD parts (exact geometry)
#: The chord tolerance of a CAD part's loops is never coarser than this fraction of the layer height.
CHORD_OF_LAYER: float = 0.01
#: Section edges whose ends are closer than this (times the part's size) are joined into one loop.
CHAIN_RTOL: float = 1e-6
#: An exact loop replaces a mesh loop when its median distance to the mesh loop's points is at most
#: the loop's longest mesh segment plus this many chord tolerances ...
MATCH_CHORDS: float = 10.0
#: ... and its length agrees with the mesh loop's within this fraction (plus MATCH_CHORDS chords).
MATCH_LENGTH_RTOL: float = 0.05
