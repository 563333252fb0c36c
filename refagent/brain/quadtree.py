"""Quad-tree decomposition of a blocked map and the graph of its free leaves.

Theory of operation
-------------------
The blocked map (True = the robot's centre may not be there) is padded with blocked cells
to whole top-level squares (a power of two, or the leaf size cap) and cut top-down into
square leaves: a square whose cells are all free or all blocked is a leaf; any other
square is split in four. A square still mixed at the minimum leaf size is a blocked leaf,
so a path through free leaves never touches a blocked cell. Whether a square is uniform is
an O(1) look-up in a summed-area table, and each level of the tree is processed as one set
of numpy arrays, so the build loops over the (about log2 of the map size) levels only.

Two free leaves are joined in the graph when they share a stretch of edge (4-adjacency by
boundary overlap; touching in a corner is not enough). An edge's *portal* is the midpoint
of the shared stretch, and its weight is the length of the way centre -> portal -> centre,
so a shortest leaf path is the shortest path through the portals. The search is A*
(networkx's algorithm step for step, on the edge lists) with the straight-line distance
between leaf centres as heuristic.

Coordinates are cell units of the blocked array (see :mod:`refagent.brain.raster`).
"""

from __future__ import annotations

import functools
import heapq
import itertools
import math
import operator
from dataclasses import dataclass, field
from typing import Any, cast

import networkx as nx
import numpy as np

from refagent.brain import kernels
from refagent.brain.raster import BoolArray, FloatArray, IntArray

Point = tuple[float, float]

#: How far, in cells, portal end points are pulled in from the corners of the leaves.
PORTAL_INSET = 0.01


