"""Raster geometry: the separable disk inflation against its definition."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from refagent.brain.raster import disk_offsets, inflate


def _inflate_by_definition(occ: np.ndarray, radius_cells: float) -> np.ndarray:
    """Blocked where some offset of the disk lands on an occupied cell: one loop over
    the disk's offsets and the map's cells, slow and plainly right."""
    nx, ny = occ.shape
    out = np.zeros_like(occ)
    for i in range(nx):
        for j in range(ny):
            out[i, j] = any(
                0 <= i + di < nx and 0 <= j + dj < ny and occ[i + di, j + dj]
                for di, dj in disk_offsets(radius_cells)
            )
    return out


@settings(max_examples=150, deadline=None)
@given(
    occ=arrays(np.bool_, st.tuples(st.integers(1, 14), st.integers(1, 14))),
    radius=st.floats(0.0, 9.0, allow_nan=False),
)
def test_inflate_equals_its_definition(occ: np.ndarray, radius: float) -> None:
    got = inflate(occ, radius)
    assert got.dtype == np.bool_ and got.shape == occ.shape
    assert np.array_equal(got, _inflate_by_definition(occ, radius))


def test_inflate_leaves_its_input_alone() -> None:
    occ = np.zeros((9, 7), dtype=np.bool_)
    occ[4, 3] = True
    before = occ.copy()
    out = inflate(occ, 2.0)
    assert np.array_equal(occ, before)
    assert out[4, 1] and out[2, 3] and not out[4, 0] and not out[0, 0]
