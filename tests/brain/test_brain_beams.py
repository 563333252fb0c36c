"""The precomputed-cone sonar fusion gives the same map as the exact one."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from refagent.brain import GridConfig, OccupancyGrid


def _cells(grid: OccupancyGrid) -> dict[tuple[int, int], float]:
    lo = grid.logodds
    ix, iy = np.nonzero(lo)
    return {
        grid.index_to_cell(int(a), int(b)): round(float(lo[a, b]), 9)
        for a, b in zip(ix, iy, strict=True)
    }


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(-3, 3),
    y=st.floats(-3, 3),
    theta=st.floats(-math.pi, math.pi),
    ranges=st.lists(st.one_of(st.none(), st.floats(0.0, 6.0)), min_size=16, max_size=16),
    offset=st.sampled_from([0.0, 0.15]),
    clear=st.sampled_from([None, 3.0]),
)
def test_templated_fusion_equals_exact(
    x: float,
    y: float,
    theta: float,
    ranges: list[float | None],
    offset: float,
    clear: float | None,
) -> None:
    angles = [
        math.radians(a)
        for a in (90, 50, 30, 10, -10, -30, -50, -90, -90, -130, -150, -170, 170, 150, 130, 90)
    ]
    maps = []
    for quantized in (False, True):
        grid = OccupancyGrid(
            GridConfig(quantized_beams=quantized, sonar_offset=offset, free_clear_range=clear)
        )
        grid.update_sonar((x, y, theta), angles, ranges, 5.0)
        grid.update_sonar((x + 0.3, y - 0.2, theta + 0.4), angles, ranges, 5.0)
        maps.append(_cells(grid))
    assert maps[0] == maps[1]
