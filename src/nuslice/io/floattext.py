"""Numbers of the layers file formatted in bulk: the text ``json.dumps`` gives, without a Python float per value.

The layers file holds the loops' points and thicknesses rounded to 6 decimals
(``np.round(x, 6)``), written by the JSON encoder as ``repr`` of each Python float.
For a rounded value ``r`` with ``|r| < 1e9`` that text is fixed by the integer
``k = rint(r * 1e6)`` and the sign of ``r``: ``r`` is the double nearest to
``k / 1e6``, so its shortest round-trip representation is the decimal ``k / 1e6``
with trailing zeros removed (``12.5``, ``-0.000123``, ``3.0``, ``-0.0``), in
Python's exponent notation below ``1e-4`` (``5e-06``, ``-1.2e-05``).

:func:`json_arrays` builds those characters for all values at once: each value is
a fixed-width row of bytes (the brackets and commas of its JSON arrays around it)
assembled from tables of three-digit groups, with spaces where a row has no
character; the spaces are then deleted from the whole text at once (``bytes.translate``) (the JSON
writer puts no spaces between numbers). The tests compare it with ``json.dumps``.
"""

from __future__ import annotations

import numpy as np

from ..parallel import for_chunks

__all__ = ["BULK_LIMIT", "json_arrays"]

#: Values at least this large (in magnitude, after rounding) are left to the JSON encoder.
BULK_LIMIT = 1e9
_SCALE = 1e6  # 6 decimals
_SP = ord(" ")
_END = "|"  # ends each array's text in the joined bytes (never part of a number)
#: Values per chunk of :func:`json_arrays` (each value's text is made alone: chunks on two threads for many values).
_CHUNK = 1 << 17


def _tables() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Three-digit groups: all digits, leading zeros as spaces, trailing zeros as spaces; the small values' exponent texts."""
    full = np.array([list(f"{i:03d}".encode()) for i in range(1000)], np.uint8)
    lead = np.array([list(f"{i:>3d}".encode()) for i in range(1000)], np.uint8)
    trail = np.array([list(f"{i:03d}".rstrip("0").ljust(3).encode()) if i else list(b"0  ") for i in range(1000)], np.uint8)
    small = np.array([list(repr(i / _SCALE).ljust(7).encode()) for i in range(100)], np.uint8)  # 1e-06 .. 9.9e-05 (0: unused)
    return full, lead, trail, small


_FULL, _LEAD, _TRAIL, _SMALL = _tables()


def _put(out: np.ndarray, at: int, table: np.ndarray, idx: np.ndarray, sel: np.ndarray | None = None) -> None:
    """``out[at:at+3, sel] = table[idx[sel]].T`` (every value when ``sel`` is None), a contiguous column at a time."""
    if sel is None:
        for j in range(table.shape[1]):
            table[:, j].take(idx, out=out[at + j])
    elif len(sel):
        ids = idx[sel]
        for j in range(table.shape[1]):
            out[at + j, sel] = table[:, j].take(ids)


def _number_rows(r: np.ndarray, out: np.ndarray) -> None:
    """``out`` (17, n) uint8: ``repr`` of each rounded value down its column, padded with spaces anywhere."""
    k = np.rint(r * _SCALE).astype(np.int64)
    a = np.abs(k)
    ip, frac = np.divmod(a, 1_000_000)
    out[0, np.signbit(r)] = ord("-")
    # integer part in rows 1..9: groups of three, leading zeros as spaces
    g1, g0 = np.divmod(ip, 1000)
    mid = np.flatnonzero(ip >= 1000)
    _put(out, 7, _LEAD, g0)
    if len(mid):
        _put(out, 7, _FULL, g0, mid)
        g2, g1 = np.divmod(g1, 1000)
        _put(out, 4, _LEAD, g1, mid)
        big = np.flatnonzero(ip >= 1_000_000)
        _put(out, 4, _FULL, g1, big)
        _put(out, 1, _LEAD, g2, big)
    out[10] = ord(".")
    # fraction in rows 11..16: trailing zeros as spaces, at least one digit
    hi, lo = np.divmod(frac, 1000)
    some = np.flatnonzero(lo)
    _put(out, 11, _TRAIL, hi)
    _put(out, 11, _FULL, hi, some)
    _put(out, 14, _TRAIL, lo, some)
    # below 1e-4 (k = 1 .. 99): Python's exponent notation
    sel = np.flatnonzero((a > 0) & (a < 100))
    if len(sel):
        for j in range(_SMALL.shape[1]):
            out[1 + j, sel] = _SMALL[:, j].take(a[sel])
        out[8:, sel] = _SP


def json_arrays(values: np.ndarray, groups: np.ndarray, row: int) -> list[str] | None:
    """The JSON text of ``values`` split into arrays, as ``json.dumps`` writes them without spaces.

    Parameters
    ----------
    values : (n,) float
        Values already rounded to 6 decimals (``np.round(x, 6)``), in order.
    groups : (g + 1,) int
        Array ``i`` holds the rows ``groups[i]:groups[i + 1]`` (offsets into the rows).
    row : int
        Values per row: 1 gives flat arrays (``[a,b,c]``), 3 arrays of triples
        (``[[x,y,z],[x,y,z]]``).

    Returns
    -------
    list of str or None
        One text per array, or None when a value is not finite or not below
        ``BULK_LIMIT`` in magnitude (the caller then uses the JSON encoder).
    """
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    groups = np.asarray(groups, dtype=np.int64)
    n = len(v)
    if not (np.abs(v) < BULK_LIMIT).all():  # NaN fails too
        return None
    sizes = np.diff(groups)
    if n == 0:
        return ["[]"] * len(sizes)
    col = np.arange(n) % row
    rows = np.arange(n) // row
    nonempty = sizes > 0
    opens = np.zeros(n // row, bool)
    closes = np.zeros(n // row, bool)
    opens[groups[:-1][nonempty]] = True
    closes[groups[1:][nonempty] - 1] = True
    mat = np.full((2 + 17 + 3, n), _SP, np.uint8)  # a column per value (contiguous writes), transposed at the end
    # before a value: "[" opening its array, "[" opening its row (rows of several values)
    first = col == 0
    mat[0, first & opens[rows]] = ord("[")
    if row > 1:
        mat[1, first] = ord("[")
    for_chunks(lambda s, e: _number_rows(v[s:e], mat[2:19, s:e]), n, _CHUNK)  # (each value's column alone: two threads)
    # after it: "," inside a row; at a row's end "]" closing the row, then "]|" closing the array or ","
    end = col == row - 1
    last = end & closes[rows]
    mat[19] = ord(",")
    if row > 1:
        mat[19, end] = ord("]")
        mat[20, end] = ord(",")
        mat[20, last] = ord("]")
        mat[21, last] = ord(_END)
    else:
        mat[19, last] = ord("]")
        mat[20, last] = ord(_END)
    rows_text = for_chunks(lambda s, e: np.ascontiguousarray(mat[:, s:e].T).tobytes(), n, _CHUNK)
    text = b"".join(rows_text).translate(None, b" ").decode("ascii")
    texts = iter(text.split(_END))
    return [next(texts) if s else "[]" for s in sizes.tolist()]
