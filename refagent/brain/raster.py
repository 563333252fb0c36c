"""Raster geometry on boolean cell maps: inflation by a disk and exact segment traversal.

Coordinates here are *cell units* of an array: array cell ``[ix, iy]`` covers the square
``[ix, ix + 1) x [iy, iy + 1)``; a point ``(u, v)`` in cell units lies in cell
``(floor(u), floor(v))``. The grid and the planner convert metres to cell units before
calling these functions, so the geometry is written once.
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
import numpy.typing as npt

from refagent.brain import kernels

BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]

#: Intervals of a segment shorter than this (in cells) are ignored: they arise where the
#: segment passes exactly through a cell corner, touching the diagonal cells in one point.
_CORNER_EPS = kernels.CORNER_EPS


def disk_offsets(radius_cells: float) -> list[tuple[int, int]]:
    """Offsets ``(di, dj)`` of the cells a disk of ``radius_cells`` centred on a cell centre
    overlaps with positive area (exact circle-to-square distance, strictly below the radius).

    A cell at offset ``(di, dj)`` is within reach when the nearest point of its square is
    closer than the radius to the centre of cell ``(0, 0)``; ``(0, 0)`` is always included.
    """
    if not math.isfinite(radius_cells) or radius_cells < 0:
        raise ValueError(f"radius_cells must be finite and >= 0, got {radius_cells!r}")
    n = math.ceil(radius_cells + 0.5)
    out: list[tuple[int, int]] = []
    for di in range(-n, n + 1):
        for dj in range(-n, n + 1):
            gap = math.hypot(max(abs(di) - 0.5, 0.0), max(abs(dj) - 0.5, 0.0))
            if (di, dj) == (0, 0) or gap < radius_cells:
                out.append((di, dj))
    return out


def inflate(occupied: BoolArray, radius_cells: float) -> BoolArray:
    """Dilate ``occupied`` by a disk: a cell becomes blocked when a disk of ``radius_cells``
    around its centre overlaps an occupied cell (see :func:`disk_offsets`).

    Separable, since every row of the disk is one run of offsets ``-w .. w``: the map is
    first dilated along ``iy`` by each run's half-width ``w`` (grown one cell at a time),
    then the rows of the disk are OR-ed in, shifted along ``ix``. About three times fewer
    shifted ORs than one per offset of the disk, and never a loop over cells.
    """
    if occupied.ndim != 2:
        raise ValueError(f"occupied must be a 2-D array, got shape {occupied.shape}")
    occ = np.asarray(occupied, dtype=np.bool_)
    nx, ny = occ.shape
    runs = _disk_runs(float(radius_cells))
    along: dict[int, BoolArray] = {0: occ}
    grown = occ
    for w in range(1, max(w for _, w in runs) + 1):
        grown = grown.copy()
        if w < ny:
            grown[:, w:] |= occ[:, :-w]  # occupied w cells below
            grown[:, :-w] |= occ[:, w:]  # and w cells above
        along[w] = grown
    out = np.zeros_like(occ)
    for di, w in runs:
        if abs(di) >= nx:
            continue
        # out[i, :] |= along[w][i + di, :] wherever i + di is inside the array
        dst_x = slice(max(-di, 0), nx - max(di, 0))
        src_x = slice(max(di, 0), nx - max(-di, 0))
        out[dst_x] |= along[w][src_x]
    return out


@functools.lru_cache(maxsize=64)
def _disk_runs(radius_cells: float) -> tuple[tuple[int, int], ...]:
    """The disk of :func:`disk_offsets` as one run ``dj = -w .. w`` per row ``di``:
    ``((di, w), ...)``. A disk is symmetric and convex, so each row is such a run.
    Cached: a planner inflates by the same two or three radii again and again."""
    runs: dict[int, int] = {}
    offsets = disk_offsets(radius_cells)
    for di, dj in offsets:
        runs[di] = max(runs.get(di, 0), abs(dj))
    assert len(offsets) == sum(2 * w + 1 for w in runs.values()), "disk rows are runs"
    return tuple(sorted(runs.items()))


def _check_finite(x0: float, y0: float, x1: float, y1: float) -> None:
    for value in (x0, y0, x1, y1):
        if not math.isfinite(value):
            raise ValueError(f"segment end points must be finite, got {(x0, y0, x1, y1)!r}")


def segment_cells(x0: float, y0: float, x1: float, y1: float) -> tuple[IntArray, IntArray]:
    """Every cell whose interior the segment ``(x0, y0) -> (x1, y1)`` (cell units) crosses,
    in order from the first point, and the cells holding the two end points.

    Exact: the segment is cut at every integer grid line it crosses and each piece is
    assigned to the cell holding its midpoint. A segment through a cell corner does not
    count the two diagonal cells it only touches in that corner point.
    """
    _check_finite(x0, y0, x1, y1)
    dx = x1 - x0
    dy = y1 - y0
    parts: list[FloatArray] = [np.array([0.0, 1.0])]
    if dx != 0.0:
        ks = np.arange(math.floor(min(x0, x1)) + 1, math.ceil(max(x0, x1)), dtype=np.float64)
        parts.append((ks - x0) / dx)
    if dy != 0.0:
        ks = np.arange(math.floor(min(y0, y1)) + 1, math.ceil(max(y0, y1)), dtype=np.float64)
        parts.append((ks - y0) / dy)
    t = np.sort(np.concatenate(parts))
    lengths = np.diff(t)
    if lengths.size == 0 or not np.any(lengths > _CORNER_EPS):
        mids = np.array([0.5])
    else:
        mids = ((t[:-1] + t[1:]) * 0.5)[lengths > _CORNER_EPS]
    ix = np.floor(x0 + mids * dx).astype(np.int64)
    iy = np.floor(y0 + mids * dy).astype(np.int64)
    # an end point on a grid line lies in the cell above/right of it, which the pieces
    # need not cross: it is added, so that the end points' own cells always count
    first = (math.floor(x0), math.floor(y0))
    last = (math.floor(x1), math.floor(y1))
    if (int(ix[0]), int(iy[0])) != first:
        ix = np.concatenate([[first[0]], ix])
        iy = np.concatenate([[first[1]], iy])
    if (int(ix[-1]), int(iy[-1])) != last:
        ix = np.concatenate([ix, [last[0]]])
        iy = np.concatenate([iy, [last[1]]])
    return ix, iy


def segment_is_free(blocked: BoolArray, x0: float, y0: float, x1: float, y1: float) -> bool:
    """True when no cell the segment crosses (see :func:`segment_cells`) is blocked and the
    whole segment lies inside the array (cells outside count as blocked)."""
    _check_finite(x0, y0, x1, y1)
    if kernels.COMPILED:  # the compiled twin, the same answer (refagent.brain.kernels)
        return bool(kernels.compiled_kernels.segment_free(blocked, x0, y0, x1, y1))
    crossings = abs(math.floor(x1) - math.floor(x0)) + abs(math.floor(y1) - math.floor(y0))
    nx, ny = blocked.shape
    if crossings <= _SHORT_SEGMENT:
        # short segments, the planner's smoothing checks above all, are walked in plain
        # Python: numpy's per-call cost is many times the work on a dozen cells
        cells = _segment_cells_list(x0, y0, x1, y1)
        for i, j in cells:
            if not (0 <= i < nx and 0 <= j < ny):
                return False
        return not any(blocked[i, j] for i, j in cells)
    ix, iy = segment_cells(x0, y0, x1, y1)
    if ix.min() < 0 or iy.min() < 0 or ix.max() >= nx or iy.max() >= ny:
        return False
    return not bool(blocked[ix, iy].any())


#: Segments crossing at most this many grid lines are walked by `_segment_cells_list`.
_SHORT_SEGMENT = 40


def _segment_cells_list(x0: float, y0: float, x1: float, y1: float) -> list[tuple[int, int]]:
    """:func:`segment_cells` as a list of ``(ix, iy)``, computed with the same floating-
    point operations in the same order, so that both give the same cells bit for bit
    (a test checks it)."""
    dx = x1 - x0
    dy = y1 - y0
    t = [0.0, 1.0]
    if dx != 0.0:
        t += [(k - x0) / dx for k in range(math.floor(min(x0, x1)) + 1, math.ceil(max(x0, x1)))]
    if dy != 0.0:
        t += [(k - y0) / dy for k in range(math.floor(min(y0, y1)) + 1, math.ceil(max(y0, y1)))]
    t.sort()
    mids = [(a + b) * 0.5 for a, b in itertools.pairwise(t) if b - a > _CORNER_EPS]
    if not mids:
        mids = [0.5]
    cells = [(math.floor(x0 + m * dx), math.floor(y0 + m * dy)) for m in mids]
    first = (math.floor(x0), math.floor(y0))
    last = (math.floor(x1), math.floor(y1))
    if cells[0] != first:
        cells.insert(0, first)
    if cells[-1] != last:
        cells.append(last)
    return cells
