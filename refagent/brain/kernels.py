"""The brain's measured hot spots, each as a plain numpy reference and, when numba is
installed (the ``fast`` extra), a compiled twin of it.

The numpy functions are the reference: they are the code to read, and they run when
numba is absent. A compiled twin walks the same elements in the same order and does the
same floating-point operations on them (no fast-math, so no reordering or fused
multiply-adds), so both give the same maps bit for bit; tests/brain/test_brain_kernels.py
holds every pair equal on recorded and random input, and a whole-robot run equal with
either. Which one the brain uses is fixed at import: the compiled one when numba can be
imported, unless the environment sets ``GROUNDCOMM_NUMBA=0``; `COMPILED` says which,
and `select` changes it.

Kernels:

- `sonar_evidence`: the candidate cells of a sonar reading and the log-odds change each
  gets (`OccupancyGrid._fuse_templates`);
- `add_evidence`: adds those changes into the map window and clamps it;
- `fill_disk`: sets the cells of a disk, the robot's footprint (`mark_free_disk`);
- `segment_free`: compiled only, the twin of `refagent.brain.raster.segment_is_free`
  (whose reference stays there, with the segment geometry it shares), which the
  planner's smoothing and path checks call tens of thousands of times a run;
- `adjacent_pairs` and `components`: compiled only, the twins of the quad-tree's
  `_adjacent_pairs` and `_components` (refagent.brain.quadtree), most of a
  decomposition's cost.
"""

from __future__ import annotations

import bisect
import math
import os
from types import SimpleNamespace
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from refagent.brain.beams import ANGLE_BINS, SUBCELLS, TemplateSet, angle_bin

#: Pieces of a segment shorter than this (cells) are corner touches (refagent.brain.raster).
CORNER_EPS = 1e-9

