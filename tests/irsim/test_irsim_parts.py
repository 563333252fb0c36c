"""The IR-SIM host's parts on their own: frames, the sonar ring, the radio, the world
file's markers and the motion requests."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("irsim", reason="the irsim extra is not installed")

from irsim_testkit import message

from irsimhost import (
    Frame,
    MotionError,
    Radio,
    RadioConfig,
    SonarConfig,
    SonarError,
    SonarRing,
    WorldFileError,
    command_for,
    read_markers,
    world_path,
)
from irsimhost.motion import check_motion

BEAMS = np.linspace(-math.pi, math.pi, 120, endpoint=False)


def test_frame_maps_points_and_poses_both_ways() -> None:
    frame = Frame.random(np.random.default_rng(4), (0.0, 0.0, 10.0, 8.0))
    x, y = frame.to_own(3.0, -2.0)
    assert frame.to_world(x, y) == pytest.approx((3.0, -2.0))
    pose = frame.pose_to_own(1.0, 2.0, 3.0)
    assert frame.pose_to_world(*pose) == pytest.approx((1.0, 2.0, 3.0))
    again = Frame.from_poses((1.0, 2.0, 3.0), pose)
    assert (again.ox, again.oy, again.phi % (2 * math.pi)) == pytest.approx(
        (frame.ox, frame.oy, frame.phi % (2 * math.pi))
    )


def test_sonar_reads_the_nearest_hit_in_each_cone_from_the_transducer() -> None:
    ring = SonarRing(SonarConfig(), BEAMS, offset=0.2, lidar_range_max=5.2)
    ranges = np.full(120, 5.2)
    valid = np.zeros(120, dtype=bool)
    ahead = int(np.argmin(np.abs(BEAMS - math.radians(9.0))))  # a wall 1.2 m off, 9 deg left
    ranges[ahead], valid[ahead] = 1.2, True
    readings = ring.read(ranges, valid)
    assert len(readings) == 16 == len(ring.angles)
    angles = SonarConfig().angles_deg
    heard = {a for a, r in zip(angles, readings, strict=True) if r is not None}
    assert heard == {10.0}  # the only cone (-5 to 25 degrees) that holds the 9-degree beam
    ten = readings[angles.index(10.0)]
    # the transducer sits 0.2 m out along 10 degrees: a little under 1.2 - 0.2 short
    expected = math.dist(
        (1.2 * math.cos(BEAMS[ahead]), 1.2 * math.sin(BEAMS[ahead])),
        (0.2 * math.cos(math.radians(10)), 0.2 * math.sin(math.radians(10))),
    )
    assert ten == pytest.approx(expected)
    assert ten == pytest.approx(1.0, abs=0.01)


def test_sonar_reports_no_echo_beyond_its_range_and_for_misses() -> None:
    ring = SonarRing(SonarConfig(max_range=2.0), BEAMS, offset=0.2, lidar_range_max=5.2)
    readings = ring.read(np.full(120, 3.0), np.ones(120, dtype=bool))
    assert readings == [None] * 16  # 2.8 m from every transducer: beyond 2 m
    assert ring.read(np.full(120, 1.0), np.zeros(120, dtype=bool)) == [None] * 16


def test_sonar_refuses_a_lidar_that_misses_a_cone_or_falls_short() -> None:
    front = np.linspace(-math.pi / 2, math.pi / 2, 60)  # IR-SIM's default: a half circle
    with pytest.raises(SonarError, match="-130 degree transducer"):
        SonarRing(SonarConfig(), front, offset=0.2, lidar_range_max=5.2, robot="robot_0")
    with pytest.raises(SonarError, match=r"robot_0: the lidar reaches 3\.0 m"):
        SonarRing(SonarConfig(), BEAMS, offset=0.2, lidar_range_max=3.0, robot="robot_0")


def _radio(**config: object) -> Radio:
    return Radio(RadioConfig(**config), np.random.default_rng(0))  # type: ignore[arg-type]


POSITIONS = {0: (0.0, 0.0), 1: (5.0, 0.0), 2: (9.0, 0.0)}


def test_radio_delivers_in_range_next_step_and_broadcasts_to_all() -> None:
    radio = _radio()
    assert radio.send(0, 0.0, 0, message(0, 1), POSITIONS)
    assert radio.send(0, 0.0, 0, message(0, 2, 2), POSITIONS)  # 9 m: beyond 6 m
    assert radio.send(0, 0.0, 2, message(2, "*", 3), POSITIONS)
    assert radio.deliver(0) == {}
    due = radio.deliver(1)
    assert due == {1: [message(0, 1), message(2, "*", 3)], 0: [message(2, "*", 3)]}
    assert due[0][0] is not due[1][1]  # every receiver has its own copy
    assert radio.stats.out_of_range[0] == 1
    assert [m.message for m in radio.log] == [message(0, 1), message(0, 2, 2), message(2, "*", 3)]


def test_radio_drops_and_counts_invalid_messages_and_carries_on() -> None:
    radio = _radio()
    bad = {**message(0, 1), "msg_id": -1}
    assert not radio.send(0, 0.0, 0, bad, POSITIONS)
    assert not radio.send(0, 0.0, 0, message(1, 0), POSITIONS)  # names another sender
    assert not radio.send(0, 0.0, 0, {**message(0, 1), "msg_id": 2.0e400}, POSITIONS)
    assert not radio.send(0, 0.0, 0, "not a message", POSITIONS)
    assert radio.dropped == 4 and radio.log == []
    assert "sender" in radio.stats.last_invalid_reason[0] or radio.stats.last_invalid_reason[0]
    assert radio.send(0, 0.1, 0, message(0, 1), POSITIONS)
    assert radio.deliver(1) == {1: [message(0, 1)]}


def test_radio_withholds_goal_broadcasts_from_muted_robots_only() -> None:
    radio = _radio(goal_muted=frozenset({1}))
    radio.send(0, 0.0, 0, message(0, "*"), POSITIONS)
    radio.send(0, 0.0, 0, message(0, 1, 2), POSITIONS)
    assert radio.deliver(1) == {2: [message(0, "*")], 1: [message(0, 1, 2)]}
    assert radio.stats.muted[0] == 1


def test_radio_loss_comes_from_its_generator() -> None:
    def lost(seed: int) -> int:
        radio = Radio(RadioConfig(loss_prob=0.5), np.random.default_rng(seed))
        for i in range(40):
            radio.send(i, 0.0, 0, message(0, 1, i + 1), POSITIONS)
        return radio.stats.lost[0]

    assert lost(1) == lost(1)
    assert 5 < lost(1) < 35


def test_markers_are_read_from_the_custom_block_and_bad_ones_named() -> None:
    features, goal = read_markers(
        {"groundcomm": {"markers": [{"id": 1, "at": [1, 2.5]}], "goal": {"id": 0, "at": [3, 4]}}}
    )
    assert [(m.id, m.kind, m.x, m.y) for m in features] == [(1, "feature", 1.0, 2.5)]
    assert goal is not None and (goal.kind, goal.x, goal.y) == ("goal", 3.0, 4.0)
    assert read_markers({}) == ((), None)
    with pytest.raises(WorldFileError, match=r"markers\[1\].at must be two finite numbers"):
        read_markers({"groundcomm": {"markers": [{"id": 1, "at": [0, 0]}, {"id": 2, "at": [1]}]}})
    with pytest.raises(WorldFileError, match="repeated marker id"):
        read_markers(
            {"groundcomm": {"markers": [{"id": 1, "at": [0, 0]}, {"id": 1, "at": [1, 1]}]}}
        )
    with pytest.raises(WorldFileError, match="unknown key"):
        read_markers({"groundcomm": {"goals": []}})
    with pytest.raises(WorldFileError, match="no built-in world 'nowhere'"):
        world_path("nowhere")


def test_drive_is_clipped_to_the_robots_limits_and_other_requests_reported() -> None:
    limits = ((-0.5, -1.5), (0.5, 1.5))
    assert command_for({"kind": "drive", "v": 2.0, "w": -3.0}, *limits).velocity == (0.5, -1.5)
    assert command_for({"kind": "drive", "v": 0.0, "w": 0.0}, *limits).status == "idle"
    assert command_for({"kind": "drive", "v": 0.1, "w": 0.0}, *limits).status == "moving"
    assert command_for({"kind": "stop"}, *limits).velocity == (0.0, 0.0)
    assert command_for({"kind": "resume"}, *limits).velocity is None  # IR-SIM's behaviour
    goto = command_for({"kind": "goto", "x": 1.0, "y": 2.0}, *limits)
    assert (goto.velocity, goto.status) == ((0.0, 0.0), "blocked")
    assert command_for(None, *limits).status == "idle"


@pytest.mark.parametrize(
    ("motion", "fault"),
    [
        ({"kind": "fly"}, "kind must be one of"),
        ({"kind": "drive", "v": 1.0}, "missing"),
        ({"kind": "drive", "v": float("nan"), "w": 0.0}, "finite number"),
        ({"kind": "follow", "peer": -2}, "agent id"),
        ([1, 2], "object or null"),
    ],
)
def test_malformed_motion_is_refused_with_its_fault(motion: object, fault: str) -> None:
    with pytest.raises(MotionError, match=fault):
        check_motion(motion)
