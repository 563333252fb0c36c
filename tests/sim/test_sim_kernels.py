"""The compiled sight test gives the numpy one's answers bit for bit (groundsim.kernels)."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from groundsim import kernels, load_layout
from groundsim.geometry import SightWalls
from groundsim.repeatability import run_scenario

pytestmark = pytest.mark.skipif(
    kernels.compiled_sight_blocked is None, reason="needs numba (the fast extra)"
)


@pytest.fixture
def restore() -> Iterator[None]:
    was = kernels.COMPILED
    yield
    kernels.select(was)


def _both(sight: SightWalls, p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    tables_p, tables_q = sight.tables(p), sight.tables(q)
    kernels.select(False)
    reference = sight.blocked(p, tables_p, q, tables_q)
    kernels.select(True)
    compiled = sight.blocked(p, tables_p, q, tables_q)
    return reference, compiled


@pytest.mark.parametrize("name", ["office_11", "hallway_11", "split_8"])
def test_compiled_sight_equals_numpy_on_random_points(name: str, restore: None) -> None:
    layout = load_layout(name)
    sight = SightWalls(layout.sight_a, layout.sight_b)
    rng = np.random.default_rng(21)
    for _ in range(5):
        p = np.array([layout.sample_free_point(rng) for _ in range(16)])
        q = np.concatenate([p, np.array([layout.sample_free_point(rng) for _ in range(12)])])
        reference, compiled = _both(sight, p, q)
        assert reference.dtype == compiled.dtype == np.bool_
        assert np.array_equal(reference, compiled)
        assert 0.0 < reference.mean() < 1.0


def test_compiled_sight_equals_numpy_on_degenerate_points(restore: None) -> None:
    # Wall end points, midpoints and points on the walls' lines, where float32 signs
    # are decided by rounding: both must round alike.
    layout = load_layout("office_11")
    sight = SightWalls(layout.sight_a, layout.sight_b)
    a, b = layout.sight_a, layout.sight_b
    points = np.concatenate([a, b, (a + b) / 2.0, 2.0 * b - a, a + 1e-7])
    reference, compiled = _both(sight, points[:40], points)
    assert np.array_equal(reference, compiled)


def test_sight_without_walls_blocks_nothing(restore: None) -> None:
    sight = SightWalls(np.zeros((0, 2)), np.zeros((0, 2)))
    p = np.array([[0.0, 0.0], [1.0, 1.0]])
    reference, compiled = _both(sight, p, p)
    assert not reference.any() and not compiled.any()


def test_a_noisy_run_is_the_same_with_either_sight_test(restore: None) -> None:
    kernels.select(False)
    reference = run_scenario(seed=4, layout="office_8", robots=6, seconds=12.0)
    kernels.select(True)
    compiled = run_scenario(seed=4, layout="office_8", robots=6, seconds=12.0)
    assert reference == compiled


def test_select_refuses_the_compiled_test_without_numba(
    restore: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    # restore comes first, so it puts the choice back after numba is back
    monkeypatch.setattr(kernels, "compiled_sight_blocked", None)
    with pytest.raises(RuntimeError, match="numba"):
        kernels.select(True)
    kernels.select(False)  # the numpy test is always there
    assert kernels.COMPILED is False
