"""What each robot perceives of the others and of the markers (PORT-4).

IR-SIM gives every object's true state, and a field-of-view test without occlusion; a
robot of the port perceives a peer or a marker only within its reading range and with
nothing solid between them. The host tests both for all (robot, target) pairs at once:
the distance against each target's range, then, for the pairs in range, whether the
segment between them crosses IR-SIM's static obstacles (walls and furniture), in one
vectorised shapely call against their prepared union. Other robots do not hide a
target (a marker on a mast is read over them, as in the project's own simulator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

__all__ = ["Sight", "SightConfig"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SightConfig:
    """Reading ranges in metres from the robot's centre: of a peer's marker, a feature
    marker and the goal marker (the goal is seen close up, as the reference robot
    expects: its ``goal_sight`` is 1 m)."""

    robot_range: float = 8.0
    feature_range: float = 8.0
    goal_range: float = 1.0

    def __post_init__(self) -> None:
        for name in ("robot_range", "feature_range", "goal_range"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"SightConfig: {name} must be finite and >= 0, got {value!r}")


class Sight:
    """Line-of-sight tests against a fixed set of solid geometries."""

    def __init__(self, solids: list[Any]) -> None:
        self._solid = shapely.union_all(solids) if solids else None
        if self._solid is not None:
            shapely.prepare(self._solid)

    def visible(
        self, origins: FloatArray, targets: FloatArray, ranges: FloatArray
    ) -> NDArray[np.bool_]:
        """(N, M) booleans: whether each of N origins (N, 2) perceives each of M targets
        (M, 2) within its range (M,) and with a clear line between them."""
        n, m = origins.shape[0], targets.shape[0]
        dx = targets[None, :, 0] - origins[:, 0, None]
        dy = targets[None, :, 1] - origins[:, 1, None]
        seen = dx * dx + dy * dy <= np.asarray(ranges)[None, :] ** 2
        if self._solid is None or n == 0 or m == 0:
            return seen
        rows, cols = np.nonzero(seen)
        if rows.size:
            segments = np.stack([origins[rows], targets[cols]], axis=1)
            lines = shapely.linestrings(segments)
            seen[rows, cols] = ~shapely.intersects(lines, self._solid)
        return seen
