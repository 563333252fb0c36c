"""The simulated world: a host of the agent port (spec/port.md) over pymunk.

Theory of operation. ``World.step`` is one control step (default 10 Hz):

1. Messages due now are delivered to each robot's inbox (radio, PORT-6, PORT-9).
2. Sensors read the arena for every robot in the arena at once: the sonar ring every
   ``SonarConfig.period_steps`` steps, the fiducial reader every step.
3. In increasing id order, each robot's agent gets its observation (built exactly per
   the port schema's ``$defs/observation``, everything in the robot's own frame) and
   returns an action: its messages go to the radio, its motion request replaces the
   current one unless it is null (PORT-8).
4. Each robot's request becomes a wheel command; the physics runs the control period
   in fixed time steps; a robot that touched something and did not move as commanded
   is ``blocked`` at its next observation (PORT-7).

All randomness comes from the generator given to the world, split once into
independent streams (placement, sonar, perception, radio, odometry, agents), so the
same seed gives the same run bit for bit; ``groundsim.determinism`` checks it.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from .frames import Frame, OdometryConfig, wrap_angle
from .geometry import EdgeTerms, FloatArray, SightWalls
from .layout import Layout, load_layout
from .motion import MotionConfig, MotionError, MotionRequest, Plan, plan
from .radio import Radio, RadioConfig
from .robot import Physics, RobotBody, RobotConfig
from .sensors import FiducialConfig, SonarConfig, fiducial_pairs, read_sonar

_IDLE = Plan(0.0, 0.0, "idle")

__all__ = [
    "Agent",
    "AgentError",
    "AgentFactory",
    "PlacementError",
    "World",
    "WorldConfig",
]


class Agent(Protocol):
    """What the world drives: the in-process binding of the agent port (PORT-1)."""

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        """One control step: observation in, action out (PORT-2)."""
        ...


class AgentFactory(Protocol):
    """Makes an agent from its id, its generator and a parameter object (PORT-10)."""

    def __call__(
        self, agent_id: int, rng: np.random.Generator, params: dict[str, Any]
    ) -> Agent: ...


class AgentError(RuntimeError):
    """An agent raised an exception during its step; names the agent and the time."""


class PlacementError(ValueError):
    """A robot cannot be placed where asked (off the free space, or on another robot)."""


@dataclass(frozen=True)
class WorldConfig:
    """Every setting of the world; the defaults are the project's simulator defaults."""

    control_rate: float = 10.0
    physics_dt: float = 0.05
    robot: RobotConfig = field(default_factory=RobotConfig)
    sonar: SonarConfig = field(default_factory=SonarConfig)
    fiducial: FiducialConfig = field(default_factory=FiducialConfig)
    radio: RadioConfig = field(default_factory=RadioConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    odometry: OdometryConfig = field(default_factory=OdometryConfig)
    goal_marker_id: int = 0
    spawn_separation: float = 0.7

    def __post_init__(self) -> None:
        if not (self.control_rate > 0.0 and self.physics_dt > 0.0):
            raise ValueError("WorldConfig: control_rate and physics_dt must be positive")
        ratio = self.control_period / self.physics_dt
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ValueError(
                f"WorldConfig: the control period {self.control_period} s must be a whole "
                f"number of physics steps of {self.physics_dt} s"
            )
        if self.spawn_separation < 2 * self.robot.radius:
            raise ValueError("WorldConfig: spawn_separation must be at least a robot width")

    @property
    def control_period(self) -> float:
        """Seconds between control steps."""
        return 1.0 / self.control_rate

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return max(1, round(self.control_period / self.physics_dt))


class _CallableAgent:
    """Adapts a plain function ``obs -> action`` to the agent interface."""

    def __init__(self, fn: Callable[[dict[str, Any]], dict[str, Any]]) -> None:
        self.fn = fn

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        return self.fn(obs)


@dataclass
class _Robot:
    id: int
    agent: Agent
    body: RobotBody
    frame: Frame
    believed: Frame
    own_estimate: tuple[float, float, float]
    pose: tuple[float, float, float]  # true world pose, refreshed after every physics run
    active: bool = True
    request: MotionRequest | None = None
    blocked: bool = False
    plan: Plan | None = None  # the plan of the last step, when it does not depend on pose
    inbox: list[Any] = field(default_factory=list)
    sonar: list[float | None] | None = None


@dataclass
class _Roster:
    """What the fiducial reader needs of the robots in the arena and the markers, kept
    from step to step until a robot comes or goes or the goal moves (``World._roster``).

    Targets are the robots (their markers, first, in id order), the feature markers,
    then the goal marker if there is one.
    """

    key: tuple[tuple[int, ...], tuple[float, float] | None]  # robot ids in the arena, goal
    ids: list[int]  # of every target
    kinds: list[str]  # of every target ("" for a robot)
    ranges: FloatArray  # (T,) reading range of every target
    markers: FloatArray  # (T - N, 2) the fixed targets: features, then the goal
    frames: FloatArray | None  # (N, 3) believed frames; None with odometry drift (they move)
    frame_cos: FloatArray | None  # cos and sin of the frames' rotations, with ``frames``
    frame_sin: FloatArray | None


class World:
    """The arena, its robots and their agents; see the module docstring for a step."""

    def __init__(
        self,
        layout: Layout | str | Path,
        rng: np.random.Generator,
        config: WorldConfig | None = None,
    ) -> None:
        self.layout = layout if isinstance(layout, Layout) else load_layout(layout)
        self.config = config or WorldConfig()
        streams = rng.spawn(6)
        self._place_rng, self._sonar_rng, self._percept_rng = streams[:3]
        radio_rng, self._odom_rng, self._agent_rng = streams[3:]
        self.radio = Radio(self.config.radio, radio_rng)
        self.physics = Physics(self.layout, self.config.physics_dt)
        self.step_index = 0
        self.goal: tuple[float, float] | None = None
        self.invalid_actions: Counter[int] = Counter()
        self.blocked_steps: Counter[int] = Counter()
        self.last_invalid_action: dict[int, str] = {}
        self.message_log: list[tuple[int, Any]] | None = None
        """When a list (a recording is on: ``groundsim.experiment.recording``), every message
        the radio accepts is appended to it as (sender, message); None: nothing is kept."""
        self._robots: dict[int, _Robot] = {}
        self._positions: dict[int, tuple[float, float]] | None = None
        self._sonar_angles = [float(a) for a in self.config.sonar.mount_angles()]
        # Settings read for every robot at every step, looked up once (the config is frozen).
        self._sonar_on = self.config.sonar.enabled
        self._sonar_max_range = self.config.sonar.max_range
        self._body_radius = self.config.robot.radius
        self._no_echoes: list[float | None] = [None] * len(self._sonar_angles)
        self._features = self.layout.feature_positions()
        self._feature_ids = [f.id for f in self.layout.features]
        self._sight = SightWalls(self.layout.sight_a, self.layout.sight_b)
        self._edge_terms = EdgeTerms.of(self.layout.edge_a, self.layout.edge_b)
        self._drift_on = self.config.odometry.enabled
        self._roster: _Roster | None = None  # rebuilt when robots come or go (_roster_for)

    # ----------------------------------------------------------------- population

    def add_robot(
        self,
        agent_id: int,
        agent: Agent | Callable[[dict[str, Any]], dict[str, Any]],
        pose: tuple[float, float, float] | None = None,
        frame: Frame | None = None,
    ) -> None:
        """Put a new robot in the arena, driven by ``agent``.

        ``pose`` is its world pose; None draws a free one at random. Its private frame
        is ``frame`` if given, else its start pose (origin and heading 0 at the start,
        as in the paper): either way it is kept for the rest of the trial.
        """
        if agent_id in self._robots:
            raise PlacementError(f"robot {agent_id} is already in the world")
        if not 0 <= agent_id <= 2147483647:
            raise PlacementError(f"robot id {agent_id} is outside 0..2147483647")
        actual = pose if pose is not None else self.random_pose(exclude=agent_id)
        if pose is not None:
            self._check_free(agent_id, actual)
        body = RobotBody(self.config.robot)
        body.place(*actual)
        own_frame = frame if frame is not None else Frame(actual[0], actual[1], actual[2])
        driver: Agent = agent if hasattr(agent, "step") else _CallableAgent(agent)
        robot = _Robot(
            agent_id,
            driver,
            body,
            own_frame,
            own_frame,
            own_frame.pose_to_own(*actual),
            body.pose(),
        )
        self._robots = dict(sorted({**self._robots, agent_id: robot}.items()))
        self.physics.add(agent_id, body)

    def add_agents(
        self,
        factory: AgentFactory,
        ids: list[int],
        params: dict[str, Any] | None = None,
    ) -> None:
        """Make one agent per id with ``factory(id, rng, params)`` and add its robot.

        Each agent's generator is spawned from the world's agent stream, in id order.
        """
        for agent_id in sorted(ids):
            agent_rng = self._agent_rng.spawn(1)[0]
            self.add_robot(agent_id, factory(agent_id, agent_rng, dict(params or {})))

    def remove_robot(self, agent_id: int) -> None:
        """Take a robot out of the arena (e.g. it found the goal); its frame is kept."""
        robot = self._robots[agent_id]
        if robot.active:
            self.physics.remove(agent_id)
            robot.active = False
            robot.request = None
            robot.plan = None
            robot.blocked = False
            robot.inbox = []
            robot.sonar = None

    def place_robot(self, agent_id: int, pose: tuple[float, float, float] | None = None) -> None:
        """Re-place a robot (in or out of the arena) at ``pose`` or a random free pose.

        The private frame does not change: the pose it reports afterwards is its new
        true pose in that same frame (the simulator keeps localisation).
        """
        robot = self._robots[agent_id]
        actual = pose if pose is not None else self.random_pose(exclude=agent_id)
        if pose is not None:
            self._check_free(agent_id, actual)
        if robot.active:
            self.physics.remove(agent_id)
        robot.body.place(*actual)
        robot.pose = robot.body.pose()
        robot.own_estimate = robot.believed.pose_to_own(*actual)
        robot.request = None
        robot.plan = None
        robot.blocked = False
        robot.active = True
        self.physics.add(agent_id, robot.body)

    def random_pose(self, exclude: int | None = None) -> tuple[float, float, float]:
        """A free pose in the spawn regions, clear of every robot in the arena."""
        sep = self.config.spawn_separation
        others = [r.body.pose()[:2] for r in self._robots.values() if r.active and r.id != exclude]
        for _ in range(1000):
            x, y = self.layout.sample_free_point(self._place_rng, self.config.robot.radius)
            theta = float(self._place_rng.uniform(-math.pi, math.pi))
            if all(math.hypot(x - ox, y - oy) >= sep for ox, oy in others):
                return x, y, theta
        raise PlacementError("no free pose left: the spawn regions are too crowded")

    def _check_free(self, agent_id: int, pose: tuple[float, float, float]) -> None:
        x, y, _ = pose
        room = float(self.layout.clearance_at(np.array([[x, y]]))[0])
        if room < self.config.robot.radius:
            raise PlacementError(
                f"robot {agent_id} at ({x:.3f}, {y:.3f}) would overlap a wall or obstacle"
            )
        for other in self._robots.values():
            if other.active and other.id != agent_id:
                ox, oy, _ = other.body.pose()
                if math.hypot(x - ox, y - oy) < 2 * self.config.robot.radius:
                    raise PlacementError(
                        f"robot {agent_id} at ({x:.3f}, {y:.3f}) would overlap robot {other.id}"
                    )

    def place_goal(self, x: float, y: float) -> None:
        """Put the goal marker at a world point."""
        self.goal = (float(x), float(y))

    def clear_goal(self) -> None:
        """Take the goal marker away."""
        self.goal = None

    # ------------------------------------------------------------------ state

    @property
    def t(self) -> float:
        """Host time in seconds (PORT-3): control steps taken times the period."""
        return self.step_index / self.config.control_rate

    @property
    def robot_ids(self) -> list[int]:
        """Ids of every robot of the trial, in or out of the arena."""
        return list(self._robots)

    @property
    def active_ids(self) -> list[int]:
        """Ids of the robots in the arena, in increasing order."""
        return [r.id for r in self._robots.values() if r.active]

    def is_active(self, agent_id: int) -> bool:
        """Whether the robot is in the arena."""
        return self._robots[agent_id].active

    def agent(self, agent_id: int) -> Agent:
        """The agent driving a robot."""
        return self._robots[agent_id].agent

    def true_pose(self, agent_id: int) -> tuple[float, float, float]:
        """World pose (x, y, theta wrapped to [-pi, pi)) of a robot."""
        x, y, theta = self._robots[agent_id].body.pose()
        return x, y, wrap_angle(theta)

    def frame(self, agent_id: int) -> Frame:
        """A robot's private frame, as fixed at the start of the trial."""
        return self._robots[agent_id].frame

    def believed_frame(self, agent_id: int) -> Frame:
        """The frame the robot's observations are in now (equal to ``frame`` unless
        odometry drift is on)."""
        return self._robots[agent_id].believed

    def own_pose(self, agent_id: int) -> tuple[float, float, float]:
        """The pose the robot reports of itself, in its own frame."""
        robot = self._robots[agent_id]
        if self.config.odometry.enabled:
            return robot.own_estimate
        return robot.frame.pose_to_own(*robot.pose)

    def motion_status(self, agent_id: int) -> str:
        """The status the robot's next observation will report (PORT-7)."""
        robot = self._robots[agent_id]
        return self._status(robot, self._evaluate(robot))

    @property
    def dropped_messages(self) -> dict[int, int]:
        """Invalid messages dropped so far, per sender id (PORT-9)."""
        return dict(self.radio.stats.invalid)

    def poses_array(self) -> FloatArray:
        """(N, 3) true poses of the robots in the arena, in id order (for checks)."""
        rows = [r.body.pose() for r in self._robots.values() if r.active]
        return np.array(rows, dtype=np.float64).reshape(-1, 3)

    # ------------------------------------------------------------------- loop

    def run(self, seconds: float) -> None:
        """Take control steps until ``seconds`` more of host time have passed."""
        for _ in range(round(seconds * self.config.control_rate)):
            self.step()

    def step(self) -> None:
        """One control step for every robot in the arena (see the module docstring)."""
        cfg = self.config
        k = self.step_index
        t = self.t
        period = cfg.control_period
        robots = [r for r in self._robots.values() if r.active]
        self._positions = None
        present = {r.id for r in robots}
        for receiver, items in self.radio.deliver(k, present).items():
            self._robots[receiver].inbox.extend(items)
        if not robots:
            self.step_index += 1
            return
        poses = np.array([r.pose for r in robots], dtype=np.float64)
        positions = poses[:, :2].copy()
        headings = poses[:, 2].copy()
        if cfg.sonar.enabled and k % cfg.sonar.period_steps == 0:
            self._read_sonar(robots, positions, headings)
        roster = self._roster_for(robots)
        if roster.frames is None:  # odometry drift: the believed frames move every step
            frames = np.array([(r.believed.ox, r.believed.oy, r.believed.phi) for r in robots])
            own = self._own_poses(poses, frames)
        else:
            frames = roster.frames
            own = self._own_poses(poses, frames, roster.frame_cos, roster.frame_sin)
        peers, markers = self._read_fiducials(roster, positions, headings, frames, own)
        plans: list[Plan] = []
        for index, robot in enumerate(robots):
            # A drive, stop or resume plan does not change with the pose: reuse it.
            current = robot.plan if robot.plan is not None else self._evaluate(robot)
            obs = self._observation(robot, t, current, own[index], peers[index], markers[index])
            try:
                action = robot.agent.step(obs)
            except Exception as exc:
                raise AgentError(
                    f"agent {robot.id} raised in its step at t={t:.2f}: {exc!r}"
                ) from exc
            if self._apply_action(robot, action, k):
                current = self._evaluate(robot)
            plans.append(current)
            robot.plan = (
                current
                if robot.request is None or robot.request.kind in ("drive", "stop", "resume")
                else None
            )
            robot.body.command(current.v, current.w, robot.pose[2], period)
        for _ in range(cfg.substeps):
            self.physics.step()
        self._after_physics(robots, plans)
        self.step_index += 1

    # ---------------------------------------------------------------- helpers

    def _roster_for(self, robots: list[_Robot]) -> _Roster:
        """The fiducial reader's view of the targets (kept while nothing came or went)."""
        key = (tuple(r.id for r in robots), self.goal)
        roster = self._roster
        if roster is not None and roster.key == key:
            return roster
        fcfg = self.config.fiducial
        n = len(robots)
        parts = [self._features]
        kinds = [""] * n + ["feature"] * len(self._feature_ids)
        ids = [r.id for r in robots] + self._feature_ids
        ranges = [fcfg.robot_range] * n + [fcfg.feature_range] * len(self._feature_ids)
        if self.goal is not None:
            parts.append(np.array([self.goal]))
            kinds.append("goal")
            ids.append(self.config.goal_marker_id)
            ranges.append(fcfg.goal_range)
        frames = cos = sin = None
        if not self._drift_on:  # without drift a believed frame never changes
            frames = np.array([(r.believed.ox, r.believed.oy, r.believed.phi) for r in robots])
            cos, sin = np.cos(frames[:, 2]), np.sin(frames[:, 2])
        roster = _Roster(
            key, ids, kinds, np.array(ranges), np.concatenate(parts), frames, cos, sin
        )
        self._roster = roster
        return roster

    @staticmethod
    def _own_poses(
        poses: FloatArray,
        frames: FloatArray,
        cos: FloatArray | None = None,
        sin: FloatArray | None = None,
    ) -> list[tuple[float, float, float]]:
        """Each robot's pose in its own (believed) frame, for all robots at once.

        ``cos`` and ``sin`` are those of the frames' rotations, when already known.
        """
        if cos is None or sin is None:
            cos, sin = np.cos(frames[:, 2]), np.sin(frames[:, 2])
        c, s = cos, sin
        dx = poses[:, 0] - frames[:, 0]
        dy = poses[:, 1] - frames[:, 1]
        theta = (poses[:, 2] - frames[:, 2] + math.pi) % (2.0 * math.pi) - math.pi
        return list(
            zip((c * dx + s * dy).tolist(), (c * dy - s * dx).tolist(), theta.tolist(), strict=True)
        )

    def _read_sonar(
        self, robots: list[_Robot], positions: FloatArray, headings: FloatArray
    ) -> None:
        ranges = read_sonar(
            self.config.sonar,
            positions,
            headings,
            self.config.robot.radius,
            self.layout.edge_a,
            self.layout.edge_b,
            self._sonar_rng,
            self._edge_terms,
        )
        for robot, row in zip(robots, ranges.tolist(), strict=True):
            robot.sonar = [None if v != v else v for v in row]  # NaN -> no echo

    def _read_fiducials(
        self,
        roster: _Roster,
        positions: FloatArray,
        headings: FloatArray,
        frames: FloatArray,
        own: list[tuple[float, float, float]],
    ) -> tuple[list[list[dict[str, Any]]], list[list[dict[str, Any]]]]:
        """Per robot: the peers and the markers it reads now, in its own frame (PORT-4)."""
        fcfg = self.config.fiducial
        n = positions.shape[0]
        ids, kinds = roster.ids, roster.kinds
        targets = np.concatenate([positions, roster.markers])
        visible = fiducial_pairs(fcfg, positions, headings, targets, roster.ranges, self._sight)
        rows, cols = np.nonzero(visible)
        # World -> own frame for every reading at once: R(-phi) (w - o).
        c, s = np.cos(frames[rows, 2]), np.sin(frames[rows, 2])
        dx = targets[cols, 0] - frames[rows, 0]
        dy = targets[cols, 1] - frames[rows, 1]
        px, py = c * dx + s * dy, c * dy - s * dx
        if fcfg.range_std > 0.0 or fcfg.bearing_std > 0.0:
            own_xy = np.array([(o[0], o[1]) for o in own]).reshape(-1, 2)[rows]
            rx, ry = px - own_xy[:, 0], py - own_xy[:, 1]
            noise = self._percept_rng.normal(0.0, 1.0, size=(rows.shape[0], 2))
            dist = np.maximum(np.hypot(rx, ry) + fcfg.range_std * noise[:, 0], 0.0)
            bearing = np.arctan2(ry, rx) + fcfg.bearing_std * noise[:, 1]
            px = own_xy[:, 0] + dist * np.cos(bearing)
            py = own_xy[:, 1] + dist * np.sin(bearing)
        peers: list[list[dict[str, Any]]] = [[] for _ in range(n)]
        markers: list[list[dict[str, Any]]] = [[] for _ in range(n)]
        for i, j, x, y in zip(rows.tolist(), cols.tolist(), px.tolist(), py.tolist(), strict=True):
            if j < n:
                peers[i].append({"id": ids[j], "x": x, "y": y})
            else:
                markers[i].append({"id": ids[j], "kind": kinds[j], "x": x, "y": y})
        return peers, markers

    def _observation(
        self,
        robot: _Robot,
        t: float,
        current: Plan,
        own: tuple[float, float, float],
        peers: list[dict[str, Any]],
        markers: list[dict[str, Any]],
    ) -> dict[str, Any]:
        sonar: dict[str, Any] | None = None
        if self._sonar_on:
            ranges = robot.sonar if robot.sonar is not None else self._no_echoes
            sonar = {
                "angles": list(self._sonar_angles),
                "ranges": list(ranges),
                "max_range": self._sonar_max_range,
                "offset": self._body_radius,  # ranges are from the body (PORT-5)
            }
        inbox, robot.inbox = robot.inbox, []
        status = current.status
        if status == "moving" and robot.blocked:
            status = "blocked"
        return {
            "t": t,
            "pose": {"x": own[0], "y": own[1], "theta": own[2]},
            "peers": peers,
            "markers": markers,
            "sonar": sonar,
            "messages": inbox,
            "motion": {"status": status},
        }

    def _evaluate(self, robot: _Robot) -> Plan:
        """Plan the robot's current request from its current true pose."""
        request = robot.request
        if request is None:
            return _IDLE
        kind = request.kind
        rcfg = self.config.robot
        if kind == "drive":  # the common case, inline
            v = min(max(request.v, -rcfg.max_speed), rcfg.max_speed)
            w = min(max(request.w, -rcfg.max_turn_rate), rcfg.max_turn_rate)
            return Plan(v, w, "moving" if (v != 0.0 or w != 0.0) else "idle")
        if kind in ("stop", "resume"):
            return _IDLE
        target: tuple[float, float] | None
        if kind == "goto":
            target = robot.believed.to_world(request.x, request.y)
        else:
            peer = self._robots.get(request.peer)
            target = peer.pose[:2] if peer is not None and peer.active else None
        return plan(
            request, robot.pose, target, self.config.motion, rcfg.max_speed, rcfg.max_turn_rate
        )

    @staticmethod
    def _status(robot: _Robot, current: Plan) -> str:
        if current.status == "moving" and robot.blocked:
            return "blocked"
        return current.status

    def _apply_action(
        self,
        robot: _Robot,
        action: Any,
        k: int,
    ) -> bool:
        """Carry out an action's messages and motion; True if the request changed.

        A malformed action is counted against the robot and ignored in the part that
        is malformed; it never stops the world.
        """
        if type(action) is not dict:
            self._bad_action(robot.id, f"action is {type(action).__name__}, not an object")
            return False
        if len(action) != 2 or "motion" not in action or "messages" not in action:
            unknown = set(action) - {"messages", "motion"}
            missing = {"messages", "motion"} - set(action)
            self._bad_action(
                robot.id, f"action has unknown keys {sorted(unknown)} or lacks {sorted(missing)}"
            )
        messages = action.get("messages", [])
        if type(messages) is list:
            for message in messages:
                accepted = self.radio.send(k, robot.id, message, self._position_map())
                if accepted and self.message_log is not None:
                    self.message_log.append((robot.id, message))
        else:
            self._bad_action(robot.id, "action messages is not a list")
        motion = action.get("motion")
        if motion is None:
            return False
        try:
            request = MotionRequest.from_json(motion)
        except MotionError as exc:
            self._bad_action(robot.id, str(exc))
            return False
        robot.request = request
        robot.blocked = False
        return True

    def _position_map(self) -> dict[int, tuple[float, float]]:
        """World positions of the robots in the arena at the start of this step."""
        if self._positions is None:
            self._positions = {r.id: r.pose[:2] for r in self._robots.values() if r.active}
        return self._positions

    def _bad_action(self, agent_id: int, reason: str) -> None:
        self.invalid_actions[agent_id] += 1
        self.last_invalid_action[agent_id] = reason

    def _after_physics(self, robots: list[_Robot], plans: list[Plan]) -> None:
        """New poses, blocked detection (PORT-7) and odometry for the step just run."""
        period = self.config.control_period
        share = self.config.motion.blocked_progress
        drift = self._drift_on
        for robot, p in zip(robots, plans, strict=True):
            x0, y0, a0 = robot.pose
            robot.pose = x1, y1, a1 = robot.body.pose()
            blocked = False
            if p.v != 0.0:
                progress = (x1 - x0) * math.cos(a0) + (y1 - y0) * math.sin(a0)
                if progress * math.copysign(1.0, p.v) < share * abs(p.v) * period:
                    blocked = robot.body.in_contact()
            elif p.w != 0.0 and (a1 - a0) * math.copysign(1.0, p.w) < share * abs(p.w) * period:
                blocked = robot.body.in_contact()
            robot.blocked = blocked
            if blocked:
                self.blocked_steps[robot.id] += 1
            if drift:
                self._drift(robot, (x0, y0, a0), (x1, y1, a1))

    def _drift(
        self, robot: _Robot, before: tuple[float, float, float], after: tuple[float, float, float]
    ) -> None:
        """Integrate a noisy copy of the true body-frame increment into the estimate."""
        odo = self.config.odometry
        x0, y0, a0 = before
        x1, y1, a1 = after
        c, s = math.cos(a0), math.sin(a0)
        fwd = c * (x1 - x0) + s * (y1 - y0)
        side = -s * (x1 - x0) + c * (y1 - y0)
        turn = a1 - a0
        dist = math.hypot(fwd, side)
        noise = self._odom_rng.normal(0.0, 1.0, size=3)
        fwd += float(noise[0]) * odo.trans_std * dist
        side += float(noise[1]) * odo.side_std * dist
        turn += float(noise[2]) * (odo.rot_std * abs(turn) + odo.rot_per_m_std * dist)
        ex, ey, et = robot.own_estimate
        ce, se = math.cos(et), math.sin(et)
        robot.own_estimate = (
            ex + ce * fwd - se * side,
            ey + se * fwd + ce * side,
            wrap_angle(et + turn),
        )
        robot.believed = Frame.from_poses((x1, y1, a1), robot.own_estimate)

    def render(
        self,
        path: str | Path,
        groundings: list[tuple[int, float, float]] | None = None,
        title: str | None = None,
    ) -> Path:
        """Draw the objective view to a PNG file (see ``groundsim.render``)."""
        from .render import render_world

        return render_world(self, path, groundings=groundings, title=title)
