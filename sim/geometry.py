"""Plane geometry of the world, vectorised with numpy.

Every solid of an arena (wall pieces, obstacles, the boundary) is a convex quadrilateral
given counter-clockwise. From the solids come three flat arrays used by the sensors:
their edges (for range finding), their diagonals (for line-of-sight tests: a segment
between two points outside a convex quadrilateral crosses it exactly when it crosses
one of its diagonals) and the polygons themselves (for clearance and inside tests).

Nothing here loops over rays or points in Python; the loops run over a handful of
array operations, so the cost grows with the number of array elements only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from . import kernels

__all__ = [
    "EdgeTerms",
    "FloatArray",
    "RayRing",
    "SightWalls",
    "cast_rays",
    "cast_ring",
    "clearance",
    "pairs_blocked",
    "polygon_diagonals",
    "polygon_edges",
    "rect_polygon",
    "segment_polygon",
    "segments_blocked",
]

FloatArray = NDArray[np.float64]


def rect_polygon(x0: float, y0: float, x1: float, y1: float) -> FloatArray:
    """The axis-aligned rectangle [x0, x1] x [y0, y1] as a (4, 2) counter-clockwise polygon."""
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


def segment_polygon(
    a: tuple[float, float],
    b: tuple[float, float],
    half_thickness: float,
    extend_a: bool,
    extend_b: bool,
) -> FloatArray:
    """A wall piece from a to b with the given half thickness, as a (4, 2) CCW polygon.

    An end is pushed out by the half thickness when ``extend_*`` is set, so that walls
    meeting at a corner close it; the ends beside a door gap are not extended, so the
    gap keeps its nominal width.
    """
    pa = np.asarray(a, dtype=np.float64)
    pb = np.asarray(b, dtype=np.float64)
    length = float(np.hypot(*(pb - pa)))
    u = (pb - pa) / length
    n = np.array([-u[1], u[0]])
    pa = pa - u * half_thickness if extend_a else pa
    pb = pb + u * half_thickness if extend_b else pb
    h = n * half_thickness
    return np.array([pa - h, pb - h, pb + h, pa + h], dtype=np.float64)


def polygon_edges(polygons: list[FloatArray]) -> tuple[FloatArray, FloatArray]:
    """Start points and end points, each (E, 2), of every edge of the polygons."""
    if not polygons:
        empty = np.zeros((0, 2))
        return empty, empty.copy()
    stack = np.stack(polygons)  # (P, 4, 2)
    start = stack.reshape(-1, 2)
    end = np.roll(stack, -1, axis=1).reshape(-1, 2)
    return start.copy(), end.copy()


def polygon_diagonals(polygons: list[FloatArray]) -> tuple[FloatArray, FloatArray]:
    """Start and end points, each (2P, 2), of both diagonals of every quadrilateral."""
    if not polygons:
        empty = np.zeros((0, 2))
        return empty, empty.copy()
    stack = np.stack(polygons)
    start = np.concatenate([stack[:, 0], stack[:, 1]])
    end = np.concatenate([stack[:, 2], stack[:, 3]])
    return start, end


def clearance(points: FloatArray, polygons: list[FloatArray]) -> FloatArray:
    """Distance from each of the (N, 2) points to the nearest solid; 0 inside a solid."""
    n = points.shape[0]
    if not polygons:
        return np.full(n, np.inf)
    stack = np.stack(polygons)  # (P, 4, 2)
    a = stack.reshape(-1, 2)
    b = np.roll(stack, -1, axis=1).reshape(-1, 2)
    out = np.empty(n)
    chunk = 4096  # bounds the (chunk, E) temporaries
    for lo in range(0, n, chunk):
        p = points[lo : lo + chunk]
        d = b - a  # (E, 2)
        ap_x = p[:, 0, None] - a[None, :, 0]
        ap_y = p[:, 1, None] - a[None, :, 1]
        len2 = np.maximum((d * d).sum(axis=1), 1e-18)
        s = np.clip((ap_x * d[:, 0] + ap_y * d[:, 1]) / len2, 0.0, 1.0)
        dx = ap_x - s * d[:, 0]
        dy = ap_y - s * d[:, 1]
        dist = np.sqrt(dx * dx + dy * dy).min(axis=1)
        # Inside a CCW convex polygon: on the left of all four edges.
        cross = d[:, 0] * ap_y - d[:, 1] * ap_x  # (chunk, E)
        inside = np.any(np.all(cross.reshape(len(p), -1, 4) >= 0.0, axis=2), axis=1)
        out[lo : lo + chunk] = np.where(inside, 0.0, dist)
    return out


def cast_rays(
    origins: FloatArray,
    angles: FloatArray,
    edge_a: FloatArray,
    edge_b: FloatArray,
    circles: FloatArray,
    circle_radius: float,
    max_range: float,
) -> FloatArray:
    """Distance along each ray to the first edge or circle it meets; inf for none.

    ``origins`` is (R, 2): one origin per group of rays (a robot's centre); ``angles``
    is (R, K), world angles of the K rays of each group. Edges are segments
    ``edge_a[e] -> edge_b[e]``; circles are (C, 2) centres of one radius. A circle that
    holds the origin (the robot's own body) is ignored, and so is a solid edge that faces
    away from the origin or lies beyond ``max_range``: a ray from outside a closed solid
    meets a facing edge first. Hits further than ``max_range`` are reported as inf.
    """
    r_count, k_count = angles.shape
    ux = np.cos(angles)[:, :, None]  # (R, K, 1)
    uy = np.sin(angles)[:, :, None]
    best = np.full((r_count, k_count), np.inf)
    if edge_a.shape[0]:
        best = np.minimum(best, _cast_edges(origins, ux, uy, edge_a, edge_b, max_range))
    if circles.shape[0]:
        px = circles[None, :, 0] - origins[:, 0, None]  # (R, C)
        py = circles[None, :, 1] - origins[:, 1, None]
        c = px * px + py * py - circle_radius * circle_radius  # > 0: origin outside
        near = (c > 0.0) & (c < (max_range + circle_radius) ** 2)
        if near.any():
            bproj = ux * px[:, None, :] + uy * py[:, None, :]  # (R, K, C)
            disc = bproj * bproj - c[:, None, :]
            with np.errstate(invalid="ignore"):
                t = bproj - np.sqrt(disc)
            hit = (disc >= 0.0) & (t > 0.0) & near[:, None, :]
            best = np.minimum(best, np.where(hit, t, np.inf).min(axis=2))
    best[best > max_range] = np.inf
    return best


def _cast_edges(
    origins: FloatArray,
    ux: FloatArray,
    uy: FloatArray,
    edge_a: FloatArray,
    edge_b: FloatArray,
    max_range: float,
) -> FloatArray:
    """First hit of every ray on the edges that face its origin (see cast_rays)."""
    dx = edge_b[:, 0] - edge_a[:, 0]  # (E,)
    dy = edge_b[:, 1] - edge_a[:, 1]
    aox = edge_a[None, :, 0] - origins[:, 0, None]  # (R, E)
    aoy = edge_a[None, :, 1] - origins[:, 1, None]
    # Solving O + t U = A + s D gives t = ((O - A) x D) / (D x U) and
    # s = ((O - A) x U) / (D x U). Polygons are CCW (inside on the left of each edge),
    # so the origin is on an edge's outer side exactly when tnum = (O - A) x D > 0;
    # only such edges can be met first by a ray from outside.
    tnum = aoy * dx - aox * dy
    len2 = np.maximum(dx * dx + dy * dy, 1e-18)
    s = np.clip(-(aox * dx + aoy * dy) / len2, 0.0, 1.0)
    ex = aox + s * dx
    ey = aoy + s * dy
    reach = (ex * ex + ey * ey) <= max_range * max_range
    keep = (tnum > 0.0) & reach  # (R, E)
    width = int(keep.sum(axis=1).max()) if keep.size else 0
    if width == 0:
        return np.full(ux.shape[:2], np.inf)
    # Gather each origin's kept edges into a dense (R, width) block, padding with a
    # copy flagged invalid, so the per-ray work scales with the edges that matter.
    order = np.argsort(~keep, axis=1, kind="stable")[:, :width]
    rows = np.arange(origins.shape[0])[:, None]
    valid = keep[rows, order][:, None, :]  # (R, 1, W)
    g_aox = aox[rows, order][:, None, :]
    g_aoy = aoy[rows, order][:, None, :]
    g_dx = dx[order][:, None, :]
    g_dy = dy[order][:, None, :]
    g_tnum = tnum[rows, order][:, None, :]
    den = uy * g_dx - ux * g_dy  # D x U: > 0 when the ray heads into the edge
    snum = g_aoy * ux - g_aox * uy  # s * den: the hit lies on the edge iff 0 <= s <= 1
    hit = (snum >= 0.0) & (snum <= den) & valid
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(hit, g_tnum / den, np.inf)
    result: FloatArray = t.min(axis=2)
    return result


@dataclass(frozen=True, eq=False)
class EdgeTerms:
    """The per-edge terms ``cast_ring`` needs, computed once for a fixed set of edges
    (an arena's walls) instead of at every sweep: direction D = B - A and length |D|."""

    dx: FloatArray
    dy: FloatArray
    length: FloatArray

    @classmethod
    def of(cls, edge_a: FloatArray, edge_b: FloatArray) -> EdgeTerms:
        """The terms of the edges ``edge_a[e] -> edge_b[e]``."""
        dx = edge_b[:, 0] - edge_a[:, 0]
        dy = edge_b[:, 1] - edge_a[:, 1]
        return cls(dx, dy, np.sqrt(dx * dx + dy * dy))


@dataclass(frozen=True, eq=False)
class RayRing:
    """Fixed ray offsets (radians from the heading), sorted once for ``cast_ring``."""

    offsets: FloatArray
    order: NDArray[np.intp]
    ext: FloatArray

    @classmethod
    def of(cls, offsets: FloatArray) -> RayRing:
        """Prepare a ring of rays at ``offsets`` from the heading."""
        offsets = np.asarray(offsets, dtype=np.float64)
        wrapped = (offsets + np.pi) % (2.0 * np.pi) - np.pi
        order = np.argsort(wrapped, kind="stable")
        ext = np.concatenate([wrapped[order], wrapped[order] + 2.0 * np.pi])
        return cls(offsets, order, ext)


def cast_ring(
    origins: FloatArray,
    headings: FloatArray,
    ring: RayRing,
    edge_a: FloatArray,
    edge_b: FloatArray,
    circles: FloatArray,
    circle_radius: float,
    max_range: float,
    terms: EdgeTerms | None = None,
) -> FloatArray:
    """``cast_rays`` for rings of rays at fixed offsets from each origin's heading.

    Returns (R, K): ray k of origin r points at world angle
    ``headings[r] + ring.offsets[k]``. Same results as ``cast_rays``, found by an
    angular sweep instead of testing every ray against every edge: each facing edge
    (and each body) is seen from the origin under an interval of angles, the sorted ray
    offsets inside it are found by binary search, and only those (ray, obstacle) pairs
    are solved; a ray has a handful of candidates instead of every edge in range.
    ``terms``, if given, are ``EdgeTerms.of(edge_a, edge_b)``, kept by the caller.
    """
    r_count, k_count = origins.shape[0], ring.offsets.shape[0]
    two_pi = 2.0 * np.pi
    best = np.full(r_count * k_count, np.inf)
    if terms is None:
        terms = EdgeTerms.of(edge_a, edge_b)
    dx, dy = terms.dx, terms.dy
    # Edges facing the origin (origin on the outer side: tnum > 0, see _cast_edges).
    aox = edge_a[None, :, 0] - origins[:, 0, None]
    aoy = edge_a[None, :, 1] - origins[:, 1, None]
    tnum = aoy * dx - aox * dy
    # tnum / |D| is the origin's distance to the edge's line: beyond max_range, no hit.
    reach = max_range * terms.length
    e_rows, e_cols = np.nonzero((tnum > 0.0) & (tnum < reach))
    e_ax = aox[e_rows, e_cols]
    e_ay = aoy[e_rows, e_cols]
    # Seen from outside, a CCW edge runs clockwise: from angle(A) down to angle(B).
    ang_a = np.arctan2(e_ay, e_ax)
    ang_b = np.arctan2(e_ay + dy[e_cols], e_ax + dx[e_cols])
    # Bodies other than the origin's own, within reach.
    px = circles[None, :, 0] - origins[:, 0, None]
    py = circles[None, :, 1] - origins[:, 1, None]
    d2 = px * px + py * py
    c_rows, c_cols = np.nonzero(
        (d2 > circle_radius * circle_radius) & (d2 < (max_range + circle_radius) ** 2)
    )
    c_px = px[c_rows, c_cols]
    c_py = py[c_rows, c_cols]
    c_d2 = d2[c_rows, c_cols]
    centre = np.arctan2(c_py, c_px)
    half = np.arcsin(np.minimum(circle_radius / np.sqrt(c_d2), 1.0))
    owner = np.concatenate([e_rows, c_rows])
    lo = np.concatenate([ang_b, centre - half]) - headings[owner]
    lo = (lo + np.pi) % two_pi - np.pi
    hi = lo + np.concatenate([(ang_a - ang_b) % two_pi, 2.0 * half])
    first = np.searchsorted(ring.ext, lo, side="left")
    count = np.searchsorted(ring.ext, hi, side="right") - first
    n_edge = e_rows.shape[0]
    edge_total = int(count[:n_edge].sum())
    total = edge_total + int(count[n_edge:].sum())
    if total == 0:
        return best.reshape(r_count, k_count)
    # One entry per (obstacle, ray inside its interval); edge entries come first.
    pair = np.repeat(np.arange(owner.shape[0]), count)
    step = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
    ray = ring.order[(first[pair] + step) % k_count]
    who = owner[pair]
    flat = who * k_count + ray
    all_angles = (headings[:, None] + ring.offsets[None, :]).ravel()
    ux = np.cos(all_angles)[flat]
    uy = np.sin(all_angles)[flat]
    t = np.empty(total)
    pe = pair[:edge_total]
    ce = e_cols[pe]
    den = dx[ce] * uy[:edge_total] - dy[ce] * ux[:edge_total]
    with np.errstate(divide="ignore", invalid="ignore"):
        te = tnum[e_rows[pe], ce] / den
    t[:edge_total] = np.where(den > 0.0, te, np.inf)
    pc = pair[edge_total:] - n_edge
    b = c_px[pc] * ux[edge_total:] + c_py[pc] * uy[edge_total:]
    disc = b * b - (c_d2[pc] - circle_radius * circle_radius)
    tb = b - np.sqrt(np.maximum(disc, 0.0))
    t[edge_total:] = np.where((disc >= 0.0) & (tb > 0.0), tb, np.inf)
    np.minimum.at(best, flat, t)
    best[best > max_range] = np.inf
    return best.reshape(r_count, k_count)


def segments_blocked(
    p: FloatArray, q: FloatArray, wall_a: FloatArray, wall_b: FloatArray
) -> NDArray[np.bool_]:
    """For each pair of (N, 2) points p[i], q[i]: does segment p-q cross a wall segment?

    Walls are given as segments (the diagonals of the solids). A proper crossing is
    required on both segments, so touching an end point does not block.
    """
    idx = np.arange(p.shape[0])
    return pairs_blocked(p, idx, q, idx, wall_a, wall_b)


def pairs_blocked(
    p: FloatArray,
    p_index: NDArray[np.intp],
    q: FloatArray,
    q_index: NDArray[np.intp],
    wall_a: FloatArray,
    wall_b: FloatArray,
) -> NDArray[np.bool_]:
    """``segments_blocked`` for the segments p[p_index[i]] - q[q_index[i]].

    Which side of each wall line a point lies on is computed once per point, not once
    per pair, so many pairs over few distinct points (robots and markers) stay cheap.
    """
    n = p_index.shape[0]
    if n == 0 or wall_a.shape[0] == 0:
        return np.zeros(n, dtype=bool)
    wdx = wall_b[:, 0] - wall_a[:, 0]
    wdy = wall_b[:, 1] - wall_a[:, 1]
    wc = wdx * wall_a[:, 1] - wdy * wall_a[:, 0]
    # Side of each point relative to each wall line (sign of (B - A) x (P - A)).
    side_p = np.outer(p[:, 1], wdx) - np.outer(p[:, 0], wdy) - wc
    side_q = np.outer(q[:, 1], wdx) - np.outer(q[:, 0], wdy) - wc
    straddle = (side_p[p_index] * side_q[q_index]) < 0.0
    pp = p[p_index]
    sdx = q[q_index, 0] - pp[:, 0]
    sdy = q[q_index, 1] - pp[:, 1]
    k = sdx * pp[:, 1] - sdy * pp[:, 0]
    # Side of each wall end point relative to the line p -> q.
    o3 = np.outer(sdx, wall_a[:, 1]) - np.outer(sdy, wall_a[:, 0]) - k[:, None]
    o4 = np.outer(sdx, wall_b[:, 1]) - np.outer(sdy, wall_b[:, 0]) - k[:, None]
    crossed = straddle & ((o3 * o4) < 0.0)
    result: NDArray[np.bool_] = crossed.any(axis=1)
    return result


class SightWalls:
    """Wall segments prepared for many line-of-sight tests between few points.

    A segment p-q is blocked when it properly crosses a wall segment a-b: p and q lie
    on opposite sides of the line a-b, and a and b on opposite sides of the line p-q.
    Both tests are sign tests of cross products that split into a table per point
    (``tables``: one row per wall, one column per point), so a dense (P, Q) block of
    segments costs a few array operations. Tables are float32: a sign flips only for a
    wall end within micrometres of a sight line, far below any sensor's resolution.
    """

    def __init__(self, wall_a: FloatArray, wall_b: FloatArray) -> None:
        f32 = np.float32
        self.count = wall_a.shape[0]
        self.ax, self.ay = wall_a[:, 0].astype(f32), wall_a[:, 1].astype(f32)
        self.bx, self.by = wall_b[:, 0].astype(f32), wall_b[:, 1].astype(f32)
        self.dx = self.bx - self.ax
        self.dy = self.by - self.ay
        self.c = self.dx * self.ay - self.dy * self.ax

    def tables(self, points: FloatArray) -> tuple[NDArray[np.float32], ...]:
        """Per wall and point, (W, M) each: side of the wall line, p x a and p x b."""
        pts = np.asarray(points, dtype=np.float32).reshape(-1, 2)
        x, y = pts[None, :, 0], pts[None, :, 1]
        return (
            y * self.dx[:, None] - x * self.dy[:, None] - self.c[:, None],
            x * self.ay[:, None] - y * self.ax[:, None],
            x * self.by[:, None] - y * self.bx[:, None],
        )

    def blocked(
        self,
        p: FloatArray,
        p_tables: tuple[NDArray[np.float32], ...],
        q: FloatArray,
        q_tables: tuple[NDArray[np.float32], ...],
    ) -> NDArray[np.bool_]:
        """(P, Q): is the segment p[i] - q[j] blocked by a wall?"""
        if self.count == 0:
            return np.zeros((p.shape[0], q.shape[0]), dtype=bool)
        side_p, pa, pb = p_tables
        side_q, qa, qb = q_tables
        p32 = np.asarray(p, dtype=np.float32)
        q32 = np.asarray(q, dtype=np.float32)
        if kernels.COMPILED:  # the same test, compiled (groundsim.kernels)
            out = np.empty((p.shape[0], q.shape[0]), dtype=bool)
            kernels.compiled_sight_blocked(side_p, pa, pb, side_q, qa, qb, p32, q32, out)
            return out
        # q x p for every pair; then (q - p) x (a - p) = q x a - p x a - q x p.
        qxp = q32[None, :, 0] * p32[:, None, 1] - q32[None, :, 1] * p32[:, None, 0]
        # Blocks are (W, P, Q), walls outermost, so the final "any wall" is a fast
        # element-wise OR of (P, Q) slabs.
        crossed = (side_p < 0.0)[:, :, None] != (side_q < 0.0)[:, None, :]
        o3 = qa[:, None, :] - pa[:, :, None]
        o3 -= qxp
        o4 = qb[:, None, :] - pb[:, :, None]
        o4 -= qxp
        o3 *= o4
        crossed &= o3 < 0.0
        result: NDArray[np.bool_] = np.logical_or.reduce(crossed, axis=0)
        return result
