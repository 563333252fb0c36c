"""Spatial entropy of the 15 x 15 box around the robot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from refagent.brain import (
    CellState,
    OccupancyGrid,
    binary_entropy,
    box_entropy,
    entropy_box,
    spatial_entropy,
    spatial_entropy_reading,
)


def grid_of(occupied: np.ndarray, known: np.ndarray | None = None) -> OccupancyGrid:
    """A grid whose window is the given map, cell (0, 0) of the array at cell (-20, -20)."""
    return OccupancyGrid.from_occupancy(occupied, (-20, -20), known=known)


def test_binary_entropy_values() -> None:
    assert binary_entropy(0.0) == 0.0 and binary_entropy(1.0) == 0.0
    assert binary_entropy(0.5) == pytest.approx(1.0)
    assert binary_entropy(0.25) == pytest.approx(0.811278, abs=1e-6)
    assert binary_entropy(0.2) < 0.75 < binary_entropy(0.25)  # the paper's threshold
    with pytest.raises(ValueError, match="probability"):
        binary_entropy(1.5)


def test_uniform_free_box_has_zero_entropy() -> None:
    grid = grid_of(np.zeros((40, 40), dtype=bool))
    assert spatial_entropy(grid, 0.0, 0.0) == 0.0
    full = grid_of(np.ones((40, 40), dtype=bool))
    assert spatial_entropy(full, 0.0, 0.0) == 0.0


def test_half_occupied_box_has_entropy_one() -> None:
    occ = np.zeros((40, 40), dtype=bool)
    occ[:, 20:] = True  # occupied for y >= 0
    grid = grid_of(occ)
    reading = spatial_entropy_reading(grid, 0.05, -0.05)  # robot in cell (0, -1)
    assert reading.box == (-7, -8, 7, 6)
    assert reading.known_cells == 225 and reading.occupied_cells == 15 * 7
    assert reading.entropy == pytest.approx(binary_entropy(105 / 225))
    # unknown cells count as not free: the bottom row unknown makes it half and half
    known = np.ones((40, 40), dtype=bool)
    known[:, 12] = False
    reading = spatial_entropy_reading(grid_of(occ, known), 0.05, -0.05)
    assert reading.known_cells == 15 * 14 and reading.occupied_cells == 15 * 7
    assert reading.entropy == pytest.approx(binary_entropy(120 / 225))


def test_unknown_cells_count_as_not_free_and_too_little_known_gives_zero() -> None:
    occ = np.zeros((40, 40), dtype=bool)
    occ[20:, 20:] = True
    known = np.zeros((40, 40), dtype=bool)
    # around the robot at (0, 0): a known 9 x 15 band (60 % of the box) with the occupied
    # quarter x >= 0, y >= 0 inside it
    known[13:28, 16:25] = True
    grid = grid_of(occ, known)
    reading = spatial_entropy_reading(grid, 0.05, 0.05)
    assert reading.box == (-7, -7, 7, 7)
    assert reading.known_cells == 15 * 9
    assert reading.occupied_cells == 8 * 5  # x cells 0..7, y cells 0..4
    # not free: the 40 occupied cells and the 90 unknown ones
    assert reading.entropy == pytest.approx(binary_entropy(130 / 225))
    # with only 40 % of the box known the place is not judged
    sparse = known.copy()
    sparse[13:28, 22:25] = False
    assert spatial_entropy(grid_of(occ, sparse), 0.05, 0.05) == 0.0
    lenient = spatial_entropy(grid_of(occ, sparse), 0.05, 0.05, min_known_share=0.3)
    assert lenient == pytest.approx(binary_entropy((16 + 135) / 225))
    states = np.full((15, 15), CellState.UNKNOWN, dtype=np.int8)
    assert box_entropy(states) == 0.0


def test_box_shifts_to_stay_inside_the_known_map() -> None:
    occ = np.zeros((40, 40), dtype=bool)
    occ[5, :] = True  # a wall at cell x = -15
    known = np.zeros((40, 40), dtype=bool)
    known[5:35, 5:35] = True  # known map: cells -15..14 on both axes
    grid = grid_of(occ, known)
    # robot two cells from the known map's left edge: the box moves right to start there
    x, y = grid.cell_to_world(-13, 0)
    assert entropy_box(grid, x, y) == (-15, -7, -1, 7)
    reading = spatial_entropy_reading(grid, x, y)
    assert reading.known_cells == 225 and reading.occupied_cells == 15
    assert reading.entropy == pytest.approx(binary_entropy(15 / 225))
    # near the top-right corner it moves down and left
    x, y = grid.cell_to_world(13, 12)
    assert entropy_box(grid, x, y) == (0, 0, 14, 14)
    # a known map narrower than the box: the box is centred on it along that axis
    narrow = np.zeros((40, 40), dtype=bool)
    narrow[15:25, 10:30] = True  # 10 cells wide in x
    grid = grid_of(np.zeros((40, 40), dtype=bool), narrow)
    assert entropy_box(grid, *grid.cell_to_world(-4, 0)) == (-7, -7, 7, 7)
    # without the shift the box would hang over the unknown and hold fewer known cells
    assert spatial_entropy_reading(grid, *grid.cell_to_world(-4, 0)).known_cells == 150


def test_entropy_from_a_sonar_map_of_a_corner() -> None:
    """End to end: a robot in a room corner maps two walls; the corner is mixed space."""
    grid = OccupancyGrid()
    ring = [k * math.pi / 8 for k in range(16)]
    for _ in range(4):
        for pose in [(0.0, 0.0, 0.0), (0.2, 0.1, 0.5)]:
            # walls at x = 0.6 and y = 0.6 as seen from pose (ranges to the nearer wall)
            ranges: list[float | None] = []
            for a in ring:
                ca, sa = math.cos(pose[2] + a), math.sin(pose[2] + a)
                d = [(0.6 - pose[0]) / ca if ca > 1e-9 else math.inf]
                d += [(0.6 - pose[1]) / sa if sa > 1e-9 else math.inf]
                r = min(d)
                ranges.append(r if r < 3.0 else None)
            grid.update_sonar(pose, ring, ranges, 3.0)
        grid.mark_free_disk(0.0, 0.0, 0.2)
    reading = spatial_entropy_reading(grid, 0.0, 0.0)
    assert reading.occupied_cells > 0
    assert reading.known_cells >= 0.5 * 225
    assert 0.3 < reading.entropy <= 1.0
