"""Path planning on the occupancy grid: quad-tree leaves, graph search, then smoothing.

Theory of operation
-------------------
1. The grid gives a *blocked map*: occupied cells (and unknown ones, unless unknown space
   is treated as free, the default, which lets a robot plan into unexplored space and
   replan when it turns out blocked), inflated by the robot's radius so that the robot is
   a point on it (:meth:`OccupancyGrid.blocked`).
2. The blocked map is decomposed into a quad-tree and its free leaves joined in a graph
   (:mod:`refagent.brain.quadtree`); A* finds the shortest leaf sequence (start -> portals
   and leaf centres -> goal), and the funnel algorithm pulls the path taut inside that
   corridor of leaves, so its corners sit at the obstacles' corners rather than at the
   portals' midpoints.
3. Smoothing, as in the paper: while some three consecutive points a-b-c have a free
   straight segment a-c on the blocked map, b is dropped (:func:`smooth_path`).

A start in a blocked cell (a robot pressed against a wall sits in the inflated margin)
first escapes to the nearest free cell within ``start_escape``; a goal in a blocked cell
is replaced by the nearest free cell within ``goal_tolerance`` that the start can reach.
:class:`Planner` reuses the decomposition while the blocked map is unchanged, so planning
again on a map that only changed in log-odds, not in state, costs the search alone.

:func:`grid_astar` is a plain 8-connected grid A*, the reference the tests compare with.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from refagent.brain.grid import OccupancyGrid
from refagent.brain.quadtree import Point, QuadTree, decompose
from refagent.brain.raster import BoolArray, FloatArray, segment_cells, segment_is_free

__all__ = [
    "Planner",
    "PlannerConfig",
    "grid_astar",
    "path_length",
    "plan_on_blocked",
    "smooth_path",
]


def path_length(points: Sequence[Point]) -> float:
    """Sum of the segment lengths of a polyline."""
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(points))


def densify(points: Sequence[Point], step: float) -> list[Point]:
    """The polyline with extra points on each segment, at most ``step`` apart."""
    out: list[Point] = [points[0]]
    for a, b in itertools.pairwise(points):
        n = max(1, math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / step))
        out.extend(
            (a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(1, n)
        )
        out.append(b)  # exact, not round-tripped
    return out


def smooth_path(points: Sequence[Point], blocked: BoolArray) -> list[Point]:
    """The paper's smoothing: repeatedly drop b from consecutive a-b-c when the straight
    segment a-c crosses no blocked cell, until no point can be dropped. End points stay."""
    pts = list(points)
    # each pass checks again the shortcuts the last one refused; the map does not change
    # meanwhile, so their answers are kept
    refused: set[tuple[Point, Point]] = set()
    changed = True
    while changed:
        changed = False
        i = 0
        while i + 2 < len(pts):
            a, c = pts[i], pts[i + 2]
            if (a, c) not in refused and segment_is_free(blocked, a[0], a[1], c[0], c[1]):
                del pts[i + 1]
                changed = True
            else:
                refused.add((a, c))
                i += 1
    return pts


def _nearest_free_cells(
    tree: QuadTree, point: Point, radius_cells: float
) -> tuple[list[tuple[int, int]], list[int]]:
    """Free cells within ``radius_cells`` of ``point`` (cell units), nearest first, with
    the component of each."""
    u, v = point
    nx_, ny_ = tree.shape
    r = math.ceil(radius_cells)
    i_lo, i_hi = max(0, math.floor(u) - r), min(nx_, math.floor(u) + r + 1)
    j_lo, j_hi = max(0, math.floor(v) - r), min(ny_, math.floor(v) + r + 1)
    if i_lo >= i_hi or j_lo >= j_hi:
        return [], []
    sub = tree.label[i_lo:i_hi, j_lo:j_hi]
    ii, jj = np.nonzero(sub >= 0)
    d = np.hypot(ii + i_lo + 0.5 - u, jj + j_lo + 0.5 - v)
    keep = d <= radius_cells
    order = np.argsort(d[keep], kind="stable")
    ci = (ii[keep][order] + i_lo).tolist()
    cj = (jj[keep][order] + j_lo).tolist()
    comps = tree.component[sub[ii[keep][order], jj[keep][order]]].tolist()
    return list(zip(ci, cj, strict=True)), comps


def plan_on_blocked(
    blocked: BoolArray,
    start: Point,
    goal: Point,
    *,
    tree: QuadTree | None = None,
    start_escape_cells: float = 0.0,
    goal_tolerance_cells: float = 0.0,
    max_leaf: int | None = 16,
    densify_step: float | None = 1.0,
) -> list[Point] | None:
    """Plan from ``start`` to ``goal`` (cell units of ``blocked``) and smooth the path.

    ``tree`` is a decomposition of this very ``blocked`` map to reuse (built when None).
    A start in a blocked cell escapes to the nearest free cell within
    ``start_escape_cells``; a blocked goal is replaced by the nearest free cell within
    ``goal_tolerance_cells`` reachable from the start. The path is the shortest way
    through the leaf corridor the search picks (:meth:`QuadTree.taut_path`), split into
    pieces of at most ``densify_step`` cells (None: not split) so that the smoothing can
    cut a corner anywhere along it, then smoothed (:func:`smooth_path`). Returns the
    waypoints, start first and (possibly replaced) goal last, or None when the goal cannot
    be reached.
    """
    if densify_step is not None and not (math.isfinite(densify_step) and densify_step > 0):
        raise ValueError(f"densify_step must be > 0 or None, got {densify_step!r}")
    if tree is None:
        tree = decompose(blocked, max_leaf=max_leaf)
    elif tree.shape != blocked.shape:
        raise ValueError(f"tree shape {tree.shape} does not match blocked map {blocked.shape}")
    for name, (u, v) in (("start", start), ("goal", goal)):
        if not (math.isfinite(u) and math.isfinite(v)):
            raise ValueError(f"{name} must be finite, got {(u, v)!r}")

    if tree.leaf_at(*start) >= 0:
        starts: list[tuple[Point, int]] = [(start, int(tree.component[tree.leaf_at(*start)]))]
    else:
        cells, comps = _nearest_free_cells(tree, start, start_escape_cells)
        starts = [((i + 0.5, j + 0.5), c) for (i, j), c in zip(cells, comps, strict=True)]
    if tree.leaf_at(*goal) >= 0:
        goals: list[tuple[Point, int]] = [(goal, int(tree.component[tree.leaf_at(*goal)]))]
    else:
        cells, comps = _nearest_free_cells(tree, goal, goal_tolerance_cells)
        goals = [((i + 0.5, j + 0.5), c) for (i, j), c in zip(cells, comps, strict=True)]

    # nearest start escape first, then the nearest goal stand-in in the same component
    best_goal: dict[int, Point] = {}
    for point, comp in goals:
        best_goal.setdefault(comp, point)
    for s_point, comp in starts:
        if comp in best_goal:
            raw = tree.taut_path(s_point, best_goal[comp])
            if raw is None:  # pragma: no cover - same component implies a leaf path
                return None
            if not all(segment_is_free(blocked, *a, *b) for a, b in itertools.pairwise(raw)):
                # a taut path grazing a blocked cell's side along a grid line: fall back
                # to the portal midpoints, which keep inside the leaves
                raw = tree.raw_path(s_point, best_goal[comp])
                assert raw is not None
            if densify_step is not None:
                raw = densify(raw, densify_step)
            smoothed = smooth_path(raw, blocked)
            # an escaping start keeps its own point first: the robot is there
            return smoothed if s_point == start else [start, *smoothed]
    return None


def grid_astar(
    blocked: BoolArray, start: tuple[int, int], goal: tuple[int, int]
) -> tuple[float, list[tuple[int, int]]] | None:
    """Reference planner: 8-connected A* over cell centres of ``blocked``, no corner
    cutting (a diagonal step needs both side cells free). Returns the length in cells and
    the cells from ``start`` to ``goal``, or None when unreachable or an end is blocked."""
    nx_, ny_ = blocked.shape
    for name, (i, j) in (("start", start), ("goal", goal)):
        if not (0 <= i < nx_ and 0 <= j < ny_):
            raise ValueError(f"{name} cell {(i, j)} is outside the map {blocked.shape}")
    if blocked[start] or blocked[goal]:
        return None
    free = (~blocked).tolist()
    sqrt2 = math.sqrt(2.0)
    gi, gj = goal

    def h(i: int, j: int) -> float:
        dx, dy = abs(i - gi), abs(j - gj)
        return (sqrt2 - 1.0) * min(dx, dy) + max(dx, dy)

    best = {start: 0.0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    heap = [(h(*start), 0.0, start)]
    steps = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]
    while heap:
        _, g, cell = heapq.heappop(heap)
        if cell == goal:
            path = [cell]
            while path[-1] in parent:
                path.append(parent[path[-1]])
            return g, path[::-1]
        if g > best[cell]:
            continue
        i, j = cell
        for di, dj in steps:
            ni, nj = i + di, j + dj
            if not (0 <= ni < nx_ and 0 <= nj < ny_) or not free[ni][nj]:
                continue
            if di and dj and not (free[i + di][j] and free[i][j + dj]):
                continue
            ng = g + (sqrt2 if di and dj else 1.0)
            nxt = (ni, nj)
            if ng < best.get(nxt, math.inf):
                best[nxt] = ng
                parent[nxt] = cell
                heapq.heappush(heap, (ng + h(ni, nj), ng, nxt))
    return None


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of :class:`Planner`.

    Attributes:
        robot_radius: radius in metres the blocked map is inflated by (half the robot
            width; 0.2 m matches the two-robot-widths = 80 cm of the consistency measure).
        unknown_is_free: plan through unknown cells (optimistic exploration) when true.
        start_escape: how far, in metres, a start in a blocked cell may escape.
        goal_tolerance: how far, in metres, a blocked goal may be moved to a free cell.
        max_leaf_cells: largest free quad-tree leaf side in cells (a power of two), or
            None for no limit.
        margin_cells: free cells added around start and goal when they lie outside the
            stored map (unknown space, planned through when ``unknown_is_free``).
        densify_step: longest piece, in metres, the path is cut into before smoothing
            (None: smooth the corridor path's own corners only).
        whole_cell_clearance: inflate by half a cell diagonal more than ``robot_radius``,
            so that every point of a free cell, not only its centre, is at least
            ``robot_radius`` from every occupied cell (a path may run anywhere inside the
            free cells it crosses).
        direct_first: try the straight line first: when start and goal are free and the
            segment between them crosses only free cells, it is the shortest path and is
            returned without decomposing the map (most of a robot's plans go to a spot it
            can see, and the decomposition is the planner's main cost).
        narrow_radius: when no path keeps the full clearance, plan again with the
            obstacles inflated by this radius only (metres; None: never). Sonar smears
            a door jamb's echo into the doorway, and the full clearance of both jambs can
            close a doorway the robot fits through.
        reuse_updates: a decomposition is reused for new plans while the grid has had at
            most this many updates (version steps) since it was built, provided the plan
            it gives keeps clear on the current map; otherwise it is rebuilt and the plan
            made again (0: rebuild on every change). The map changes with every sonar
            reading, mostly far from the path, and the decomposition is the planner's
            main cost.
    """

    robot_radius: float = 0.2
    unknown_is_free: bool = True
    start_escape: float = 1.0
    goal_tolerance: float = 0.5
    max_leaf_cells: int | None = 16
    margin_cells: int = 4
    densify_step: float | None = 0.3
    whole_cell_clearance: bool = True
    direct_first: bool = True
    narrow_radius: float | None = 0.2
    reuse_updates: int = 40

    def __post_init__(self) -> None:
        for name in ("robot_radius", "start_escape", "goal_tolerance"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"PlannerConfig.{name} must be finite and >= 0, got {value!r}")
        m = self.max_leaf_cells
        if m is not None and (m < 1 or m & (m - 1)):
            raise ValueError(f"PlannerConfig.max_leaf_cells must be a power of two, got {m!r}")
        d = self.densify_step
        if d is not None and not (math.isfinite(d) and d > 0):
            raise ValueError(f"PlannerConfig.densify_step must be > 0 or None, got {d!r}")
        if self.margin_cells < 0:
            raise ValueError(f"PlannerConfig.margin_cells must be >= 0, got {self.margin_cells}")
        if self.reuse_updates < 0:
            raise ValueError(f"PlannerConfig.reuse_updates must be >= 0, got {self.reuse_updates}")
        n = self.narrow_radius
        if n is not None and not (math.isfinite(n) and 0 <= n <= self.robot_radius):
            raise ValueError(
                f"PlannerConfig.narrow_radius must be None or in [0, robot_radius], got {n!r}"
            )


