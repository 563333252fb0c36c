"""Low-level motion for the robot brain: steering to a point, following a path with
replanning, reactive obstacle avoidance, and frontier targets for exploration.

Everything works in the robot's own frame and returns wheel commands (v, w): forward
speed in m/s and turn rate in rad/s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from refagent.brain import CellState, OccupancyGrid, Planner

__all__ = ["PathFollower", "avoid", "frontier_points", "steer", "wrap"]

Point = tuple[float, float]
Pose = tuple[float, float, float]
Command = tuple[float, float]


def wrap(angle: float) -> float:
    """The angle in (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


def steer(
    pose: Pose, target: Point, max_v: float, max_w: float, slow_within: float = 0.5
) -> Command:
    """A wheel command that turns toward `target` and drives when roughly facing it."""
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    distance = math.hypot(dx, dy)
    error = wrap(math.atan2(dy, dx) - pose[2])
    w = max(-max_w, min(max_w, 2.0 * error))
    if abs(error) > math.radians(60):
        return (0.0, w)  # turn on the spot first
    v = max_v * math.cos(error) ** 2 * min(1.0, distance / slow_within)
    return (v, w)


def avoid(
    command: Command,
    angles: Sequence[float],
    ranges: Sequence[float | None],
    distance: float,
    max_w: float,
) -> Command:
    """Reactive avoidance layered over any command: slow down when something is ahead,
    and turn toward the more open side when it is closer than `distance`."""
    v, w = command
    if v <= 0.0 or not angles:
        return command
    front_left = front_right = math.inf
    for a, r in zip(angles, ranges, strict=True):
        if r is None or abs(wrap(a)) > math.radians(35):
            continue
        if a >= 0:
            front_left = min(front_left, r)
        else:
            front_right = min(front_right, r)
    nearest = min(front_left, front_right)
    if nearest < distance:
        turn = max_w if front_left > front_right else -max_w
        return (0.0, turn)
    if nearest < 2.0 * distance:
        v *= (nearest - distance) / distance
    return (v, w)


def frontier_points(grid: OccupancyGrid) -> np.ndarray:
    """Centres (metres) of free cells next to unknown ones: where exploring pays off."""
    states = grid.states()
    padded = np.pad(states, 1, constant_values=CellState.UNKNOWN)
    unknown = padded == CellState.UNKNOWN
    near_unknown = unknown[:-2, 1:-1] | unknown[2:, 1:-1] | unknown[1:-1, :-2] | unknown[1:-1, 2:]
    frontier = (states == CellState.FREE) & near_unknown
    ix, iy = np.nonzero(frontier)
    if ix.size == 0:
        return np.empty((0, 2))
    i0, j0 = grid.origin_cell
    res = grid.resolution
    return np.stack(((ix + i0 + 0.5) * res, (iy + j0 + 0.5) * res), axis=1)


class PathFollower:
    """Follows a planned path to a goal, checking and replanning it now and then."""

    def __init__(self, planner: Planner, tolerance: float, replan_period: float) -> None:
        self.planner = planner
        self.tolerance = tolerance
        self.replan_period = replan_period
        self.goal: Point | None = None
        self.path: list[Point] = []
        self.unreachable = False
        self._checked_at = -math.inf

    def set_goal(self, grid: OccupancyGrid, position: Point, goal: Point, now: float) -> bool:
        """Plan to `goal`; False (and `unreachable`) when no path exists."""
        self.goal = goal
        path = self.planner.plan(grid, position, goal)
        self._checked_at = now
        self.unreachable = path is None
        self.path = [] if path is None else list(path[1:])
        return not self.unreachable

    def clear(self) -> None:
        self.goal = None
        self.path = []
        self.unreachable = False

    def arrived(self, position: Point) -> bool:
        return self.goal is not None and math.dist(position, self.goal) <= self.tolerance

    def command(
        self, grid: OccupancyGrid, pose: Pose, now: float, max_v: float, max_w: float
    ) -> Command:
        """The wheel command along the path (stops when arrived or unreachable)."""
        position = (pose[0], pose[1])
        if self.goal is None or self.unreachable or self.arrived(position):
            return (0.0, 0.0)
        while (
            self.path and math.dist(position, self.path[0]) <= self.tolerance and len(self.path) > 1
        ):
            self.path.pop(0)
        if now - self._checked_at >= self.replan_period or not self.path:
            self._checked_at = now
            path, _ = self.planner.replan_if_blocked(grid, position, self.path, self.goal)
            if path is None:
                self.unreachable = True
                return (0.0, 0.0)
            self.path = list(path[1:]) or [self.goal]
        return steer(pose, self.path[0], max_v, max_w)
