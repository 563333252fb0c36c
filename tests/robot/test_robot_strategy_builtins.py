"""Each built-in grounding strategy's trigger, as a unit: the feature range, the entropy
period and threshold, and nothing while a conversation is held."""

from __future__ import annotations

import numpy as np
import pytest

from refagent.brain import OccupancyGrid, spatial_entropy
from refagent.robot import (
    EnvironmentFeature,
    GroundingPlace,
    LabelAtMeeting,
    NoGrounding,
    RobotConfig,
    RobotConfigError,
    SeenMarker,
    SpatialEntropy,
    StrategyContext,
)

RNG = np.random.default_rng(0)


def _grid(every: int) -> OccupancyGrid:
    """A known 40 x 40 cell map around the origin; every `every`-th column occupied
    (0: all free)."""
    occupied = np.zeros((40, 40), dtype=bool)
    if every:
        occupied[::every, :] = True
    return OccupancyGrid.from_occupancy(occupied, (-20, -20))


def _context(
    config: RobotConfig,
    *,
    now: float = 0.0,
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    grid: OccupancyGrid | None = None,
    markers: tuple[SeenMarker, ...] = (),
    talking: bool = False,
) -> StrategyContext:
    return StrategyContext(now, pose, grid or _grid(0), markers, talking, config)


# ---- environment feature ------------------------------------------------------------


def test_feature_within_range_is_grounded_and_beyond_it_not() -> None:
    cfg = RobotConfig(strategy="environment_feature")
    strategy = EnvironmentFeature(cfg, RNG)
    markers = (
        SeenMarker(5, "feature", 1.0, 1.0),  # 1.41 m
        SeenMarker(6, "feature", 2.0, 0.0),  # exactly at the 2 m range: counts
        SeenMarker(7, "feature", 0.0, -2.05),  # just beyond
        SeenMarker(0, "goal", 0.5, 0.0),  # a goal is not a feature
    )
    places = strategy.places_to_ground(_context(cfg, pose=(0.0, 0.0, 1.0), markers=markers))
    assert places == (GroundingPlace(1.0, 1.0, "feature"), GroundingPlace(2.0, 0.0, "feature"))


def test_feature_range_is_the_configured_one_and_measured_from_the_robot() -> None:
    cfg = RobotConfig(strategy="environment_feature", feature_range=3.0)
    strategy = EnvironmentFeature(cfg, RNG)
    far = (SeenMarker(5, "feature", 12.5, 10.0),)
    assert strategy.places_to_ground(_context(cfg, pose=(10.0, 10.0, 0.0), markers=far)) == (
        GroundingPlace(12.5, 10.0, "feature"),
    )
    assert strategy.places_to_ground(_context(cfg, pose=(9.0, 10.0, 0.0), markers=far)) == ()


def test_no_feature_grounding_while_a_conversation_is_held() -> None:
    cfg = RobotConfig(strategy="environment_feature")
    strategy = EnvironmentFeature(cfg, RNG)
    near = (SeenMarker(5, "feature", 0.5, 0.0),)
    assert strategy.places_to_ground(_context(cfg, markers=near, talking=True)) == ()
    assert strategy.places_to_ground(_context(cfg, markers=near)) != ()


# ---- spatial entropy ----------------------------------------------------------------


def test_entropy_is_checked_once_per_period() -> None:
    cfg = RobotConfig(strategy="spatial_entropy")  # period 10 s, threshold 0.75
    strategy = SpatialEntropy(cfg, RNG)
    mixed = _grid(3)  # a third occupied: H(1/3) = 0.918 > 0.75
    here = [GroundingPlace(0.0, 0.0, "entropy")]

    def ask(now: float, talking: bool = False) -> list[GroundingPlace]:
        return list(strategy.places_to_ground(_context(cfg, now=now, grid=mixed, talking=talking)))

    assert ask(0.0) == here  # the first step checks at once
    assert ask(5.0) == [] and ask(9.9) == []
    assert ask(10.0) == here  # a whole period later
    # a check due during a conversation is used up: the period restarts from it
    assert ask(20.0, talking=True) == []
    assert ask(25.0) == [] and ask(29.9) == []
    assert ask(30.0) == here


