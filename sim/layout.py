"""Arena layouts as data files, and their loader.

A layout is a YAML (or JSON) file: the arena size, interior walls as centre-line
segments with door gaps, rectangular obstacles, feature markers and spawn regions.
The boundary walls are implied by the size: free space is the open box
[0, width] x [0, height]. Coordinates are metres in the world (objective) frame.

Loading validates a file twice. First against ``LAYOUT_SCHEMA`` (shapes and types),
then against geometry: doors lie inside their wall, everything lies inside the arena,
feature ids are unique, markers sit where a robot can stand, spawn regions are mostly
free, and all free space is one region a robot of the default size can travel
(on a 5 cm grid). Every failure raises ``LayoutError`` naming the file, the key and
what is wrong.

Built-in layouts live in ``sim/layouts/<name>.yaml``; ``load_layout`` takes such a
name or the path of a file of one's own.
"""

from __future__ import annotations

import json
from collections import deque
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from jsonschema import Draft202012Validator
from numpy.typing import NDArray

from .geometry import (
    FloatArray,
    clearance,
    polygon_diagonals,
    polygon_edges,
    rect_polygon,
    segment_polygon,
)

__all__ = [
    "GRID_RESOLUTION",
    "LAYOUT_DIR",
    "LAYOUT_SCHEMA",
    "ROBOT_RADIUS",
    "Door",
    "Feature",
    "Layout",
    "LayoutError",
    "layout_names",
    "load_layout",
]

LAYOUT_DIR = Path(__file__).resolve().parent / "layouts"
"""Directory of the built-in layout files."""

ROBOT_RADIUS = 0.2
"""Radius (m) of the default robot body: a Pioneer DX2 is about 0.40 m wide."""

GRID_RESOLUTION = 0.05
"""Cell size (m) of the free-space grid used for validation and random placement."""

_MIN_POCKET_AREA = 0.02  # m^2: grid specks this small are discretisation, not rooms
_MIN_SPAWN_FREE_SHARE = 0.5

_POINT = {
    "type": "array",
    "items": {"type": "number"},
    "minItems": 2,
    "maxItems": 2,
}

LAYOUT_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "Arena layout",
    "type": "object",
    "additionalProperties": False,
    "required": ["name", "size", "walls", "features", "spawn"],
    "properties": {
        "name": {"type": "string", "pattern": "^[A-Za-z0-9_-]{1,64}$"},
        "description": {"type": "string"},
        "size": {
            "type": "array",
            "items": {"type": "number", "exclusiveMinimum": 0, "maximum": 100},
            "minItems": 2,
            "maxItems": 2,
        },
        "wall_thickness": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
        "walls": {
            "type": "array",
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["from", "to"],
                "properties": {
                    "from": _POINT,
                    "to": _POINT,
                    "doors": {
                        "type": "array",
                        "items": {
                            "type": "object",
                            "additionalProperties": False,
                            "required": ["at", "width"],
                            "properties": {
                                "at": {"type": "number", "exclusiveMinimum": 0},
                                "width": {"type": "number", "exclusiveMinimum": 0},
                            },
                        },
                    },
                },
            },
        },
        "obstacles": {
            "type": "array",
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["min", "max"],
                "properties": {"min": _POINT, "max": _POINT},
            },
        },
        "features": {
            "type": "array",
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["id", "at"],
                "properties": {
                    "id": {"type": "integer", "minimum": 0, "maximum": 2147483647},
                    "at": _POINT,
                    "kind": {"enum": ["doorway", "junction", "entrance", "corridor", "landmark"]},
                },
            },
        },
        "spawn": {
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["min", "max"],
                "properties": {"min": _POINT, "max": _POINT},
            },
        },
    },
}

_VALIDATOR = Draft202012Validator(LAYOUT_SCHEMA)


class LayoutError(ValueError):
    """A layout file is missing, unreadable, or breaks the schema or the geometry rules."""


@dataclass(frozen=True)
class Feature:
    """An environment feature marker: its fiducial id, world position and kind."""

    id: int
    x: float
    y: float
    kind: str


@dataclass(frozen=True)
class Door:
    """A door gap in a wall: the centre-line segment the gap spans (world frame)."""

    x0: float
    y0: float
    x1: float
    y1: float


