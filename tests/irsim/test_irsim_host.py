"""The IR-SIM host on small worlds: observations by the port schema in private frames,
sight, motion and its status, odometry, bad worlds and bad actions, determinism."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("irsim", reason="the irsim extra is not installed")

from irsim_testkit import box_world, message, observation_validator, robot_entry, scripted

from irsimhost import HostConfig, HostError, IrsimHost
from irsimhost.scene import WorldFileError

MARKERS = {
    "groundcomm": {"markers": [{"id": 5, "at": [1.0, 5.0]}], "goal": {"id": 0, "at": [3.5, 1.0]}}
}
DRIVE = {"messages": [], "motion": {"kind": "drive", "v": 0.4, "w": 0.0}}


def _host(path: Path, factory: object, seed: int = 1, **config: object) -> IrsimHost:
    return IrsimHost(path, np.random.default_rng(seed), factory, config=HostConfig(**config))  # type: ignore[arg-type]


def test_observations_follow_the_port_schema_in_each_robots_own_frame(tmp_path: Path) -> None:
    # two robots 4.2 m apart in an open box, a feature marker and the goal
    world = box_world(
        tmp_path, [robot_entry([[1.0, 1.0, 0.0], [4.0, 4.0, math.pi]])], custom=MARKERS
    )
    factory = scripted()
    host = _host(world, factory)
    host.show_goal()
    host.run(0.3)
    validator = observation_validator()
    for agent_id, agent in factory.made.items():
        assert [o["t"] for o in agent.observations] == [0.0, 0.1, 0.2]
        for obs in agent.observations:
            validator.validate(obs)
        obs = agent.observations[-1]
        frame = host.frame(agent_id)
        x, y, theta = frame.pose_to_own(*host.true_pose(agent_id))
        assert (obs["pose"]["x"], obs["pose"]["y"], obs["pose"]["theta"]) == pytest.approx(
            (x, y, theta)
        )
        other = 1 - agent_id
        (peer,) = obs["peers"]
        assert peer["id"] == other
        assert (peer["x"], peer["y"]) == pytest.approx(frame.to_own(*host.true_pose(other)[:2]))
        assert [m["id"] for m in obs["markers"]] == [5]  # the goal is beyond 1 m of both
        assert len(obs["sonar"]["ranges"]) == len(obs["sonar"]["angles"]) == 16
        assert obs["sonar"]["offset"] == pytest.approx(0.2)
    frames = {(host.frame(i).ox, host.frame(i).oy, host.frame(i).phi) for i in host.ids}
    assert len(frames) == 2  # a frame of its own each


def test_sonar_hears_the_wall_ahead_at_its_distance_from_the_body(tmp_path: Path) -> None:
    world = box_world(tmp_path, [robot_entry([[4.0, 3.0, 0.0]])])  # east wall 2 m ahead
    factory = scripted()
    _host(world, factory).run(0.1)
    sonar = factory.made[0].observations[0]["sonar"]
    ahead = [r for a, r in zip(sonar["angles"], sonar["ranges"], strict=True) if abs(a) < 0.2]
    # the wall's face is at x = 5.95: 1.95 m from the centre, 1.75 m from the body
    assert all(r is not None and 1.7 < r < 1.76 for r in ahead)


def test_a_wall_hides_peers_and_markers_behind_it(tmp_path: Path) -> None:
    wall = [(3.0, 3.0, 0.1, 6.0, 0.0)]  # a wall along x = 3 from y = 0 to 6
    custom = {"groundcomm": {"markers": [{"id": 1, "at": [4.0, 5.0]}, {"id": 2, "at": [1.0, 5.0]}]}}
    world = box_world(
        tmp_path, [robot_entry([[1.5, 3.0, 0.0], [4.5, 3.0, 0.0]])], inner=wall, custom=custom
    )
    factory = scripted()
    _host(world, factory).run(0.1)
    left, right = factory.made[0].observations[0], factory.made[1].observations[0]
    assert left["peers"] == [] and right["peers"] == []
    assert [m["id"] for m in left["markers"]] == [2]
    assert [m["id"] for m in right["markers"]] == [1]


def test_the_goal_is_seen_close_up_once_shown(tmp_path: Path) -> None:
    world = box_world(tmp_path, [robot_entry([[3.0, 1.0, 0.0]])], custom=MARKERS)
    factory = scripted()
    host = _host(world, factory)
    host.run(0.1)
    host.show_goal()
    host.run(0.1)
    seen = [
        [m for m in obs["markers"] if m["kind"] == "goal"] for obs in factory.made[0].observations
    ]
    assert seen[0] == []
    (goal,) = seen[1]
    assert goal["kind"] == "goal" and goal["id"] == 0
    assert (goal["x"], goal["y"]) == pytest.approx(host.frame(0).to_own(3.5, 1.0))
    assert host.goal_seen_at == {0: 0.1}  # when the host first showed it the goal


def test_drive_moves_the_robot_and_a_wall_blocks_it(tmp_path: Path) -> None:
    world = box_world(tmp_path, [robot_entry([[4.5, 3.0, 0.0]])])  # 1.25 m from the east wall
    factory = scripted({0: DRIVE})
    host = _host(world, factory)
    host.run(1.0)
    x1 = host.true_pose(0)[0]
    assert x1 == pytest.approx(4.5 + 0.4 * 1.0, abs=0.01)  # carried out from the first step
    statuses = [o["motion"]["status"] for o in factory.made[0].observations]
    assert statuses[0] == "idle" and set(statuses[1:]) == {"moving"}  # PORT-7: next step
    host.run(4.0)
    assert host.true_pose(0)[0] < 5.95 - 0.2 + 0.02  # held at the wall
    assert factory.made[0].observations[-1]["motion"]["status"] == "blocked"
    assert host.blocked_steps[0] > 0


def test_requests_this_host_cannot_carry_out_are_reported_blocked(tmp_path: Path) -> None:
    world = box_world(tmp_path, [robot_entry([[3.0, 3.0, 0.0]])])
    factory = scripted({0: {"messages": [], "motion": {"kind": "goto", "x": 1.0, "y": 0.0}}})
    host = _host(world, factory)
    host.run(0.5)
    assert factory.made[0].observations[-1]["motion"]["status"] == "blocked"
    assert host.true_pose(0)[:2] == pytest.approx((3.0, 3.0))


def test_resume_hands_the_robot_to_its_irsim_behaviour(tmp_path: Path) -> None:
    entry = robot_entry([[1.0, 3.0, 0.0]], goal=[5.0, 3.0, 0.0], behavior={"name": "dash"})
    factory = scripted({0: {"messages": [], "motion": {"kind": "resume"}}})
    host = _host(tmp_path and box_world(tmp_path, [entry]), factory)
    host.run(2.0)
    assert host.true_pose(0)[0] > 1.5  # IR-SIM's dash behaviour drove it towards its goal
    assert factory.made[0].observations[-1]["motion"]["status"] == "idle"


def test_wheel_odometry_drifts_with_irsims_motion_noise(tmp_path: Path) -> None:
    kinematics = {"name": "diff", "noise": True, "alpha": [0.05, 0.0, 0.0, 0.05]}
    world = box_world(tmp_path, [robot_entry([[1.0, 3.0, 0.0]], kinematics=kinematics)])
    turn = {0: {"messages": [], "motion": {"kind": "drive", "v": 0.3, "w": 0.2}}}

    def drift(odometry: str) -> float:
        factory = scripted(turn)
        host = _host(world, factory, odometry=odometry)
        host.run(5.0)
        pose = factory.made[0].observations[-1]["pose"]
        truth = host.frame(0).pose_to_own(*host.true_pose(0))
        return math.dist((pose["x"], pose["y"]), truth[:2])

    assert drift("exact") < 0.05  # one step behind the truth at most
    assert drift("wheels") > drift("exact")


def test_malformed_actions_are_counted_and_the_run_carries_on(tmp_path: Path) -> None:
    world = box_world(tmp_path, [robot_entry([[1.0, 1.0, 0.0], [3.0, 1.0, 0.0]])])
    bad = {"messages": [{**message(0, 1), "msg_id": -4}], "motion": {"kind": "jump"}}
    factory = scripted({0: bad, 1: {"messages": "none", "motion": None, "extra": 1}})
    host = _host(world, factory)
    host.run(0.2)
    assert host.radio.dropped == 2
    assert host.invalid_actions[0] == 2 and "kind must be one of" in host.last_invalid_action[0]
    assert host.invalid_actions[1] == 4  # unknown key and messages not a list, per step


def test_robots_the_host_cannot_drive_are_refused_by_name(tmp_path: Path) -> None:
    omni = box_world(
        tmp_path, [robot_entry([[1.0, 1.0, 0.0]], kinematics={"name": "omni"})], name="omni"
    )
    with pytest.raises(HostError, match="robot_0: kinematics is 'omni'"):
        _host(omni, scripted())
    blind = box_world(tmp_path, [robot_entry([[1.0, 1.0, 0.0]], sensors=[])], name="blind")
    with pytest.raises(HostError, match="robot_0: has no lidar2d"):
        _host(blind, scripted())
    half = {"name": "lidar2d", "range_max": 5.2, "angle_range": 3.14, "number": 60}
    narrow = box_world(tmp_path, [robot_entry([[1.0, 1.0, 0.0]], sensors=[half])], name="narrow")
    with pytest.raises(HostError, match="robot_0: no lidar beam falls in"):
        _host(narrow, scripted())
    badmark = box_world(
        tmp_path,
        [robot_entry([[1.0, 1.0, 0.0]])],
        name="badmark",
        custom={"groundcomm": {"markers": [{"id": "x", "at": [0, 0]}]}},
    )
    with pytest.raises(WorldFileError, match=r"markers\[0\].id must be an integer"):
        _host(badmark, scripted())


def test_the_same_seed_gives_the_same_run(tmp_path: Path) -> None:
    kinematics = {"name": "diff", "noise": True}
    world = box_world(
        tmp_path, [robot_entry([[1.0, 1.0, 0.5], [4.0, 4.0, -2.0]], kinematics=kinematics)]
    )
    spin = {
        0: {"messages": [message(0, 1)], "motion": {"kind": "drive", "v": 0.3, "w": 0.4}},
        1: {"messages": [], "motion": {"kind": "drive", "v": 0.2, "w": -0.3}},
    }

    def run(seed: int) -> list[object]:
        factory = scripted(spin)
        host = _host(world, factory, seed=seed, odometry="wheels")
        host.run(2.0)
        return [o for agent in factory.made.values() for o in agent.observations]

    assert run(7) == run(7)
    assert run(7) != run(8)
