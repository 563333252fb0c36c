"""A host of the agent port over IR-SIM: IR-SIM robots driven by port agents.

Theory of operation. ``IrsimHost.step`` is one control step; IR-SIM's ``step_time``
(0.1 s in the office world) is the control period, one IR-SIM step per control step:

1. Messages due now go to each robot's inbox (``irsimhost.radio``, PORT-6, PORT-9).
2. For every robot, in increasing id order (PORT-2): its observation is built from
   IR-SIM's state, in the robot's private frame (``irsimhost.frames``): its pose; the
   peers and markers it perceives (``irsimhost.sight``, PORT-4); its sonar ring, made
   from its IR-SIM lidar scan (``irsimhost.sonar``, PORT-5); its inbox; the status of
   its motion request (PORT-7). Its agent returns an action: the messages go to the
   radio, the motion request replaces the current one unless it is null (PORT-8).
3. Each request becomes an IR-SIM velocity command (``irsimhost.motion``) and IR-SIM
   runs one step for every robot at once (kinematics, contacts, lidar).
4. A robot that touched something and did not move as commanded is ``blocked`` at its
   next observation; with wheel odometry on, each robot's estimate of its own pose is
   moved by the velocity its wheels were commanded, not by where it went.

All randomness comes from the one generator given to the host, split once into streams
(frames, radio, IR-SIM's own generator, the agents), so the same seed gives the same run
bit for bit. Agents are made by a port factory (PORT-10), ``refagent.robot`` 's by
default; the host never looks inside them.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ._irsim import make_env
from .frames import Frame, wrap_angle
from .motion import IDLE, Command, MotionError, check_motion, command_for
from .radio import Radio, RadioConfig
from .scene import Marker, read_markers, world_path
from .sight import Sight, SightConfig
from .sonar import SonarConfig, SonarError, SonarRing

__all__ = ["Agent", "AgentError", "AgentFactory", "HostConfig", "HostError", "IrsimHost"]

ODOMETRY = ("exact", "wheels")


class Agent(Protocol):
    """The in-process binding of the agent port (PORT-1): what the host drives."""

    def step(self, obs: dict[str, Any]) -> dict[str, Any]: ...

    def hook(self, request: dict[str, Any]) -> dict[str, Any]: ...


AgentFactory = Callable[[int, np.random.Generator, dict[str, Any]], Agent]
"""``factory(agent_id, rng, params)``, as PORT-10 defines it."""


class HostError(ValueError):
    """The world file's robots cannot be hosted (names the robot and why)."""


class AgentError(RuntimeError):
    """An agent raised during its step; names the agent and the host time."""


@dataclass(frozen=True)
class HostConfig:
    """Everything the host adds to IR-SIM.

    Attributes:
        sight: reading ranges of peers and markers.
        sonar: the 16-transducer ring made from each robot's lidar.
        radio: range, loss and the robots muted for goal broadcasts.
        odometry: ``"exact"`` reports each robot's true IR-SIM pose through its frame;
            ``"wheels"`` dead-reckons it from the commanded wheel velocities, so that
            IR-SIM's motion noise (``kinematics: {noise: true}`` in the world file) and
            wheels slipping against a wall become odometry drift.
        frame_margin: how far (m) outside the arena a private frame's origin may lie.
        blocked_progress: a moving robot in contact that covered less than this share
            of its commanded travel (or turn) in a step is ``blocked`` (PORT-7).
        log_level: IR-SIM's logging level.
    """

    sight: SightConfig = field(default_factory=SightConfig)
    sonar: SonarConfig = field(default_factory=SonarConfig)
    radio: RadioConfig = field(default_factory=RadioConfig)
    odometry: str = "exact"
    frame_margin: float = 5.0
    blocked_progress: float = 0.3
    log_level: str = "ERROR"

    def __post_init__(self) -> None:
        if self.odometry not in ODOMETRY:
            raise ValueError(
                f"HostConfig: odometry must be one of {ODOMETRY}, got {self.odometry!r}"
            )
        if not (math.isfinite(self.frame_margin) and self.frame_margin >= 0.0):
            raise ValueError("HostConfig: frame_margin must be finite and >= 0")
        if not 0.0 <= self.blocked_progress <= 1.0:
            raise ValueError("HostConfig: blocked_progress must be in [0, 1]")