@dataclass(frozen=True, eq=False)
class Layout:
    """A validated arena: geometry for physics, sensors, rendering and placement.

    ``solids`` are CCW quadrilaterals (boundary, wall pieces, obstacles). ``edge_a``/
    ``edge_b`` are their edges and ``sight_a``/``sight_b`` the diagonals of the interior
    solids (all but the boundary), for the sensors. ``clearance_grid[i, j]`` is the
    distance from the centre of the grid cell at column i, row j to the nearest solid;
    ``reachable`` marks the cells a robot of ``ROBOT_RADIUS`` can reach.
    """

    name: str
    source: Path
    width: float
    height: float
    wall_thickness: float
    description: str
    walls: tuple[tuple[float, float, float, float], ...]
    doors: tuple[Door, ...]
    obstacles: tuple[tuple[float, float, float, float], ...]
    features: tuple[Feature, ...]
    spawn: tuple[tuple[float, float, float, float], ...]
    solids: tuple[FloatArray, ...] = field(repr=False)
    edge_a: FloatArray = field(repr=False)
    edge_b: FloatArray = field(repr=False)
    sight_a: FloatArray = field(repr=False)
    sight_b: FloatArray = field(repr=False)
    clearance_grid: FloatArray = field(repr=False)
    reachable: NDArray[np.bool_] = field(repr=False)

    def clearance_at(self, points: FloatArray) -> FloatArray:
        """Exact distance from each (N, 2) world point to the nearest solid (0 inside)."""
        return clearance(np.asarray(points, dtype=np.float64).reshape(-1, 2), list(self.solids))

    def feature_positions(self) -> FloatArray:
        """(F, 2) world positions of the feature markers, in file order."""
        if not self.features:
            return np.zeros((0, 2))
        return np.array([[f.x, f.y] for f in self.features], dtype=np.float64)

    def sample_free_point(
        self, rng: np.random.Generator, radius: float = ROBOT_RADIUS, tries: int = 1000
    ) -> tuple[float, float]:
        """A point of a spawn region where a body of ``radius`` fits, drawn from ``rng``.

        Regions are chosen in proportion to their area; the draw is rejected and redone
        until the exact clearance at the point is at least ``radius``.
        """
        areas = np.array([(x1 - x0) * (y1 - y0) for x0, y0, x1, y1 in self.spawn])
        weights = areas / areas.sum()
        for _ in range(tries):
            k = int(rng.choice(len(self.spawn), p=weights))
            x0, y0, x1, y1 = self.spawn[k]
            x = float(rng.uniform(x0, x1))
            y = float(rng.uniform(y0, y1))
            if self.clearance_at(np.array([[x, y]]))[0] >= radius:
                return x, y
        raise LayoutError(f"{self.source}: no free point found in the spawn regions")


def layout_names() -> list[str]:
    """Names of the built-in layouts (files under ``LAYOUT_DIR``)."""
    names = {p.stem for ext in ("*.yaml", "*.yml", "*.json") for p in LAYOUT_DIR.glob(ext)}
    return sorted(names)


def load_layout(name_or_path: str | Path) -> Layout:
    """Load and validate a layout, by built-in name (``"office_11"``) or by file path.

    Raises LayoutError, naming the file and the offending key, for a missing file, bad
    YAML/JSON, a schema violation or a geometry violation. Results are cached per file
    and modification time.
    """
    path = _resolve(name_or_path)
    try:
        mtime = path.stat().st_mtime_ns
    except OSError as exc:
        raise LayoutError(f"{path}: cannot read layout file: {exc}") from exc
    return _load_cached(str(path), mtime)


def _resolve(name_or_path: str | Path) -> Path:
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml", ".json") or candidate.exists():
        if not candidate.exists():
            raise LayoutError(f"{candidate}: layout file not found")
        return candidate.resolve()
    for ext in (".yaml", ".yml", ".json"):
        built_in = LAYOUT_DIR / f"{name_or_path}{ext}"
        if built_in.exists():
            return built_in
    raise LayoutError(
        f"unknown layout {str(name_or_path)!r}: not a file, and not one of {layout_names()}"
    )


