"""Precomputed sonar cones: the fast path of `OccupancyGrid.update_sonar`.

Fusing a reading exactly means evaluating every cell of each beam's bounding box
(`OccupancyGrid._fuse_beams`). Most of a box lies outside the cone, so this module
precomputes, per direction bin (1 degree) and sub-cell position of the sensor (a 2 x 2
lattice), the cells of a slightly widened cone, sorted by distance. A reading takes, for
each beam, the prefix of its template up to the beam's reach and classifies those cells
on their exact geometry (true apex, true axis), all beams at once. The widening covers
the quantisation of apex and axis, so the candidates hold every cell of the exact cone
and the result equals the exact update; a test holds them equal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import numpy.typing as npt

__all__ = [
    "ANGLE_BINS",
    "SUBCELLS",
    "BeamTemplate",
    "TemplateSet",
    "TemplateTable",
    "angle_bin",
    "apex_margin",
    "beam_template",
    "beam_templates",
]

ANGLE_BINS = 360
SUBCELLS = 2  # sub-positions of the apex per cell along each axis

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class BeamTemplate:
    """Candidate cells of one quantised cone: offsets from the apex cell, and their
    distance from the quantised apex, ascending (also as a list, for `bisect`)."""

    di: IntArray
    dj: IntArray
    dist: FloatArray
    dist_list: list[float] = field(repr=False, compare=False)


class TemplateSet:
    """The templates of one (resolution, width, reach), looked up by direction bin and
    apex sub-position without hashing the floats at every beam."""

    def __init__(self, resolution: float, beam_width: float, reach: float) -> None:
        self._key = (resolution, beam_width, reach)
        self._by_bin: dict[tuple[int, int, int], BeamTemplate] = {}

        self._table: TemplateTable | None = None

    def get(self, angle_bin: int, sub_i: int, sub_j: int) -> BeamTemplate:
        key = (angle_bin, sub_i, sub_j)
        tpl = self._by_bin.get(key)
        if tpl is None:
            tpl = self._by_bin[key] = beam_template(angle_bin, sub_i, sub_j, *self._key)
        return tpl

    def table(self) -> TemplateTable:
        """Every template of the set in flat arrays (built once, on first call)."""
        if self._table is None:
            tpls = [
                self.get(b, si, sj)
                for b in range(ANGLE_BINS)
                for si in range(SUBCELLS)
                for sj in range(SUBCELLS)
            ]
            start = np.zeros(len(tpls) + 1, dtype=np.int64)
            start[1:] = np.cumsum([t.di.size for t in tpls])
            self._table = TemplateTable(
                start,
                np.concatenate([t.di for t in tpls]),
                np.concatenate([t.dj for t in tpls]),
                np.concatenate([t.dist for t in tpls]),
            )
        return self._table


@dataclass(frozen=True)
class TemplateTable:
    """All templates of a `TemplateSet`, concatenated: template ``k = (angle_bin *
    SUBCELLS + sub_i) * SUBCELLS + sub_j`` is ``start[k] .. start[k + 1]`` of the arrays
    (for code that cannot look templates up in a dict, the compiled kernels)."""

    start: IntArray
    di: IntArray
    dj: IntArray
    dist: FloatArray


@lru_cache(maxsize=64)
def beam_templates(resolution: float, beam_width: float, reach: float) -> TemplateSet:
    """The shared `TemplateSet` of these settings."""
    return TemplateSet(resolution, beam_width, reach)


def apex_margin(resolution: float) -> float:
    """How far the quantised apex may lie from the true one, in metres."""
    return resolution * math.sqrt(2.0) / (2 * SUBCELLS) + 1e-9


def angle_bin(phi: float) -> int:
    """The direction bin of angle `phi` (radians)."""
    return int((phi % (2.0 * math.pi)) / (2.0 * math.pi) * ANGLE_BINS) % ANGLE_BINS


@dataclass(frozen=True)
class _Disk:
    """Every cell within `reach` of a quantised apex, sorted by distance (stable, so ties
    keep raster order), with each cell's direction from the apex: the part of a template
    that does not depend on the direction bin, computed once per apex sub-position."""

    di: IntArray
    dj: IntArray
    dist: FloatArray
    direction: FloatArray
    slack: FloatArray  # the angular slack of each cell (see `beam_template`)


@lru_cache(maxsize=64)
def _disk(sub_i: int, sub_j: int, resolution: float, reach: float) -> _Disk:
    ax = (sub_i + 0.5) / SUBCELLS  # the quantised apex inside its cell, in cell units
    ay = (sub_j + 0.5) / SUBCELLS
    margin = apex_margin(resolution)
    n = math.ceil((reach + margin) / resolution) + 1
    offs = np.arange(-n, n + 1, dtype=np.int64)
    di = np.repeat(offs, offs.size)
    dj = np.tile(offs, offs.size)
    dx = (di + 0.5 - ax) * resolution
    dy = (dj + 0.5 - ay) * resolution
    dist = np.hypot(dx, dy)
    inside = dist <= reach + margin
    order = np.argsort(dist[inside], kind="stable")
    di, dj = di[inside][order], dj[inside][order]
    dx, dy, dist = dx[inside][order], dy[inside][order], dist[inside][order]
    # a cell of the true cone is at most half a bin plus the apex error's angle further
    # off the quantised axis; cells nearer than the apex error may lie in any direction
    slack = math.pi / ANGLE_BINS + np.arcsin(np.minimum(1.0, margin / np.maximum(dist, 1e-12)))
    return _Disk(di, dj, dist, np.arctan2(dy, dx), slack)


@lru_cache(maxsize=4096)
def beam_template(
    angle_bin: int, sub_i: int, sub_j: int, resolution: float, beam_width: float, reach: float
) -> BeamTemplate:
    """The candidates of direction bin `angle_bin` with the apex at sub-position
    (sub_i, sub_j) of its cell, out to `reach` metres from the apex: the cells of the
    apex's disk within the widened cone (the disk is already in distance order)."""
    disk = _disk(sub_i, sub_j, resolution, reach)
    phi = (angle_bin + 0.5) * (2.0 * math.pi / ANGLE_BINS)
    angle = np.abs((disk.direction - phi + math.pi) % (2.0 * math.pi) - math.pi)
    keep = angle <= beam_width / 2.0 + disk.slack
    keep |= (disk.di == 0) & (disk.dj == 0)  # the apex cell itself, whatever the angle
    dist = disk.dist[keep]
    return BeamTemplate(disk.di[keep], disk.dj[keep], dist, dist.tolist())
