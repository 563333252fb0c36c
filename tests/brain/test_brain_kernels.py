"""The compiled kernels (numba, the `fast` extra) give the same maps as the numpy ones,
bit for bit; the numpy ones are used when numba is absent or turned off."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections.abc import Iterator

import numpy as np
import pytest

from refagent.brain import GridConfig, OccupancyGrid, kernels
from refagent.brain.beams import apex_margin, beam_templates

needs_numba = pytest.mark.skipif(
    kernels.compiled_kernels is None, reason="numba is not installed (the fast extra)"
)


@pytest.fixture
def restore_selection() -> Iterator[None]:
    before = kernels.COMPILED
    yield
    kernels.select(before)


def _random_reading(rng: np.random.Generator) -> tuple[float, float, float, list[float | None]]:
    """A pose and a 16-beam reading with echoes, misses and ranges at the extremes."""
    x, y = rng.uniform(-6.0, 6.0, size=2)
    theta = float(rng.uniform(-4.0, 4.0))
    ranges: list[float | None] = []
    for _ in range(16):
        kind = rng.integers(6)
        if kind == 0:
            ranges.append(None)
        elif kind == 1:
            ranges.append(5.0)  # at the maximum: no echo
        elif kind == 2:
            ranges.append(float(rng.uniform(0.0, 0.05)))
        else:
            ranges.append(float(rng.uniform(0.0, 5.0)))
    return float(x), float(y), theta, ranges


ANGLES = [math.radians(a) for a in (90, 50, 30, 10, -10, -30, -50, -90)] * 2
ANGLES[8:] = [a + math.pi for a in ANGLES[8:]]


def _walk(seed: int, steps: int) -> OccupancyGrid:
    """A grid fused from a random walk's readings with the kernels now selected."""
    rng = np.random.default_rng(seed)
    grid = OccupancyGrid(GridConfig())
    for _ in range(steps):
        x, y, theta, ranges = _random_reading(rng)
        grid.update_sonar((x, y, theta), ANGLES, ranges, 5.0, offset=0.2)
        grid.mark_free_disk(x, y, float(rng.uniform(0.0, 0.4)))
    return grid


@needs_numba
def test_both_paths_build_the_same_map_bit_for_bit(restore_selection: None) -> None:
    grids = {}
    for compiled in (False, True):
        kernels.select(compiled)
        grids[compiled] = _walk(seed=5, steps=150)
    numpy_grid, fast_grid = grids[False], grids[True]
    assert numpy_grid.logodds.tobytes() == fast_grid.logodds.tobytes()
    assert numpy_grid.origin_cell == fast_grid.origin_cell
    assert numpy_grid.version == fast_grid.version  # the same updates changed the map
    assert numpy_grid.known_mask().sum() > 1000  # a map, not an empty window


@needs_numba
def test_both_paths_give_the_same_evidence_for_each_reading() -> None:
    compiled = kernels.compiled_kernels
    assert compiled is not None
    rng = np.random.default_rng(11)
    res, half_t, max_r = 0.1, 0.05, 5.0
    templates = beam_templates(res, math.radians(20.0), max_r + half_t)
    settings = kernels.Beams(
        max_r, 0.2, res, half_t, max_r, apex_margin(res), math.cos(math.radians(10.0)),
        math.cos(math.radians(10.0)), half_t + 1e-9, -0.4, 0.4,
    )  # fmt: skip
    for _ in range(300):
        x, y, theta, ranges = _random_reading(rng)
        ang = np.array(ANGLES)
        rng_arr = np.array([np.inf if r is None else r for r in ranges])
        want = kernels.numpy_kernels.sonar_evidence(templates, x, y, theta, ang, rng_arr, settings)
        got = compiled.sonar_evidence(templates, x, y, theta, ang, rng_arr, settings)
        for a, b in zip(want, got, strict=True):
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes()