@dataclass(frozen=True)
class QuadTree:
    """The free leaves of a decomposition, their adjacency graph and connected components.

    Attributes:
        shape: shape ``(nx, ny)`` of the blocked map decomposed.
        x0, y0, size: lower corner and side of each free leaf, in cells; leaf ``k`` covers
            cells ``x0[k] .. x0[k] + size[k] - 1`` (and likewise in y).
        blocked_leaves: how many blocked leaves the tree has (those of the padding
            included, which is cut to whole top-level squares).
        label: free-leaf id of every cell of the map (``[ix, iy]``), -1 where blocked.
        component: connected-component id of each free leaf.
        graph: networkx graph on the free-leaf ids; edge data ``weight`` and ``portal``.
            Its adjacency is built node by node as it is read (a search reads little of
            it); treat the graph as read-only.
        edges: the same adjacency as flat lists (`LeafEdges`), which the search reads.
    """

    shape: tuple[int, int]
    x0: IntArray
    y0: IntArray
    size: IntArray
    blocked_leaves: int
    label: IntArray
    component: IntArray
    graph: Any = field(repr=False)
    edges: LeafEdges = field(repr=False)

    @property
    def leaf_count(self) -> int:
        """Number of free leaves."""
        return int(self.size.size)

    def centre(self, leaf: int) -> Point:
        """Centre of a free leaf, in cell units."""
        half = 0.5 * float(self.size[leaf])
        return (float(self.x0[leaf]) + half, float(self.y0[leaf]) + half)

    def leaf_at(self, u: float, v: float) -> int:
        """Free leaf holding the point ``(u, v)`` (cell units), or -1 if it is blocked or
        outside the map."""
        ix, iy = math.floor(u), math.floor(v)
        nx_, ny_ = self.shape
        if not (0 <= ix < nx_ and 0 <= iy < ny_):
            return -1
        return int(self.label[ix, iy])

    def leaf_path(self, start_leaf: int, goal_leaf: int) -> list[int] | None:
        """Shortest sequence of free leaves from ``start_leaf`` to ``goal_leaf`` (portal
        distances), or None when they are not connected."""
        if start_leaf < 0 or goal_leaf < 0:
            return None
        if self.component[start_leaf] != self.component[goal_leaf]:
            return None
        if start_leaf == goal_leaf:
            return [start_leaf]
        return _astar(self.edges, self._centres, start_leaf, goal_leaf)

    @functools.cached_property
    def _centres(self) -> tuple[list[float], list[float]]:
        """The leaf centres (cell units) as lists, for the search's heuristic."""
        return (self.x0 + 0.5 * self.size).tolist(), (self.y0 + 0.5 * self.size).tolist()

    def raw_path(self, start: Point, goal: Point) -> list[Point] | None:
        """Unsmoothed path from ``start`` to ``goal`` (cell units, both in free leaves):
        start, then per leaf-to-leaf step the portal and the next leaf's centre, the last
        leaf's centre replaced by the goal. None when no path exists. Every segment lies
        inside one free leaf, so the path is collision-free."""
        leaves = self.leaf_path(self.leaf_at(*start), self.leaf_at(*goal))
        if leaves is None:
            return None
        points: list[Point] = [start]
        # Through the adjacency, not `graph.edges`: the edge view networkx caches on
        # the graph refers back to it, and that cycle would leave every planned-on graph
        # (thousands of dicts) to the cyclic garbage collector instead of freeing it.
        adjacency = self.graph.adj
        for k, (a, b) in enumerate(itertools.pairwise(leaves)):
            points.append(cast(Point, adjacency[a][b]["portal"]))
            if k < len(leaves) - 2:
                points.append(self.centre(b))
        points.append(goal)
        return points

    def portals(self, leaves: list[int], inset: float = PORTAL_INSET) -> list[tuple[Point, Point]]:
        """The shared edge stretches crossed along a leaf sequence, each as its ``(left,
        right)`` end points seen in the direction of travel, pulled ``inset`` cells in from
        the stretch's ends (so that a path through them keeps off the corners)."""
        out: list[tuple[Point, Point]] = []
        for a, b in itertools.pairwise(leaves):
            ax0, ay0, sa = int(self.x0[a]), int(self.y0[a]), int(self.size[a])
            bx0, by0, sb = int(self.x0[b]), int(self.y0[b]), int(self.size[b])
            if ax0 + sa == bx0 or bx0 + sb == ax0:  # side by side along x
                x = float(bx0 if ax0 + sa == bx0 else ax0)
                lo = max(ay0, by0) + inset
                hi = min(ay0 + sa, by0 + sb) - inset
                # moving +x, the left hand is +y
                out.append(((x, hi), (x, lo)) if ax0 < bx0 else ((x, lo), (x, hi)))
            else:  # one above the other
                y = float(by0 if ay0 + sa == by0 else ay0)
                lo = max(ax0, bx0) + inset
                hi = min(ax0 + sa, bx0 + sb) - inset
                # moving +y, the left hand is -x
                out.append(((lo, y), (hi, y)) if ay0 < by0 else ((hi, y), (lo, y)))
        return out

    def taut_path(self, start: Point, goal: Point) -> list[Point] | None:
        """The shortest path from ``start`` to ``goal`` inside the corridor of leaves that
        the graph search picks (the funnel algorithm over the corridor's portals), or None
        when no path exists. Its corners are portal end points."""
        leaves = self.leaf_path(self.leaf_at(*start), self.leaf_at(*goal))
        if leaves is None:
            return None
        return funnel(start, goal, self.portals(leaves))