__all__ = [
    "COMPILED",
    "Beams",
    "add_evidence",
    "compiled_kernels",
    "fill_disk",
    "numpy_kernels",
    "select",
    "sonar_evidence",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


class Beams(NamedTuple):
    """The settings of one sonar reading's fusion (`sonar_evidence`)."""

    max_range: float  # a range at or beyond this is no echo
    mount: float  # distance of the transducers from the robot's centre
    resolution: float  # of the map
    half_thickness: float  # half the radial thickness of the arc at an echo
    clear: float  # how far a beam without echo clears
    margin: float  # how far the quantised apex may lie from the true one
    cos_free: float  # cosine of half the free cone's opening
    cos_hit: float  # cosine of half the hit arc's opening
    hit_tolerance: float  # a cell this close to the echo range is on the arc
    logodds_free: float  # the change of a free cell
    logodds_occupied: float  # the change of a cell on the arc


class numpy_kernels:  # a namespace, named like a module
    """The reference implementations (numpy)."""

    @staticmethod
    def sonar_evidence(
        templates: TemplateSet,
        x: float,
        y: float,
        theta: float,
        ang: FloatArray,
        rng: FloatArray,
        beams: Beams,
    ) -> tuple[IntArray, IntArray, FloatArray]:
        """The candidate cells of one sonar reading taken at pose ``(x, y, theta)`` and
        the log-odds change of each (0 for a candidate left as it is).

        Beam ``k`` points at mounting angle ``ang[k]`` and heard an echo at ``rng[k]``
        (inf for none). Its candidates are the cells of its template (the quantised cone
        of its direction and apex) out to its reach; a candidate is free when it lies in
        the free cone short of the echo (or of ``clear``), and occupied when it lies in
        the hit cone within ``hit_tolerance`` of the echo range. Returns the candidates'
        cell coordinates and changes, beam by beam, each beam's in template order."""
        res = beams.resolution
        half_t = beams.half_thickness
        cells_i: list[IntArray] = []
        cells_j: list[IntArray] = []
        apex_i: list[int] = []
        apex_j: list[int] = []
        per_beam: list[tuple[float, float, float, float, float, float]] = []
        counts: list[int] = []
        for a, r in zip(ang.tolist(), rng.tolist(), strict=True):
            phi = theta + a
            cos_phi, sin_phi = math.cos(phi), math.sin(phi)
            sx = x + beams.mount * cos_phi
            sy = y + beams.mount * sin_phi
            ci, cj = math.floor(sx / res), math.floor(sy / res)
            sub_i = min(SUBCELLS - 1, int((sx / res - ci) * SUBCELLS))
            sub_j = min(SUBCELLS - 1, int((sy / res - cj) * SUBCELLS))
            echo = r < beams.max_range
            reach = r + half_t if echo else beams.clear
            tpl = templates.get(angle_bin(phi), sub_i, sub_j)
            n = bisect.bisect_right(tpl.dist_list, reach + beams.margin)
            cells_i.append(tpl.di[:n])
            cells_j.append(tpl.dj[:n])
            apex_i.append(ci)
            apex_j.append(cj)
            counts.append(n)
            # apex, axis, echo range (inf for none), end of the free part
            per_beam.append(
                (
                    sx,
                    sy,
                    cos_phi,
                    sin_phi,
                    r if echo else math.inf,
                    r - half_t if echo else beams.clear,
                )
            )
        repeat = np.array(counts, dtype=np.int64)
        all_i = np.concatenate(cells_i) + np.repeat(np.array(apex_i, dtype=np.int64), repeat)
        all_j = np.concatenate(cells_j) + np.repeat(np.array(apex_j, dtype=np.int64), repeat)
        p = np.array(per_beam, dtype=np.float64).reshape(-1, 6).repeat(repeat, axis=0)
        dx = (all_i + 0.5) * res - p[:, 0]
        dy = (all_j + 0.5) * res - p[:, 1]
        dist = np.sqrt(dx * dx + dy * dy)
        along = dx * p[:, 2] + dy * p[:, 3]
        free = (along >= dist * beams.cos_free) & (dist < p[:, 5])
        occ = (along >= dist * beams.cos_hit) & (np.abs(dist - p[:, 4]) <= beams.hit_tolerance)
        delta = np.where(free, beams.logodds_free, 0.0) + np.where(
            occ, beams.logodds_occupied, 0.0
        )
        return all_i, all_j, delta

    @staticmethod
    def add_evidence(
        window: FloatArray,
        all_i: IntArray,
        all_j: IntArray,
        delta: FloatArray,
        i_lo: int,
        j_lo: int,
        lo_min: float,
        lo_max: float,
    ) -> None:
        """Add each change ``delta[k]`` to cell ``(all_i[k], all_j[k])`` of ``window`` (a
        view of the map whose element ``[0, 0]`` is cell ``(i_lo, j_lo)``), the changes of
        one cell summed in candidate order first, then clamp the whole window to
        ``[lo_min, lo_max]`` in place. The window spans exactly the candidates' box."""
        wnx, wny = window.shape
        # summed over the box of all candidates, untouched ones included: their zero adds
        # nothing, and clipping a cell already within the clamps leaves it as it is, so
        # this equals summing the touched cells only, without selecting them first
        flat = (all_i - i_lo) * wny + (all_j - j_lo)
        total = np.bincount(flat, weights=delta, minlength=wnx * wny)
        np.clip(window + total.reshape(wnx, wny), lo_min, lo_max, out=window)


    @staticmethod
    def fill_disk(
        window: FloatArray,
        i_lo: int,
        j_lo: int,
        x: float,
        y: float,
        radius: float,
        res: float,
        own_i: int,
        own_j: int,
        value: float,
    ) -> None:
        """Set to ``value`` every cell of ``window`` (whose element ``[0, 0]`` is cell
        ``(i_lo, j_lo)``) with its centre within ``radius`` of ``(x, y)``, and the cell
        ``(own_i, own_j)``, which must lie in the window."""
        dx = (np.arange(i_lo, i_lo + window.shape[0]) + 0.5) * res - x
        dy = (np.arange(j_lo, j_lo + window.shape[1]) + 0.5) * res - y
        inside = (dx[:, None] ** 2 + dy[None, :] ** 2) <= radius * radius
        inside[own_i - i_lo, own_j - j_lo] = True  # the cell it stands in, however small
        window[inside] = value


def _compiled_kernels() -> Any:
    """The numba twins of `numpy_kernels`, or None when numba cannot be imported."""
    try:
        import numba
    except ImportError:
        return None

    jit = numba.njit(cache=True, nogil=True, error_model="numpy")

    two_pi = 2.0 * math.pi
    corner_eps = CORNER_EPS

    @jit
    def reading_evidence(  # type: ignore[no-untyped-def]
        start, tdi, tdj, tdist, x, y, theta, ang, rng, beams
    ):
        (max_r, mount, res, half_t, clear, margin, cos_free, cos_hit, tol, lf, lo) = beams
        nb = ang.size
        first = np.empty(nb, dtype=np.int64)
        counts = np.empty(nb, dtype=np.int64)
        total = 0
        for b in range(nb):
            phi = theta + ang[b]
            sx = x + mount * math.cos(phi)
            sy = y + mount * math.sin(phi)
            ci, cj = math.floor(sx / res), math.floor(sy / res)
            sub_i = min(SUBCELLS - 1, int((sx / res - ci) * SUBCELLS))
            sub_j = min(SUBCELLS - 1, int((sy / res - cj) * SUBCELLS))
            r = rng[b]
            reach = r + half_t if r < max_r else clear
            bin_ = int((phi % two_pi) / two_pi * ANGLE_BINS) % ANGLE_BINS
            k = (bin_ * SUBCELLS + sub_i) * SUBCELLS + sub_j
            lo_k, hi_k = start[k], start[k + 1]
            # bisect_right: the candidates not further than reach + margin
            n = np.searchsorted(tdist[lo_k:hi_k], reach + margin, side="right")
            first[b] = lo_k
            counts[b] = n
            total += n
        all_i = np.empty(total, dtype=np.int64)
        all_j = np.empty(total, dtype=np.int64)
        delta = np.empty(total, dtype=np.float64)
        m = 0
        for b in range(nb):
            phi = theta + ang[b]
            c, s = math.cos(phi), math.sin(phi)
            sx = x + mount * c
            sy = y + mount * s
            ci, cj = math.floor(sx / res), math.floor(sy / res)
            r = rng[b]
            echo = r < max_r
            echo_r = r if echo else math.inf
            free_to = r - half_t if echo else clear
            for t in range(first[b], first[b] + counts[b]):
                ii = tdi[t] + ci
                jj = tdj[t] + cj
                dx = (ii + 0.5) * res - sx
                dy = (jj + 0.5) * res - sy
                dist = math.sqrt(dx * dx + dy * dy)
                along = dx * c + dy * s
                f = lf if (along >= dist * cos_free and dist < free_to) else 0.0
                o = lo if (along >= dist * cos_hit and abs(dist - echo_r) <= tol) else 0.0
                all_i[m] = ii
                all_j[m] = jj
                delta[m] = f + o
                m += 1
        return all_i, all_j, delta

    def sonar_evidence(  # type: ignore[no-untyped-def]
        templates, x, y, theta, ang, rng, beams
    ):
        table = templates.table()
        return reading_evidence(
            table.start, table.di, table.dj, table.dist, x, y, theta, ang, rng, tuple(beams)
        )

    @jit
    def add_evidence(window, all_i, all_j, delta, i_lo, j_lo, lo_min, lo_max):  # type: ignore[no-untyped-def]
        wnx, wny = window.shape
        total = np.zeros(wnx * wny, dtype=np.float64)
        for k in range(delta.size):
            total[(all_i[k] - i_lo) * wny + (all_j[k] - j_lo)] += delta[k]
        for a in range(wnx):
            for b in range(wny):
                v = window[a, b] + total[a * wny + b]
                # np.clip's order: the lower bound first, then the upper one
                if v < lo_min:
                    v = lo_min
                if v > lo_max:
                    v = lo_max
                window[a, b] = v

    @jit
    def fill_disk(window, i_lo, j_lo, x, y, radius, res, own_i, own_j, value):  # type: ignore[no-untyped-def]
        r2 = radius * radius
        for a in range(window.shape[0]):
            dx = (i_lo + a + 0.5) * res - x
            for b in range(window.shape[1]):
                dy = (j_lo + b + 0.5) * res - y
                if dx * dx + dy * dy <= r2:
                    window[a, b] = value
        window[own_i - i_lo, own_j - j_lo] = value

    @jit
    def segment_free(blocked, x0, y0, x1, y1):  # type: ignore[no-untyped-def]
        # the cells of raster._segment_cells_list (the same floating-point operations),
        # each checked as it is found: inside the map and not blocked
        nx_, ny_ = blocked.shape
        dx = x1 - x0
        dy = y1 - y0
        kx0, kx1 = math.floor(min(x0, x1)) + 1, math.ceil(max(x0, x1))
        ky0, ky1 = math.floor(min(y0, y1)) + 1, math.ceil(max(y0, y1))
        n = 2
        if dx != 0.0:
            n += max(0, kx1 - kx0)
        if dy != 0.0:
            n += max(0, ky1 - ky0)
        t = np.empty(n, dtype=np.float64)
        t[0] = 0.0
        t[1] = 1.0
        m = 2
        if dx != 0.0:
            for k in range(kx0, kx1):
                t[m] = (k - x0) / dx
                m += 1
        if dy != 0.0:
            for k in range(ky0, ky1):
                t[m] = (k - y0) / dy
                m += 1
        t.sort()
        # the end points' own cells always count
        for i, j in ((math.floor(x0), math.floor(y0)), (math.floor(x1), math.floor(y1))):
            if not (0 <= i < nx_ and 0 <= j < ny_) or blocked[i, j]:
                return False
        pieces = 0
        for q in range(n - 1):
            a, b = t[q], t[q + 1]
            if b - a > corner_eps:
                pieces += 1
                mid = (a + b) * 0.5
                i, j = math.floor(x0 + mid * dx), math.floor(y0 + mid * dy)
                if not (0 <= i < nx_ and 0 <= j < ny_) or blocked[i, j]:
                    return False
        if pieces == 0:
            i, j = math.floor(x0 + 0.5 * dx), math.floor(y0 + 0.5 * dy)
            if not (0 <= i < nx_ and 0 <= j < ny_) or blocked[i, j]:
                return False
        return True

    @jit
    def adjacent_pairs(first, second):  # type: ignore[no-untyped-def]
        # the distinct pairs (a, b) of neighbouring cells of two leaves, sorted by a then
        # b, as quadtree._adjacent_pairs gives them
        nx_, ny_ = first.shape
        count = 1
        for p in range(nx_):
            for q in range(ny_):
                count = max(count, first[p, q] + 1, second[p, q] + 1)
        keys = np.empty(nx_ * ny_, dtype=np.int64)
        m = 0
        for p in range(nx_):
            for q in range(ny_):
                a, b = first[p, q], second[p, q]
                if a >= 0 and b >= 0 and a != b:
                    keys[m] = a * count + b
                    m += 1
        unique = np.unique(keys[:m])
        return unique // count, unique % count

    @jit
    def components(n, a, b):  # type: ignore[no-untyped-def]
        # union-find; components numbered in order of their smallest node, as
        # quadtree._components numbers them
        parent = np.arange(n)
        for k in range(a.size):
            ra, rb = a[k], b[k]
            while parent[ra] != ra:
                ra = parent[ra]
            while parent[rb] != rb:
                rb = parent[rb]
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)
        ids = np.empty(n, dtype=np.int64)
        label = np.full(n, -1, dtype=np.int64)
        next_id = 0
        for node in range(n):
            root = node
            while parent[root] != root:
                root = parent[root]
            if label[root] < 0:
                label[root] = next_id
                next_id += 1
            ids[node] = label[root]
        return ids

    return SimpleNamespace(
        sonar_evidence=sonar_evidence,
        add_evidence=add_evidence,
        fill_disk=fill_disk,
        segment_free=segment_free,
        adjacent_pairs=adjacent_pairs,
        components=components,
    )


#: The compiled kernels (None when numba is not installed), whether or not they are used.
compiled_kernels = _compiled_kernels()
#: Whether the brain uses the compiled kernels.
COMPILED = compiled_kernels is not None and os.environ.get("GROUNDCOMM_NUMBA", "1") != "0"

_NAMES = ("sonar_evidence", "add_evidence", "fill_disk")


def select(compiled: bool) -> None:
    """Use the compiled kernels (True) or the numpy ones (False) from now on, in this
    process (for tests and benchmarks that compare the two). Raises ``RuntimeError`` when
    the compiled ones are asked for without numba."""
    global COMPILED
    if compiled and compiled_kernels is None:
        raise RuntimeError("the compiled kernels need numba (pip install 'groundcomm[fast]')")
    chosen = compiled_kernels if compiled else numpy_kernels
    for name in _NAMES:
        globals()[name] = getattr(chosen, name)
    COMPILED = compiled


sonar_evidence: Any
add_evidence: Any
fill_disk: Any
select(COMPILED)
