"""Occupancy grid: growth keeps coordinates, sonar fusion, a scripted scan of a room."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from refagent.brain import CellState, GridConfig, OccupancyGrid

Rect = tuple[float, float, float, float]  # xmin, ymin, xmax, ymax

RING = [math.radians(a) for a in (90, 50, 30, 10, -10, -30, -50, -90)]
RING += [math.radians(a) for a in (-90, -130, -150, -170, 170, 150, 130, 90)]
BEAM = math.radians(30.0)


# ---------------------------------------------------------------- synthetic geometry
def room_walls(x0: float, y0: float, x1: float, y1: float, t: float = 0.1) -> list[Rect]:
    """Four walls of thickness t around the inside rectangle (x0, y0)-(x1, y1)."""
    return [
        (x0 - t, y0 - t, x1 + t, y0),
        (x0 - t, y1, x1 + t, y1 + t),
        (x0 - t, y0, x0, y1),
        (x1, y0, x1 + t, y1),
    ]


def ray_cast(rects: list[Rect], ox: float, oy: float, angles: np.ndarray) -> np.ndarray:
    """Distance along each ray from (ox, oy) to the first axis-aligned box (slab method)."""
    dx, dy = np.cos(angles), np.sin(angles)
    best = np.full(angles.shape, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for ax, ay, bx, by in rects:
            tx1, tx2 = (ax - ox) / dx, (bx - ox) / dx
            ty1, ty2 = (ay - oy) / dy, (by - oy) / dy
            t_in = np.maximum(np.minimum(tx1, tx2), np.minimum(ty1, ty2))
            t_out = np.minimum(np.maximum(tx1, tx2), np.maximum(ty1, ty2))
            hit = (t_out >= np.maximum(t_in, 0.0)) & (t_in >= 0.0)
            best = np.where(hit, np.minimum(best, t_in), best)
    return best


def sonar_reading(
    rects: list[Rect], pose: tuple[float, float, float], max_range: float, rays: int = 9
) -> list[float | None]:
    """A sonar ring: each transducer reports the nearest echo within its cone."""
    x, y, th = pose
    out: list[float | None] = []
    for a in RING:
        d = float(ray_cast(rects, x, y, th + a + np.linspace(-BEAM / 2, BEAM / 2, rays)).min())
        out.append(None if d >= max_range else d)
    return out


def true_occupancy(rects: list[Rect], grid: OccupancyGrid) -> np.ndarray:
    """Cells of the grid's window whose square overlaps a box with positive area."""
    nx, ny = grid.shape
    i0, j0 = grid.origin_cell
    r = grid.resolution
    xs = (np.arange(nx) + i0) * r
    ys = (np.arange(ny) + j0) * r
    occ = np.zeros((nx, ny), dtype=bool)
    for ax, ay, bx, by in rects:
        occ |= ((xs < bx) & (xs + r > ax))[:, None] & ((ys < by) & (ys + r > ay))[None, :]
    return occ


def drive(
    waypoints: list[tuple[float, float]], step: float = 0.1
) -> list[tuple[float, float, float]]:
    """Poses every ``step`` metres along a polyline, heading along it."""
    poses = []
    for (ax, ay), (bx, by) in itertools.pairwise(waypoints):
        n = max(1, int(math.hypot(bx - ax, by - ay) / step))
        th = math.atan2(by - ay, bx - ax)
        poses += [(ax + (bx - ax) * k / n, ay + (by - ay) * k / n, th) for k in range(n)]
    return poses


# ---------------------------------------------------------------- growth
def test_initial_window_is_40_by_40_centred_on_origin() -> None:
    grid = OccupancyGrid()
    assert grid.shape == (40, 40)
    assert grid.origin_cell == (-20, -20)
    assert grid.bounds == pytest.approx((-2.0, -2.0, 2.0, 2.0))
    assert grid.world_to_cell(0.05, -0.05) == (0, -1)
    assert grid.cell_to_world(0, -1) == pytest.approx((0.05, -0.05))


def _marked_grid() -> tuple[OccupancyGrid, dict[tuple[int, int], float]]:
    """A grid with distinct values in a few cells, the four corner cells included."""
    grid = OccupancyGrid()
    for corner in [(-20, -20), (19, 19), (-20, 19), (19, -20)]:
        grid.mark_free_disk(*grid.cell_to_world(*corner), 0.0)
    # beams well inside the window mark echoes of different strengths
    for k, cell in enumerate([(0, 0), (3, -7), (-9, 5)]):
        x, y = grid.cell_to_world(*cell)
        for _ in range(k + 1):
            grid.update_sonar((x, y + 0.3, -math.pi / 2), [0.0], [0.3], 1.0)
    assert grid.shape == (40, 40)
    values = {}
    for cell in [(-20, -20), (19, 19), (-20, 19), (19, -20), (0, 0), (3, -7), (-9, 5), (0, 2)]:
        ix, iy = grid.cell_to_index(*cell)
        values[cell] = float(grid.logodds[ix, iy])
    assert len(set(values.values())) >= 4
    return grid, values