def _astar(
    edges: LeafEdges, centres: tuple[list[float], list[float]], source: int, target: int
) -> list[int]:
    """The leaf path networkx's ``astar_path`` finds from ``source`` to ``target`` (which
    must be connected), with the straight line between leaf centres as heuristic: the same
    algorithm step for step, the same queue entries and tie-breaking counter, so the same
    path; it reads the neighbours straight from the edge arrays instead of through the
    graph's rows (the search was mostly that overhead)."""
    cx, cy = centres
    gx, gy = cx[target], cy[target]
    start, other, edge, weight = edges.start, edges.other, edges.edge, edges.weight
    counter = itertools.count()
    queue: list[tuple[float, int, int, float, int | None]] = [
        (0, next(counter), source, 0, None)
    ]
    enqueued: dict[int, tuple[float, float]] = {}
    explored: dict[int, int | None] = {}
    while queue:
        _, _, node, dist, parent = heapq.heappop(queue)
        if node == target:
            path = [node]
            back = parent
            while back is not None:
                path.append(back)
                back = explored[back]
            path.reverse()
            return path
        if node in explored:
            if explored[node] is None:  # the start keeps its own (missing) parent
                continue
            if enqueued[node][0] < dist:  # a better way was queued after this one
                continue
        explored[node] = parent
        for pos in range(start[node], start[node + 1]):
            neighbour = other[pos]
            cost = dist + weight[edge[pos]]
            if neighbour in enqueued:
                queued, h = enqueued[neighbour]
                if queued <= cost:
                    continue
            else:
                h = math.hypot(cx[neighbour] - gx, cy[neighbour] - gy)
            enqueued[neighbour] = cost, h
            heapq.heappush(queue, (cost + h, next(counter), neighbour, cost, node))
    raise ValueError(f"leaf {target} cannot be reached from leaf {source}")