@dataclass
class _Robot:
    """One IR-SIM robot and what the host keeps of it."""

    id: int
    obj: Any  # IR-SIM's object
    agent: Agent
    frame: Frame  # the private frame, fixed for the run
    ring: SonarRing
    lidar: Any  # IR-SIM's lidar2d sensor of the robot
    vel_min: tuple[float, float]
    vel_max: tuple[float, float]
    estimate: tuple[float, float, float]  # own-frame pose it believes (wheel odometry)
    request: dict[str, Any] | None = None
    command: Command = IDLE
    blocked: bool = False
    inbox: list[Any] = field(default_factory=list)

    def true_pose(self) -> tuple[float, float, float]:
        s = self.obj.state
        return float(s[0, 0]), float(s[1, 0]), wrap_angle(float(s[2, 0]))


class IrsimHost:
    """IR-SIM's robots, each driven by a port agent; see the module docstring."""

    def __init__(
        self,
        world: str | Path,
        rng: np.random.Generator,
        factory: AgentFactory | None = None,
        params: Mapping[str, Any] | None = None,
        config: HostConfig | None = None,
    ) -> None:
        """Load the world file (a built-in name such as ``"office"`` or a path), make
        one agent per IR-SIM robot with ``factory(id, rng, params)`` (the reference
        robot's by default) and draw every robot's private frame.

        Raises HostError when a robot is not a differential drive with a lidar that can
        make its sonar ring, and scene.WorldFileError for a bad ``custom`` block."""
        self.config = config or HostConfig()
        self.path = world_path(world)
        frame_rng, radio_rng, irsim_rng, agent_rng = rng.spawn(4)
        seed = int(irsim_rng.integers(0, 2**31 - 1))
        self.env = make_env(self.path, seed, self.config.log_level)
        self.dt = float(self.env.step_time)
        self.features, self.goal_marker = read_markers(self.env.env_config.parse.get("custom"))
        self.goal: Marker | None = None  # shown with show_goal (the task begins)
        self.goal_seen_at: dict[int, float] = {}  # robot -> host time it first saw the goal
        self.radio = Radio(self.config.radio, radio_rng)
        self.step_index = 0
        self.invalid_actions: Counter[int] = Counter()
        self.last_invalid_action: dict[int, str] = {}
        self.blocked_steps: Counter[int] = Counter()
        world_obj = self.env._world
        x0, x1 = world_obj.x_range
        y0, y1 = world_obj.y_range
        m = self.config.frame_margin
        self.bounds = (float(x0), float(y0), float(x1), float(y1))
        solids = [o.geometry for o in self.env.obstacle_list if not o.unobstructed]
        self.sight = Sight(solids)
        make = factory or _reference_factory()
        self._robots: dict[int, _Robot] = {}
        robots = sorted(self.env.robot_list, key=lambda o: o.id)
        if not robots:
            raise HostError(f"{self.path}: the world file has no robot")
        agent_rngs = agent_rng.spawn(len(robots))
        for obj, arng in zip(robots, agent_rngs, strict=True):
            frame = Frame.random(frame_rng, (x0 - m, y0 - m, x1 + m, y1 + m))
            lidar, ring = self._sonar_ring(obj)
            vmin = tuple(float(v) for v in np.ravel(obj.vel_min)[:2])
            vmax = tuple(float(v) for v in np.ravel(obj.vel_max)[:2])
            robot = _Robot(
                id=int(obj.id),
                obj=obj,
                agent=make(int(obj.id), arng, dict(params or {})),
                frame=frame,
                ring=ring,
                lidar=lidar,
                vel_min=(vmin[0], vmin[1]),
                vel_max=(vmax[0], vmax[1]),
                estimate=(0.0, 0.0, 0.0),
            )
            robot.estimate = frame.pose_to_own(*robot.true_pose())
            self._robots[robot.id] = robot

    def _sonar_ring(self, obj: Any) -> tuple[Any, SonarRing]:
        name = obj.name
        kinematics = getattr(obj.kf, "name", None) if obj.kf is not None else None
        if kinematics != "diff":
            raise HostError(f"{name}: kinematics is {kinematics!r}; this host drives 'diff' robots")
        if obj.shape != "circle":
            raise HostError(f"{name}: shape is {obj.shape!r}; this host needs a circle body")
        lidars = [s for s in obj.sensors if getattr(s, "sensor_type", "") == "lidar2d"]
        if not lidars:
            raise HostError(f"{name}: has no lidar2d sensor to make its sonar ring from")
        lidar = lidars[0]
        offset = np.ravel(lidar.offset)
        if abs(float(offset[0])) > 1e-9 or abs(float(offset[1])) > 1e-9:
            raise HostError(f"{name}: the lidar must sit at the robot's centre (offset x, y = 0)")
        angles = np.asarray(lidar.angle_list, dtype=np.float64) + float(offset[2])
        try:
            ring = SonarRing(
                self.config.sonar, angles, float(obj.radius), float(lidar.range_max), name
            )
        except SonarError as exc:
            raise HostError(str(exc)) from None
        return lidar, ring

    # ------------------------------------------------------------------ state

    @property
    def t(self) -> float:
        """Host time in seconds (PORT-3): control steps taken times the period."""
        return round(self.step_index * self.dt, 9)

    @property
    def ids(self) -> list[int]:
        """The robots' agent ids (their IR-SIM object ids), in increasing order."""
        return list(self._robots)

    def agent(self, agent_id: int) -> Agent:
        """The agent driving a robot."""
        return self._robots[agent_id].agent

    def frame(self, agent_id: int) -> Frame:
        """A robot's private frame (fixed for the run)."""
        return self._robots[agent_id].frame

    def believed_frame(self, agent_id: int) -> Frame:
        """The frame the robot's observations are in now: its private frame, or, with
        wheel odometry, the one in which its drifted estimate is its true pose."""
        robot = self._robots[agent_id]
        if self.config.odometry == "exact":
            return robot.frame
        return Frame.from_poses(robot.true_pose(), robot.estimate)

    def true_pose(self, agent_id: int) -> tuple[float, float, float]:
        """A robot's IR-SIM world pose (x, y, theta in [-pi, pi))."""
        return self._robots[agent_id].true_pose()

    def trajectory(self, agent_id: int) -> NDArray[np.float64]:
        """(K, 2) world positions the robot has passed, as IR-SIM recorded them."""
        points = [np.ravel(s)[:2] for s in self._robots[agent_id].obj.trajectory]
        return np.array(points, dtype=np.float64).reshape(-1, 2)

    def show_goal(self, at: tuple[float, float] | None = None) -> Marker:
        """Put the goal marker in the arena: at the world file's place, or at ``at``.
        ``goal_seen_at`` then records when each robot first perceives it."""
        if at is None:
            if self.goal_marker is None:
                raise ValueError(f"{self.path}: the world file places no goal")
            self.goal = self.goal_marker
        else:
            gid = self.goal_marker.id if self.goal_marker is not None else 0
            self.goal = Marker(gid, "goal", float(at[0]), float(at[1]))
        self.goal_seen_at = {}
        return self.goal

    def hide_goal(self) -> None:
        """Take the goal marker out of the arena."""
        self.goal = None

    # ------------------------------------------------------------------- loop

    def run(self, seconds: float, until: Callable[[IrsimHost], bool] | None = None) -> None:
        """Take control steps for ``seconds`` of host time, or until ``until(host)``."""
        for _ in range(round(seconds / self.dt)):
            self.step()
            if until is not None and until(self):
                return

    def step(self) -> None:
        """One control step for every robot (see the module docstring)."""
        k, t = self.step_index, self.t
        robots = list(self._robots.values())
        for receiver, items in self.radio.deliver(k).items():
            self._robots[receiver].inbox.extend(items)
        poses = np.array([r.true_pose() for r in robots], dtype=np.float64)
        positions = {r.id: (float(p[0]), float(p[1])) for r, p in zip(robots, poses, strict=True)}
        peers, markers = self._perceive(robots, poses)
        for index, robot in enumerate(robots):
            obs = self._observation(robot, t, peers[index], markers[index])
            try:
                action = robot.agent.step(obs)
            except Exception as exc:
                raise AgentError(
                    f"agent {robot.id} raised in its step at t={t:.2f}: {exc!r}"
                ) from exc
            self._apply(robot, action, k, t, positions)
        commands: dict[str, NDArray[np.float64]] = {}
        for robot in robots:
            robot.command = command_for(robot.request, robot.vel_min, robot.vel_max)
            if robot.command.velocity is not None:
                v, w = robot.command.velocity
                commands[robot.obj.name] = np.array([[v], [w]])
        self.env.step(commands)
        for robot, before in zip(robots, poses, strict=True):
            self._after_step(robot, before)
        self.step_index += 1

    # ---------------------------------------------------------------- helpers

    def _perceive(
        self, robots: list[_Robot], poses: NDArray[np.float64]
    ) -> tuple[list[list[dict[str, Any]]], list[list[dict[str, Any]]]]:
        """Per robot: the peers and markers it perceives, in its own frame (PORT-4)."""
        sight = self.config.sight
        n = len(robots)
        marks = list(self.features) + ([self.goal] if self.goal is not None else [])
        targets = np.concatenate(
            [poses[:, :2], np.array([(mk.x, mk.y) for mk in marks]).reshape(-1, 2)]
        )
        ranges = np.array(
            [sight.robot_range] * n
            + [sight.goal_range if mk.kind == "goal" else sight.feature_range for mk in marks]
        )
        seen = self.sight.visible(poses[:, :2], targets, ranges)
        np.fill_diagonal(seen[:, :n], False)
        peers: list[list[dict[str, Any]]] = [[] for _ in range(n)]
        markers: list[list[dict[str, Any]]] = [[] for _ in range(n)]
        for i, robot in enumerate(robots):
            frame = self.believed_frame(robot.id)
            for j in np.flatnonzero(seen[i]).tolist():
                x, y = frame.to_own(float(targets[j, 0]), float(targets[j, 1]))
                if j < n:
                    peers[i].append({"id": robots[j].id, "x": x, "y": y})
                else:
                    mk = marks[j - n]
                    markers[i].append({"id": mk.id, "kind": mk.kind, "x": x, "y": y})
                    if mk.kind == "goal":
                        self.goal_seen_at.setdefault(robot.id, self.t)
        return peers, markers

    def _observation(
        self,
        robot: _Robot,
        t: float,
        peers: list[dict[str, Any]],
        markers: list[dict[str, Any]],
    ) -> dict[str, Any]:
        """The robot's observation, exactly per the port schema (``$defs/observation``)."""
        if self.config.odometry == "exact":
            x, y, theta = robot.frame.pose_to_own(*robot.true_pose())
        else:
            x, y, theta = robot.estimate
        lidar = robot.lidar
        inbox, robot.inbox = robot.inbox, []
        status = robot.command.status
        if status == "moving" and robot.blocked:
            status = "blocked"
        return {
            "t": t,
            "pose": {"x": x, "y": y, "theta": theta},
            "peers": peers,
            "markers": markers,
            "sonar": {
                "angles": list(robot.ring.angles),
                "ranges": robot.ring.read(lidar.range_data, lidar.valid),
                "max_range": self.config.sonar.max_range,
                "offset": robot.ring.offset,
            },
            "messages": inbox,
            "motion": {"status": status},
        }

    def _apply(
        self,
        robot: _Robot,
        action: Any,
        k: int,
        t: float,
        positions: Mapping[int, tuple[float, float]],
    ) -> None:
        """Carry out an action: its messages go to the radio, its motion request
        replaces the current one unless it is null. A malformed action is counted
        against the robot and ignored in the part that is malformed."""
        if type(action) is not dict:
            self._bad_action(robot.id, f"action is {type(action).__name__}, not an object")
            return
        if set(action) != {"messages", "motion"}:
            self._bad_action(robot.id, f"action keys are {sorted(action)}, not messages and motion")
        messages = action.get("messages", [])
        if type(messages) is list:
            for message in messages:
                self.radio.send(k, t, robot.id, message, positions)
        else:
            self._bad_action(robot.id, "action messages is not a list")
        motion = action.get("motion")
        if motion is None:
            return
        try:
            robot.request = check_motion(motion)
        except MotionError as exc:
            self._bad_action(robot.id, str(exc))
            return
        robot.blocked = False

    def _bad_action(self, agent_id: int, reason: str) -> None:
        self.invalid_actions[agent_id] += 1
        self.last_invalid_action[agent_id] = reason

    def _after_step(self, robot: _Robot, before: NDArray[np.float64]) -> None:
        """Blocked detection (PORT-7) and wheel odometry for the step just run."""
        x0, y0, a0 = (float(v) for v in before)
        x1, y1, a1 = robot.true_pose()
        blocked = False
        if robot.command.moves and robot.command.velocity is not None:
            v, w = robot.command.velocity
            share = self.config.blocked_progress
            if v != 0.0:
                progress = (x1 - x0) * math.cos(a0) + (y1 - y0) * math.sin(a0)
                stalled = progress * math.copysign(1.0, v) < share * abs(v) * self.dt
            else:
                turned = wrap_angle(a1 - a0)
                stalled = turned * math.copysign(1.0, w) < share * abs(w) * self.dt
            blocked = stalled and bool(robot.obj.contact.in_contact)
        robot.blocked = blocked
        if blocked:
            self.blocked_steps[robot.id] += 1
        if self.config.odometry == "wheels":
            # what the wheels were driven at (IR-SIM's velocity before its motion noise)
            v, w = (float(u) for u in np.ravel(robot.obj.velocity)[:2])
            ex, ey, et = robot.estimate
            robot.estimate = (
                ex + v * math.cos(et) * self.dt,
                ey + v * math.sin(et) * self.dt,
                wrap_angle(et + w * self.dt),
            )


def _reference_factory() -> AgentFactory:
    from refagent.robot import make_robot_agent

    return make_robot_agent
