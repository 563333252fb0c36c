"""Occupancy grid in the robot's own frame, fused from sonar returns with a cone beam model.

Theory of operation
-------------------
The map is a square-celled grid (10 cm by default) in the robot's private frame. A cell
has fixed *cell coordinates* ``(i, j)``: it covers ``[i r, (i + 1) r) x [j r, (j + 1) r)``
in metres, ``r`` the resolution. Cell coordinates never change; the grid only stores a
window of them, starting 20 cells each way from the origin (cells -20..19 on each axis,
a 40 x 40 window centred on (0, 0)). When an update touches a cell outside the window,
the window grows on the side that needs it, by 5 % of its size along that axis (at least
one cell), repeatedly until it covers the update. Growth copies the stored cells into the
larger array, so every cell keeps its coordinates and its value.

Each cell holds the log-odds ``l = log(p / (1 - p))`` that it is occupied, 0 (p = 0.5) for
a cell never observed. A sonar return is fused as evidence, by addition in log-odds (the
usual independent-evidence update), then clamped so that the map can still change its
mind about a cell, e.g. when another robot moves away:

- cells inside the beam cone (``beam_width`` wide, centred on the transducer's axis)
  closer than the echo by more than half ``hit_thickness`` get ``logodds_free`` (< 0);
- cells in the cone whose distance is within half ``hit_thickness`` of the echo range (a
  thin arc) get ``logodds_occupied`` (> 0);
- a transducer with no echo (``None``, or a range at or beyond the maximum) clears the
  whole cone up to ``free_clear_range`` (the maximum range unless configured shorter).

A cell is *free* when its probability is below ``free_threshold``, *occupied* above
``occupied_threshold`` and *unknown* otherwise. With the defaults a cell needs two
consistent returns to be called free or occupied: a wide cone puts its whole arc at the
echo range, though the echo came from one point of it, so a single hit is weak evidence
that the free evidence of other beams must be able to overturn.

Array layout: arrays returned by this module are indexed ``[ix, iy]`` (x first), with
``ix = i - origin_cell[0]`` and ``iy = j - origin_cell[1]``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
import numpy.typing as npt

from refagent.brain import kernels
from refagent.brain.beams import apex_margin, beam_templates
from refagent.brain.raster import inflate

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
Int8Array = npt.NDArray[np.int8]
IntArray = npt.NDArray[np.int64]

Pose = tuple[float, float, float]


class CellState(IntEnum):
    """The state of one cell, as stored in the arrays :meth:`OccupancyGrid.states` returns."""

    UNKNOWN = 0
    FREE = 1
    OCCUPIED = 2


@dataclass(frozen=True)
class GridConfig:
    """Parameters of the map and of the sonar beam model (paper values as defaults).

    Attributes:
        resolution: cell side in metres (the paper: 10 cm).
        initial_half_cells: cells each way from the origin at start (the paper: 20).
        growth_rate: share of an axis' size added when the map grows (the paper: 5 %).
        max_cells: largest allowed size of an axis, a guard against a corrupt pose
            (an update needing more raises ``ValueError``).
        beam_width: full opening angle of a sonar cone, radians (about 30 degrees).
        hit_thickness: radial thickness in metres of the arc marked occupied at an echo.
        free_width: opening angle, radians, of the part of the cone cleared short of an
            echo (at most ``beam_width``): an echo is the nearest return somewhere in
            the cone, so its edges are not trusted to be clear.
        quantized_beams: take each beam's candidate cells from a precomputed cone
            (refagent.brain.beams), several times faster than evaluating every cell of
            its bounding box, with the same result.
        hit_width: opening angle, radians, of the part of that arc marked occupied (the
            beam's axis region; at most ``beam_width``): a narrower arc keeps door gaps
            open on the map.
        free_clear_range: distance up to which a beam without echo clears the cone;
            ``None`` means up to the sensor's maximum range.
        sonar_offset: distance of each transducer from the robot centre, metres, along its
            mounting angle (0 when the host measures ranges from the centre).
        logodds_free: log-odds added to a cell seen free by one beam (negative).
        logodds_occupied: log-odds added to a cell at an echo by one beam (positive).
        logodds_min: lower clamp of a cell's log-odds.
        logodds_max: upper clamp of a cell's log-odds.
        free_threshold: a cell with occupancy probability below this is free.
        occupied_threshold: a cell with occupancy probability above this is occupied.
    """

    resolution: float = 0.1
    initial_half_cells: int = 20
    growth_rate: float = 0.05
    max_cells: int = 20_000
    beam_width: float = math.radians(30.0)
    hit_thickness: float = 0.1
    hit_width: float = math.radians(20.0)
    free_width: float = math.radians(20.0)
    quantized_beams: bool = True
    free_clear_range: float | None = None
    sonar_offset: float = 0.0
    logodds_free: float = -0.4
    logodds_occupied: float = 0.4
    logodds_min: float = -4.0
    logodds_max: float = 4.0
    free_threshold: float = 0.35
    occupied_threshold: float = 0.65

    def __post_init__(self) -> None:
        def positive(name: str, value: float) -> None:
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"GridConfig.{name} must be a finite number > 0, got {value!r}")

        positive("resolution", self.resolution)
        positive("growth_rate", self.growth_rate)
        positive("hit_thickness", self.hit_thickness)
        positive("hit_width", self.hit_width)
        positive("free_width", self.free_width)
        if not 0 < self.beam_width < math.pi:
            raise ValueError(f"GridConfig.beam_width must be in (0, pi), got {self.beam_width!r}")
        if self.initial_half_cells < 1:
            raise ValueError(
                f"GridConfig.initial_half_cells must be >= 1, got {self.initial_half_cells!r}"
            )
        if self.max_cells < 2 * self.initial_half_cells:
            raise ValueError(
                f"GridConfig.max_cells must be >= 2 * initial_half_cells, got {self.max_cells!r}"
            )
        if self.free_clear_range is not None:
            positive("free_clear_range", self.free_clear_range)
        if not (math.isfinite(self.sonar_offset) and self.sonar_offset >= 0):
            raise ValueError(f"GridConfig.sonar_offset must be >= 0, got {self.sonar_offset!r}")
        if not self.logodds_free < 0 < self.logodds_occupied:
            raise ValueError("GridConfig needs logodds_free < 0 < logodds_occupied")
        if not self.logodds_min < 0 < self.logodds_max:
            raise ValueError("GridConfig needs logodds_min < 0 < logodds_max")
        if not 0 < self.free_threshold <= 0.5 <= self.occupied_threshold < 1:
            raise ValueError("GridConfig needs 0 < free_threshold <= 0.5 <= occupied_threshold < 1")


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


def _finite(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return v


def _reading_arrays(
    angles: Sequence[float], ranges: Sequence[float | None]
) -> tuple[FloatArray, FloatArray]:
    """A sonar reading as float arrays, ``None`` (no echo) as infinity; ValueError for an
    angle that is not finite or a range that is negative or NaN. Converted by numpy in
    one go, which for numbers gives the values float() gives; only a reading that fails
    the checks is gone over item by item, for the error to name the item."""
    try:
        ang = np.array(angles, dtype=np.float64)
        rng = np.array([math.inf if v is None else v for v in ranges], dtype=np.float64)
    except (TypeError, ValueError):
        pass
    else:
        if ang.ndim == rng.ndim == 1 and np.isfinite(ang).all() and (rng >= 0.0).all():
            return ang, rng  # (a NaN range fails ``>= 0.0`` too)
    ang = np.array([_finite("sonar angle", a) for a in angles], dtype=np.float64)
    rng = np.empty(len(ranges), dtype=np.float64)
    for k, value in enumerate(ranges):
        if value is None:
            rng[k] = np.inf
            continue
        v = float(value)
        if math.isnan(v) or v < 0:
            raise ValueError(f"sonar range {k} must be >= 0 or None, got {value!r}")
        rng[k] = v
    return ang, rng


class OccupancyGrid:
    """A growing log-odds occupancy grid in the robot's own frame (see the module docstring).

    Every mutating method increments :attr:`version`, so that a consumer (the planner) can
    tell cheaply whether the map may have changed.
    """

    def __init__(self, config: GridConfig | None = None) -> None:
        self.config = config if config is not None else GridConfig()
        n = self.config.initial_half_cells
        self._i0 = -n
        self._j0 = -n
        self._lo: FloatArray = np.zeros((2 * n, 2 * n), dtype=np.float64)
        self._lo_free = _logit(self.config.free_threshold)
        self._lo_occ = _logit(self.config.occupied_threshold)
        self.version = 0

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_occupancy(
        cls,
        occupied: BoolArray,
        origin_cell: tuple[int, int],
        config: GridConfig | None = None,
        *,
        known: BoolArray | None = None,
    ) -> OccupancyGrid:
        """A grid whose window is exactly ``occupied`` (indexed ``[ix, iy]``), its cell
        ``[0, 0]`` at cell coordinates ``origin_cell``: occupied cells at the upper clamp,
        the others at the lower clamp, or unknown where ``known`` is given and false.

        Meant for synthetic maps (tests, benchmarks) and for loading a saved map.
        """
        occ = np.asarray(occupied, dtype=np.bool_)
        if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
            raise ValueError(f"occupied must be a non-empty 2-D array, got shape {occ.shape}")
        grid = cls(config)
        if max(occ.shape) > grid.config.max_cells:
            raise ValueError(f"occupied shape {occ.shape} exceeds max_cells")
        lo = np.where(occ, grid.config.logodds_max, grid.config.logodds_min)
        if known is not None:
            kn = np.asarray(known, dtype=np.bool_)
            if kn.shape != occ.shape:
                raise ValueError(f"known shape {kn.shape} differs from occupied {occ.shape}")
            lo = np.where(kn, lo, 0.0)
        grid._lo = lo.astype(np.float64)
        grid._i0, grid._j0 = int(origin_cell[0]), int(origin_cell[1])
        return grid

    # ------------------------------------------------------------------ geometry
    @property
    def resolution(self) -> float:
        return self.config.resolution

    @property
    def origin_cell(self) -> tuple[int, int]:
        """Cell coordinates ``(i, j)`` of array element ``[0, 0]``."""
        return (self._i0, self._j0)

    @property
    def shape(self) -> tuple[int, int]:
        """``(nx, ny)``: the number of cells stored along x and y."""
        nx, ny = self._lo.shape
        return (int(nx), int(ny))

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """The stored window in metres: ``(xmin, ymin, xmax, ymax)``."""
        r = self.resolution
        nx, ny = self.shape
        return (self._i0 * r, self._j0 * r, (self._i0 + nx) * r, (self._j0 + ny) * r)

    @property
    def logodds(self) -> FloatArray:
        """A read-only view of the log-odds array (``[ix, iy]``)."""
        view = self._lo.view()
        view.flags.writeable = False
        return view

    def world_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """Cell coordinates ``(i, j)`` of the cell holding the point ``(x, y)`` (metres)."""
        r = self.resolution
        return (
            math.floor(_finite("x", x) / r),
            math.floor(_finite("y", y) / r),
        )

    def cell_to_world(self, i: int, j: int) -> tuple[float, float]:
        """The centre, in metres, of the cell with cell coordinates ``(i, j)``."""
        r = self.resolution
        return ((i + 0.5) * r, (j + 0.5) * r)

    def cell_to_index(self, i: int, j: int) -> tuple[int, int]:
        """Array index ``(ix, iy)`` of cell ``(i, j)``; may lie outside the window."""
        return (i - self._i0, j - self._j0)

    def index_to_cell(self, ix: int, iy: int) -> tuple[int, int]:
        """Cell coordinates of array index ``(ix, iy)``."""
        return (ix + self._i0, iy + self._j0)

    def contains_cell(self, i: int, j: int) -> bool:
        """True when cell ``(i, j)`` is inside the stored window."""
        ix, iy = self.cell_to_index(i, j)
        nx, ny = self.shape
        return 0 <= ix < nx and 0 <= iy < ny

    # ------------------------------------------------------------------ growth
    def _grown(self, lo_end: int, hi_end: int, start: int, size: int) -> tuple[int, int]:
        """New (start, size) of one axis so that cells lo_end..hi_end fit, growing by
        ``growth_rate`` of the current size (>= 1 cell) per step on the needing side."""
        rate = self.config.growth_rate
        while lo_end < start:
            step = max(1, math.ceil(rate * size))
            start -= step
            size += step
            if size > self.config.max_cells:
                break
        while hi_end > start + size - 1:
            step = max(1, math.ceil(rate * size))
            size += step
            if size > self.config.max_cells:
                break
        if size > self.config.max_cells:
            raise ValueError(
                f"map would need more than max_cells={self.config.max_cells} cells along an "
                f"axis to cover cells {lo_end}..{hi_end}; is the pose corrupt?"
            )
        return start, size

    def ensure_cells(self, i_min: int, j_min: int, i_max: int, j_max: int) -> bool:
        """Grow the window so that it covers cells ``i_min..i_max`` x ``j_min..j_max``
        (inclusive). Returns True when it grew. Existing cells keep coordinates and values.
        """
        nx, ny = self.shape
        i0, new_nx = self._grown(i_min, i_max, self._i0, nx)
        j0, new_ny = self._grown(j_min, j_max, self._j0, ny)
        if (i0, j0, new_nx, new_ny) == (self._i0, self._j0, nx, ny):
            return False
        lo = np.zeros((new_nx, new_ny), dtype=np.float64)
        ox, oy = self._i0 - i0, self._j0 - j0
        lo[ox : ox + nx, oy : oy + ny] = self._lo
        self._lo, self._i0, self._j0 = lo, i0, j0
        self.version += 1
        return True

    def ensure_point(self, x: float, y: float) -> bool:
        """Grow the window so that it holds the point ``(x, y)``; True when it grew."""
        i, j = self.world_to_cell(x, y)
        return self.ensure_cells(i, j, i, j)

    # ------------------------------------------------------------------ updates
    def update_sonar(
        self,
        pose: Pose,
        angles: Sequence[float],
        ranges: Sequence[float | None],
        max_range: float,
        beam_width: float | None = None,
        offset: float | None = None,
    ) -> None:
        """Fuse one reading of a sonar ring taken at ``pose`` = ``(x, y, theta)``.

        ``angles`` are the transducers' mounting angles (radians, robot frame, 0 ahead),
        ``ranges`` one range per transducer in metres or ``None`` for no echo (a range at
        or beyond ``max_range`` also counts as no echo). All beams are processed at once
        as numpy arrays of shape (beams, cells along x, cells along y) over each beam's own
        bounding box; nothing loops over cells. ``beam_width`` (radians) and ``offset``
        (metres from the robot's centre to the transducers) override the configured cone
        width and ``sonar_offset`` for this reading. Raises ``ValueError`` on a non-finite
        pose, mismatched lengths, a negative or NaN range, or a bad ``max_range`` or
        ``beam_width``.
        """
        if len(pose) != 3:
            raise ValueError(f"pose must be (x, y, theta), got {pose!r}")
        x, y, theta = (_finite(name, v) for name, v in zip(("x", "y", "theta"), pose, strict=True))
        max_r = _finite("max_range", max_range)
        if max_r <= 0:
            raise ValueError(f"max_range must be > 0, got {max_range!r}")
        if len(angles) != len(ranges):
            raise ValueError(
                f"sonar has {len(angles)} angles but {len(ranges)} ranges; they must match"
            )
        width = self.config.beam_width if beam_width is None else _finite("beam_width", beam_width)
        if not 0 < width < math.pi:
            raise ValueError(f"beam_width must be in (0, pi), got {beam_width!r}")
        mount = self.config.sonar_offset if offset is None else _finite("offset", offset)
        if mount < 0:
            raise ValueError(f"offset must be >= 0, got {offset!r}")
        if len(angles) == 0:
            return
        ang, rng = _reading_arrays(angles, ranges)
        if self.config.quantized_beams:
            self._fuse_templates(x, y, theta, ang, rng, max_r, width, mount)
        else:
            self._fuse_beams(x, y, theta, ang, rng, max_r, width, mount)

    def _fuse_templates(
        self,
        x: float,
        y: float,
        theta: float,
        ang: FloatArray,
        rng: FloatArray,
        max_r: float,
        width: float,
        mount: float,
    ) -> None:
        """The evidence of `_fuse_beams`, with the candidate cells of each beam taken
        from a precomputed cone (refagent.brain.beams) instead of its bounding box, then
        classified on their exact geometry, all beams at once (the numpy reference of
        `kernels.sonar_evidence`, or its compiled twin)."""
        cfg = self.config
        res = cfg.resolution
        half = width / 2.0
        half_t = cfg.hit_thickness / 2.0
        hit_half = min(half, cfg.hit_width / 2.0)
        clear = max_r if cfg.free_clear_range is None else min(cfg.free_clear_range, max_r)
        margin = apex_margin(res)
        # only the part of the cone within free_width or hit_width of the axis is ever
        # changed, so the candidates need cover no more
        touched_width = min(width, max(cfg.free_width, cfg.hit_width))
        templates = beam_templates(res, touched_width, max_r + half_t)
        free_half = min(half, cfg.free_width / 2.0)
        # each beam's candidates (the prefix of its template out to its reach), classified:
        # free in the free cone short of the echo; only the arc near the axis gains
        # occupancy (see `_fuse_beams`)
        all_i, all_j, delta = kernels.sonar_evidence(
            templates,
            x,
            y,
            theta,
            ang,
            rng,
            kernels.Beams(
                max_r,
                mount,
                res,
                half_t,
                clear,
                margin,
                math.cos(free_half),
                math.cos(hit_half),
                half_t + 1e-9,
                cfg.logodds_free,
                cfg.logodds_occupied,
            ),
        )
        if delta.size == 0 or not delta.any():
            return
        i_lo, i_hi = int(all_i.min()), int(all_i.max())
        j_lo, j_hi = int(all_j.min()), int(all_j.max())
        self.ensure_cells(i_lo, j_lo, i_hi, j_hi)
        ox, oy = i_lo - self._i0, j_lo - self._j0
        window = self._lo[ox : ox + i_hi - i_lo + 1, oy : oy + j_hi - j_lo + 1]
        kernels.add_evidence(
            window, all_i, all_j, delta, i_lo, j_lo, cfg.logodds_min, cfg.logodds_max
        )
        self.version += 1

    def _fuse_beams(
        self,
        x: float,
        y: float,
        theta: float,
        ang: FloatArray,
        rng: FloatArray,
        max_r: float,
        width: float,
        mount: float,
    ) -> None:
        cfg = self.config
        res = cfg.resolution
        half = width / 2.0
        half_t = cfg.hit_thickness / 2.0
        clear = max_r if cfg.free_clear_range is None else min(cfg.free_clear_range, max_r)
        echo = rng < max_r
        r = np.where(echo, rng, 0.0)
        # how far each beam reaches, and up to where it is free
        reach = np.where(echo, r + half_t, clear)
        free_to = np.where(echo, r - half_t, clear)
        phi = theta + ang
        sx = x + mount * np.cos(phi)
        sy = y + mount * np.sin(phi)

        # bounding box of each cone sector: its apex, the two arc ends, and the arc's
        # extreme points along the axes when the arc contains an axis direction
        axis_dirs = np.array([0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi])
        cand = np.concatenate(
            [
                (phi - half)[:, None],
                (phi + half)[:, None],
                np.broadcast_to(axis_dirs, (len(phi), 4)),
            ],
            axis=1,
        )
        diff = (cand - phi[:, None] + math.pi) % (2 * math.pi) - math.pi
        inside = np.abs(diff) <= half + 1e-12
        px = np.where(inside, sx[:, None] + reach[:, None] * np.cos(cand), sx[:, None])
        py = np.where(inside, sy[:, None] + reach[:, None] * np.sin(cand), sy[:, None])
        i_lo = np.floor(np.minimum(px.min(axis=1), sx) / res).astype(np.int64)
        i_hi = np.floor(np.maximum(px.max(axis=1), sx) / res).astype(np.int64)
        j_lo = np.floor(np.minimum(py.min(axis=1), sy) / res).astype(np.int64)
        j_hi = np.floor(np.maximum(py.max(axis=1), sy) / res).astype(np.int64)
        self.ensure_cells(int(i_lo.min()), int(j_lo.min()), int(i_hi.max()), int(j_hi.max()))

        # one common box size for all beams, each anchored at its own lower corner
        w = int((i_hi - i_lo).max()) + 1
        h = int((j_hi - j_lo).max()) + 1
        ci = i_lo[:, None] + np.arange(w)[None, :]  # (K, w) cell coordinates
        cj = j_lo[:, None] + np.arange(h)[None, :]  # (K, h)
        dx = ((ci + 0.5) * res - sx[:, None])[:, :, None]  # (K, w, 1)
        dy = ((cj + 0.5) * res - sy[:, None])[:, None, :]  # (K, 1, h)
        dist = np.sqrt(dx * dx + dy * dy)  # (K, w, h)
        along = dx * np.cos(phi)[:, None, None] + dy * np.sin(phi)[:, None, None]
        # only the beam's middle is trusted to be clear short of the echo: near the
        # cone's edges something closer may have been missed
        free_cone = along >= dist * math.cos(min(half, cfg.free_width / 2.0))
        free = free_cone & (dist < free_to[:, None, None])
        # The echo came from somewhere on the arc, most likely near its axis: marking the
        # whole 30-degree arc would paint door gaps shut, so only a narrower arc gains
        # occupancy, while the whole cone short of the echo is cleared.
        hit_half = min(half, cfg.hit_width / 2.0)
        hit_cone = along >= dist * math.cos(hit_half)
        occ = hit_cone & echo[:, None, None] & (np.abs(dist - r[:, None, None]) <= half_t + 1e-9)
        delta = np.where(free, cfg.logodds_free, 0.0) + np.where(occ, cfg.logodds_occupied, 0.0)

        # sum the evidence over the window all beams span (not the whole map, so the cost
        # does not grow with the map), then add and clamp there
        wi0, wj0 = int(i_lo.min()), int(j_lo.min())
        wnx, wny = int(i_hi.max()) - wi0 + 1, int(j_hi.max()) - wj0 + 1
        ix = np.broadcast_to((ci - wi0)[:, :, None], delta.shape)
        iy = np.broadcast_to((cj - wj0)[:, None, :], delta.shape)
        touched = (delta != 0.0) & (ix < wnx) & (iy < wny)
        flat = ix[touched] * wny + iy[touched]
        total = np.bincount(flat, weights=delta[touched], minlength=wnx * wny)
        ox, oy = wi0 - self._i0, wj0 - self._j0
        window = self._lo[ox : ox + wnx, oy : oy + wny]
        np.clip(window + total.reshape(wnx, wny), cfg.logodds_min, cfg.logodds_max, out=window)
        self.version += 1

    def mark_free_disk(self, x: float, y: float, radius: float) -> None:
        """Mark free (lower clamp) every cell whose centre lies within ``radius`` metres of
        ``(x, y)``, and the cell holding ``(x, y)``: the robot's own footprint, since it
        stands there."""
        x = _finite("x", x)
        y = _finite("y", y)
        radius = _finite("radius", radius)
        if radius < 0:
            raise ValueError(f"radius must be >= 0, got {radius!r}")
        res = self.resolution
        i_lo, j_lo = self.world_to_cell(x - radius, y - radius)
        i_hi, j_hi = self.world_to_cell(x + radius, y + radius)
        self.ensure_cells(i_lo, j_lo, i_hi, j_hi)
        ci_own, cj_own = self.world_to_cell(x, y)
        sub = self._lo[i_lo - self._i0 : i_hi - self._i0 + 1, j_lo - self._j0 : j_hi - self._j0 + 1]
        kernels.fill_disk(
            sub, i_lo, j_lo, x, y, radius, res, ci_own, cj_own, self.config.logodds_min
        )
        self.version += 1

    def mark_occupied(self, x: float, y: float) -> None:
        """Mark the cell holding ``(x, y)`` occupied (upper clamp): evidence other than
        sonar, e.g. the robot pushed against something there."""
        i, j = self.world_to_cell(x, y)
        self.ensure_cells(i, j, i, j)
        ix, iy = self.cell_to_index(i, j)
        self._lo[ix, iy] = self.config.logodds_max
        self.version += 1

    # ------------------------------------------------------------------ queries
    def probabilities(self) -> FloatArray:
        """Occupancy probability of every stored cell (``[ix, iy]``)."""
        out: FloatArray = 1.0 / (1.0 + np.exp(-self._lo))
        return out

    def states(self) -> Int8Array:
        """:class:`CellState` code of every stored cell (``[ix, iy]``), as ``int8``."""
        out = np.full(self._lo.shape, CellState.UNKNOWN, dtype=np.int8)
        out[self._lo < self._lo_free] = CellState.FREE
        out[self._lo > self._lo_occ] = CellState.OCCUPIED
        return out

    def occupied_mask(self) -> BoolArray:
        """True for every stored cell in state OCCUPIED."""
        out: BoolArray = self._lo > self._lo_occ
        return out

    def free_mask(self) -> BoolArray:
        """True for every stored cell in state FREE (``states() == FREE``, without the
        codes)."""
        out: BoolArray = self._lo < self._lo_free
        return out

    def known_mask(self) -> BoolArray:
        """True for every stored cell that is FREE or OCCUPIED."""
        out: BoolArray = (self._lo < self._lo_free) | (self._lo > self._lo_occ)
        return out

    def probability_at(self, x: float, y: float) -> float:
        """Occupancy probability of the cell holding ``(x, y)``; 0.5 outside the window."""
        i, j = self.world_to_cell(x, y)
        if not self.contains_cell(i, j):
            return 0.5
        ix, iy = self.cell_to_index(i, j)
        return float(1.0 / (1.0 + math.exp(-float(self._lo[ix, iy]))))

    def occupied_near(self, x: float, y: float, cells: int = 1) -> bool:
        """Whether any cell within ``cells`` cells (a square) of the one holding
        ``(x, y)`` is OCCUPIED; cells outside the window are not."""
        i, j = self.world_to_cell(x, y)
        ix, iy = i - self._i0, j - self._j0
        nx, ny = self._lo.shape
        lo_x, hi_x = max(0, ix - cells), min(nx, ix + cells + 1)
        lo_y, hi_y = max(0, iy - cells), min(ny, iy + cells + 1)
        if lo_x >= hi_x or lo_y >= hi_y:
            return False
        # a handful of cells: as Python floats, numpy's per-call cost is most of the work
        limit = self._lo_occ
        return any(v > limit for row in self._lo[lo_x:hi_x, lo_y:hi_y].tolist() for v in row)

    def state_at(self, x: float, y: float) -> CellState:
        """State of the cell holding ``(x, y)``; UNKNOWN outside the window."""
        i, j = self.world_to_cell(x, y)
        if not self.contains_cell(i, j):
            return CellState.UNKNOWN
        ix, iy = self.cell_to_index(i, j)
        lo = float(self._lo[ix, iy])
        if lo < self._lo_free:
            return CellState.FREE
        if lo > self._lo_occ:
            return CellState.OCCUPIED
        return CellState.UNKNOWN

    def known_cell_bounds(self) -> tuple[int, int, int, int] | None:
        """Cell coordinates ``(i_min, j_min, i_max, j_max)`` (inclusive) of the bounding box
        of known cells, or None when no cell is known."""
        known = self.known_mask()
        xs = np.flatnonzero(known.any(axis=1))
        if xs.size == 0:
            return None
        ys = np.flatnonzero(known.any(axis=0))
        return (
            int(xs[0]) + self._i0,
            int(ys[0]) + self._j0,
            int(xs[-1]) + self._i0,
            int(ys[-1]) + self._j0,
        )

    def blocked(
        self,
        robot_radius: float,
        *,
        unknown_is_free: bool = True,
        region: tuple[int, int, int, int] | None = None,
    ) -> BoolArray:
        """The planning map: True where the robot's centre may not be.

        A cell is blocked when it is OCCUPIED (or UNKNOWN, when ``unknown_is_free`` is
        false) or when a disk of ``robot_radius`` metres around its centre overlaps such a
        cell. ``region`` = ``(i0, j0, nx, ny)`` selects the cells (cell coordinates of the
        first cell, and sizes) and may extend beyond the window: cells outside it are
        unknown. The default region is the window itself. Indexed ``[ix, iy]`` from ``i0``.
        """
        radius = _finite("robot_radius", robot_radius)
        if radius < 0:
            raise ValueError(f"robot_radius must be >= 0, got {robot_radius!r}")
        nx, ny = self.shape
        i0, j0, rx, ry = region if region is not None else (self._i0, self._j0, nx, ny)
        if rx < 1 or ry < 1:
            raise ValueError(f"region sizes must be >= 1, got {region!r}")
        lo = np.zeros((rx, ry), dtype=np.float64)  # unknown outside the window
        # overlap of the region and the window, in both index systems
        ax0, ay0 = max(i0, self._i0), max(j0, self._j0)
        ax1, ay1 = min(i0 + rx, self._i0 + nx), min(j0 + ry, self._j0 + ny)
        if ax0 < ax1 and ay0 < ay1:
            lo[ax0 - i0 : ax1 - i0, ay0 - j0 : ay1 - j0] = self._lo[
                ax0 - self._i0 : ax1 - self._i0, ay0 - self._j0 : ay1 - self._j0
            ]
        obstacle = lo > self._lo_occ if unknown_is_free else lo >= self._lo_free
        return inflate(obstacle, radius / self.resolution)
