"""The 16-transducer sonar ring, derived from an IR-SIM 2D lidar (PORT-5).

The reference robot maps with a Pioneer-like sonar ring: 16 wide cones, each giving the
nearest echo somewhere inside it. IR-SIM robots carry a 2D lidar instead (``lidar2d``:
many thin beams and their ranges from the sensor). A transducer's reading is made from
the lidar beams that fall inside its cone: each beam's hit point, measured from the
transducer (which sits on the body, ``offset`` metres from the centre along its mounting
angle), the nearest of them. A cone with no valid hit, or whose nearest hit is beyond
``max_range``, is no echo (``None``). This is the sonar's own physics in the small (the
first echo in the cone comes back first), so the robot's cone beam model of the map
applies as it does to a real ring.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["PIONEER_SONAR_ANGLES_DEG", "SonarConfig", "SonarError", "SonarRing"]

FloatArray = NDArray[np.float64]

PIONEER_SONAR_ANGLES_DEG: tuple[float, ...] = (
    90.0,
    50.0,
    30.0,
    10.0,
    -10.0,
    -30.0,
    -50.0,
    -90.0,
    -90.0,
    -130.0,
    -150.0,
    -170.0,
    170.0,
    150.0,
    130.0,
    90.0,
)
"""Mounting angles of a Pioneer DX2 ring (degrees, 0 ahead, CCW): front eight, rear
eight."""


class SonarError(ValueError):
    """A robot's lidar cannot stand in for the sonar ring (names the robot and why)."""


@dataclass(frozen=True)
class SonarConfig:
    """The ring: mounting angles (degrees), cone width (radians), maximum range (m)."""

    angles_deg: tuple[float, ...] = PIONEER_SONAR_ANGLES_DEG
    beam_width: float = math.radians(30.0)
    max_range: float = 5.0

    def __post_init__(self) -> None:
        if not self.angles_deg or not all(math.isfinite(a) for a in self.angles_deg):
            raise ValueError("SonarConfig: need at least one finite mounting angle")
        if not 0.0 < self.beam_width < math.pi:
            raise ValueError(f"SonarConfig: beam_width must be in (0, pi), got {self.beam_width}")
        if not (math.isfinite(self.max_range) and self.max_range > 0.0):
            raise ValueError(f"SonarConfig: max_range must be > 0, got {self.max_range}")

    def mount_angles(self) -> list[float]:
        """Mounting angles in radians (robot frame, 0 ahead, CCW)."""
        return [math.radians(a) for a in self.angles_deg]


class SonarRing:
    """The ring of one robot, built once for its lidar's beam directions."""

    def __init__(
        self,
        config: SonarConfig,
        beam_angles: FloatArray,
        offset: float,
        lidar_range_max: float,
        robot: str = "robot",
    ) -> None:
        """``beam_angles`` are the lidar's beam directions in the robot frame (radians),
        ``offset`` the transducers' distance from the centre (the body radius). Raises
        SonarError when a cone holds no beam or the lidar reaches less far than the
        sonar must."""
        self.config = config
        self.offset = float(offset)
        self.angles = config.mount_angles()
        if lidar_range_max < config.max_range + self.offset:
            raise SonarError(
                f"{robot}: the lidar reaches {lidar_range_max} m from the centre; the sonar "
                f"needs {config.max_range} m from the body, {config.max_range + self.offset} m"
            )
        beams = np.asarray(beam_angles, dtype=np.float64)
        members: list[NDArray[np.int64]] = []
        for deg, a in zip(config.angles_deg, self.angles, strict=True):
            off = (beams - a + math.pi) % (2.0 * math.pi) - math.pi
            inside = np.flatnonzero(np.abs(off) <= config.beam_width / 2.0 + 1e-9)
            if inside.size == 0:
                raise SonarError(
                    f"{robot}: no lidar beam falls in the {deg:g} degree transducer's cone; "
                    "the lidar must see all round, with beams closer together than the cone"
                )
            members.append(inside)
        width = max(m.size for m in members)
        n = beams.size
        # (transducers, width) beam indices, padded with n: a slot that reads no echo
        self._index = np.full((len(members), width), n, dtype=np.int64)
        cos_between = np.ones((len(members), width))
        for i, (m, a) in enumerate(zip(members, self.angles, strict=True)):
            self._index[i, : m.size] = m
            cos_between[i, : m.size] = np.cos(beams[m] - a)
        self._cos = cos_between
        self._n = n

    def read(self, ranges: FloatArray, valid: NDArray[np.bool_]) -> list[float | None]:
        """One reading per transducer from a lidar scan (ranges from the centre, and
        which beams hit something within the lidar's band)."""
        d = np.where(valid, np.asarray(ranges, dtype=np.float64), np.inf)
        d = np.append(d, np.inf)[self._index]
        r = self.offset
        # distance from the transducer at r along its axis to the hit at d along the beam
        with np.errstate(invalid="ignore"):
            from_transducer = np.sqrt(np.maximum(d * d + r * r - 2.0 * d * r * self._cos, 0.0))
        from_transducer = np.where(np.isfinite(d), from_transducer, np.inf)
        nearest = from_transducer.min(axis=1)
        limit = self.config.max_range
        return [float(v) if v <= limit else None for v in nearest.tolist()]