@pytest.mark.parametrize(
    ("side", "point", "axis", "grows_low"),
    [
        ("left", (-2.05, 0.0), 0, True),
        ("right", (2.05, 0.0), 0, False),
        ("bottom", (0.0, -2.05), 1, True),
        ("top", (0.0, 2.05), 1, False),
    ],
)
def test_growth_at_every_edge_keeps_coordinates(
    side: str, point: tuple[float, float], axis: int, grows_low: bool
) -> None:
    grid, values = _marked_grid()
    before_shape, before_origin = grid.shape, grid.origin_cell
    before = grid.logodds.copy()
    assert grid.ensure_point(*point), side
    shape, origin = grid.shape, grid.origin_cell
    step = max(1, math.ceil(0.05 * before_shape[axis]))
    # only the needing axis grows, by 5 % (at least one cell), on the needing side
    assert shape[axis] == before_shape[axis] + step
    assert shape[1 - axis] == before_shape[1 - axis]
    expected_origin = list(before_origin)
    if grows_low:
        expected_origin[axis] -= step
    assert origin == tuple(expected_origin)
    # every old cell keeps its value at the same cell coordinates
    for cell, value in values.items():
        ix, iy = grid.cell_to_index(*cell)
        assert grid.logodds[ix, iy] == value
        assert grid.state_at(*grid.cell_to_world(*cell)) == grid.states()[ix, iy]
    ox, oy = grid.cell_to_index(*before_origin)
    np.testing.assert_array_equal(
        grid.logodds[ox : ox + before_shape[0], oy : oy + before_shape[1]], before
    )
    # the new cells are unknown
    assert np.count_nonzero(grid.logodds) == np.count_nonzero(before)


def test_growth_repeats_until_the_update_fits_and_sonar_grows_the_map() -> None:
    grid = OccupancyGrid()
    # a beam 4.5 m to the right needs several 5 % steps on the right side only
    grid.update_sonar((1.5, 0.0, 0.0), [0.0], [4.55], 5.0)
    i_hit, _ = grid.world_to_cell(6.05, 0.0)
    assert grid.contains_cell(i_hit, 0)
    assert grid.origin_cell[0] == -20
    assert grid.shape[1] == 40 or grid.origin_cell[1] < -20
    size = 40
    while -20 + size - 1 < grid.world_to_cell(6.1, 0.0)[0]:
        size += max(1, math.ceil(0.05 * size))
    assert grid.shape[0] == size
    assert grid.state_at(6.05, 0.0) == CellState.UNKNOWN  # one return is not yet certain
    assert grid.probability_at(6.05, 0.0) > 0.5


def test_corrupt_pose_raises_instead_of_allocating() -> None:
    grid = OccupancyGrid()
    with pytest.raises(ValueError, match="max_cells"):
        grid.update_sonar((1e9, 0.0, 0.0), [0.0], [1.0], 5.0)
    with pytest.raises(ValueError, match="finite"):
        grid.update_sonar((math.nan, 0.0, 0.0), [0.0], [1.0], 5.0)
    with pytest.raises(ValueError, match="must match"):
        grid.update_sonar((0.0, 0.0, 0.0), [0.0, 1.0], [1.0], 5.0)
    with pytest.raises(ValueError, match="range 0"):
        grid.update_sonar((0.0, 0.0, 0.0), [0.0], [-1.0], 5.0)
    with pytest.raises(ValueError, match="max_range"):
        grid.update_sonar((0.0, 0.0, 0.0), [0.0], [1.0], 0.0)
    with pytest.raises(ValueError, match="beam_width"):
        GridConfig(beam_width=4.0)
    assert grid.version == 0 and grid.shape == (40, 40)