def _keeps_clear(blocked: BoolArray, path: Sequence[Point]) -> bool:
    """Whether a path (cell units) crosses only free cells of ``blocked``, its first
    segment excepted when it starts in a blocked cell (a start escaping the margin)."""
    u, v = path[0]
    first = 1 if blocked[math.floor(u), math.floor(v)] else 0
    return all(
        segment_is_free(blocked, a[0], a[1], b[0], b[1])
        for a, b in itertools.pairwise(path[first:])
    )


#: The planning region's sides are whole multiples of this many cells.
_REGION_BLOCK = 16


@dataclass
class _Level:
    """The blocked map and decomposition cached for one inflation radius."""

    radius: float
    grid: OccupancyGrid | None = None
    version: int = -1
    region: tuple[int, int, int, int] | None = None
    blocked: BoolArray | None = None
    tree: QuadTree | None = None
    tree_version: int = -1  # the grid version the tree was built from


class Planner:
    """Plans on an :class:`OccupancyGrid` in the robot's own frame (metres).

    A plan keeps the full clearance (:meth:`inflation_radius`) where it can; when no path
    does, it is planned again with the obstacles inflated by ``narrow_radius`` only, and
    a path stays valid (:meth:`is_path_free`) while it keeps that narrower clearance.

    The blocked maps and decompositions are cached per inflation radius: one is rebuilt
    only when the grid object, the planning region or that blocked map changes (a new
    log-odds value that leaves every cell's state as it was keeps the cache).
    :attr:`decompositions` counts the rebuilds, and :attr:`direct_plans` the plans the
    straight line answered without one.
    """

    def __init__(self, config: PlannerConfig | None = None) -> None:
        self.config = config if config is not None else PlannerConfig()
        self.decompositions = 0
        self.direct_plans = 0  # plans answered by the straight line (`direct_first`)
        self._grid: OccupancyGrid | None = None
        self._region: tuple[int, int, int, int] | None = None
        self._levels: dict[float, _Level] = {}

    @property
    def decomposition(self) -> QuadTree | None:
        """The cached quad-tree of the full clearance, if any."""
        if self._grid is None:
            return None
        level = self._levels.get(self.inflation_radius(self._grid))
        return None if level is None else level.tree

    def invalidate(self) -> None:
        """Forget the cached maps and decompositions (the next plan rebuilds them)."""
        self._grid = None
        self._region = None
        self._levels.clear()

    def inflation_radius(self, grid: OccupancyGrid) -> float:
        """The radius, in metres, the planner inflates the grid's obstacles by."""
        extra = grid.resolution * math.sqrt(0.5) if self.config.whole_cell_clearance else 0.0
        return self.config.robot_radius + extra

    def _radii(self, grid: OccupancyGrid) -> list[float]:
        """The inflation radii plans are tried with, widest first."""
        full = self.inflation_radius(grid)
        narrow = self.config.narrow_radius
        return [full] if narrow is None or narrow >= full else [full, narrow]

    def _region_for(
        self, grid: OccupancyGrid, points: Sequence[Point]
    ) -> tuple[int, int, int, int]:
        """The stored window, grown to hold every point with a margin around it (or the
        cached region when it holds all that)."""
        gi, gj = grid.origin_cell
        nx_, ny_ = grid.shape
        i_lo, j_lo, i_hi, j_hi = gi, gj, gi + nx_ - 1, gj + ny_ - 1
        m = self.config.margin_cells + math.ceil(self.inflation_radius(grid) / grid.resolution)
        for x, y in points:
            ci, cj = grid.world_to_cell(x, y)
            if not grid.contains_cell(ci, cj):
                i_lo, i_hi = min(i_lo, ci - m), max(i_hi, ci + m)
                j_lo, j_hi = min(j_lo, cj - m), max(j_hi, cj + m)
        # rounded out to whole blocks, so that the region (and with it the cached
        # decomposition) changes only every few growths of the map
        i_lo, j_lo = (
            _REGION_BLOCK * (i_lo // _REGION_BLOCK),
            _REGION_BLOCK * (j_lo // _REGION_BLOCK),
        )
        i_hi = _REGION_BLOCK * (i_hi // _REGION_BLOCK + 1) - 1
        j_hi = _REGION_BLOCK * (j_hi // _REGION_BLOCK + 1) - 1
        limit = grid.config.max_cells
        if i_hi - i_lo + 1 > limit or j_hi - j_lo + 1 > limit:
            raise ValueError(f"planning region for {points!r} exceeds max_cells={limit}")
        cached = self._region
        if grid is self._grid and cached is not None:
            # a cached region that already holds all of this one is kept, so checking a
            # path that reaches into unknown space does not rebuild the decomposition
            ci0, cj0, cnx, cny = cached
            if ci0 <= i_lo and cj0 <= j_lo and i_hi < ci0 + cnx and j_hi < cj0 + cny:
                return cached
        return (i_lo, j_lo, i_hi - i_lo + 1, j_hi - j_lo + 1)

    def _blocked_map(
        self, grid: OccupancyGrid, points: Sequence[Point], radius: float | None = None
    ) -> tuple[tuple[int, int, int, int], BoolArray]:
        """The blocked map of the planning region inflated by ``radius`` (the full
        clearance by default), cached by grid version."""
        region = self._region_for(grid, points)
        self._grid, self._region = grid, region
        r = self.inflation_radius(grid) if radius is None else radius
        level = self._levels.setdefault(r, _Level(r))
        same_place = level.grid is grid and level.region == region
        if same_place and grid.version == level.version and level.blocked is not None:
            return region, level.blocked
        blocked = grid.blocked(r, unknown_is_free=self.config.unknown_is_free, region=region)
        if not same_place:
            level.tree = None  # another region: the tree's cells do not match
        elif level.tree is not None:
            current = level.tree_version == level.version
            if current and level.blocked is not None and np.array_equal(blocked, level.blocked):
                level.tree_version = grid.version  # no cell changed: still current
            elif grid.version - level.tree_version > self.config.reuse_updates:
                level.tree = None  # too old to be worth trying
        level.grid, level.version, level.region, level.blocked = (
            grid,
            grid.version,
            region,
            blocked,
        )
        return region, blocked

    def standable_cells(self, grid: OccupancyGrid) -> BoolArray:
        """Over the grid's window (``[ix, iy]``), where the robot's centre may stand with
        the full clearance (see :meth:`standable`)."""
        region, blocked = self._blocked_map(grid, [])
        gi, gj = grid.origin_cell
        nx_, ny_ = grid.shape
        ox, oy = gi - region[0], gj - region[1]  # the region holds the whole window
        out: BoolArray = ~blocked[ox : ox + nx_, oy : oy + ny_]
        return out

    def standable(self, grid: OccupancyGrid, points: FloatArray) -> BoolArray:
        """For each row ``(x, y)`` of ``points`` (metres), whether the robot's centre may
        stand there with the full clearance (points outside the stored map count as
        unknown space). A target for which this is false can only be planned to a
        stand-in, so callers choosing among many prefer those for which it is true."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if pts.shape[0] == 0:
            return np.zeros(0, dtype=np.bool_)
        region, blocked = self._blocked_map(grid, [])
        res = grid.resolution
        ix = np.floor(pts[:, 0] / res).astype(np.int64) - region[0]
        iy = np.floor(pts[:, 1] / res).astype(np.int64) - region[1]
        inside = (ix >= 0) & (iy >= 0) & (ix < region[2]) & (iy < region[3])
        out = np.full(pts.shape[0], self.config.unknown_is_free, dtype=np.bool_)
        out[inside] = ~blocked[ix[inside], iy[inside]]
        return out

    def _tree(self, radius: float, blocked: BoolArray, *, fresh: bool = False) -> QuadTree:
        """The decomposition for the cached blocked map of ``radius``: the cached one when
        it is still worth trying (see ``reuse_updates``), a new one when ``fresh`` and the
        cached one is out of date."""
        level = self._levels[radius]
        if level.tree is None or (fresh and level.tree_version != level.version):
            level.tree = decompose(blocked, max_leaf=self.config.max_leaf_cells)
            level.tree_version = level.version
            self.decompositions += 1
        return level.tree

    def plan(self, grid: OccupancyGrid, start: Point, goal: Point) -> list[Point] | None:
        """Waypoints in metres from ``start`` to ``goal``, start first, goal (or its
        stand-in, see the module docstring) last; None when the goal is unreachable even
        with the narrow clearance."""
        for radius in self._radii(grid):
            path = self._plan_with(grid, start, goal, radius)
            if path is not None:
                return path
        return None

    def _plan_with(
        self, grid: OccupancyGrid, start: Point, goal: Point, radius: float
    ) -> list[Point] | None:
        res = grid.resolution
        region, blocked = self._blocked_map(grid, [start, goal], radius)
        i0, j0 = region[0], region[1]
        u0, v0 = start[0] / res - i0, start[1] / res - j0
        u1, v1 = goal[0] / res - i0, goal[1] / res - j0
        if self.config.direct_first and segment_is_free(blocked, u0, v0, u1, v1):
            # the straight line is the shortest path (the check covers both end cells)
            self.direct_plans += 1
            return [(float(start[0]), float(start[1])), (float(goal[0]), float(goal[1]))]
        level = self._levels[radius]
        path = self._search(grid, blocked, (u0, v0), (u1, v1), self._tree(radius, blocked))
        if level.tree_version != level.version and (
            path is None or not _keeps_clear(blocked, path)
        ):
            # the reused decomposition is out of date where it matters: rebuild it
            tree = self._tree(radius, blocked, fresh=True)
            path = self._search(grid, blocked, (u0, v0), (u1, v1), tree)
        if path is None:
            return None
        out = [((u + i0) * res, (v + j0) * res) for u, v in path]
        out[0] = (float(start[0]), float(start[1]))  # exact, not round-tripped
        return out

    def _search(
        self, grid: OccupancyGrid, blocked: BoolArray, start: Point, goal: Point, tree: QuadTree
    ) -> list[Point] | None:
        """`plan_on_blocked` with this planner's settings (cell units)."""
        cells = 1.0 / grid.resolution
        return plan_on_blocked(
            blocked,
            start,
            goal,
            tree=tree,
            start_escape_cells=self.config.start_escape * cells,
            goal_tolerance_cells=self.config.goal_tolerance * cells,
            densify_step=None
            if self.config.densify_step is None
            else self.config.densify_step * cells,
        )

    def is_path_free(
        self, grid: OccupancyGrid, position: Point, remaining: Sequence[Point]
    ) -> bool:
        """Whether the way ``position`` -> ``remaining[0]`` -> ... -> ``remaining[-1]`` is
        still free on the current map, with the narrowest clearance a plan may use.

        Every segment must cross only free cells of the inflated map, except that when the
        robot already stands in a blocked (inflated) cell, the first segment is checked
        against the obstacles themselves only, since the robot has to leave the margin.
        """
        if not remaining:
            return True
        points = [position, *remaining]
        radius = self._radii(grid)[-1]
        region, blocked = self._blocked_map(grid, points, radius)  # no decomposition needed
        res = grid.resolution
        i0, j0 = region[0], region[1]
        uv = [(x / res - i0, y / res - j0) for x, y in points]
        first = 0
        u, v = uv[0]
        if blocked[math.floor(u), math.floor(v)]:
            obstacles = grid.blocked(
                0.0, unknown_is_free=self.config.unknown_is_free, region=region
            )
            ix, iy = segment_cells(uv[0][0], uv[0][1], uv[1][0], uv[1][1])
            if bool(obstacles[ix, iy].any()):
                return False
            first = 1
        return all(
            segment_is_free(blocked, a[0], a[1], b[0], b[1])
            for a, b in zip(uv[first:], uv[first + 1 :], strict=False)
        )

    def replan_if_blocked(
        self, grid: OccupancyGrid, position: Point, remaining: Sequence[Point], goal: Point
    ) -> tuple[list[Point] | None, bool]:
        """Keep the remaining path while it is free, else plan anew from ``position``.

        Returns ``(path, replanned)``: the path to follow (``[position, *remaining]`` when
        kept) or None when the goal became unreachable, and whether a new plan was made.
        """
        if remaining and self.is_path_free(grid, position, remaining):
            return [position, *remaining], False
        return self.plan(grid, position, goal), True
