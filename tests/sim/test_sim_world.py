"""The host loop: observations per the port schema, private frames, agents, population."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sim_testkit import message, observation_validator

from groundsim import (
    AgentError,
    FiducialConfig,
    Frame,
    OdometryConfig,
    PlacementError,
    RadioConfig,
    RobotConfig,
    ScriptedAgent,
    SonarConfig,
    WanderAgent,
    World,
    WorldConfig,
)
from refagent.observation import looks_valid


def _world(seed: int = 0, config: WorldConfig | None = None, layout: str = "office_8") -> World:
    return World(layout, np.random.default_rng(seed), config)


def test_observations_follow_the_port_schema() -> None:
    world = _world()
    agents: list[ScriptedAgent] = []
    for i in range(4):
        agent = ScriptedAgent([(0.5, {"kind": "drive", "v": 0.3, "w": 0.2}, [message(i, "*")])])
        agents.append(agent)
        world.add_robot(i, agent)
    world.place_goal(*world.layout.sample_free_point(np.random.default_rng(1)))
    world.run(3.0)
    validator = observation_validator()
    for agent in agents:
        assert len(agent.observations) == 30
        for k, obs in enumerate(agent.observations):
            errors = list(validator.iter_errors(obs))
            assert not errors, errors[0].message
            # and they take the agents' quick check of PORT-13, not its slow path
            assert looks_valid(obs, obs["t"])
            assert obs["t"] == pytest.approx(k * 0.1)
        assert any(obs["messages"] for obs in agent.observations)


def test_step_order_is_by_robot_id() -> None:
    world = _world()
    order: list[int] = []

    def recorder(agent_id: int) -> Any:
        def step(obs: dict[str, Any]) -> dict[str, Any]:
            order.append(agent_id)
            return {"messages": [], "motion": None}

        return step

    for i in (5, 2, 9, 0):
        world.add_robot(i, recorder(i))
    world.run(0.2)
    assert order == [0, 2, 5, 9, 0, 2, 5, 9]


def test_private_frame_starts_at_the_start_pose() -> None:
    world = _world(seed=4)
    agent = ScriptedAgent([(0.0, {"kind": "drive", "v": 0.3, "w": 0.4}, [])])
    world.add_robot(7, agent)  # random start pose from the world's generator
    x, y, theta = world.true_pose(7)
    assert world.frame(7) == Frame(x, y, world.frame(7).phi)
    assert math.isclose(world.frame(7).phi, theta)
    world.run(3.0)
    first = agent.observations[0]["pose"]
    assert (first["x"], first["y"], first["theta"]) == (0.0, 0.0, 0.0)
    # The own pose follows the true motion exactly (default: exact localisation).
    own = world.own_pose(7)
    back = world.frame(7).pose_to_world(*own)
    assert back[:2] == pytest.approx(world.true_pose(7)[:2], abs=1e-9)


def test_marker_positions_map_back_to_the_world() -> None:
    world = _world(seed=2, config=WorldConfig(fiducial=FiducialConfig(robot_range=20.0)))
    agents = [ScriptedAgent() for _ in range(3)]
    world.add_robot(0, agents[0], (2.0, 2.5, 0.7))
    world.add_robot(1, agents[1], (3.0, 1.0, -2.0))
    world.add_robot(2, agents[2], (1.0, 1.5, 2.9))
    world.place_goal(2.6, 3.0)
    world.step()
    obs = agents[0].observations[0]
    frame = world.frame(0)
    features = {f.id: (f.x, f.y) for f in world.layout.features}
    assert obs["markers"], "robot 0 sees door markers and the goal"
    for marker in obs["markers"]:
        want = world.goal if marker["kind"] == "goal" else features[marker["id"]]
        assert frame.to_world(marker["x"], marker["y"]) == pytest.approx(want, abs=1e-9)
    assert sorted(p["id"] for p in obs["peers"]) == [1, 2]
    for peer in obs["peers"]:
        want = world.true_pose(peer["id"])[:2]
        assert frame.to_world(peer["x"], peer["y"]) == pytest.approx(want, abs=1e-9)
    # Every robot has its own frame: the same goal has different own coordinates.
    goal_in_1 = [m for m in agents[1].observations[0]["markers"] if m["kind"] == "goal"]
    assert goal_in_1 == [] or goal_in_1[0]["x"] != obs["markers"][0]["x"]


def test_frame_round_trip() -> None:
    frame = Frame(3.0, -1.0, 2.2)
    x, y = frame.to_own(5.5, 4.25)
    assert frame.to_world(x, y) == pytest.approx((5.5, 4.25))
    pose = frame.pose_to_world(*frame.pose_to_own(1.0, 2.0, 3.0))
    assert pose == pytest.approx((1.0, 2.0, 3.0))
    assert Frame.from_poses((1.0, 2.0, 0.5), (0.3, -0.2, 0.1)).pose_to_own(1.0, 2.0, 0.5) == (
        pytest.approx((0.3, -0.2, 0.1))
    )


def test_replacement_keeps_the_frame() -> None:
    world = _world(seed=5)
    agent = ScriptedAgent()
    world.add_robot(0, agent)
    frame = world.frame(0)
    world.remove_robot(0)
    assert world.active_ids == []
    world.run(0.5)
    assert agent.observations == []  # a removed robot is not stepped
    world.place_robot(0, (6.0, 6.0, 1.0))
    world.step()
    assert world.frame(0) == frame
    pose = agent.observations[-1]["pose"]
    assert frame.pose_to_world(pose["x"], pose["y"], pose["theta"])[:2] == pytest.approx(
        (6.0, 6.0), abs=1e-9
    )


def test_removed_robot_is_invisible_and_unreachable() -> None:
    world = _world()
    a, b = ScriptedAgent(), ScriptedAgent([(0.0, None, [message(1, 0)])])
    world.add_robot(0, a, (1.0, 1.0, 0.0))
    world.add_robot(1, b, (2.0, 1.0, 0.0))
    world.remove_robot(0)
    world.run(0.3)
    assert b.observations[0]["peers"] == []
    assert world.radio.stats.undeliverable[1] == 1


def test_placement_rejects_walls_and_overlaps() -> None:
    world = _world()
    world.add_robot(0, ScriptedAgent(), (1.0, 1.0, 0.0))
    with pytest.raises(PlacementError, match="wall"):
        world.add_robot(1, ScriptedAgent(), (4.0, 1.0, 0.0))
    with pytest.raises(PlacementError, match="robot 0"):
        world.add_robot(1, ScriptedAgent(), (1.2, 1.1, 0.0))
    with pytest.raises(PlacementError, match="already"):
        world.add_robot(0, ScriptedAgent())


def test_random_placement_is_free_and_apart() -> None:
    world = _world(seed=11, layout="hallway_8")
    world.add_agents(WanderAgent, list(range(16)))
    poses = world.poses_array()
    assert np.all(world.layout.clearance_at(poses[:, :2]) >= world.config.robot.radius)
    d = np.hypot(*(poses[:, None, :2] - poses[None, :, :2]).transpose(2, 0, 1))
    assert d[np.triu_indices(16, 1)].min() >= world.config.spawn_separation


def test_bad_actions_are_counted_not_fatal() -> None:
    world = _world()
    actions: list[Any] = [
        "not a dict",
        {"messages": [], "motion": {"kind": "fly"}},
        {"messages": "nope", "motion": None},
        {"messages": [], "motion": {"kind": "goto", "x": 1.0}},
        {"messages": [], "motion": None, "extra": 1},
    ]
    world.add_robot(0, lambda obs: actions[min(round(obs["t"] * 10), 4)], (1, 1, 0))
    world.run(0.5)
    assert world.invalid_actions[0] == 5
    assert "extra" in world.last_invalid_action[0]  # the latest reason is kept


def test_agent_exception_names_the_agent() -> None:
    world = _world()

    def broken(obs: dict[str, Any]) -> dict[str, Any]:
        raise RuntimeError("boom")

    world.add_robot(3, broken, (1.0, 1.0, 0.0))
    with pytest.raises(AgentError, match=r"agent 3 .* t=0\.00.*boom"):
        world.step()


def test_factory_gets_its_id_generator_and_params() -> None:
    made: list[tuple[int, float, dict[str, Any]]] = []

    def factory(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Any:
        made.append((agent_id, float(rng.random()), params))
        return ScriptedAgent()

    world = _world(seed=1)
    world.add_agents(factory, [3, 1], {"k": 1})
    again = _world(seed=1)
    seen = list(made)
    made.clear()
    again.add_agents(factory, [3, 1], {"k": 1})
    assert [m[0] for m in seen] == [1, 3]
    assert seen == made  # same seed, same agent generators
    assert seen[0][1] != seen[1][1]


def test_odometry_drift_moves_the_frame_but_keeps_observations_consistent() -> None:
    config = WorldConfig(odometry=OdometryConfig(trans_std=0.05, rot_std=0.05))
    world = _world(seed=3, config=config)
    agent = ScriptedAgent([(0.0, {"kind": "drive", "v": 0.4, "w": 0.3}, [])])
    world.add_robot(0, agent, (2.0, 2.0, 0.0))
    world.run(8.0)
    believed = world.believed_frame(0)
    assert believed != world.frame(0)
    # The reported pose is the drifted estimate; mapped through the believed frame it
    # lands on the true pose.
    own = world.own_pose(0)
    assert believed.pose_to_world(*own)[:2] == pytest.approx(world.true_pose(0)[:2], abs=1e-9)
    exact = world.frame(0).pose_to_own(*world.true_pose(0))
    assert math.hypot(own[0] - exact[0], own[1] - exact[1]) > 1e-3


def test_failed_replacement_leaves_the_robot_where_it_was() -> None:
    world = _world()
    world.add_robot(0, ScriptedAgent(), (1.0, 1.0, 0.0))
    with pytest.raises(PlacementError):
        world.place_robot(0, (4.0, 1.0, 0.0))  # inside the wall x = 4
    assert world.is_active(0) and world.true_pose(0)[:2] == pytest.approx((1.0, 1.0))


@pytest.mark.parametrize(
    "make",
    [
        lambda: WorldConfig(physics_dt=0.03),
        lambda: WorldConfig(control_rate=0.0),
        lambda: SonarConfig(min_range=6.0),
        lambda: SonarConfig(miss_prob=1.5),
        lambda: RadioConfig(loss_prob=-0.1),
        lambda: FiducialConfig(fov=0.0),
        lambda: RobotConfig(max_speed=0.0),
        lambda: OdometryConfig(rot_std=-1.0),
    ],
)
def test_bad_settings_are_refused(make: Any) -> None:
    with pytest.raises(ValueError, match="Config"):
        make()


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-50, 50),
    st.floats(-50, 50),
    st.floats(-10, 10),
    st.floats(-50, 50),
    st.floats(-50, 50),
)
def test_frame_maps_points_both_ways(ox: float, oy: float, phi: float, x: float, y: float) -> None:
    frame = Frame(ox, oy, phi)
    assert frame.to_world(*frame.to_own(x, y)) == pytest.approx((x, y), abs=1e-9)
    own = frame.points_to_own(np.array([[x, y]]))[0]
    assert tuple(own) == pytest.approx(frame.to_own(x, y), abs=1e-9)


def test_readings_follow_robots_and_goal_that_come_and_go() -> None:
    # The world keeps its fiducial targets between steps; every change must show at once.
    world = _world(config=WorldConfig(fiducial=FiducialConfig(robot_range=20.0, goal_range=20.0)))
    agents = [ScriptedAgent() for _ in range(3)]
    for i, pose in enumerate([(1.0, 1.0, 0.0), (2.0, 1.0, 0.0), (1.0, 2.0, 0.0)]):
        world.add_robot(i, agents[i], pose)

    def seen(agent: ScriptedAgent) -> tuple[list[int], bool]:
        """The peers the robot read at its last step, and whether it read the goal."""
        obs = agent.observations[-1]
        goal = any(m["kind"] == "goal" for m in obs["markers"])
        return sorted(p["id"] for p in obs["peers"]), goal

    world.step()
    assert seen(agents[0]) == ([1, 2], False)
    world.place_goal(1.5, 1.5)  # each change on its own, with the robots unchanged
    world.step()
    assert seen(agents[0]) == ([1, 2], True)
    world.goal = None  # set directly, not through clear_goal
    world.step()
    assert seen(agents[0]) == ([1, 2], False)
    world.remove_robot(2)
    world.step()
    assert seen(agents[0]) == ([1], False)
    world.place_robot(2, (1.0, 2.0, 0.0))
    world.step()
    assert seen(agents[0]) == ([1, 2], False) and seen(agents[2]) == ([0, 1], False)


def test_pose_and_command_through_chipmunk_equal_the_public_properties(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from groundsim import robot as robot_module

    assert robot_module._CP is not None, "this pymunk offers the C functions"
    body = robot_module.RobotBody(RobotConfig())
    body.place(1.25, -0.5, 0.3)
    body.command(0.4, -0.7, 0.3, 0.1)
    fast_pose = body.pose()
    fast = (tuple(body.control.velocity), body.control.angular_velocity)
    monkeypatch.setattr(robot_module, "_CP", None)
    assert body.pose() == (body.body.position.x, body.body.position.y, body.body.angle)
    assert body.pose() == fast_pose == (1.25, -0.5, 0.3)
    body.command(0.0, 0.0, 0.0, 0.1)
    body.command(0.4, -0.7, 0.3, 0.1)
    assert (tuple(body.control.velocity), body.control.angular_velocity) == fast
