"""The grounding-strategy registry: the built-ins, registering one of your own, and the
errors for unknown names, taken names and factories that make a bad strategy."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from refagent.robot import (
    STRATEGIES,
    GroundingPlace,
    GroundingStrategy,
    RobotAgent,
    RobotConfig,
    RobotConfigError,
    StrategyContext,
    StrategyError,
    make_strategy,
    register_strategy,
    strategy_names,
    unregister_strategy,
)


class _Quiet:
    """A custom strategy that never grounds but opens meetings."""

    name = "quiet_test"
    opens_meetings = True

    def __init__(self, config: RobotConfig, rng: np.random.Generator) -> None:
        self.config = config

    def places_to_ground(self, context: StrategyContext) -> tuple[GroundingPlace, ...]:
        return ()


@pytest.fixture
def quiet() -> Iterator[str]:
    register_strategy("quiet_test", _Quiet)
    yield "quiet_test"
    unregister_strategy("quiet_test")


def test_the_built_ins_are_registered_first() -> None:
    assert STRATEGIES == ("none", "label_at_meeting", "spatial_entropy", "environment_feature")
    assert strategy_names()[: len(STRATEGIES)] == STRATEGIES
    rng = np.random.default_rng(0)
    for name in STRATEGIES:
        strategy = make_strategy(name, RobotConfig(strategy=name), rng)
        assert strategy.name == name
        assert isinstance(strategy, GroundingStrategy)
        assert strategy.opens_meetings == (name == "label_at_meeting")


def test_built_in_factories_draw_nothing_from_the_generator() -> None:
    rng = np.random.default_rng(7)
    before = rng.bit_generator.state
    for name in STRATEGIES:
        make_strategy(name, RobotConfig(), rng)
    assert rng.bit_generator.state == before


def test_unknown_name_lists_the_registered_ones(quiet: str) -> None:
    with pytest.raises(StrategyError, match="unknown strategy 'label_everything'") as info:
        make_strategy("label_everything", RobotConfig(), np.random.default_rng(0))
    for name in (*STRATEGIES, quiet):
        assert repr(name) in str(info.value)
    with pytest.raises(RobotConfigError, match=r"strategy must be one of .*'quiet_test'"):
        RobotConfig(strategy="label_everything")


def test_a_registered_strategy_drives_a_robot(quiet: str) -> None:
    assert quiet in strategy_names()
    config = RobotConfig.from_mapping({"strategy": quiet})
    robot = RobotAgent(1, np.random.default_rng(0), config)
    assert isinstance(robot.strategy, _Quiet) and robot.strategy.config is config
    assert robot.opening.meetings  # opens_meetings reaches the opening policy


def test_unregistered_name_is_refused_again() -> None:
    register_strategy("passing_test", _Quiet)
    RobotConfig(strategy="passing_test")
    unregister_strategy("passing_test")
    assert "passing_test" not in strategy_names()
    with pytest.raises(RobotConfigError, match="strategy must be one of"):
        RobotConfig(strategy="passing_test")
    with pytest.raises(StrategyError, match="unknown strategy 'passing_test'"):
        unregister_strategy("passing_test")


def test_names_taken_and_built_ins_are_protected(quiet: str) -> None:
    with pytest.raises(StrategyError, match="already registered; pass replace=True"):
        register_strategy(quiet, _Quiet)
    register_strategy(quiet, _Quiet, replace=True)  # a deliberate replacement is fine
    for name in STRATEGIES:
        with pytest.raises(StrategyError, match="built-in strategy and cannot be replaced"):
            register_strategy(name, _Quiet, replace=True)
        with pytest.raises(StrategyError, match="cannot be removed"):
            unregister_strategy(name)


@pytest.mark.parametrize("name", ["", "Loud", "9lives", "two words", "a-b", 3])
def test_bad_names_are_refused(name: object) -> None:
    with pytest.raises(StrategyError, match="strategy name must be lowercase"):
        register_strategy(name, _Quiet)  # type: ignore[arg-type]


def test_a_factory_must_be_callable() -> None:
    with pytest.raises(StrategyError, match="is not callable"):
        register_strategy("broken_test", "not a factory")  # type: ignore[arg-type]
    assert "broken_test" not in strategy_names()


class _Misnamed:
    name = "something_else"
    opens_meetings = "yes"

    def __init__(self, config: RobotConfig, rng: np.random.Generator) -> None:
        pass


def test_a_bad_strategy_object_is_named_with_its_faults() -> None:
    register_strategy("misnamed_test", _Misnamed)  # type: ignore[arg-type]
    try:
        with pytest.raises(StrategyError) as info:
            RobotAgent(1, np.random.default_rng(0), RobotConfig(strategy="misnamed_test"))
        text = str(info.value)
        assert "strategy 'misnamed_test' made a bad strategy" in text
        assert "its name is 'something_else'" in text
        assert "opens_meetings is not a bool" in text
        assert "no places_to_ground method" in text
    finally:
        unregister_strategy("misnamed_test")
