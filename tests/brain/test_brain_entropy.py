"""Spatial entropy of the 15 x 15 box around the robot, under each named reading (GS-2)."""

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
from refagent.brain.entropy import (
    DEFAULT_READING,
    ENTROPY_READINGS,
    check_reading,
    normalised_entropy,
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


# ---- the named readings (GS-2) -------------------------------------------------------


def _box(free: int, occupied: int, unknown: int) -> np.ndarray:
    """A 15 x 15 box of states with the given counts (in reading order)."""
    assert free + occupied + unknown == 225
    codes = [CellState.FREE] * free + [CellState.OCCUPIED] * occupied
    codes += [CellState.UNKNOWN] * unknown
    return np.array(codes, dtype=np.int8).reshape(15, 15)


def test_readings_are_named_and_a_bad_name_lists_the_allowed_ones() -> None:
    assert ENTROPY_READINGS[0] == DEFAULT_READING == "not_free"
    assert set(ENTROPY_READINGS) == {"not_free", "known_only", "three_class", "cell_mean"}
    assert check_reading("three_class") == "three_class"
    for bad in ("gs2", "Not_Free", ""):
        with pytest.raises(ValueError, match=r"unknown spatial entropy reading.*known_only"):
            check_reading(bad)
    with pytest.raises(ValueError, match="allowed"):
        spatial_entropy(grid_of(np.zeros((40, 40), dtype=bool)), 0.0, 0.0, reading="mixed")


def test_each_reading_on_a_wall_backed_by_unknown() -> None:
    """Beside a wall: 150 free cells, a wall line of 15 occupied, 60 unknown behind it."""
    states = _box(150, 15, 60)
    assert box_entropy(states, reading="not_free") == pytest.approx(binary_entropy(75 / 225))
    assert box_entropy(states, reading="not_free") > 0.75  # 0.918
    assert box_entropy(states, reading="known_only") == pytest.approx(binary_entropy(15 / 165))
    assert box_entropy(states, reading="known_only") < 0.75  # 0.440
    h3 = -sum(s * math.log2(s) for s in (150 / 225, 15 / 225, 60 / 225)) / math.log2(3)
    assert box_entropy(states, reading="three_class") == pytest.approx(h3)
    assert 0.7 < h3 < 0.75  # 0.731: just under the threshold


def test_each_reading_on_open_floor_and_at_a_frontier() -> None:
    floor = _box(225, 0, 0)
    frontier = _box(120, 0, 105)  # half seen, nothing solid
    for reading in ("not_free", "known_only", "three_class"):
        assert box_entropy(floor, reading=reading) == 0.0
    # only not_free reads a frontier as mixed: its unknown half counts as not free
    assert box_entropy(frontier, reading="not_free") == pytest.approx(binary_entropy(105 / 225))
    assert box_entropy(frontier, reading="not_free") > 0.99
    assert box_entropy(frontier, reading="known_only") == 0.0
    # two classes of three: at most 1 / log2 3 = 0.63, under the threshold
    assert box_entropy(frontier, reading="three_class") == pytest.approx(
        binary_entropy(105 / 225) / math.log2(3)
    )
    # the same gate for every reading: under half the box known gives 0
    for reading in ENTROPY_READINGS:
        probs = np.full((15, 15), 0.5)
        assert box_entropy(_box(100, 10, 115), reading=reading, probabilities=probs) == 0.0


def test_three_class_is_one_when_the_classes_are_equal() -> None:
    assert box_entropy(_box(75, 75, 75), reading="three_class") == pytest.approx(1.0)
    assert normalised_entropy((1, 1)) == pytest.approx(1.0)
    assert normalised_entropy((5, 0, 0)) == 0.0
    with pytest.raises(ValueError, match="not all be 0"):
        normalised_entropy((0, 0, 0))


def test_cell_mean_averages_each_cells_uncertainty() -> None:
    states = _box(150, 15, 60)
    probs = np.full((15, 15), 0.5)  # unknown cells: one bit each
    probs.reshape(-1)[:150] = 0.1  # H(0.1) = 0.469
    probs.reshape(-1)[150:165] = 0.8  # H(0.8) = 0.722
    expected = (150 * binary_entropy(0.1) + 15 * binary_entropy(0.8) + 60 * 1.0) / 225
    assert box_entropy(states, reading="cell_mean", probabilities=probs) == pytest.approx(expected)
    certain = np.where(states == CellState.OCCUPIED, 1.0, 0.0)
    certain[states == CellState.UNKNOWN] = 0.5
    assert box_entropy(states, reading="cell_mean", probabilities=certain) == pytest.approx(
        60 / 225
    )
    with pytest.raises(ValueError, match="probabilities"):
        box_entropy(states, reading="cell_mean")
    with pytest.raises(ValueError, match="probabilities"):
        box_entropy(states, reading="cell_mean", probabilities=np.zeros((3, 3)))


def test_readings_on_a_grid_use_its_cells_and_probabilities() -> None:
    """End to end on a map: a wall row at y = 5 cells, two unseen rows beyond it, the
    robot at the origin; cells outside the stored window count as unknown (P = 0.5)."""
    occ = np.zeros((40, 40), dtype=bool)
    occ[:, 25] = True  # cells y = 5
    known = np.ones((40, 40), dtype=bool)
    known[:, 26:28] = False  # y = 6, 7 unseen (inside the known map's bounding box)
    grid = grid_of(occ, known)
    x, y = grid.cell_to_world(0, 0)
    box_cells = 15  # cells -7..7 on each axis: y = 6, 7 unknown (30), y = 5 occupied (15)
    readings = {
        r: spatial_entropy_reading(grid, x, y, reading=r, box_cells=box_cells)
        for r in ENTROPY_READINGS
    }
    assert {r.reading for r in readings.values()} == set(ENTROPY_READINGS)
    assert readings["not_free"].box == (-7, -7, 7, 7)
    assert readings["not_free"].entropy == pytest.approx(binary_entropy(45 / 225))
    assert readings["known_only"].entropy == pytest.approx(binary_entropy(15 / 195))
    h3 = -sum(s * math.log2(s) for s in (180 / 225, 15 / 225, 30 / 225)) / math.log2(3)
    assert readings["three_class"].entropy == pytest.approx(h3)
    p_lo = 1.0 / (1.0 + math.exp(4.0))  # the clamps of the synthetic map: +-4 log-odds
    expected = (195 * binary_entropy(p_lo) + 30 * 1.0) / 225
    assert readings["cell_mean"].entropy == pytest.approx(expected)
    # a box reaching past the stored window: the cells beyond count as unknown
    wide = spatial_entropy_reading(grid_of(occ), 0.0, 0.0, box_cells=41, reading="cell_mean")
    assert wide.known_cells == 40 * 40
    outside = 41 * 41 - 40 * 40
    assert wide.entropy == pytest.approx((40 * 40 * binary_entropy(p_lo) + outside) / (41 * 41))
