"""Quad-tree planning: complete and near-optimal against grid A*, collision-free, replanning."""

from __future__ import annotations

import copy
import itertools
import math
import pickle

import networkx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from refagent.brain import (
    OccupancyGrid,
    Planner,
    PlannerConfig,
    decompose,
    grid_astar,
    inflate,
    path_length,
    plan_on_blocked,
    segment_cells,
    segment_is_free,
    smooth_path,
)
from refagent.brain.raster import _segment_cells_list

Point = tuple[float, float]


# ---------------------------------------------------------------- helpers
def random_map(rng: np.random.Generator) -> np.ndarray:
    """A 40..110 cells map of random rectangles and disks, inflated by a 0.2 m robot."""
    n, m = int(rng.integers(40, 111)), int(rng.integers(40, 111))
    occ = np.zeros((n, m), dtype=bool)
    xx, yy = np.meshgrid(np.arange(n) + 0.5, np.arange(m) + 0.5, indexing="ij")
    for _ in range(int(rng.integers(3, 25))):
        if rng.random() < 0.5:
            x, y = int(rng.integers(0, n)), int(rng.integers(0, m))
            w, h = int(rng.integers(1, n // 4)), int(rng.integers(1, m // 4))
            occ[x : x + w, y : y + h] = True
        else:
            cx, cy, r = rng.uniform(0, n), rng.uniform(0, m), rng.uniform(1, 8)
            occ |= (xx - cx) ** 2 + (yy - cy) ** 2 < r * r
    return inflate(occ, 2.0)


def sampled_free(blocked: np.ndarray, path: list[Point]) -> bool:
    """Independent collision check: points every 0.02 cells along each segment must lie
    in a free cell; a point on a grid line (a taut path may run along a cell boundary)
    needs a free cell on one side of it, and cell corners are skipped."""
    nx, ny = blocked.shape
    padded = np.ones((nx + 2, ny + 2), dtype=bool)
    padded[1:-1, 1:-1] = blocked  # outside the map counts as blocked

    def is_blocked(ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
        return np.asarray(padded[np.clip(ix + 1, 0, nx + 1), np.clip(iy + 1, 0, ny + 1)])

    for (ax, ay), (bx, by) in itertools.pairwise(path):
        n = max(2, int(math.hypot(bx - ax, by - ay) / 0.02))
        t = np.linspace(0.0, 1.0, n)
        px, py = ax + (bx - ax) * t, ay + (by - ay) * t
        on_x = np.abs(px - np.round(px)) <= 1e-9
        on_y = np.abs(py - np.round(py)) <= 1e-9
        ix, iy = np.floor(px).astype(int), np.floor(py).astype(int)
        inside = ~on_x & ~on_y
        if is_blocked(ix[inside], iy[inside]).any():
            return False
        sel = on_x & ~on_y
        gx = np.round(px[sel]).astype(int)
        if (is_blocked(gx - 1, iy[sel]) & is_blocked(gx, iy[sel])).any():
            return False
        sel = on_y & ~on_x
        gy = np.round(py[sel]).astype(int)
        if (is_blocked(ix[sel], gy - 1) & is_blocked(ix[sel], gy)).any():
            return False
    return True


# ---------------------------------------------------------------- against grid A*
def test_random_maps_complete_near_optimal_and_collision_free() -> None:
    """Over 220 random maps: the quad-tree planner finds a path exactly when 8-connected
    grid A* (no corner cutting, same inflated map) does; the smoothed path is at most
    1.15 x the grid A* optimum. The optimum compared with is the 8-connected A* length
    (cell centre to cell centre), which overestimates the Euclidean optimum by up to
    about 8 %, so we also compare with an any-angle reference: the A* path smoothed by
    the same line-of-sight rule (an upper bound on the Euclidean optimum)."""
    rng = np.random.default_rng(20261213)
    ratios, any_angle, unreachable = [], [], 0
    for k in range(220):
        blocked = random_map(rng)
        free = np.argwhere(~blocked)
        if len(free) < 2:
            continue
        s, g = free[rng.integers(len(free), size=2)]
        start, goal = (s[0] + 0.5, s[1] + 0.5), (g[0] + 0.5, g[1] + 0.5)
        ref = grid_astar(blocked, (int(s[0]), int(s[1])), (int(g[0]), int(g[1])))
        path = plan_on_blocked(blocked, start, goal)
        if ref is None:
            assert path is None, f"map {k}: planner found a path grid A* did not"
            unreachable += 1
            continue
        assert path is not None, f"map {k}: grid A* found a path, the planner did not"
        assert path[0] == start and path[-1] == goal
        assert all(segment_is_free(blocked, *a, *b) for a, b in itertools.pairwise(path))
        assert sampled_free(blocked, path), f"map {k}: path crosses a blocked cell"
        length, cells = ref
        if length == 0:
            continue
        ratio = path_length(path) / length
        assert ratio <= 1.15, f"map {k}: {ratio:.3f} x the grid A* optimum"
        ratios.append(ratio)
        taut = smooth_path([(i + 0.5, j + 0.5) for i, j in cells], blocked)
        any_angle.append(path_length(path) / path_length(taut))
    r, a = np.array(ratios), np.array(any_angle)
    print(
        f"\n{len(r)} reachable, {unreachable} unreachable pairs; vs 8-connected A*: "
        f"max {r.max():.3f} mean {r.mean():.3f}; vs any-angle reference: max {a.max():.3f} "
        f"p95 {np.percentile(a, 95):.3f} mean {a.mean():.3f}"
    )
    assert len(r) >= 150 and unreachable >= 1
    assert a.mean() <= 1.03 and np.percentile(a, 95) <= 1.08


# ---------------------------------------------------------------- building blocks
@settings(max_examples=200, deadline=None)
@given(st.tuples(*[st.floats(-3.0, 13.0, allow_nan=False) for _ in range(4)]))
def test_segment_cells_is_the_exact_four_connected_traversal(seg: tuple[float, ...]) -> None:
    x0, y0, x1, y1 = seg
    ix, iy = segment_cells(x0, y0, x1, y1)
    cells = list(zip(ix.tolist(), iy.tolist(), strict=True))
    assert cells[0] == (math.floor(x0), math.floor(y0))
    assert cells[-1] == (math.floor(x1), math.floor(y1))
    steps = {(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(cells)}
    assert steps <= {(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)}
    # every cell a fine sampling of the segment visits is in the traversal (samples on a
    # grid line, which only touch a cell's boundary, are skipped)
    t = np.linspace(0.0, 1.0, 4001)
    px, py = x0 + (x1 - x0) * t, y0 + (y1 - y0) * t
    away = (np.abs(px - np.round(px)) > 1e-9) & (np.abs(py - np.round(py)) > 1e-9)
    sampled = set(
        zip(
            np.floor(px[away]).astype(int).tolist(),
            np.floor(py[away]).astype(int).tolist(),
            strict=True,
        )
    )
    assert sampled <= set(cells)
    # and it holds nothing more: one cell per grid line crossed, unless through a corner
    diagonal = sum(1 for dx, dy in steps if dx and dy)
    expected = 1 + abs(cells[-1][0] - cells[0][0]) + abs(cells[-1][1] - cells[0][1])
    assert len(cells) == expected or diagonal > 0


#: coordinates as the planner makes them: arbitrary floats, and cell corners and centres
_coords = st.one_of(
    st.floats(-3.0, 30.0, allow_nan=False),
    st.integers(-6, 60).map(lambda k: k * 0.5),
)


@settings(max_examples=400, deadline=None)
@given(st.tuples(_coords, _coords, _coords, _coords), st.integers(0, 2**32 - 1))
def test_the_short_segment_walk_equals_the_vectorised_traversal(
    seg: tuple[float, float, float, float], seed: int
) -> None:
    x0, y0, x1, y1 = seg
    ix, iy = segment_cells(x0, y0, x1, y1)
    assert _segment_cells_list(x0, y0, x1, y1) == list(
        zip(ix.tolist(), iy.tolist(), strict=True)
    )
    blocked = np.random.default_rng(seed).random((28, 28)) < 0.05
    inside = ix.min() >= 0 and iy.min() >= 0 and ix.max() < 28 and iy.max() < 28
    expected = bool(inside and not blocked[ix, iy].any())
    assert segment_is_free(blocked, x0, y0, x1, y1) == expected


@settings(max_examples=120, deadline=None)
@given(
    arrays(np.bool_, st.tuples(st.integers(1, 24), st.integers(1, 24))),
    st.sampled_from([None, 1, 2, 4, 8]),
)
def test_quadtree_leaves_cover_free_cells_and_adjacency_is_exact(
    blocked: np.ndarray, max_leaf: int | None
) -> None:
    tree = decompose(blocked, max_leaf=max_leaf)
    # every free cell in exactly one free leaf, no blocked cell in any
    assert np.array_equal(tree.label >= 0, ~blocked)
    counts = np.bincount(tree.label[tree.label >= 0], minlength=tree.leaf_count)
    np.testing.assert_array_equal(counts, tree.size**2)
    assert all(s & (s - 1) == 0 for s in tree.size.tolist())
    if max_leaf is not None:
        assert tree.size.max(initial=1) <= max_leaf
    # graph edges are exactly the leaf pairs that share a stretch of edge
    expected = set()
    for a in range(tree.leaf_count):
        for b in range(a + 1, tree.leaf_count):
            ax0, ay0, sa = tree.x0[a], tree.y0[a], tree.size[a]
            bx0, by0, sb = tree.x0[b], tree.y0[b], tree.size[b]
            y_overlap = min(ay0 + sa, by0 + sb) - max(ay0, by0)
            x_overlap = min(ax0 + sa, bx0 + sb) - max(ax0, bx0)
            touch_x = ax0 + sa == bx0 or bx0 + sb == ax0
            touch_y = ay0 + sa == by0 or by0 + sb == ay0
            if (touch_x and y_overlap > 0) or (touch_y and x_overlap > 0):
                expected.add((a, b))
    found = {(min(a, b), max(a, b)) for a, b in tree.graph.edges}
    assert found == expected
    # components of the leaf graph are the 4-connected components of free cells
    free = ~blocked
    for a, b in expected:
        assert tree.component[a] == tree.component[b]
    n_comp = len(set(tree.component.tolist()))
    assert n_comp == _count_components(free)


def _count_components(free: np.ndarray) -> int:
    seen = np.zeros_like(free)
    count = 0
    for start in zip(*np.nonzero(free), strict=True):
        if seen[start]:
            continue
        count += 1
        stack = [start]
        seen[start] = True
        while stack:
            i, j = stack.pop()
            for ni, nj in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                inside = 0 <= ni < free.shape[0] and 0 <= nj < free.shape[1]
                if inside and free[ni, nj] and not seen[ni, nj]:
                    seen[ni, nj] = True
                    stack.append((ni, nj))
    return count


def test_corridor_path_is_pulled_taut_round_the_corner() -> None:
    # an L of aligned 4-cell leaves: along the bottom, then up the right-hand arm
    blocked = np.ones((8, 16), dtype=bool)
    blocked[0:8, 0:4] = False
    blocked[4:8, 0:16] = False
    tree = decompose(blocked)
    assert sorted(tree.size.tolist()) == [4, 4, 4, 4, 4]
    start, goal = (1.0, 1.0), (6.0, 14.0)
    taut = tree.taut_path(start, goal)
    raw = tree.raw_path(start, goal)
    assert taut is not None and raw is not None
    # the shortest way in the corridor bends only at the inner corner (4, 4), where the
    # two portals' end points (pulled 0.01 in from the corner) are its waypoints
    assert 3 <= len(taut) <= 4
    assert all(math.dist(p, (4.0, 4.0)) < 0.02 for p in taut[1:-1])
    best = math.dist(start, (4.0, 4.0)) + math.dist((4.0, 4.0), goal)
    assert path_length(taut) == pytest.approx(best, abs=0.03)
    assert path_length(taut) < path_length(raw) - 0.5
    smoothed = plan_on_blocked(blocked, start, goal)
    assert smoothed is not None and len(smoothed) == 3
    assert path_length(smoothed) == pytest.approx(best, abs=0.03)


def test_smoothing_finds_the_corner_a_narrow_corridor_misses() -> None:
    # free space wraps round a block whose corner is at (6, 5); the leaf corridor found
    # squeezes under the block, and the smoothing cuts across to the corner
    blocked = np.zeros((10, 10), dtype=bool)
    blocked[0:6, 5:10] = True
    start, goal = (1.5, 1.5), (8.5, 8.5)
    path = plan_on_blocked(blocked, start, goal)
    assert path is not None and len(path) == 3 and math.dist(path[1], (6.0, 5.0)) < 0.02
    best = math.dist(start, (6.0, 5.0)) + math.dist((6.0, 5.0), goal)
    assert path_length(path) == pytest.approx(best, abs=0.03)


def test_smoothing_drops_only_points_with_a_free_shortcut() -> None:
    blocked = np.zeros((10, 10), dtype=bool)
    blocked[4:6, 0:7] = True
    detour = [(1.5, 1.5), (1.5, 8.5), (8.5, 8.5), (8.5, 1.5)]
    assert smooth_path(detour, blocked) == detour  # every shortcut crosses the wall
    assert sampled_free(blocked, detour)
    assert not sampled_free(blocked, [(1.5, 1.5), (8.5, 1.5)])  # the checker does check
    assert not segment_is_free(blocked, 1.5, 1.5, 8.5, 1.5)
    straight = [(0.5, 8.5), (3.0, 8.6), (5.0, 8.4), (9.5, 8.5)]
    assert smooth_path(straight, blocked) == [(0.5, 8.5), (9.5, 8.5)]


# ---------------------------------------------------------------- the Planner on a grid
def two_rooms() -> OccupancyGrid:
    """A 6 x 4 m box split by a wall at x = 0 with doors at y = -1.0 and y = +1.0."""
    occ = np.zeros((60, 40), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[30, :] = True
    occ[30, 6:14] = False  # door around y = -1.0 m
    occ[30, 26:34] = False  # door around y = +1.0 m
    return OccupancyGrid.from_occupancy(occ, (-30, -20))


def test_plan_in_open_space_is_one_straight_segment() -> None:
    grid = OccupancyGrid.from_occupancy(np.zeros((40, 40), dtype=bool), (-20, -20))
    path = Planner().plan(grid, (-1.23, -1.5), (1.61, 1.2))
    assert path is not None and len(path) == 2
    assert path[0] == (-1.23, -1.5) and path[1] == pytest.approx((1.61, 1.2))


def test_plan_through_a_door_and_replan_when_it_closes() -> None:
    grid = two_rooms()
    planner = Planner()
    start, goal = (-1.5, 1.2), (1.5, 1.2)
    path = planner.plan(grid, start, goal)
    assert path is not None and path[0] == start and path[-1] == pytest.approx(goal)
    assert path_length(path) < 3.2  # straight through the upper door
    assert planner.is_path_free(grid, path[0], path[1:])
    before = planner.decompositions
    # an update that changes log-odds but no cell's state keeps the decomposition
    grid.mark_free_disk(-1.5, 1.2, 0.2)
    assert planner.plan(grid, start, goal) == path
    assert planner.decompositions == before
    # something else in the far corner does not disturb the path
    grid.mark_occupied(-2.5, -1.8)
    assert planner.replan_if_blocked(grid, path[0], path[1:], goal) == (path, False)
    # close the upper door: the path is blocked, the new one goes through the lower door
    for k in range(8):
        grid.mark_occupied(0.05, 0.65 + 0.1 * k)
    assert not planner.is_path_free(grid, path[0], path[1:])
    new, replanned = planner.replan_if_blocked(grid, path[0], path[1:], goal)
    assert replanned and new is not None and new[-1] == pytest.approx(goal)
    assert min(y for _, y in new) < -0.5
    assert planner.is_path_free(grid, new[0], new[1:])
    # close the lower door too: unreachable
    for k in range(8):
        grid.mark_occupied(0.05, -1.35 + 0.1 * k)
    assert planner.replan_if_blocked(grid, new[0], new[1:], goal) == (None, True)


def test_start_in_the_margin_escapes_and_blocked_goal_moves_to_free_cell() -> None:
    grid = two_rooms()
    planner = Planner()
    near_wall = (-2.85, 0.3)  # 0.15 m from the outer wall, inside the inflated margin
    path = planner.plan(grid, near_wall, (1.5, 0.0))
    assert path is not None and path[0] == near_wall
    assert math.dist(path[0], path[1]) <= 1.0
    assert planner.is_path_free(grid, path[0], path[1:])
    # a goal in the wall between the doors is replaced by a free cell within 0.5 m
    path = planner.plan(grid, (-1.5, 0.0), (0.05, 0.0))
    assert path is not None and 0.2 <= math.dist(path[-1], (0.05, 0.0)) <= 0.5
    # a goal deep inside an obstacle is unreachable
    occ = np.zeros((40, 40), dtype=bool)
    occ[20:35, 20:35] = True
    solid = OccupancyGrid.from_occupancy(occ, (-20, -20))
    assert planner.plan(solid, (-1.0, -1.0), (0.75, 0.75)) is None


def test_goal_in_unknown_space_beyond_the_map() -> None:
    grid = OccupancyGrid()  # all unknown, 4 x 4 m window
    grid.mark_free_disk(0.0, 0.0, 0.3)
    planner = Planner()
    path = planner.plan(grid, (0.0, 0.0), (6.0, -5.0))
    assert path is not None and path[-1] == pytest.approx((6.0, -5.0))
    # open unknown space: the straight line answers, with no decomposition
    assert len(path) == 2 and planner.direct_plans == 1 and planner.decompositions == 0
    mid = (0.5 * (path[0][0] + path[-1][0]), 0.5 * (path[0][1] + path[-1][1]))
    assert planner.is_path_free(grid, mid, path[-1:])
    # around an obstacle in unknown space the quad-tree plans, once for both queries
    grid.mark_occupied(3.0, -2.5)
    path = planner.plan(grid, (0.0, 0.0), (6.0, -5.0))
    assert path is not None and len(path) > 2 and planner.decompositions == 1
    assert planner.is_path_free(grid, path[1], path[2:])
    assert planner.plan(grid, path[1], (6.0, -5.0)) is not None
    assert planner.decompositions == 1
    cautious = Planner(PlannerConfig(unknown_is_free=False))
    assert cautious.plan(grid, (0.0, 0.0), (6.0, -5.0)) is None


def test_a_doorway_narrowed_by_sonar_smear_is_planned_with_the_narrow_clearance() -> None:
    # a 0.6 m doorway: with the full clearance (0.27 m each side) no path fits through,
    # with the bare robot radius (0.2 m) one does; without the fallback none is found
    # (the map is whole planning blocks, so that no unknown margin leads round the wall)
    occ = np.zeros((64, 32), dtype=bool)
    occ[31:33, :] = True  # a wall across x = -0.1 .. 0.1
    occ[31:33, 13:19] = False  # the doorway, y = -0.3 .. 0.3
    grid = OccupancyGrid.from_occupancy(occ, (-32, -16))
    start, goal = (-2.0, 0.0), (2.0, 0.5)
    strict = Planner(PlannerConfig(narrow_radius=None))
    assert strict.plan(grid, start, goal) is None
    planner = Planner()
    path = planner.plan(grid, start, goal)
    assert path is not None and path[-1] == pytest.approx(goal)
    assert planner.is_path_free(grid, path[0], path[1:])
    # the path keeps the narrow clearance from every occupied cell centre
    for a, b in itertools.pairwise(path):
        for t in np.linspace(0.0, 1.0, 50):
            x, y = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
            ix, iy = np.nonzero(occ)
            cx, cy = (ix - 32 + 0.5) * 0.1, (iy - 16 + 0.5) * 0.1
            assert np.hypot(cx - x, cy - y).min() >= 0.2 - 1e-9
    with pytest.raises(ValueError, match="narrow_radius"):
        PlannerConfig(narrow_radius=0.5)


def test_a_recent_decomposition_is_reused_while_its_plans_keep_clear() -> None:
    grid = two_rooms()
    planner = Planner()
    start, goal = (-1.5, 1.2), (1.5, -1.2)
    path = planner.plan(grid, start, goal)
    assert path is not None and planner.decompositions == 1
    # a change far from the way: the old decomposition still gives a clear plan
    grid.mark_occupied(-2.5, -1.8)
    again = planner.plan(grid, start, goal)
    assert again is not None and planner.decompositions == 1
    assert planner.is_path_free(grid, again[0], again[1:])
    assert min(y for _, y in again) < -0.5  # through the lower door
    # close that door: the plan the old decomposition gives is not clear, so the
    # planner rebuilds and goes through the upper door
    for k in range(8):
        grid.mark_occupied(0.05, -1.35 + 0.1 * k)
    rerouted = planner.plan(grid, start, goal)
    assert rerouted is not None and planner.decompositions == 2
    assert max(y for _, y in rerouted) > 0.5
    assert planner.is_path_free(grid, rerouted[0], rerouted[1:])
    fresh = Planner().plan(grid, start, goal)
    assert rerouted == fresh
    # with reuse off, every change rebuilds
    strict = Planner(PlannerConfig(reuse_updates=0))
    strict.plan(grid, start, goal)
    grid.mark_occupied(-2.5, 1.8)
    strict.plan(grid, start, goal)
    assert strict.decompositions == 2


def test_same_input_same_path_and_bad_input_is_refused() -> None:
    grid = two_rooms()
    a = Planner().plan(grid, (-2.0, -1.5), (2.2, 1.6))
    b = Planner().plan(grid, (-2.0, -1.5), (2.2, 1.6))
    assert a == b and a is not None
    with pytest.raises(ValueError, match="finite"):
        Planner().plan(grid, (math.nan, 0.0), (1.0, 1.0))
    with pytest.raises(ValueError, match="max_cells"):
        Planner().plan(grid, (0.0, 0.0), (1e7, 0.0))
    with pytest.raises(ValueError, match="robot_radius"):
        PlannerConfig(robot_radius=-1.0)
    with pytest.raises(ValueError, match="power of two"):
        PlannerConfig(max_leaf_cells=12)


@pytest.mark.parametrize("seed", range(6))
def test_leaf_graph_read_by_a_search_first_equals_one_read_whole(seed: int) -> None:
    """The adjacency rows are made as a search reads them; whatever the order of reading,
    the graph is the same networkx graph, rows and neighbours in the same order, and the
    two rows of an edge share its data dict."""
    rng = np.random.default_rng(seed)
    blocked = random_map(rng)
    whole = decompose(blocked, max_leaf=16).graph
    rows_whole = [(k, list(row.items())) for k, row in whole.adj.items()]
    searched = decompose(blocked, max_leaf=16)
    n = searched.leaf_count
    for _ in range(5):
        searched.leaf_path(int(rng.integers(n)), int(rng.integers(n)))
    graph = searched.graph
    assert len(graph) == n and list(graph) == list(range(n)) and (n - 1) in graph
    assert n not in graph and -1 not in graph and "0" not in graph
    assert graph.adj.get(n) is None and graph.adj.get(0) is not None
    assert [(k, list(row.items())) for k, row in graph.adj.items()] == rows_whole
    assert graph.number_of_edges() == whole.number_of_edges()
    for a, b, data in graph.edges(data=True):
        assert graph.adj[b][a] is data and set(data) == {"weight", "portal"}
    with pytest.raises(KeyError):
        graph.adj[n]
    # a numpy integer names a node as an int does, before and after the rows are made
    fresh = decompose(blocked, max_leaf=16).graph
    assert np.int64(1) in fresh and fresh.adj[np.int64(1)] == whole.adj[1]
    # copies and pickles are the complete graph
    for other in (copy.deepcopy(fresh), pickle.loads(pickle.dumps(fresh))):
        assert [(k, list(row.items())) for k, row in other.adj.items()] == rows_whole


@pytest.mark.parametrize("seed", range(6))
def test_leaf_search_finds_the_path_networkx_finds(seed: int) -> None:
    """The leaf search on the edge lists is networkx's A* step for step: the same leaf
    path for every pair, ties between equally long paths included; a pickled tree (its
    graph rows then a plain dict) searches alike."""
    rng = np.random.default_rng(seed)
    tree = decompose(random_map(rng), max_leaf=16)
    copied = pickle.loads(pickle.dumps(tree))
    cx = (tree.x0 + 0.5 * tree.size).tolist()
    cy = (tree.y0 + 0.5 * tree.size).tolist()

    def heuristic(a: int, b: int) -> float:
        return math.hypot(cx[a] - cx[b], cy[a] - cy[b])

    n, compared = tree.leaf_count, 0
    for _ in range(60):
        a, b = int(rng.integers(n)), int(rng.integers(n))
        if tree.component[a] != tree.component[b]:
            assert tree.leaf_path(a, b) is None
            continue
        want = networkx.astar_path(tree.graph, a, b, heuristic=heuristic)
        assert tree.leaf_path(a, b) == want == copied.leaf_path(a, b)
        compared += len(want) > 3
    assert compared > 10  # most pairs are some leaves apart


def test_the_cached_blocked_map_follows_every_change_of_the_grid() -> None:
    """The planner inflates again only round the obstacle cells that changed; after each
    of a run of changes its map is the grid's blocked map made anew."""
    occ = np.zeros((60, 60), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    grid = OccupancyGrid.from_occupancy(occ, (-30, -30))
    planner = Planner()
    rng = np.random.default_rng(5)
    for step in range(20):
        if step % 3 == 0:
            grid.mark_occupied(*rng.uniform(-2.9, 2.9, size=2))
        elif step % 3 == 1:
            grid.mark_free_disk(*rng.uniform(-2.5, 2.5, size=2), 0.5)
        cells = planner.standable_cells(grid)
        anew = grid.blocked(planner.inflation_radius(grid))
        assert np.array_equal(cells, ~anew)
