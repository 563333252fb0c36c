"""Spatial entropy of the map around the robot: how mixed free and occupied space is there.

The label-spatial-entropy strategy samples this every ``period`` seconds (the paper: 10 s)
and makes a grounding when it exceeds ``threshold`` (the paper: 0.75). Both numbers belong
to the strategy; this module is the pure measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from refagent.brain.grid import CellState, Int8Array, OccupancyGrid

#: Side of the box, in cells (the paper's "fifteen" cells read as a 15 x 15 box: 1.5 m).
BOX_CELLS = 15
#: Share of the box that must be known for the entropy to count (see :func:`box_entropy`).
MIN_KNOWN_SHARE = 0.5


def binary_entropy(p: float) -> float:
    """``H(p) = -p log2 p - (1 - p) log2 (1 - p)`` in bits, with ``H(0) = H(1) = 0``."""
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"p must be a probability in [0, 1], got {p!r}")
    if p in (0.0, 1.0):
        return 0.0
    return -p * math.log2(p) - (1.0 - p) * math.log2(1.0 - p)


@dataclass(frozen=True)
class EntropyReading:
    """One measurement: the entropy and how it was obtained.

    Attributes:
        entropy: the spatial entropy in bits, in [0, 1].
        box: the cells used, ``(i_min, j_min, i_max, j_max)`` inclusive cell coordinates.
        known_cells: how many cells of the box are FREE or OCCUPIED.
        occupied_cells: how many cells of the box are OCCUPIED.
    """

    entropy: float
    box: tuple[int, int, int, int]
    known_cells: int
    occupied_cells: int


def box_entropy(states: Int8Array, min_known_share: float = MIN_KNOWN_SHARE) -> float:
    """Entropy of a box of :class:`CellState` codes.

    Contract (spec clause GS-2): ``p`` is the share of the box's cells that are not FREE
    (OCCUPIED or UNKNOWN), and the entropy is the binary entropy ``H(p)``. When fewer than
    ``min_known_share`` of the box's cells are known (default 0.5), too little has been
    seen to judge the place and the entropy is 0.

    Why unknown cells count with the occupied ones: sonar draws a wall as a line one or two
    cells thick and never sees behind it or inside an obstacle, so the solid part of a
    place shows in the map as occupied cells backed by unknown ones. Counting occupied
    cells among known cells only would make a robot beside a wall read a box about one
    tenth occupied (H = 0.47) and almost never pass the paper's 0.75; counted this way, a
    doorway, a corner or a cluttered spot reads as mixed and open floor as plain.
    """
    if not 0.0 <= min_known_share <= 1.0:
        raise ValueError(f"min_known_share must be in [0, 1], got {min_known_share!r}")
    if states.size == 0:
        raise ValueError("the box holds no cells")
    free = int(np.count_nonzero(states == CellState.FREE))
    known = free + int(np.count_nonzero(states == CellState.OCCUPIED))
    if known == 0 or known < min_known_share * states.size:
        return 0.0
    return binary_entropy(1.0 - free / states.size)


def entropy_box(
    grid: OccupancyGrid, x: float, y: float, box_cells: int = BOX_CELLS
) -> tuple[int, int, int, int]:
    """The box of ``box_cells`` x ``box_cells`` cells around the robot at ``(x, y)``, as
    inclusive cell coordinates ``(i_min, j_min, i_max, j_max)``.

    The box is centred on the robot's cell, then shifted along each axis to lie inside the
    known map (the bounding box of known cells) when the robot is near its edge. Along an
    axis where the known map is narrower than the box, the box is centred on the known map.
    """
    if box_cells < 1:
        raise ValueError(f"box_cells must be >= 1, got {box_cells!r}")
    ci, cj = grid.world_to_cell(x, y)
    lo_i, lo_j = ci - box_cells // 2, cj - box_cells // 2
    known = grid.known_cell_bounds()
    if known is not None:
        lo_i = _shift_inside(lo_i, known[0], known[2], box_cells)
        lo_j = _shift_inside(lo_j, known[1], known[3], box_cells)
    return (lo_i, lo_j, lo_i + box_cells - 1, lo_j + box_cells - 1)


def _shift_inside(lo: int, k_min: int, k_max: int, size: int) -> int:
    extent = k_max - k_min + 1
    if extent < size:
        return k_min - (size - extent) // 2
    return min(max(lo, k_min), k_max - size + 1)


def spatial_entropy_reading(
    grid: OccupancyGrid,
    x: float,
    y: float,
    *,
    box_cells: int = BOX_CELLS,
    min_known_share: float = MIN_KNOWN_SHARE,
) -> EntropyReading:
    """The spatial entropy around ``(x, y)`` with the box it used (see :func:`box_entropy`
    for how unknown cells count and :func:`entropy_box` for the box)."""
    box = entropy_box(grid, x, y, box_cells)
    states = _box_states(grid, box)
    occupied = int(np.count_nonzero(states == CellState.OCCUPIED))
    known = occupied + int(np.count_nonzero(states == CellState.FREE))
    return EntropyReading(
        entropy=box_entropy(states, min_known_share),
        box=box,
        known_cells=known,
        occupied_cells=occupied,
    )


def spatial_entropy(
    grid: OccupancyGrid,
    x: float,
    y: float,
    *,
    box_cells: int = BOX_CELLS,
    min_known_share: float = MIN_KNOWN_SHARE,
) -> float:
    """The spatial entropy (bits, in [0, 1]) of the box around the robot at ``(x, y)``.

    A pure function of the map and the position: the box is :func:`entropy_box`, the
    entropy :func:`box_entropy` (the share of cells not free; 0 when under
    ``min_known_share`` of the box is known).
    """
    return spatial_entropy_reading(
        grid, x, y, box_cells=box_cells, min_known_share=min_known_share
    ).entropy


def _box_states(grid: OccupancyGrid, box: tuple[int, int, int, int]) -> Int8Array:
    """States of the box's cells; cells outside the stored window are UNKNOWN."""
    i_min, j_min, i_max, j_max = box
    out = np.full((i_max - i_min + 1, j_max - j_min + 1), CellState.UNKNOWN, dtype=np.int8)
    states = grid.states()
    gi, gj = grid.origin_cell
    nx, ny = grid.shape
    ax0, ay0 = max(i_min, gi), max(j_min, gj)
    ax1, ay1 = min(i_max + 1, gi + nx), min(j_max + 1, gj + ny)
    if ax0 < ax1 and ay0 < ay1:
        out[ax0 - i_min : ax1 - i_min, ay0 - j_min : ay1 - j_min] = states[
            ax0 - gi : ax1 - gi, ay0 - gj : ay1 - gj
        ]
    return out
