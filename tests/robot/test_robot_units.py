"""Robot brain pieces that need no simulator: configuration, steering, avoidance,
frontiers, and the agent port contract with a hand-made observation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from refagent.brain import OccupancyGrid
from refagent.robot import RobotAgent, RobotConfig, RobotConfigError
from refagent.robot.navigation import Coverage, avoid, frontier_points, steer


def test_defaults_are_the_papers_numbers() -> None:
    cfg = RobotConfig()
    assert (cfg.entropy_threshold, cfg.entropy_period, cfg.entropy_box_cells) == (0.75, 10.0, 15)
    assert (cfg.feature_range, cfg.give_up_time, cfg.max_speed) == (2.0, 600.0, 0.5)
    assert cfg.protocol.meeting_range == 4.0 and cfg.protocol.epsilon == 0.5
    assert cfg.grid.resolution == 0.1 and cfg.grid.initial_half_cells == 20
    assert cfg.grid.growth_rate == 0.05


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"strategy": "label_everything"}, "strategy must be one of"),
        ({"reference": "iconic"}, "reference must be one of"),
        ({"autonomous": "yes"}, "autonomous must be true or false"),
        ({"entropy_threshold": 1.5}, "entropy_threshold"),
        ({"entropy_box_cells": 14}, "odd"),
        ({"max_speed": "fast"}, "max_speed must be a number"),
        ({"give_up_time": -1}, "give_up_time must be finite and >= 0"),
        ({"colour": "red"}, "unknown robot key 'colour'"),
        ({"grid": {"resolutio": 0.1}}, "grid: unknown key"),
        ({"grid": "fine"}, "grid must be a table"),
        ({"protocol": {"cooldown": "long"}}, "protocol: parameter 'cooldown'"),
    ],
)
def test_bad_configuration_names_the_key(data: dict[str, object], message: str) -> None:
    with pytest.raises(RobotConfigError, match=message):
        RobotConfig.from_mapping(data)


def test_nested_configuration() -> None:
    cfg = RobotConfig.from_mapping(
        {"strategy": "spatial_entropy", "protocol": {"epsilon": 0.4}, "grid": {"resolution": 0.05}}
    )
    assert cfg.strategy == "spatial_entropy" and cfg.protocol.epsilon == 0.4
    assert cfg.grid.resolution == 0.05


def test_steer_turns_first_then_drives() -> None:
    v, w = steer((0.0, 0.0, 0.0), (0.0, 2.0), 0.5, 1.5)
    assert v == 0.0 and w > 0  # target to the left: turn on the spot
    v, w = steer((0.0, 0.0, 0.0), (2.0, 0.1), 0.5, 1.5)
    assert v > 0.4 and abs(w) < 0.2


def test_avoid_turns_toward_open_side() -> None:
    angles = [math.radians(a) for a in (10, 30, -10, -30)]
    v, w = avoid((0.5, 0.0), angles, [0.3, 2.0, 2.0, 2.0], 0.4, 1.5)
    assert v == 0.0 and w < 0  # blocked ahead-left: turn right
    assert avoid((0.5, 0.0), angles, [5.0, None, 5.0, None], 0.4, 1.5) == (0.5, 0.0)


def test_frontiers_lie_between_free_and_unknown() -> None:
    occupied = np.zeros((20, 20), dtype=bool)
    occupied[0, :] = occupied[:, 0] = occupied[:, 19] = True  # walls on three sides
    known = np.zeros((20, 20), dtype=bool)
    known[:10, :] = True  # the left half is known; beyond it, and beyond the map, unknown
    grid = OccupancyGrid.from_occupancy(occupied, (0, 0), known=known)
    points = frontier_points(grid)
    assert len(points) == 18
    assert np.allclose(points[:, 0], 0.95)  # the free column next to the unknown half


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_frontiers_are_every_free_cell_with_an_unknown_neighbour(seed: int) -> None:
    """Against the definition, cell by cell, on a random map: beyond the window is
    unknown, so free cells on its edge are frontier cells too."""
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(1, 12)), int(rng.integers(1, 12)))
    occupied = rng.random(shape) < 0.2
    known = rng.random(shape) < 0.7
    grid = OccupancyGrid.from_occupancy(occupied, (-3, 5), known=known)
    free = known & ~occupied
    expected = []
    for ix in range(shape[0]):
        for iy in range(shape[1]):
            around = [(ix - 1, iy), (ix + 1, iy), (ix, iy - 1), (ix, iy + 1)]
            unknown_next = any(
                not (0 <= i < shape[0] and 0 <= j < shape[1]) or not known[i, j]
                for i, j in around
            )
            if free[ix, iy] and unknown_next:
                expected.append([(ix - 3 + 0.5) * 0.1, (iy + 5 + 0.5) * 0.1])
    assert frontier_points(grid).tolist() == expected  # the same points, in cell order


def test_coverage_tells_searched_cells_from_the_others() -> None:
    coverage = Coverage(cell=0.5, sight=1.0)
    coverage.visit(-3.1, 2.2)
    coverage.visit(0.4, -0.3)
    ci = np.array([-7, -6, -6, 0, 0, -1, 5, -2**20])
    cj = np.array([4, 4, 5, -1, 0, -1, 5, 2**20])
    expected = [(i, j) not in coverage.seen for i, j in zip(ci.tolist(), cj.tolist(), strict=True)]
    assert coverage._unseen(ci, cj).tolist() == expected
    assert not all(expected) and any(expected)
    coverage.reset()
    assert coverage._unseen(ci, cj).all()


def test_robot_answers_the_port() -> None:
    robot = RobotAgent(1, np.random.default_rng(0))
    angles = [math.radians(a) for a in (90, 50, 30, 10, -10, -30, -50, -90)]
    obs = {
        "t": 0.0,
        "pose": {"x": 0.0, "y": 0.0, "theta": 0.0},
        "peers": [{"id": 2, "x": 3.0, "y": 0.0}],
        "markers": [],
        "sonar": {"angles": angles, "ranges": [2.0] * 8, "max_range": 5.0, "offset": 0.2},
        "messages": [],
        "motion": {"status": "idle"},
    }
    action = robot.step(obs)
    assert action["messages"][0]["type"] == "LABEL_MEETING_START"  # LM-1
    assert action["motion"] == {"kind": "stop"}
    assert robot.grid.known_mask().any()
    made = robot.hook({"hook": "create_grounding", "x": 1.0, "y": 1.0})["grounding"]
    assert robot.hook({"hook": "list_groundings"})["groundings"] == [made]
    assert robot.hook({"hook": "begin_iteration"}) == {}
    with pytest.raises(ValueError, match="unknown hook"):
        robot.hook({"hook": "teleport"})


def test_a_robot_that_is_not_autonomous_opens_only_what_it_is_asked_to() -> None:
    robot = RobotAgent(1, np.random.default_rng(0), RobotConfig(autonomous=False))
    obs = {
        "t": 0.0,
        "pose": {"x": 0.0, "y": 0.0, "theta": 0.0},
        "peers": [{"id": 2, "x": 3.0, "y": 0.0}],  # within meeting_range (LM-1)
        "markers": [],
        "sonar": None,
        "messages": [],
        "motion": {"status": "idle"},
    }
    assert robot.step(obs)["messages"] == []  # PORT-10: autonomous false
    assert robot.hook({"hook": "initiate", "protocol": "label_at_meeting", "peer": 2}) == {
        "accepted": True
    }
    sent = robot.step({**obs, "t": 0.1})["messages"]
    assert [m["type"] for m in sent] == ["LABEL_MEETING_START"]


def test_control_group_makes_and_tells_nothing() -> None:
    robot = RobotAgent(1, np.random.default_rng(0), RobotConfig(strategy="none"))
    obs = {
        "t": 0.0,
        "pose": {"x": 0.0, "y": 0.0, "theta": 0.0},
        "peers": [{"id": 2, "x": 3.0, "y": 0.0}],
        "markers": [{"id": 0, "kind": "goal", "x": 0.5, "y": 0.0}],
        "sonar": None,
        "messages": [],
        "motion": {"status": "idle"},
    }
    action = robot.step(obs)
    assert action["messages"] == []
    assert robot.found_goal and action["motion"] == {"kind": "stop"}