def test_entropy_threshold_is_strict_and_configurable() -> None:
    mixed = _grid(3)
    value = spatial_entropy(mixed, 0.0, 0.0)
    assert 0.9 < value < 0.95
    below = RobotConfig(strategy="spatial_entropy", entropy_threshold=value - 1e-9)
    at = RobotConfig(strategy="spatial_entropy", entropy_threshold=value)
    assert SpatialEntropy(below, RNG).places_to_ground(_context(below, grid=mixed)) == (
        GroundingPlace(0.0, 0.0, "entropy"),
    )
    assert SpatialEntropy(at, RNG).places_to_ground(_context(at, grid=mixed)) == ()


@pytest.mark.parametrize("every", [0, 10])  # all free; a tenth occupied: H(0.1) = 0.47
def test_a_plain_map_is_not_grounded(every: int) -> None:
    cfg = RobotConfig(strategy="spatial_entropy")
    strategy = SpatialEntropy(cfg, RNG)
    assert strategy.places_to_ground(_context(cfg, grid=_grid(every))) == ()


def test_entropy_grounds_where_the_robot_stands() -> None:
    cfg = RobotConfig(strategy="spatial_entropy")
    strategy = SpatialEntropy(cfg, RNG)
    places = strategy.places_to_ground(_context(cfg, pose=(0.35, -0.45, 2.0), grid=_grid(3)))
    assert places == (GroundingPlace(0.35, -0.45, "entropy"),)


def _wall_backed_by_unknown() -> OccupancyGrid:
    """Robot at the origin, a wall row 3 cells away with four unseen rows behind it, open
    floor beyond (so the known map's bounding box holds the 15 x 15 box unshifted): in
    the box 150 free cells, 15 occupied, 60 unknown."""
    occupied = np.zeros((40, 40), dtype=bool)
    occupied[:, 23] = True
    known = np.ones((40, 40), dtype=bool)
    known[:, 24:28] = False
    return OccupancyGrid.from_occupancy(occupied, (-20, -20), known=known)


@pytest.mark.parametrize(
    ("reading", "grounds"),
    [("not_free", True), ("known_only", False), ("three_class", False), ("cell_mean", False)],
)
def test_the_named_reading_decides_the_grounding(reading: str, grounds: bool) -> None:
    """The same wall grounds under not_free (H(75/225) = 0.92) and under no other
    reading: known_only H(15/165) = 0.44, three_class 0.73, and the cells are nearly
    certain (cell_mean 0.36)."""
    cfg = RobotConfig(strategy="spatial_entropy", entropy_reading=reading)
    grid = _wall_backed_by_unknown()
    expected = (GroundingPlace(0.0, 0.0, "entropy"),) if grounds else ()
    assert SpatialEntropy(cfg, RNG).places_to_ground(_context(cfg, grid=grid)) == expected
    value = spatial_entropy(grid, 0.0, 0.0, reading=reading)
    assert (value > cfg.entropy_threshold) is grounds


def test_the_default_reading_is_not_free_and_a_bad_one_is_refused() -> None:
    assert RobotConfig().entropy_reading == "not_free"
    cfg = RobotConfig.from_mapping(
        {"strategy": "spatial_entropy", "entropy_reading": "three_class"}
    )
    assert cfg.entropy_reading == "three_class"
    for bad in ("gs2", 3, None):
        with pytest.raises(RobotConfigError, match=r"entropy_reading must be one of \[.*cell_mean"):
            RobotConfig.from_mapping({"entropy_reading": bad})


# ---- label-at-meeting and the control group ----------------------------------------


@pytest.mark.parametrize(("factory", "meets"), [(LabelAtMeeting, True), (NoGrounding, False)])
def test_meeting_and_control_strategies_never_ground_on_their_own(
    factory: type[LabelAtMeeting | NoGrounding], meets: bool
) -> None:
    cfg = RobotConfig(strategy=factory.name)
    strategy = factory(cfg, RNG)
    assert strategy.opens_meetings is meets
    busy = _context(cfg, grid=_grid(3), markers=(SeenMarker(5, "feature", 0.5, 0.0),))
    assert strategy.places_to_ground(busy) == ()
