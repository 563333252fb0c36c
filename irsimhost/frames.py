"""Private frames: each robot's own coordinates, hidden from every other robot.

IR-SIM keeps one world frame for everything. The agent port wants each robot to see
the world in a frame of its own (spec/port.md: "Each agent has a private frame"), so the
host draws one rigid transform per robot at random and reports everything through it:
a ``Frame`` with origin (ox, oy) and rotation phi maps a world point w to own
coordinates R(-phi) (w - o) and a world heading theta to theta - phi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Frame", "wrap_angle"]


def wrap_angle(a: float) -> float:
    """The angle a, in radians, wrapped into [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Frame:
    """A rigid transform between IR-SIM's world frame and one robot's own frame."""

    ox: float
    oy: float
    phi: float

    @classmethod
    def random(cls, rng: np.random.Generator, bounds: tuple[float, float, float, float]) -> Frame:
        """A frame with its origin drawn uniformly in ``bounds`` (x0, y0, x1, y1) and
        its heading uniformly in [-pi, pi)."""
        x0, y0, x1, y1 = bounds
        ox, oy = rng.uniform((x0, y0), (x1, y1))
        return cls(float(ox), float(oy), float(rng.uniform(-math.pi, math.pi)))

    @classmethod
    def from_poses(
        cls, world: tuple[float, float, float], own: tuple[float, float, float]
    ) -> Frame:
        """The frame in which the world pose ``world`` has own coordinates ``own``."""
        phi = world[2] - own[2]
        c, s = math.cos(phi), math.sin(phi)
        return cls(world[0] - (c * own[0] - s * own[1]), world[1] - (s * own[0] + c * own[1]), phi)

    def to_own(self, x: float, y: float) -> tuple[float, float]:
        """Own coordinates of the world point (x, y)."""
        c, s = math.cos(self.phi), math.sin(self.phi)
        dx, dy = x - self.ox, y - self.oy
        return c * dx + s * dy, -s * dx + c * dy

    def to_world(self, x: float, y: float) -> tuple[float, float]:
        """World coordinates of the own-frame point (x, y)."""
        c, s = math.cos(self.phi), math.sin(self.phi)
        return self.ox + c * x - s * y, self.oy + s * x + c * y

    def pose_to_own(self, x: float, y: float, theta: float) -> tuple[float, float, float]:
        """Own-frame pose of the world pose (x, y, theta)."""
        ox, oy = self.to_own(x, y)
        return ox, oy, wrap_angle(theta - self.phi)

    def pose_to_world(self, x: float, y: float, theta: float) -> tuple[float, float, float]:
        """World pose of the own-frame pose (x, y, theta)."""
        wx, wy = self.to_world(x, y)
        return wx, wy, wrap_angle(theta + self.phi)
