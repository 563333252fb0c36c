"""Private frames: the map between the world frame and each robot's own frame.

A robot's frame is fixed at the start of a trial: its origin is the robot's first
pose and its heading 0 is the robot's first heading (both random, from the world's
generator). A ``Frame`` with origin (ox, oy) and rotation phi maps a world point w to
own coordinates R(-phi) (w - o), and a world heading theta to theta - phi.

With exact localisation (the default) the frame never changes. ``OdometryConfig``
turns on drift: the robot's estimate of its own pose then wanders from the truth, and
since every observation is reported relative to that estimate, the effective frame
(``Frame.from_poses``) moves with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .geometry import FloatArray

__all__ = ["Frame", "OdometryConfig", "wrap_angle"]


def wrap_angle(a: float) -> float:
    """The angle a, in radians, wrapped into [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Frame:
    """A rigid transform between the world frame and a robot's own frame."""

    ox: float
    oy: float
    phi: float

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

    def points_to_own(self, points: FloatArray) -> FloatArray:
        """Own coordinates of (N, 2) world points."""
        c, s = math.cos(self.phi), math.sin(self.phi)
        d = np.asarray(points, dtype=np.float64) - np.array([self.ox, self.oy])
        return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])


@dataclass(frozen=True)
class OdometryConfig:
    """Odometry drift, off by default (exact localisation, as in the paper's simulator).

    Per control step, with true travel ``ds`` (m) and turn ``dtheta`` (rad) in the
    robot's body frame, the estimate moves by the true increment plus Gaussian errors:
    forward std ``trans_std * |ds|``, sideways std ``side_std * |ds|``, turn std
    ``rot_std * |dtheta| + rot_per_m_std * |ds|``.
    """

    trans_std: float = 0.0
    side_std: float = 0.0
    rot_std: float = 0.0
    rot_per_m_std: float = 0.0

    def __post_init__(self) -> None:
        if min(self.trans_std, self.side_std, self.rot_std, self.rot_per_m_std) < 0.0:
            raise ValueError("OdometryConfig: standard deviations must not be negative")

    @property
    def enabled(self) -> bool:
        """Whether any drift term is on."""
        return any(
            v > 0.0 for v in (self.trans_std, self.side_std, self.rot_std, self.rot_per_m_std)
        )
