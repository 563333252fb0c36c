"""Low-level motion for the robot brain: steering to a point, following a path with
replanning, reactive obstacle avoidance, and frontier targets for exploration.

Everything works in the robot's own frame and returns wheel commands (v, w): forward
speed in m/s and turn rate in rad/s.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from refagent.brain import OccupancyGrid, Planner

__all__ = ["PathFollower", "avoid", "avoid_reach", "frontier_points", "steer", "wrap"]

Point = tuple[float, float]
Pose = tuple[float, float, float]
Command = tuple[float, float]


def wrap(angle: float) -> float:
    """The angle in (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


def steer(
    pose: Pose, target: Point, max_v: float, max_w: float, slow_within: float = 0.5
) -> Command:
    """A wheel command that turns toward `target` and drives when roughly facing it,
    slowing down within `slow_within` metres of it (0: no slowing down)."""
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    distance = math.hypot(dx, dy)
    error = wrap(math.atan2(dy, dx) - pose[2])
    w = max(-max_w, min(max_w, 2.0 * error))
    if abs(error) > math.radians(60):
        return (0.0, w)  # turn on the spot first
    v = max_v * math.cos(error) ** 2
    if slow_within > 0.0:
        v *= min(1.0, distance / slow_within)
    return (v, w)


def avoid(
    command: Command,
    angles: Sequence[float],
    ranges: Sequence[float | None],
    distance: float,
    max_w: float,
) -> Command:
    """Reactive avoidance layered over any command: slow down when something is close
    straight ahead, and turn toward the more open side when it is closer than `distance`
    ahead, or closer than `SIDE_SHARE` of it off the bow.

    Only transducers aimed within 15 degrees of ahead slow the robot down: an oblique one
    hears a wall the robot is merely driving along, and slowing for that would keep it
    crawling through every doorway and corridor (the planned path already keeps clear of
    the mapped walls; this layer is for what the map misses, other robots above all)."""
    v, w = command
    if v <= 0.0 or not angles:
        return command
    if len(ranges) != len(angles):
        raise ValueError(f"{len(angles)} sonar angles but {len(ranges)} ranges")
    ahead = left = right = math.inf
    for k, is_ahead, is_left in _bow_transducers(tuple(angles)):
        r = ranges[k]
        if r is None:
            continue
        if is_ahead:
            ahead = min(ahead, r)
        else:
            r = r / SIDE_SHARE  # as near as an echo ahead this much closer
        if is_left:
            left = min(left, r)
        else:
            right = min(right, r)
    if min(left, right) < distance:
        turn = max_w if left > right else -max_w
        return (0.0, turn)
    if ahead < avoid_reach(distance):
        v *= (ahead - distance) / distance
    return (v, w)


@functools.lru_cache(maxsize=32)
def _bow_transducers(angles: tuple[float, ...]) -> tuple[tuple[int, bool, bool], ...]:
    """The transducers `avoid` listens to, in ring order: (index, aimed ahead (else off
    the bow), aimed to the left). A robot's ring is the same at every step, so this is
    worked out once per ring rather than for every transducer at every step."""
    out = []
    for k, a in enumerate(angles):
        off = abs(a) if -math.pi < a <= math.pi else abs(wrap(a))  # mounting angles: in range
        if off <= _BOW:
            out.append((k, off <= _AHEAD, a >= 0))
    return tuple(out)


def avoid_reach(distance: float) -> float:
    """The range from which on an echo cannot change `avoid`'s command, whatever its
    bearing: it slows down for echoes ahead closer than this and turns for nearer ones
    still (ahead: `distance`; off the bow: `SIDE_SHARE` of it)."""
    return 2.0 * distance


#: Transducers this close to ahead count as ahead; those up to `_BOW` as off the bow.
_AHEAD = math.radians(15.0)
_BOW = math.radians(35.0)
#: An echo off the bow makes the robot turn away when closer than this share of the
#: avoidance distance.
SIDE_SHARE = 0.6


def frontier_points(grid: OccupancyGrid) -> np.ndarray:
    """Centres (metres) of free cells next to unknown ones, in cell order (``ix``, then
    ``iy``): where exploring pays off. Cells beyond the stored window are unknown, so
    every free cell on its edge counts."""
    free = grid.free_mask()
    unknown = ~grid.known_mask()
    nx_, ny_ = free.shape
    # whether a 4-neighbour is unknown: shifts of the flat (row-major) array, one row
    # (ny_ cells) for the x neighbours and one cell for the y ones; numpy is several
    # times quicker on such contiguous runs than on 2-D slices. A y shift wraps from
    # one row's end to the next row's start, which only the edge columns see, and
    # those have a neighbour outside the window anyway.
    u = unknown.ravel()
    near = np.empty_like(u)
    near[ny_:] = u[:-ny_]
    near[:ny_] = True  # the first row: its x - 1 neighbour is outside
    near[:-ny_] |= u[ny_:]
    near[1:] |= u[:-1]
    near[:-1] |= u[1:]
    edge = near.reshape(nx_, ny_)
    edge[-1] = True
    edge[:, 0] = True
    edge[:, -1] = True
    # flat indices and divmod: the same cells in the same order as np.nonzero gives,
    # which on a 2-D array is several times slower
    ix, iy = np.divmod(np.flatnonzero(free.ravel() & near), ny_)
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
        """At the goal, or at the free stand-in the planner chose for a blocked goal."""
        if self.goal is None:
            return False
        ends = [self.goal, self.path[-1]] if self.path else [self.goal]
        return any(math.dist(position, end) <= self.tolerance for end in ends)

    def command(
        self, grid: OccupancyGrid, pose: Pose, now: float, max_v: float, max_w: float
    ) -> Command:
        """The wheel command along the path (stops when arrived or unreachable)."""
        position = (pose[0], pose[1])
        if self.goal is None or self.unreachable or self.arrived(position):
            return (0.0, 0.0)
        while len(self.path) > 1 and math.dist(position, self.path[0]) <= self.tolerance:
            self.path.pop(0)
        if now - self._checked_at >= self.replan_period or not self.path:
            self._checked_at = now
            path, _ = self.planner.replan_if_blocked(grid, position, self.path, self.goal)
            if path is None:
                self.unreachable = True
                return (0.0, 0.0)
            self.path = list(path[1:]) or [self.goal]
        # slow down for the end of the path only: a waypoint on the way is driven through
        last = len(self.path) == 1
        return steer(pose, self.path[0], max_v, max_w, slow_within=0.5 if last else 0.0)


class Coverage:
    """Where the robot has already looked for the goal: coarse cells whose whole area it
    has passed close enough to see (the goal is seen only a metre or so away), so that
    the search goes where it has not looked rather than where it has not mapped: sonar
    maps a room long before the robot has been near every spot of it.

    `seen` (the searched coarse cells) is for reading: it changes through `visit` and
    `reset` only, which the look-ups of many cells at once (`_unseen`) rely on."""

    def __init__(self, cell: float = 0.5, sight: float = 1.0) -> None:
        self.cell = cell
        # a cell is searched once the robot passed this close to its centre: then every
        # point of the cell was within `sight`
        self.reach = max(0.0, sight - cell * math.sqrt(0.5))
        self.seen: set[tuple[int, int]] = set()
        self._last: Point | None = None
        # `seen` as sorted int64 keys (`_key`), for looking many cells up at once; made
        # again when `seen` has changed since
        self._keys = np.empty(0, dtype=np.int64)
        self._keys_of = -1  # the size of `seen` the keys were made from

    def reset(self) -> None:
        self.seen.clear()
        self._last = None
        self._keys_of = -1

    def visit(self, x: float, y: float) -> None:
        if self._last is not None and math.dist(self._last, (x, y)) < 0.2:
            return
        self._last = (x, y)
        c, reach = self.cell, self.reach
        for i in range(math.floor((x - reach) / c), math.floor((x + reach) / c) + 1):
            for j in range(math.floor((y - reach) / c), math.floor((y + reach) / c) + 1):
                if math.hypot((i + 0.5) * c - x, (j + 0.5) * c - y) <= reach:
                    self.seen.add((i, j))

    def unsearched(self, points: np.ndarray) -> np.ndarray:
        """The points (rows of metres) that lie in coarse cells not searched yet."""
        if len(points) == 0 or not self.seen:
            return points
        ci = np.floor(points[:, 0] / self.cell).astype(np.int64)
        cj = np.floor(points[:, 1] / self.cell).astype(np.int64)
        out: np.ndarray = points[self._unseen(ci, cj)]
        return out

    def _unseen(self, ci: np.ndarray, cj: np.ndarray) -> np.ndarray:
        """For each coarse cell (ci[k], cj[k]), whether it is not searched yet."""
        if len(self.seen) != self._keys_of:  # `seen` only grows between resets
            self._keys = np.sort(np.array([_key(i, j) for i, j in self.seen], dtype=np.int64))
            self._keys_of = len(self.seen)
        keys = self._keys
        wanted = _key(ci.astype(np.int64), cj.astype(np.int64))
        if keys.size == 0:
            return np.ones(wanted.shape, dtype=bool)
        at = np.minimum(np.searchsorted(keys, wanted), keys.size - 1)
        out: np.ndarray = keys[at] != wanted
        return out

    def unsearched_targets(
        self, grid: OccupancyGrid, allowed: np.ndarray | None = None
    ) -> np.ndarray:
        """One point (metres) in each coarse cell not searched yet: the centre of the cell
        of ``allowed`` (default: the FREE cells of the grid's window, ``[ix, iy]``) nearest
        the coarse cell's centre, ties to the lower ``ix`` then ``iy``."""
        if allowed is None:
            allowed = grid.free_mask()
        if not allowed.any():
            return np.empty((0, 2))
        res = grid.resolution
        k = round(self.cell / res)
        if k < 1 or abs(k * res - self.cell) > 1e-9 * self.cell:
            raise ValueError(
                f"the coverage cell ({self.cell} m) must be a whole number of map cells "
                f"({res} m)"
            )
        i0, j0 = grid.origin_cell
        nx_, ny_ = allowed.shape
        # blocks of k x k map cells, aligned on the coarse cells (absolute cell coordinates)
        a0, b0 = k * (i0 // k), k * (j0 // k)
        bx, by = -(-(i0 + nx_ - a0) // k), -(-(j0 + ny_ - b0) // k)
        padded = np.zeros((bx * k, by * k), dtype=bool)
        padded[i0 - a0 : i0 - a0 + nx_, j0 - b0 : j0 - b0 + ny_] = allowed
        blocks = padded.reshape(bx, k, by, k).transpose(0, 2, 1, 3).reshape(bx, by, k * k)
        qi, qj = np.nonzero(blocks.any(axis=2))
        if self.seen:
            unseen = self._unseen(qi + a0 // k, qj + b0 // k)
            qi, qj = qi[unseen], qj[unseen]
        # in each block left, the first allowed cell from the centre outwards
        order = _block_order(k)
        offset = order[np.argmax(blocks[qi, qj][:, order], axis=1)]
        cells_i = a0 + qi * k + offset // k
        cells_j = b0 + qj * k + offset % k
        return np.stack(((cells_i + 0.5) * res, (cells_j + 0.5) * res), axis=1)


def _key(i: Any, j: Any) -> Any:
    """One int64 for a coarse cell (i, j), |i|, |j| < 2**31 (a map of 10^9 m), that
    orders as the pairs do."""
    return (i << 32) + (j + (1 << 31))


@functools.cache
def _block_order(k: int) -> np.ndarray:
    """The cells of a k x k block (flat index di * k + dj) from the block's centre
    outwards, ties to the lower di then dj."""
    di, dj = np.divmod(np.arange(k * k), k)
    d = np.hypot(di + 0.5 - 0.5 * k, dj + 0.5 - 0.5 * k)
    return np.lexsort((dj, di, np.round(d, 9)))
