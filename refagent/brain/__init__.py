"""Robot brain, mapping and planning layer: the sonar occupancy grid, spatial entropy and
the quad-tree path planner. numpy and networkx, with compiled twins of the measured hot
spots where numba is installed (refagent.brain.kernels); no simulator imports."""

from refagent.brain.entropy import (
    BOX_CELLS,
    MIN_KNOWN_SHARE,
    EntropyReading,
    binary_entropy,
    box_entropy,
    entropy_box,
    spatial_entropy,
    spatial_entropy_reading,
)
from refagent.brain.grid import CellState, GridConfig, OccupancyGrid
from refagent.brain.planner import (
    Planner,
    PlannerConfig,
    grid_astar,
    path_length,
    plan_on_blocked,
    smooth_path,
)
from refagent.brain.quadtree import QuadTree, decompose
from refagent.brain.raster import disk_offsets, inflate, segment_cells, segment_is_free

__all__ = [
    "BOX_CELLS",
    "MIN_KNOWN_SHARE",
    "CellState",
    "EntropyReading",
    "GridConfig",
    "OccupancyGrid",
    "Planner",
    "PlannerConfig",
    "QuadTree",
    "binary_entropy",
    "box_entropy",
    "decompose",
    "disk_offsets",
    "entropy_box",
    "grid_astar",
    "inflate",
    "path_length",
    "plan_on_blocked",
    "segment_cells",
    "segment_is_free",
    "smooth_path",
    "spatial_entropy",
    "spatial_entropy_reading",
]