def _cross(o: Point, a: Point, b: Point) -> float:
    """z of (a - o) x (b - o): positive when b is to the left of o -> a."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def funnel(start: Point, goal: Point, portals: list[tuple[Point, Point]]) -> list[Point]:
    """Shortest path from ``start`` to ``goal`` through a sequence of portals (each a
    ``(left, right)`` segment seen in the direction of travel), by the funnel algorithm:
    the apex keeps the narrowest wedge that sees every next portal, and a corner becomes a
    waypoint when the wedge closes over it."""
    gates = [(start, start), *portals, (goal, goal)]
    path: list[Point] = [start]
    apex = left = right = start
    apex_i = left_i = right_i = 0
    i = 1
    while i < len(gates):
        new_left, new_right = gates[i]
        # tighten the right side when the new right point is left of (inside) it
        if _cross(apex, right, new_right) >= 0.0:
            if apex == right or _cross(apex, left, new_right) < 0.0:
                right, right_i = new_right, i
            else:  # the right side crossed the left one: the left corner is a waypoint
                path.append(left)
                apex, apex_i = left, left_i
                right, right_i = apex, apex_i
                i = apex_i + 1
                continue
        if _cross(apex, left, new_left) <= 0.0:
            if apex == left or _cross(apex, right, new_left) > 0.0:
                left, left_i = new_left, i
            else:  # the left side crossed the right one: the right corner is a waypoint
                path.append(right)
                apex, apex_i = right, right_i
                left, left_i = apex, apex_i
                i = apex_i + 1
                continue
        i += 1
    if path[-1] != goal:
        path.append(goal)
    return path


def _pow2_floor(n: int) -> int:
    return 1 << (n.bit_length() - 1)


def decompose(blocked: BoolArray, *, min_leaf: int = 1, max_leaf: int | None = None) -> QuadTree:
    """Quad-tree decomposition of ``blocked`` (``[ix, iy]``, True = blocked).

    ``min_leaf`` (a power of two, default 1 cell) is the smallest square: a mixed square of
    that size becomes a blocked leaf. ``max_leaf`` (a power of two, or None for no limit)
    caps the side of free leaves; smaller leaves cost more graph nodes but keep leaf
    centres closer to the shortest route, which helps the smoothed path.
    """
    grid = np.asarray(blocked, dtype=np.bool_)
    if grid.ndim != 2 or grid.shape[0] < 1 or grid.shape[1] < 1:
        raise ValueError(f"blocked must be a non-empty 2-D array, got shape {grid.shape}")
    if min_leaf < 1 or min_leaf & (min_leaf - 1):
        raise ValueError(f"min_leaf must be a power of two >= 1, got {min_leaf!r}")
    if max_leaf is not None and (max_leaf < min_leaf or max_leaf & (max_leaf - 1)):
        raise ValueError(f"max_leaf must be a power of two >= min_leaf, got {max_leaf!r}")
    nx_, ny_ = grid.shape
    n = 1 << max(0, (max(nx_, ny_) - 1).bit_length())
    side = n if max_leaf is None else min(n, _pow2_floor(max_leaf))
    side = max(side, min_leaf)
    # Padded with blocked cells to whole top-level squares only: squares wholly outside
    # the map would all be blocked leaves, so the free leaves (and their order) are the
    # same as on a power-of-two square, at a fraction of the cells for a capped leaf size.
    px, py = -(-nx_ // side) * side, -(-ny_ // side) * side
    padded = np.ones((px, py), dtype=np.bool_)
    padded[:nx_, :ny_] = grid
    sat = np.zeros((px + 1, py + 1), dtype=np.int64)
    sat[1:, 1:] = padded.cumsum(axis=0).cumsum(axis=1)

    starts_x = np.arange(0, px, side, dtype=np.int64)
    starts_y = np.arange(0, py, side, dtype=np.int64)
    xs = np.repeat(starts_x, starts_y.size)
    ys = np.tile(starts_y, starts_x.size)
    leaf_x: list[IntArray] = []
    leaf_y: list[IntArray] = []
    leaf_s: list[IntArray] = []
    blocked_leaves = 0
    while xs.size:
        total = sat[xs + side, ys + side] - sat[xs, ys + side] - sat[xs + side, ys] + sat[xs, ys]
        free = total == 0
        full = total == side * side
        mixed = ~(free | full)
        leaf_x.append(xs[free])
        leaf_y.append(ys[free])
        leaf_s.append(np.full(int(free.sum()), side, dtype=np.int64))
        blocked_leaves += int(full.sum())
        if side <= min_leaf:
            blocked_leaves += int(mixed.sum())
            break
        mx, my = xs[mixed], ys[mixed]
        side //= 2
        xs = np.concatenate([mx, mx + side, mx, mx + side])
        ys = np.concatenate([my, my, my + side, my + side])

    x0 = np.concatenate(leaf_x) if leaf_x else np.zeros(0, dtype=np.int64)
    y0 = np.concatenate(leaf_y) if leaf_y else np.zeros(0, dtype=np.int64)
    size = np.concatenate(leaf_s) if leaf_s else np.zeros(0, dtype=np.int64)
    label = _label_cells((px, py), x0, y0, size)
    graph, component, edges = _leaf_graph(label, x0, y0, size)
    return QuadTree(
        shape=(int(nx_), int(ny_)),
        x0=x0,
        y0=y0,
        size=size,
        blocked_leaves=blocked_leaves,
        label=label[:nx_, :ny_].copy(),
        component=component,
        graph=graph,
        edges=edges,
    )


def _label_cells(
    shape: tuple[int, int], x0: IntArray, y0: IntArray, size: IntArray
) -> IntArray:
    """Leaf id of every cell of the padded map (-1 outside free leaves), filled one leaf
    size at a time with broadcast index arrays."""
    label = np.full(shape, -1, dtype=np.int64)
    ids = np.arange(size.size, dtype=np.int64)
    for side in np.unique(size).tolist():
        sel = size == side
        offs = np.arange(side, dtype=np.int64)
        xi = x0[sel][:, None, None] + offs[None, :, None]
        yi = y0[sel][:, None, None] + offs[None, None, :]
        label[xi, yi] = ids[sel][:, None, None]
    return label


def _adjacent_pairs(first: IntArray, second: IntArray) -> tuple[IntArray, IntArray]:
    """Distinct leaf pairs (a, b) with a cell of a next to a cell of b along one axis,
    sorted by a, then b."""
    if kernels.COMPILED:  # the compiled twin, the same pairs (refagent.brain.kernels)
        pairs: tuple[IntArray, IntArray] = kernels.compiled_kernels.adjacent_pairs(first, second)
        return pairs
    both = (first >= 0) & (second >= 0) & (first != second)
    a = first[both]
    b = second[both]
    count = int(max(a.max(initial=-1), b.max(initial=-1))) + 1
    keys = np.unique(a * count + b)
    return keys // max(count, 1), keys % max(count, 1)


def _leaf_graph(
    label: IntArray, x0: IntArray, y0: IntArray, size: IntArray
) -> tuple[Any, IntArray, LeafEdges]:
    """The networkx graph of free leaves, the component id of each leaf and the graph's
    edge lists."""
    ha, hb = _adjacent_pairs(label[:-1, :], label[1:, :])  # a left of b
    va, vb = _adjacent_pairs(label[:, :-1], label[:, 1:])  # a below b
    x1 = x0 + size
    y1 = y0 + size
    # portal: midpoint of the shared stretch of boundary
    h_px = x0[hb].astype(np.float64)
    h_py = 0.5 * (np.maximum(y0[ha], y0[hb]) + np.minimum(y1[ha], y1[hb]))
    v_px = 0.5 * (np.maximum(x0[va], x0[vb]) + np.minimum(x1[va], x1[vb]))
    v_py = y0[vb].astype(np.float64)
    a = np.concatenate([ha, va])
    b = np.concatenate([hb, vb])
    px: FloatArray = np.concatenate([h_px, v_px])
    py: FloatArray = np.concatenate([h_py, v_py])
    cx = x0 + 0.5 * size
    cy = y0 + 0.5 * size
    weight = np.hypot(cx[a] - px, cy[a] - py) + np.hypot(cx[b] - px, cy[b] - py)

    graph = nx.Graph()
    # networkx's documented dict-of-dict-of-dict layout (node -> neighbour -> edge data),
    # with each node's row built when first asked for: a search reads the rows of the
    # few leaves it expands (about one in twenty, measured on the robots' maps), and the
    # planner rebuilds this graph each time the map changes.
    edges = LeafEdges.build(size.size, a, b, weight)
    graph._adj = _LazyAdjacency(edges, px, py)
    graph._node = _LazyNodes(size.size)
    return graph, _components(size.size, a, b), edges


class _LazyRows(dict[int, Any]):
    """A dict of the keys ``0 .. n - 1`` whose values are made on first access.

    Indexing and ``get`` make the one value asked for, and membership answers without
    making any; every other way of looking at the whole (length, iteration, views,
    copies, comparison) or of changing it first makes them all, so that to anything but
    indexing it is the complete dict.
    """

    def __init__(self, n: int) -> None:
        super().__init__()
        self._n = n
        self._complete = n == 0

    def _make(self, key: int) -> Any:
        raise NotImplementedError

    def _index(self, key: object) -> int | None:
        """The key as a node id that may still be made, else None."""
        try:
            k = operator.index(key)  # type: ignore[arg-type]
        except TypeError:
            return None
        return k if 0 <= k < self._n and not self._complete else None

    def __missing__(self, key: Any) -> Any:
        k = self._index(key)
        if k is None:
            raise KeyError(key)
        value = self._make(k)
        dict.__setitem__(self, k, value)
        return value

    def _fill(self) -> None:
        """Make every value, keeping the keys in order ``0 .. n - 1`` whatever the order
        they were first asked for in (so iteration, and networkx's edge order with it,
        is as for an eagerly filled dict)."""
        if not self._complete:
            made = dict(dict.items(self))
            dict.clear(self)
            for key in range(self._n):
                dict.__setitem__(self, key, made[key] if key in made else self._make(key))
            self._complete = True

    def __contains__(self, key: object) -> bool:
        return dict.__contains__(self, key) or self._index(key) is not None

    def get(self, key: Any, default: Any = None) -> Any:
        return self[key] if key in self else default  # noqa: SIM401 (self.get is this)

    __hash__ = None  # a dict, so unhashable (the __eq__ set below does not imply it)

    def clear(self) -> None:
        dict.clear(self)
        self._complete = True

    def __reduce__(self) -> tuple[type[dict[int, Any]], tuple[dict[int, Any]]]:
        return (dict, (self.copy(),))  # pickled and copied as the complete, plain dict


def _filled_first(name: str) -> Any:
    """The dict method ``name``, run after every value of the `_LazyRows` is made."""
    method = getattr(dict, name)

    def call(self: _LazyRows, *args: Any, **kwargs: Any) -> Any:
        self._fill()
        return method(self, *args, **kwargs)

    call.__name__ = call.__qualname__ = name
    return call


# every way of looking at the whole, and every change by hand (after which the rows are
# an ordinary dict); indexing, membership and `get` stay lazy
for _name in (
    "__len__",
    "__iter__",
    "keys",
    "values",
    "items",
    "copy",
    "__eq__",
    "__repr__",
    "__setitem__",
    "__delitem__",
    "pop",
    "popitem",
    "setdefault",
    "update",
):
    setattr(_LazyRows, _name, _filled_first(_name))


class _LazyNodes(_LazyRows):
    """The node attribute dicts: empty, one per leaf."""

    def _make(self, key: int) -> dict[str, Any]:
        return {}


@dataclass(frozen=True)
class LeafEdges:
    """The leaf graph's adjacency as flat lists: the neighbours of leaf ``k`` are
    ``other[start[k]:start[k + 1]]``, in edge order, over the edges ``edge[...]`` of
    length ``weight[e]``, shared by the graph's rows and the search (`_astar`)."""

    start: list[int]
    other: list[int]
    edge: list[int]
    weight: list[float]

    @classmethod
    def build(cls, n: int, a: IntArray, b: IntArray, weight: FloatArray) -> LeafEdges:
        """From the edges ``a[e] - b[e]`` of ``n`` leaves."""
        # both ends of each edge, edge by edge, sorted stably by node: a row lists its
        # neighbours in edge order, as adding the edges one by one would (the order
        # decides between equally good paths in a search)
        ends = np.column_stack((a, b)).ravel()
        order = np.argsort(ends, kind="stable")
        return cls(
            np.searchsorted(ends[order], np.arange(n + 1)).tolist(),
            np.column_stack((b, a)).ravel()[order].tolist(),
            np.repeat(np.arange(a.size), 2)[order].tolist(),
            weight.tolist(),
        )