# ---------------------------------------------------------------- beam model
def test_repeated_returns_make_cells_more_certain() -> None:
    grid = OccupancyGrid()
    echo_p, free_p = [], []
    for _ in range(12):
        grid.update_sonar((0.0, 0.0, 0.0), [0.0], [1.55], 5.0)
        echo_p.append(grid.probability_at(1.55, 0.0))
        free_p.append(grid.probability_at(0.8, 0.0))
    assert all(b > a for a, b in itertools.pairwise(echo_p[:6]))
    assert all(b < a for a, b in itertools.pairwise(free_p[:6]))
    assert echo_p[0] < 0.65 < echo_p[1]  # two consistent returns make it occupied
    # clamped: certainty saturates rather than growing without bound
    cfg = grid.config
    assert echo_p[-1] == pytest.approx(1.0 / (1.0 + math.exp(-cfg.logodds_max)))
    assert free_p[-1] == pytest.approx(1.0 / (1.0 + math.exp(-cfg.logodds_min)))
    assert grid.state_at(1.55, 0.0) == CellState.OCCUPIED
    assert grid.state_at(0.8, 0.0) == CellState.FREE
    # beyond the echo and outside the cone nothing was learnt
    assert grid.state_at(2.0, 0.0) == CellState.UNKNOWN
    assert grid.state_at(0.8, 0.8) == CellState.UNKNOWN
    # the cone: 30 degrees wide, so 10 degrees off axis is inside, 20 is not
    assert grid.state_at(1.0 * math.cos(0.17), 1.0 * math.sin(0.17)) == CellState.FREE
    assert grid.state_at(1.0 * math.cos(0.35), 1.0 * math.sin(0.35)) == CellState.UNKNOWN


def test_no_echo_clears_up_to_max_range_or_configured_range() -> None:
    grid = OccupancyGrid()
    for _ in range(3):
        grid.update_sonar((0.0, 0.0, math.pi / 2), [0.0], [None], 3.0)
    assert grid.state_at(0.0, 2.8) == CellState.FREE
    assert grid.state_at(0.0, 3.2) == CellState.UNKNOWN
    assert not grid.occupied_mask().any()
    short = OccupancyGrid(GridConfig(free_clear_range=1.0))
    for _ in range(3):
        short.update_sonar((0.0, 0.0, 0.0), [0.0], [3.5], 3.0)  # at or past max: no echo
    assert short.state_at(0.9, 0.0) == CellState.FREE
    assert short.state_at(1.5, 0.0) == CellState.UNKNOWN


def test_all_transducers_in_one_update_and_footprint() -> None:
    grid = OccupancyGrid()
    ranges: list[float | None] = [1.0] * len(RING)
    for _ in range(2):
        grid.update_sonar((0.0, 0.0, 0.3), RING, ranges, 5.0)
    for a in RING[:8]:
        assert grid.state_at(math.cos(a + 0.3), math.sin(a + 0.3)) == CellState.OCCUPIED
    # the robot's footprint: an echo next to the robot is overruled where it stands
    near = OccupancyGrid()
    for _ in range(2):
        near.update_sonar((0.05, 0.05, 0.0), [0.0], [0.1], 5.0)
    assert near.state_at(0.15, 0.0) == CellState.OCCUPIED
    near.mark_free_disk(0.05, 0.05, 0.2)
    for x, y in [(0.15, 0.0), (0.0, 0.15), (-0.1, -0.1)]:
        assert near.state_at(x, y) == CellState.FREE
    assert near.state_at(0.0, 0.35) == CellState.UNKNOWN


def test_blocked_map_inflates_obstacles_and_optionally_unknown() -> None:
    occupied = np.zeros((20, 20), dtype=bool)
    occupied[10, 10] = True
    known = np.ones((20, 20), dtype=bool)
    known[:, 18:] = False
    grid = OccupancyGrid.from_occupancy(occupied, (-10, -10), known=known)
    blocked = grid.blocked(0.2)
    # disk of 0.2 m around each cell centre: cells up to 2 away along an axis, (2, 1) too
    assert blocked[12, 10] and blocked[8, 10] and blocked[12, 11] and blocked[11, 11]
    assert not blocked[13, 10] and not blocked[12, 12] and not blocked[10, 13]
    assert int(blocked.sum()) == 21
    assert not blocked[:, 18:].any()
    strict = grid.blocked(0.0, unknown_is_free=False)
    assert strict[:, 18:].all() and strict[10, 10] and int(strict.sum()) == 1 + 2 * 20
    # a region beyond the window is unknown there
    region = grid.blocked(0.0, unknown_is_free=False, region=(-12, -10, 24, 20))
    assert region.shape == (24, 20) and region[:2].all() and region[-2:].all()


