"""The search and motion pieces of the reference robot: avoidance that reacts to what is
ahead and not to walls beside it, echoes of mapped walls left to the planner, the
coarse cells of the coverage search and where the robot can stand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from refagent.brain import CellState, OccupancyGrid, Planner
from refagent.robot import RobotAgent, RobotConfig
from refagent.robot.navigation import Coverage, avoid

RING = [math.radians(a) for a in (90, 50, 30, 10, -10, -30, -50, -90)]


def test_avoid_slows_for_what_is_ahead_not_for_a_wall_alongside() -> None:
    # a wall 0.5 m to the left, seen by the 30 degree transducer at 0.6 m: no slowing
    ranges: list[float | None] = [0.3, 0.45, 0.6, 4.0, 4.0, 4.0, 4.0, 4.0]
    assert avoid((0.5, 0.0), RING, ranges, 0.4, 1.5) == (0.5, 0.0)
    # something 0.6 m straight ahead: slower, not stopped
    v, w = avoid((0.5, 0.0), RING, [4.0, 4.0, 4.0, 0.6, 0.6, 4.0, 4.0, 4.0], 0.4, 1.5)
    assert 0.0 < v < 0.5 and w == 0.0
    # off the bow and close (under 0.6 x 0.4 m): turn away from it, to the right
    v, w = avoid((0.5, 0.0), RING, [4.0, 4.0, 0.2, 4.0, 4.0, 4.0, 4.0, 4.0], 0.4, 1.5)
    assert v == 0.0 and w < 0.0


def _room() -> OccupancyGrid:
    """A 4 x 4 m room (cells -20..19), walls one cell thick, all of it observed."""
    occ = np.zeros((40, 40), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return OccupancyGrid.from_occupancy(occ, (-20, -20))


def _brute_force_targets(coverage: Coverage, grid: OccupancyGrid, allowed: np.ndarray) -> dict:
    """Coarse cell -> distance of the chosen point from its centre, the slow way."""
    i0, j0 = grid.origin_cell
    best: dict[tuple[int, int], float] = {}
    for ix, iy in zip(*np.nonzero(allowed), strict=True):
        x, y = (ix + i0 + 0.5) * grid.resolution, (iy + j0 + 0.5) * grid.resolution
        key = (math.floor(x / coverage.cell), math.floor(y / coverage.cell))
        if key in coverage.seen:
            continue
        d = math.hypot(x - (key[0] + 0.5) * coverage.cell, y - (key[1] + 0.5) * coverage.cell)
        best[key] = min(best.get(key, math.inf), d)
    return best


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_coverage_targets_are_the_allowed_cell_nearest_each_unsearched_centre(seed: int) -> None:
    grid = _room()
    rng = np.random.default_rng(seed)
    allowed = (grid.states() == CellState.FREE) & (rng.random(grid.shape) < 0.6)
    coverage = Coverage(cell=0.5, sight=1.0)
    coverage.visit(-1.0, 0.5)  # searched round this point
    targets = coverage.unsearched_targets(grid, allowed)
    expected = _brute_force_targets(coverage, grid, allowed)
    got = {}
    for x, y in targets:
        key = (math.floor(x / 0.5), math.floor(y / 0.5))
        got[key] = math.hypot(x - (key[0] + 0.5) * 0.5, y - (key[1] + 0.5) * 0.5)
        # each target is an allowed cell's centre
        i, j = grid.world_to_cell(x, y)
        assert allowed[grid.cell_to_index(i, j)]
    assert got.keys() == expected.keys() and len(targets) == len(got)
    for key, d in expected.items():
        assert got[key] == pytest.approx(d)
    with pytest.raises(ValueError, match="whole number of map cells"):
        Coverage(cell=0.55).unsearched_targets(grid)


def test_standable_cells_keep_the_clearance_from_walls() -> None:
    grid = _room()
    planner = Planner()
    cells = planner.standable_cells(grid)
    assert cells.shape == grid.shape
    # the inflation (0.2 m + half a cell diagonal, 2.7 cells) keeps the wall and the
    # three cells next to it off
    assert not cells[:4, :].any() and not cells[:, -4:].any()
    assert cells[4:-4, 4:-4].all()
    points = np.array([[0.0, 0.0], [-1.95, 0.0], [50.0, 50.0]])
    # outside the stored map is unknown space, planned through
    assert planner.standable(grid, points).tolist() == [True, False, True]


def test_occupied_near_looks_one_cell_round() -> None:
    grid = _room()
    assert grid.occupied_near(-1.85, 0.0)  # one cell from the wall at x = -2.0 .. -1.9
    assert not grid.occupied_near(-1.75, 0.0)
    assert not grid.occupied_near(40.0, 40.0)  # outside the window: nothing known


def test_echoes_of_mapped_walls_are_left_to_the_planner() -> None:
    robot = RobotAgent(1, np.random.default_rng(0))
    robot.grid = _room()
    robot._pose = (1.5, 0.0, 0.0)  # facing the wall at x = 1.9 .. 2.0
    sonar = {"angles": RING, "ranges": [4.0, 4.0, 4.0, 0.2, 0.2, 4.0, 4.0, 4.0], "offset": 0.2}
    kept = robot._unmapped_echoes(sonar)
    assert kept[3] is None and kept[4] is None  # the echoes of the mapped wall
    assert kept[0] == 4.0  # transducers far round are not checked
    # an echo from free space (another robot, say) is kept for avoidance
    robot._pose = (0.0, 0.0, 0.0)
    assert robot._unmapped_echoes(sonar)[3] == 0.2


def test_echoes_of_peers_are_left_out_exactly_as_by_measuring_every_one() -> None:
    # the box test in front of math.dist must change no outcome, also for echoes that
    # lie right at peer_echo_radius from a robot
    robot = RobotAgent(1, np.random.default_rng(0))
    radius = robot.config.peer_echo_radius
    rng = np.random.default_rng(3)
    angles = [math.radians(a) for a in range(-180, 180, 15)]
    left_out = 0
    for _ in range(300):
        x, y, theta = (float(v) for v in rng.uniform(-2.0, 2.0, size=3))
        robot._pose = (x, y, theta)
        ranges: list[float | None] = [
            None if rng.random() < 0.2 else float(rng.uniform(0.0, 3.0)) for _ in angles
        ]
        peers = {}
        for pid in range(int(rng.integers(0, 4))):
            k = int(rng.integers(len(angles)))  # a robot on or right by some echo's circle
            r = ranges[k] if ranges[k] is not None else 1.0
            ex = x + (0.2 + r) * math.cos(theta + angles[k])
            ey = y + (0.2 + r) * math.sin(theta + angles[k])
            bearing = float(rng.uniform(-math.pi, math.pi))
            spread = float(rng.choice([0.0, 1e-12, -1e-12, 0.01, -0.01]))
            peers[pid + 2] = (
                ex + (radius + spread) * math.cos(bearing),
                ey + (radius + spread) * math.sin(bearing),
            )
        robot._peers = peers
        kept = [
            (a, r)
            for a, r in zip(angles, ranges, strict=True)
            if r is None
            or not any(
                math.dist(
                    (
                        x + (0.2 + r) * math.cos(theta + a),
                        y + (0.2 + r) * math.sin(theta + a),
                    ),
                    p,
                )
                <= radius
                for p in peers.values()
            )
        ]
        got_angles, got_ranges = robot._without_peer_echoes(angles, ranges, 0.2)
        assert list(zip(got_angles, got_ranges, strict=True)) == kept
        left_out += len(angles) - len(kept)
    assert left_out > 100  # the case at hand was met often


def test_the_finder_always_tells_and_with_tell_radius_only_near_the_goal() -> None:
    """GR-1: by default (the paper's rule) the finder broadcasts its grounding nearest
    the goal wherever it lies; with `tell_radius` set, an indexical reference only when
    that grounding lies that close to the goal."""

    def finder(
        reference: str, grounding_at: tuple[float, float], tell_radius: float | None = 1.5
    ) -> list[str]:
        config = RobotConfig(reference=reference, tell_radius=tell_radius)
        robot = RobotAgent(1, np.random.default_rng(0), config)
        robot.hook({"hook": "create_grounding", "x": grounding_at[0], "y": grounding_at[1]})
        robot.hook({"hook": "create_grounding", "x": -3.0, "y": 3.0})
        obs = {
            "t": 0.0,
            "pose": {"x": 0.0, "y": 0.0, "theta": 0.0},
            "peers": [],
            "markers": [{"id": 0, "kind": "goal", "x": 0.8, "y": 0.0}],
            "sonar": None,
            "messages": [],
            "motion": {"status": "idle"},
        }
        return [m["type"] for m in robot.step(obs)["messages"]]

    assert finder("indexical", (1.5, 0.5)) == ["GOAL"]  # 0.86 m from the goal
    assert finder("indexical", (3.0, 1.0)) == []  # 2.4 m: the hint would mislead
    assert finder("symbolic", (3.0, 1.0)) == ["GOAL"]  # symbolic locates the goal itself
    assert finder("indexical", (3.0, 1.0), tell_radius=None) == ["GOAL"]  # the paper's rule
    assert RobotConfig().tell_radius is None
