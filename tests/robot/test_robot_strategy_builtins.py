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
