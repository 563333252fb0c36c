"""Pioneer DX2-like robots in a pymunk space.

A robot is a dynamic circle of ``RobotConfig.radius`` (a DX2 is about 0.40 m wide),
driven as a differential-drive base: each control step a kinematic control body is
given the commanded forward speed (along the robot's heading) and turn rate, and two
constraints with bounded force (a pivot joint for the velocity, a gear joint for the
turn rate) pull the robot after it. Contacts with walls and other robots are solved
together with those constraints, so a robot that pushes against an obstacle stops
(or slides along it) instead of passing through, and pushing robots stall against
each other. ``Physics.step`` advances the space with a fixed time step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import pymunk

from .layout import ROBOT_RADIUS, Layout

__all__ = ["Physics", "RobotBody", "RobotConfig"]

# Property setters called directly: pymunk routes attribute assignment through a
# typing mixin's __setattr__, which doubles the cost of the per-step command update.
_SET_VELOCITY = vars(pymunk.Body)["velocity"].fset
_SET_ANGULAR_VELOCITY = vars(pymunk.Body)["angular_velocity"].fset


def _chipmunk() -> Any:
    """pymunk's own C functions (its cffi ``lib``), or None where this pymunk lacks them.

    Reading a body's position through ``Body.position`` builds a ``Vec2d``, 3 of the 4
    microseconds of the read, and each setter adds a Python call; the world reads every
    pose and sets every command once per control step, so it calls the C functions
    behind the properties instead, with the same doubles in and out. Without that
    module or the ``Body._body`` handle (another pymunk), the public properties are used.
    """
    try:
        from pymunk._chipmunk_cffi import lib
    except ImportError:
        return None
    probe = pymunk.Body(1.0, 1.0)
    names = ("cpBodyGetPosition", "cpBodyGetAngle", "cpBodySetVelocity", "cpBodySetAngularVelocity")
    if not (hasattr(probe, "_body") and all(hasattr(lib, name) for name in names)):
        return None
    return lib


_CP = _chipmunk()

_ROBOT_CATEGORY = 0b10
_WALL_CATEGORY = 0b01


@dataclass(frozen=True)
class RobotConfig:
    """Body and drive limits of a robot (SI units).

    ``max_force`` and ``max_torque`` bound what the drive can exert to follow its
    command; a robot commanded to stand still holds with ``hold_force`` instead (its
    wheels are braked), so a driving robot stalls against a standing one rather than
    shoving it away.
    """

    radius: float = ROBOT_RADIUS
    mass: float = 9.0
    max_speed: float = 0.5
    max_turn_rate: float = 1.5
    max_force: float = 300.0
    max_torque: float = 60.0
    hold_force: float = 900.0

    def __post_init__(self) -> None:
        values = (
            self.radius,
            self.mass,
            self.max_speed,
            self.max_turn_rate,
            self.max_force,
            self.max_torque,
            self.hold_force,
        )
        if min(values) <= 0.0:
            raise ValueError("RobotConfig: every size, mass, limit and force must be positive")


class RobotBody:
    """One robot's pymunk body, shape and drive constraints."""

    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        moment = pymunk.moment_for_circle(config.mass, 0.0, config.radius)
        self.body = pymunk.Body(config.mass, moment)
        self.shape = pymunk.Circle(self.body, config.radius)
        self.shape.friction = 0.0
        self.shape.elasticity = 0.0
        self.shape.filter = pymunk.ShapeFilter(categories=_ROBOT_CATEGORY)
        self.control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.pivot = pymunk.PivotJoint(self.control, self.body, (0.0, 0.0), (0.0, 0.0))
        self.pivot.max_bias = 0.0  # match velocities only; never pull back to a position
        self.pivot.max_force = config.max_force
        self.gear = pymunk.GearJoint(self.control, self.body, 0.0, 1.0)
        self.gear.max_bias = 0.0
        self.gear.max_force = config.max_torque
        self.v = 0.0
        self.w = 0.0
        self._holding = False
        self.command(0.0, 0.0, 0.0, 0.0)

    def command(self, v: float, w: float, heading: float, period: float) -> None:
        """Set the wheel command for the next ``period`` seconds, clipped to the limits.

        ``heading`` is the robot's heading now. The control body is given the turn rate
        and a constant velocity along the chord of the arc the command describes
        (heading ``heading + w * period / 2``), so no per-physics-step update is needed;
        the chord differs from the arc by under a millimetre at the speed limits.
        """
        c = self.config
        self.v = min(max(v, -c.max_speed), c.max_speed)
        self.w = min(max(w, -c.max_turn_rate), c.max_turn_rate)
        holding = self.v == 0.0 and self.w == 0.0
        if holding != self._holding:
            self._holding = holding
            self.pivot.max_force = c.hold_force if holding else c.max_force
        chord = heading + self.w * period / 2.0
        velocity = (self.v * math.cos(chord), self.v * math.sin(chord))
        if _CP is not None:  # the setters' own C calls, as for pose()
            handle = self.control._body
            _CP.cpBodySetVelocity(handle, velocity)
            _CP.cpBodySetAngularVelocity(handle, self.w)
            return
        _SET_VELOCITY(self.control, velocity)
        _SET_ANGULAR_VELOCITY(self.control, self.w)

    def place(self, x: float, y: float, theta: float) -> None:
        """Put the robot at a pose, at rest."""
        self.body.position = (x, y)
        self.body.angle = theta
        self.body.velocity = (0.0, 0.0)
        self.body.angular_velocity = 0.0
        self.control.position = (x, y)
        self.control.angle = theta
        self.command(0.0, 0.0, theta, 0.0)

    def pose(self) -> tuple[float, float, float]:
        """World pose (x, y, theta); theta is not wrapped."""
        if _CP is not None:
            handle = self.body._body
            p = _CP.cpBodyGetPosition(handle)
            return p.x, p.y, _CP.cpBodyGetAngle(handle)
        p = self.body.position
        return p.x, p.y, self.body.angle

    def in_contact(self) -> bool:
        """Whether the body touches a wall, an obstacle or another robot now."""
        touching = False

        def seen(arbiter: pymunk.Arbiter) -> None:
            nonlocal touching
            if arbiter.contact_point_set.points:
                touching = True

        self.body.each_arbiter(seen)
        return touching


class Physics:
    """The pymunk space: static solids of a layout plus the robots in the arena."""

    def __init__(self, layout: Layout, dt: float, iterations: int = 10) -> None:
        self.dt = dt
        self.space = pymunk.Space()
        self.space.iterations = iterations
        self.space.gravity = (0.0, 0.0)
        for solid in layout.solids:
            poly = pymunk.Poly(self.space.static_body, [tuple(v) for v in solid.tolist()])
            poly.friction = 0.0
            poly.elasticity = 0.0
            poly.filter = pymunk.ShapeFilter(categories=_WALL_CATEGORY)
            self.space.add(poly)
        self.robots: dict[int, RobotBody] = {}

    def add(self, robot_id: int, robot: RobotBody) -> None:
        """Put a robot into the space (it must not be there already)."""
        self.space.add(robot.body, robot.shape, robot.control, robot.pivot, robot.gear)
        self.robots[robot_id] = robot
        # Keep insertion order sorted by id, so every step treats robots in id order.
        self.robots = dict(sorted(self.robots.items()))

    def remove(self, robot_id: int) -> None:
        """Take a robot out of the space."""
        robot = self.robots.pop(robot_id)
        self.space.remove(robot.body, robot.shape, robot.control, robot.pivot, robot.gear)

    def step(self) -> None:
        """Advance one fixed time step with every robot's current command."""
        self.space.step(self.dt)
