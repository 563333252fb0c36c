"""Sensor models: the 16-transducer sonar ring and the laser fiducial reader.

Both work on all robots at once, with no Python loop over rays or pairs. The sonar
casts every ray of every robot against the wall edges and the other robots' bodies in
one numpy pass (``geometry.cast_ring``, an angular sweep equal to the brute-force
``geometry.cast_rays``); the fiducial reader tests every (robot, marker) pair for
range and line of sight in one dense pass (``geometry.SightWalls``). Noise is drawn
from the ``numpy.random.Generator`` passed in, and is off by default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import NDArray

from .geometry import EdgeTerms, FloatArray, RayRing, SightWalls, cast_ring

__all__ = [
    "PIONEER_SONAR_ANGLES_DEG",
    "FiducialConfig",
    "SonarConfig",
    "fiducial_pairs",
    "read_sonar",
]

PIONEER_SONAR_ANGLES_DEG: tuple[float, ...] = (
    90.0, 50.0, 30.0, 10.0, -10.0, -30.0, -50.0, -90.0,
    -90.0, -130.0, -150.0, -170.0, 170.0, 150.0, 130.0, 90.0,
)  # fmt: skip
"""Mounting angles of the Pioneer DX2 ring: the front eight, then the rear eight."""


@dataclass(frozen=True)
class SonarConfig:
    """The sonar ring.

    Each transducer's beam of ``beam_width`` (radians) is sampled by ``rays_per_beam``
    rays spread evenly across it, cast from the robot's centre; the reading is the
    nearest echo among them, measured from the body surface (hit distance minus the
    body radius). A reading beyond ``max_range`` is no echo (None); one below
    ``min_range`` reads ``min_range``. ``noise_std`` (m) adds Gaussian noise and
    ``miss_prob`` drops an echo; both are off by default. ``period_steps`` makes the
    ring sweep every that many control steps; between sweeps the last readings
    stand. The default, 3 steps (0.3 s at 10 Hz), is about a DX2's own sweep time:
    its transducers fire one at a time per bank of eight, at about 25 Hz.
    """

    enabled: bool = True
    angles_deg: tuple[float, ...] = PIONEER_SONAR_ANGLES_DEG
    min_range: float = 0.1
    max_range: float = 5.0
    beam_width: float = math.radians(30.0)
    rays_per_beam: int = 3
    noise_std: float = 0.0
    miss_prob: float = 0.0
    period_steps: int = 3

    def mount_angles(self) -> FloatArray:
        """Mounting angles in radians, robot frame, 0 ahead, CCW positive."""
        return np.radians(np.asarray(self.angles_deg, dtype=np.float64))

    def __post_init__(self) -> None:
        if not 0.0 < self.min_range < self.max_range:
            raise ValueError("SonarConfig: need 0 < min_range < max_range")
        if self.rays_per_beam < 1 or self.period_steps < 1 or not self.angles_deg:
            raise ValueError("SonarConfig: rays_per_beam, period_steps and angles must be >= 1")
        if self.noise_std < 0.0 or not 0.0 <= self.miss_prob <= 1.0 or self.beam_width < 0.0:
            raise ValueError("SonarConfig: noise_std, beam_width >= 0 and miss_prob in [0, 1]")

    def ring(self) -> RayRing:
        """The rays of ``ray_offsets``, prepared for ``geometry.cast_ring`` (cached)."""
        return _ring(self.angles_deg, self.beam_width, self.rays_per_beam)

    def ray_offsets(self) -> FloatArray:
        """(B * K,) robot-frame angles of all rays: K per beam, spread over the beam."""
        k = self.rays_per_beam
        spread = (
            np.zeros(1) if k == 1 else np.linspace(-self.beam_width / 2, self.beam_width / 2, k)
        )
        # Keep the edge rays a little inside the nominal cone, where echoes are strong.
        spread = spread * (k - 1) / k if k > 1 else spread
        return (self.mount_angles()[:, None] + spread[None, :]).ravel()


@cache
def _ring(angles_deg: tuple[float, ...], beam_width: float, rays_per_beam: int) -> RayRing:
    config = SonarConfig(angles_deg=angles_deg, beam_width=beam_width, rays_per_beam=rays_per_beam)
    return RayRing.of(config.ray_offsets())


def read_sonar(
    config: SonarConfig,
    positions: FloatArray,
    headings: FloatArray,
    body_radius: float,
    edge_a: FloatArray,
    edge_b: FloatArray,
    rng: np.random.Generator,
    terms: EdgeTerms | None = None,
) -> FloatArray:
    """Sonar readings (N, B) of the N robots at ``positions`` (N, 2), ``headings`` (N,).

    Walls are the solids' edges; every robot body (a circle of ``body_radius``) is also
    an obstacle for the others. No echo is NaN. Noise, when configured, is drawn from
    ``rng`` in a fixed order (all Gaussian draws, then all miss draws). ``terms``, if
    given, are ``EdgeTerms.of(edge_a, edge_b)``, kept by a caller that sweeps often.
    """
    n = positions.shape[0]
    beams = len(config.angles_deg)
    reach = config.max_range + body_radius
    hits = cast_ring(
        positions, headings, config.ring(), edge_a, edge_b, positions, body_radius, reach, terms
    )
    ranges = hits.reshape(n, beams, config.rays_per_beam).min(axis=2) - body_radius
    if config.noise_std > 0.0:
        ranges = ranges + rng.normal(0.0, config.noise_std, size=ranges.shape)
    if config.miss_prob > 0.0:
        ranges = np.where(rng.random(size=ranges.shape) < config.miss_prob, np.inf, ranges)
    ranges = np.where(ranges > config.max_range, np.nan, np.maximum(ranges, config.min_range))
    return ranges


@dataclass(frozen=True)
class FiducialConfig:
    """The laser fiducial reader.

    A marker is read when it lies within its kind's range of the robot's centre, inside
    the field of view (``fov`` radians, centred ahead; the default sees all round) and
    no wall or obstacle crosses the line between them. ``range_std`` (m) and
    ``bearing_std`` (rad) add Gaussian perception noise to each reading, off by default.
    """

    robot_range: float = 8.0
    feature_range: float = 8.0
    goal_range: float = 1.0
    fov: float = 2.0 * math.pi
    range_std: float = 0.0
    bearing_std: float = 0.0

    def __post_init__(self) -> None:
        if min(self.robot_range, self.feature_range, self.goal_range) < 0.0:
            raise ValueError("FiducialConfig: ranges must not be negative")
        if not 0.0 < self.fov <= 2.0 * math.pi:
            raise ValueError("FiducialConfig: fov must be in (0, 2 pi]")
        if self.range_std < 0.0 or self.bearing_std < 0.0:
            raise ValueError("FiducialConfig: noise standard deviations must not be negative")


def fiducial_pairs(
    config: FiducialConfig,
    positions: FloatArray,
    headings: FloatArray,
    targets: FloatArray,
    target_range: FloatArray,
    sight: SightWalls,
    static_tables: tuple[NDArray[np.float32], ...] | None = None,
) -> NDArray[np.bool_]:
    """Which targets each robot reads: an (N, T) boolean array.

    ``targets`` (T, 2) are marker positions and ``target_range`` (T,) their reading
    ranges; the first N targets must be the robots themselves, in the same order as
    ``positions`` (their markers), and a robot never reads its own. ``static_tables``,
    if given, are ``sight.tables`` of the targets after the robots (the feature markers,
    which never move), so that only the moving points' tables are computed per call; for
    a few dozen targets one pass over all of them is quicker (the world's choice).
    Line of sight between two robots is made symmetric (the pair's upper entry rules).
    """
    n, m = positions.shape[0], targets.shape[0]
    if n == 0 or m == 0:
        return np.zeros((n, m), dtype=bool)
    dx = targets[None, :, 0] - positions[:, 0, None]
    dy = targets[None, :, 1] - positions[:, 1, None]
    cand = dx * dx + dy * dy <= target_range[None, :] ** 2
    if static_tables is None:
        # One pass over every target; the robots' own tables are its first N columns
        # (each entry is computed on its own, so a slice equals a separate pass).
        target_tables = sight.tables(targets)
        robot_tables = tuple(table[:, :n] for table in target_tables)
    else:
        robot_tables = sight.tables(positions)
        rest = sight.tables(targets[n + static_tables[0].shape[1] :])
        target_tables = tuple(
            np.concatenate([a, b, c], axis=1)
            for a, b, c in zip(robot_tables, static_tables, rest, strict=True)
        )
    cand &= ~sight.blocked(positions, robot_tables, targets, target_tables)
    upper = np.triu(cand[:, :n], 1)
    cand[:, :n] = upper | upper.T
    if config.fov < 2.0 * math.pi:
        bearing = np.arctan2(dy, dx) - headings[:, None]
        bearing = (bearing + math.pi) % (2.0 * math.pi) - math.pi
        cand &= np.abs(bearing) <= config.fov / 2.0
    return cand