# ---------------------------------------------------------------- scripted exploration
LAYOUTS = {
    # a room with a box in it, walls not aligned to cells
    "room_with_box": (
        [*room_walls(-2.93, -2.41, 3.17, 2.66), (0.23, -0.47, 1.05, 0.18)],
        [(-2.0, -1.6), (2.3, -1.6), (2.3, 1.8), (-2.0, 1.8), (-2.0, -1.6)],
    ),
    # a long room with two pillars, driven along a zig-zag, diagonal legs included
    "hall_with_pillars": (
        [*room_walls(-1.47, -3.96, 1.62, 4.13), (-0.6, -1.7, -0.2, -1.3), (0.4, 1.4, 0.75, 1.9)],
        [(-0.9, -3.3), (0.9, -2.4), (-0.9, -0.4), (1.0, 0.6), (-0.8, 2.4), (0.9, 3.5)],
    ),
}


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_scripted_scan_agrees_with_the_true_map(layout: str) -> None:
    rects, waypoints = LAYOUTS[layout]
    grid = OccupancyGrid()
    for pose in drive(waypoints):
        grid.update_sonar(pose, RING, sonar_reading(rects, pose, 5.0), 5.0)
        grid.mark_free_disk(pose[0], pose[1], 0.2)
    states = grid.states()
    observed = states != CellState.UNKNOWN
    truth = true_occupancy(rects, grid)
    marked = states == CellState.OCCUPIED
    agreement = float((marked == truth)[observed].mean())
    false_occupied = float((marked & ~truth)[observed].mean())
    false_free = float((~marked & truth)[observed].mean())
    print(
        f"\n{layout}: observed {int(observed.sum())} cells, agreement {agreement:.3f}, "
        f"false-occupied share {false_occupied:.3f}, false-free share {false_free:.3f}"
    )
    assert observed.sum() > 1500
    assert agreement >= 0.90
    assert false_occupied <= 0.08
    # the walls the robot saw are mapped: every true obstacle cell next to an observed
    # free cell that is truly free is marked occupied in at least 90 % of cases
    seen_free = (states == CellState.FREE) & ~truth
    next_to = np.zeros_like(truth)
    next_to[1:] |= seen_free[:-1]
    next_to[:-1] |= seen_free[1:]
    next_to[:, 1:] |= seen_free[:, :-1]
    next_to[:, :-1] |= seen_free[:, 1:]
    surface = truth & next_to
    assert float(marked[surface].mean()) >= 0.9


def test_same_readings_give_the_same_map() -> None:
    rects, waypoints = LAYOUTS["room_with_box"]
    maps = []
    for _ in range(2):
        grid = OccupancyGrid()
        for pose in drive(waypoints[:2]):
            grid.update_sonar(pose, RING, sonar_reading(rects, pose, 5.0), 5.0)
        maps.append(grid.logodds.copy())
    np.testing.assert_array_equal(maps[0], maps[1])


def test_beam_width_per_reading() -> None:
    wide, narrow = OccupancyGrid(), OccupancyGrid()
    for _ in range(2):
        wide.update_sonar((0.0, 0.0, 0.0), [0.0], [2.0], 5.0)
        narrow.update_sonar((0.0, 0.0, 0.0), [0.0], [2.0], 5.0, beam_width=math.radians(10))
    off_axis = (1.0 * math.cos(0.17), 1.0 * math.sin(0.17))  # about 10 degrees off axis
    assert wide.state_at(*off_axis) == CellState.FREE
    assert narrow.state_at(*off_axis) == CellState.UNKNOWN
    assert narrow.state_at(1.0, 0.0) == CellState.FREE
    with pytest.raises(ValueError, match="beam_width"):
        narrow.update_sonar((0.0, 0.0, 0.0), [0.0], [2.0], 5.0, beam_width=0.0)


def test_a_reading_converts_as_float_does_and_bad_items_are_named() -> None:
    from refagent.brain.grid import _reading_arrays

    rng = np.random.default_rng(4)
    for _ in range(50):
        n = int(rng.integers(1, 20))
        angles = [float(a) if rng.random() < 0.8 else int(a) for a in rng.uniform(-4, 4, n)]
        ranges = [
            None if rng.random() < 0.2 else (float(r) if rng.random() < 0.8 else int(r))
            for r in rng.uniform(0, 6, n)
        ]
        ang, rng_ = _reading_arrays(angles, ranges)
        assert ang.tolist() == [float(a) for a in angles]
        assert rng_.tolist() == [math.inf if r is None else float(r) for r in ranges]
    for bad_angles, bad_ranges, words in (
        ([0.0, math.nan], [1.0, 1.0], "sonar angle must be a finite number"),
        ([0.0, 1.0], [1.0, -0.5], "sonar range 1 must be >= 0 or None"),
        ([0.0, 1.0], [math.nan, 1.0], "sonar range 0 must be >= 0 or None"),
    ):
        with pytest.raises(ValueError, match=words):
            _reading_arrays(bad_angles, bad_ranges)
    with pytest.raises(TypeError):
        _reading_arrays([0.0, None], [1.0, 1.0])  # type: ignore[list-item]