@needs_numba
def test_both_paths_add_and_clamp_alike() -> None:
    compiled = kernels.compiled_kernels
    assert compiled is not None
    rng = np.random.default_rng(2)
    for _ in range(50):
        window = rng.uniform(-4.0, 4.0, size=(int(rng.integers(4, 30)), int(rng.integers(4, 30))))
        n = int(rng.integers(0, 400))
        all_i = rng.integers(7, 7 + window.shape[0], size=n)
        all_j = rng.integers(-3, -3 + window.shape[1], size=n)
        delta = rng.choice([-0.4, 0.0, 0.4, 0.0], size=n)
        a, b = window.copy(), window.copy()
        kernels.numpy_kernels.add_evidence(a, all_i, all_j, delta, 7, -3, -4.0, 4.0)
        compiled.add_evidence(b, all_i, all_j, delta, 7, -3, -4.0, 4.0)
        assert a.tobytes() == b.tobytes()
        c, d = window.copy(), window.copy()
        x, y, r = float(rng.uniform(0.7, 1.5)), float(rng.uniform(-0.3, 0.5)), 0.35
        kernels.numpy_kernels.fill_disk(c, 7, -3, x, y, r, 0.1, 10, 0, -4.0)
        compiled.fill_disk(d, 7, -3, x, y, r, 0.1, 10, 0, -4.0)
        assert c.tobytes() == d.tobytes()


def test_the_numpy_path_is_chosen_when_numba_is_turned_off() -> None:
    env = {**os.environ, "GROUNDCOMM_NUMBA": "0"}
    code = "from refagent.brain import kernels; print(kernels.COMPILED, kernels.sonar_evidence)"
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout
    assert out.startswith("False") and "numpy_kernels" in out


def test_asking_for_compiled_kernels_without_numba_is_an_error(
    restore_selection: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(kernels, "compiled_kernels", None)
    with pytest.raises(RuntimeError, match="numba"):
        kernels.select(True)
    kernels.select(False)
    assert kernels.sonar_evidence is kernels.numpy_kernels.sonar_evidence


@needs_numba
def test_both_paths_agree_on_which_segments_are_free(restore_selection: None) -> None:
    """Random segments, and ones along grid lines, through cell corners, leaving the map
    or of zero length, long and short: the compiled walk and the reference agree."""
    from refagent.brain.raster import segment_is_free

    rng = np.random.default_rng(8)
    blocked = rng.random((60, 45)) < 0.01
    segments = [tuple(rng.uniform(-3.0, 63.0, size=4)) for _ in range(3000)]
    segments += [tuple(float(v) for v in rng.integers(-2, 62, size=4)) for _ in range(1000)]
    segments += [(x, 10.0, x + 30.0, 10.0) for x in rng.uniform(0.0, 20.0, size=200)]
    segments += [(5.0, 5.0, 5.0 + d, 5.0 + d) for d in rng.integers(1, 40, size=200)]
    segments += [(a, b, a, b) for a, b in rng.uniform(0.0, 44.0, size=(100, 2))]
    answers = {}
    for compiled in (False, True):
        kernels.select(compiled)
        answers[compiled] = [segment_is_free(blocked, *s) for s in segments]
    assert answers[False] == answers[True]
    assert 0.05 < sum(answers[True]) / len(segments) < 0.95  # both kinds of answer met
    with pytest.raises(ValueError, match="finite"):
        segment_is_free(blocked, 0.0, 0.0, math.nan, 1.0)


@needs_numba
@pytest.mark.parametrize("seed", range(8))
def test_both_paths_decompose_a_map_alike(seed: int, restore_selection: None) -> None:
    """The same leaves, labels, components and leaf graph (edges, weights, portals, in
    order) from either path, on random maps of one or many pieces, and on a map that
    is all blocked or all free."""
    from test_brain_planner import random_map

    from refagent.brain import decompose

    rng = np.random.default_rng(seed)
    maps = [random_map(rng), rng.random((37, 52)) < 0.45]
    if seed == 0:
        maps += [np.ones((20, 20), dtype=bool), np.zeros((33, 17), dtype=bool)]
    pieces = 0
    for blocked in maps:
        trees = {}
        for compiled in (False, True):
            kernels.select(compiled)
            trees[compiled] = decompose(blocked, max_leaf=16)
        want, got = trees[False], trees[True]
        for name in ("x0", "y0", "size", "label", "component"):
            assert getattr(want, name).tobytes() == getattr(got, name).tobytes(), name
        assert want.edges == got.edges
        assert list(want.graph.edges(data=True)) == list(got.graph.edges(data=True))
        pieces = max(pieces, int(got.component.max(initial=0)) + 1)
    assert pieces > 1  # the noisy map falls into pieces
