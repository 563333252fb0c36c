"""Spatial entropy of the map around the robot: how mixed free and occupied space is there.

The label-spatial-entropy strategy samples this every ``period`` seconds (the paper: 10 s)
and makes a grounding when it exceeds ``threshold`` (the paper: 0.75). Both numbers belong
to the strategy; this module is the pure measurement.

The seed paper names the measure (the entropy of the grid cells around the robot) but not
how the map's three kinds of cell enter it, so several readings are defensible; each is
a named rule here (`ENTROPY_READINGS`, spec clause GS-2 says which one is the default
and why):

- ``"not_free"``: p = share of the box's cells that are not FREE (OCCUPIED or UNKNOWN),
  binary entropy H(p);
- ``"known_only"``: p = share of the box's *known* cells that are OCCUPIED, H(p);
  unknown cells are left out;
- ``"three_class"``: the entropy of the shares of FREE, OCCUPIED and UNKNOWN cells,
  divided by log2 3 so that it lies in [0, 1] as the others do;
- ``"cell_mean"``: the mean over the box of each cell's own binary entropy H(P(occupied)),
  a cell outside the stored map counting as P = 0.5 (one bit).

Every reading is 0 when fewer than ``min_known_share`` of the box's cells are known.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from refagent.brain.grid import CellState, FloatArray, Int8Array, OccupancyGrid

#: Side of the box, in cells (the paper's "fifteen" cells read as a 15 x 15 box: 1.5 m).
BOX_CELLS = 15
#: Share of the box that must be known for the entropy to count (see :func:`box_entropy`).
MIN_KNOWN_SHARE = 0.5
#: The named readings of the measure (module docstring), the default first.
ENTROPY_READINGS = ("not_free", "known_only", "three_class", "cell_mean")
#: The reading used unless another is named (spec clause GS-2).
DEFAULT_READING = "not_free"

_LOG2_3 = math.log2(3.0)


def check_reading(reading: str) -> str:
    """Return `reading` if it names a reading of `ENTROPY_READINGS`; otherwise raise
    ``ValueError`` naming the allowed ones."""
    if not isinstance(reading, str) or reading not in ENTROPY_READINGS:
        raise ValueError(
            f"unknown spatial entropy reading {reading!r}; allowed: {list(ENTROPY_READINGS)}"
        )
    return reading


def binary_entropy(p: float) -> float:
    """``H(p) = -p log2 p - (1 - p) log2 (1 - p)`` in bits, with ``H(0) = H(1) = 0``."""
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"p must be a probability in [0, 1], got {p!r}")
    if p in (0.0, 1.0):
        return 0.0
    return -p * math.log2(p) - (1.0 - p) * math.log2(1.0 - p)


def normalised_entropy(counts: tuple[int, ...]) -> float:
    """Shannon entropy of the shares ``counts / sum(counts)``, divided by ``log2 k`` for
    ``k = len(counts)`` classes so that it lies in [0, 1]; 0 when every count is in one
    class."""
    if len(counts) < 2 or any(c < 0 for c in counts):
        raise ValueError(f"counts must be two or more non-negative numbers, got {counts!r}")
    total = sum(counts)
    if total == 0:
        raise ValueError("counts must not all be 0")
    h = -sum((c / total) * math.log2(c / total) for c in counts if c)
    return min(1.0, h / math.log2(len(counts)))


@dataclass(frozen=True)
class EntropyReading:
    """One measurement: the entropy and how it was obtained.

    Attributes:
        entropy: the spatial entropy in [0, 1] (bits for the binary readings).
        box: the cells used, ``(i_min, j_min, i_max, j_max)`` inclusive cell coordinates.
        known_cells: how many cells of the box are FREE or OCCUPIED.
        occupied_cells: how many cells of the box are OCCUPIED.
        reading: the named reading that computed `entropy` (`ENTROPY_READINGS`).
    """

    entropy: float
    box: tuple[int, int, int, int]
    known_cells: int
    occupied_cells: int
    reading: str = DEFAULT_READING


def box_entropy(
    states: Int8Array,
    min_known_share: float = MIN_KNOWN_SHARE,
    *,
    reading: str = DEFAULT_READING,
    probabilities: FloatArray | None = None,
) -> float:
    """Entropy of a box of :class:`CellState` codes under the named `reading`.

    Contract (spec clause GS-2): when fewer than ``min_known_share`` of the box's cells
    are known (default 0.5), too little has been seen to judge the place and the entropy
    is 0, whatever the reading. Otherwise, with n cells of which f are FREE, o OCCUPIED
    and u UNKNOWN:

    - ``"not_free"``: H((o + u) / n);
    - ``"known_only"``: H(o / (f + o));
    - ``"three_class"``: the entropy of (f, o, u) / n over log2 3;
    - ``"cell_mean"``: the mean of H(P) over the box's cells, ``probabilities`` being
      each cell's occupancy probability (same shape as `states`; required here).

    Why ``"not_free"`` counts unknown cells with the occupied ones: sonar draws a wall as
    a line one or two cells thick and never sees behind it or inside an obstacle, so the
    solid part of a place shows in the map as occupied cells backed by unknown ones.
    Counted among known cells only (``"known_only"``), a robot beside a wall reads a box
    about one tenth occupied (H = 0.47), under the paper's 0.75.
    """
    check_reading(reading)
    if not 0.0 <= min_known_share <= 1.0:
        raise ValueError(f"min_known_share must be in [0, 1], got {min_known_share!r}")
    if states.size == 0:
        raise ValueError("the box holds no cells")
    free = int(np.count_nonzero(states == CellState.FREE))
    occupied = int(np.count_nonzero(states == CellState.OCCUPIED))
    known = free + occupied
    if known == 0 or known < min_known_share * states.size:
        return 0.0
    if reading == "not_free":
        return binary_entropy(1.0 - free / states.size)
    if reading == "known_only":
        return binary_entropy(occupied / known)
    if reading == "three_class":
        return normalised_entropy((free, occupied, states.size - known))
    # "cell_mean"
    if probabilities is None or probabilities.shape != states.shape:
        raise ValueError(
            "the cell_mean reading needs the box's occupancy probabilities, in the shape "
            f"of its states {states.shape}"
        )
    p = np.clip(np.asarray(probabilities, dtype=np.float64), 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = -(p * np.log2(p) + (1.0 - p) * np.log2(1.0 - p))
    h = np.nan_to_num(h, nan=0.0)  # p = 0 or 1: no uncertainty
    return float(min(1.0, max(0.0, h.mean())))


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
    reading: str = DEFAULT_READING,
) -> EntropyReading:
    """The spatial entropy around ``(x, y)`` under the named `reading`, with the box it
    used (see :func:`box_entropy` for the readings and :func:`entropy_box` for the box)."""
    check_reading(reading)
    box = entropy_box(grid, x, y, box_cells)
    states = _box_values(grid.states(), grid, box, CellState.UNKNOWN).astype(np.int8)
    probabilities = None
    if reading == "cell_mean":
        logodds = _box_values(grid.logodds, grid, box, 0.0)  # outside the map: P = 0.5
        probabilities = 1.0 / (1.0 + np.exp(-logodds))
    occupied = int(np.count_nonzero(states == CellState.OCCUPIED))
    known = occupied + int(np.count_nonzero(states == CellState.FREE))
    return EntropyReading(
        entropy=box_entropy(states, min_known_share, reading=reading, probabilities=probabilities),
        box=box,
        known_cells=known,
        occupied_cells=occupied,
        reading=reading,
    )


def spatial_entropy(
    grid: OccupancyGrid,
    x: float,
    y: float,
    *,
    box_cells: int = BOX_CELLS,
    min_known_share: float = MIN_KNOWN_SHARE,
    reading: str = DEFAULT_READING,
) -> float:
    """The spatial entropy (in [0, 1]) of the box around the robot at ``(x, y)``.

    A pure function of the map and the position: the box is :func:`entropy_box`, the
    entropy :func:`box_entropy` under the named `reading` (0 when under
    ``min_known_share`` of the box is known).
    """
    return spatial_entropy_reading(
        grid, x, y, box_cells=box_cells, min_known_share=min_known_share, reading=reading
    ).entropy


def _box_values(
    values: np.ndarray, grid: OccupancyGrid, box: tuple[int, int, int, int], fill: float
) -> np.ndarray:
    """The box's cells of a per-cell array of the grid's window (``values[ix, iy]``);
    cells outside the stored window get `fill`."""
    i_min, j_min, i_max, j_max = box
    out = np.full((i_max - i_min + 1, j_max - j_min + 1), fill, dtype=values.dtype)
    gi, gj = grid.origin_cell
    nx, ny = grid.shape
    ax0, ay0 = max(i_min, gi), max(j_min, gj)
    ax1, ay1 = min(i_max + 1, gi + nx), min(j_max + 1, gj + ny)
    if ax0 < ax1 and ay0 < ay1:
        out[ax0 - i_min : ax1 - i_min, ay0 - j_min : ay1 - j_min] = values[
            ax0 - gi : ax1 - gi, ay0 - gj : ay1 - gj
        ]
    return out