class _LazyAdjacency(_LazyRows):
    """Each leaf's neighbours and the data of the edges to them, from the edge lists.
    The two rows of an edge share one data dict, as networkx keeps it."""

    def __init__(self, edges: LeafEdges, px: FloatArray, py: FloatArray) -> None:
        super().__init__(len(edges.start) - 1)
        self._edges = edges
        self._px = px.tolist()
        self._py = py.tolist()
        self._data: list[dict[str, Any] | None] = [None] * len(edges.weight)

    def _make(self, key: int) -> dict[int, dict[str, Any]]:
        row: dict[int, dict[str, Any]] = {}
        data = self._data
        edges = self._edges
        for pos in range(edges.start[key], edges.start[key + 1]):
            e = edges.edge[pos]
            d = data[e]
            if d is None:
                d = data[e] = {"weight": edges.weight[e], "portal": (self._px[e], self._py[e])}
            row[edges.other[pos]] = d
        return row


def _components(n: int, a: IntArray, b: IntArray) -> IntArray:
    """Connected-component ids (0, 1, ... in order of each component's smallest node) of
    ``n`` nodes joined by the undirected edges ``a[k] - b[k]``.

    Vectorised union-find: every edge hooks the larger of its two roots under the smaller,
    then pointer jumping flattens the forest; repeated until every edge joins one root.
    A handful of numpy passes instead of a breadth-first search in Python, which cost as
    much as the rest of the decomposition.
    """
    if kernels.COMPILED:  # the compiled twin, the same ids (refagent.brain.kernels)
        ids: IntArray = kernels.compiled_kernels.components(n, a, b)
        return ids
    parent = np.arange(n, dtype=np.int64)
    while True:
        ra, rb = parent[a], parent[b]
        apart = ra != rb
        if not apart.any():
            break
        lo, hi = np.minimum(ra[apart], rb[apart]), np.maximum(ra[apart], rb[apart])
        np.minimum.at(parent, hi, lo)  # pointers only ever go to smaller ids: no cycles
        while True:
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand
    _, ids = np.unique(parent, return_inverse=True)
    return ids.astype(np.int64)