@cache
def _load_cached(path_text: str, mtime: int) -> Layout:
    del mtime  # part of the cache key only: an edited file is loaded afresh
    path = Path(path_text)
    try:
        text = path.read_text(encoding="utf-8")
        data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    except (OSError, UnicodeDecodeError, yaml.YAMLError, json.JSONDecodeError) as exc:
        raise LayoutError(f"{path}: cannot parse layout file: {exc}") from exc
    errors = sorted(_VALIDATOR.iter_errors(data), key=lambda e: list(e.absolute_path))
    if errors:
        err = errors[0]
        raise LayoutError(f"{path}: {_key(list(err.absolute_path))}: {err.message}")
    return _build(path, data)


def _key(parts: list[str | int]) -> str:
    text = ""
    for part in parts:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(top level)"


def _fail(path: Path, key: str, what: str) -> LayoutError:
    return LayoutError(f"{path}: {key}: {what}")


def _build(path: Path, data: dict[str, Any]) -> Layout:
    width, height = (float(v) for v in data["size"])
    thickness = float(data.get("wall_thickness", 0.1))
    half = thickness / 2.0
    eps = 1e-9

    def inside(key: str, pt: list[float]) -> None:
        x, y = pt
        if not (-eps <= x <= width + eps and -eps <= y <= height + eps):
            raise _fail(path, key, f"point ({x}, {y}) lies outside the {width} x {height} arena")

    solids: list[FloatArray] = [
        rect_polygon(-thickness, -thickness, width + thickness, 0.0),
        rect_polygon(-thickness, height, width + thickness, height + thickness),
        rect_polygon(-thickness, 0.0, 0.0, height),
        rect_polygon(width, 0.0, width + thickness, height),
    ]
    walls: list[tuple[float, float, float, float]] = []
    doors: list[Door] = []
    for i, wall in enumerate(data["walls"]):
        a, b = wall["from"], wall["to"]
        inside(f"walls[{i}].from", a)
        inside(f"walls[{i}].to", b)
        length = float(np.hypot(b[0] - a[0], b[1] - a[1]))
        if length < thickness:
            raise _fail(path, f"walls[{i}]", f"wall is {length:.3f} m long, shorter than thick")
        walls.append((a[0], a[1], b[0], b[1]))
        ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
        gaps = sorted(
            (float(d["at"]) - d["width"] / 2.0, float(d["at"]) + d["width"] / 2.0, j)
            for j, d in enumerate(wall.get("doors", []))
        )
        cursor = 0.0
        for lo, hi, j in gaps:
            if lo < cursor - eps or hi > length + eps:
                raise _fail(
                    path,
                    f"walls[{i}].doors[{j}]",
                    f"door spans {lo:.3f}..{hi:.3f} m along the wall, which must lie within "
                    f"0..{length:.3f} m and not overlap another door",
                )
            doors.append(Door(a[0] + ux * lo, a[1] + uy * lo, a[0] + ux * hi, a[1] + uy * hi))
            if lo - cursor > eps:
                solids.append(
                    segment_polygon(
                        (a[0] + ux * cursor, a[1] + uy * cursor),
                        (a[0] + ux * lo, a[1] + uy * lo),
                        half,
                        extend_a=cursor == 0.0,
                        extend_b=False,
                    )
                )
            cursor = hi
        if length - cursor > eps:
            solids.append(
                segment_polygon(
                    (a[0] + ux * cursor, a[1] + uy * cursor),
                    (b[0], b[1]),
                    half,
                    extend_a=cursor == 0.0,
                    extend_b=True,
                )
            )
    obstacles: list[tuple[float, float, float, float]] = []
    for i, obs in enumerate(data.get("obstacles", [])):
        (x0, y0), (x1, y1) = obs["min"], obs["max"]
        inside(f"obstacles[{i}].min", obs["min"])
        inside(f"obstacles[{i}].max", obs["max"])
        if not (x1 > x0 and y1 > y0):
            raise _fail(path, f"obstacles[{i}]", "max must exceed min on both axes")
        obstacles.append((x0, y0, x1, y1))
        solids.append(rect_polygon(x0, y0, x1, y1))

    # Free space on a grid of cell centres, at robot size.
    nx = round(width / GRID_RESOLUTION)
    ny = round(height / GRID_RESOLUTION)
    xs = (np.arange(nx) + 0.5) * (width / nx)
    ys = (np.arange(ny) + 0.5) * (height / ny)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    grid = clearance(np.column_stack([gx.ravel(), gy.ravel()]), solids).reshape(nx, ny)
    free = grid >= ROBOT_RADIUS
    if not free.any():
        raise _fail(path, "walls", "no free space is left for a robot")
    reachable = _largest_component(free)
    pocket = free & ~reachable
    cell_area = (width / nx) * (height / ny)
    if pocket.sum() * cell_area > _MIN_POCKET_AREA:
        ix, iy = np.argwhere(pocket)[0]
        raise _fail(
            path,
            "walls",
            f"free space near ({xs[ix]:.2f}, {ys[iy]:.2f}) ({pocket.sum() * cell_area:.2f} m^2)"
            f" cannot be reached from the rest by a robot of radius {ROBOT_RADIUS} m",
        )

    features: list[Feature] = []
    seen: dict[int, int] = {}
    for i, feat in enumerate(data["features"]):
        fid = int(feat["id"])
        if fid in seen:
            raise _fail(
                path, f"features[{i}].id", f"id {fid} is already used by features[{seen[fid]}]"
            )
        seen[fid] = i
        inside(f"features[{i}].at", feat["at"])
        fx, fy = (float(v) for v in feat["at"])
        room = float(clearance(np.array([[fx, fy]]), solids)[0])
        if room < ROBOT_RADIUS:
            raise _fail(
                path,
                f"features[{i}].at",
                f"marker at ({fx}, {fy}) is {room:.3f} m from a wall or obstacle; a robot "
                f"must be able to stand there (at least {ROBOT_RADIUS} m)",
            )
        features.append(Feature(fid, fx, fy, str(feat.get("kind", "landmark"))))

    spawn: list[tuple[float, float, float, float]] = []
    for i, region in enumerate(data["spawn"]):
        (x0, y0), (x1, y1) = region["min"], region["max"]
        inside(f"spawn[{i}].min", region["min"])
        inside(f"spawn[{i}].max", region["max"])
        if not (x1 > x0 and y1 > y0):
            raise _fail(path, f"spawn[{i}]", "max must exceed min on both axes")
        cells = (gx >= x0) & (gx <= x1) & (gy >= y0) & (gy <= y1)
        share = float(reachable[cells].mean()) if cells.any() else 0.0
        if share < _MIN_SPAWN_FREE_SHARE:
            raise _fail(
                path,
                f"spawn[{i}]",
                f"only {share:.0%} of the region is reachable free space at robot radius "
                f"{ROBOT_RADIUS} m (at least {_MIN_SPAWN_FREE_SHARE:.0%} required)",
            )
        spawn.append((x0, y0, x1, y1))

    edge_a, edge_b = polygon_edges(solids)
    # The boundary (solids[:4]) cannot cross a segment between two points of the
    # arena's box, so only the interior solids take part in line-of-sight tests.
    sight_a, sight_b = polygon_diagonals(solids[4:])
    # Layouts are cached and shared between worlds: freeze their arrays.
    for array in (*solids, edge_a, edge_b, sight_a, sight_b, grid, reachable):
        array.flags.writeable = False
    return Layout(
        name=str(data["name"]),
        source=path,
        width=width,
        height=height,
        wall_thickness=thickness,
        description=str(data.get("description", "")),
        walls=tuple(walls),
        doors=tuple(doors),
        obstacles=tuple(obstacles),
        features=tuple(features),
        spawn=tuple(spawn),
        solids=tuple(solids),
        edge_a=edge_a,
        edge_b=edge_b,
        sight_a=sight_a,
        sight_b=sight_b,
        clearance_grid=grid,
        reachable=reachable,
    )


def _largest_component(free: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The largest 4-connected component of the free cells (breadth-first search)."""
    nx, ny = free.shape
    label = np.zeros(free.shape, dtype=np.int32)
    flat_free = free.ravel()
    flat_label = label.ravel()
    best_label, best_size, current = 0, 0, 0
    for start in np.flatnonzero(flat_free):
        if flat_label[start]:
            continue
        current += 1
        flat_label[start] = current
        queue = deque([int(start)])
        size = 0
        while queue:
            cell = queue.popleft()
            size += 1
            i, j = divmod(cell, ny)
            for ni, nj in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)):
                if 0 <= ni < nx and 0 <= nj < ny:
                    n = ni * ny + nj
                    if flat_free[n] and not flat_label[n]:
                        flat_label[n] = current
                        queue.append(n)
        if size > best_size:
            best_label, best_size = current, size
    result: NDArray[np.bool_] = label == best_label
    return result
