"""The robot makes a strategy's groundings through the knowledge base only, never while
a conversation is held (LM-5), and a strategy that breaks a rule gets a clear error."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np
import pytest

from refagent.robot import (
    RobotAgent,
    RobotConfig,
    StrategyContext,
    StrategyError,
    places_to_ground,
    register_strategy,
    unregister_strategy,
)


def _obs(t: float, markers: list[dict[str, Any]], peers: bool = True) -> dict[str, Any]:
    return {
        "t": t,
        "pose": {"x": 0.0, "y": 0.0, "theta": 0.0},
        "peers": [{"id": 2, "x": 3.0, "y": 0.0}] if peers else [],
        "markers": markers,
        "sonar": None,
        "messages": [],
        "motion": {"status": "idle"},
    }


FEATURE = {"id": 11, "kind": "feature", "x": 1.5, "y": 0.0}


def test_feature_robot_grounds_through_the_store_once() -> None:
    robot = RobotAgent(1, np.random.default_rng(0), RobotConfig(strategy="environment_feature"))
    robot.step(_obs(0.0, [FEATURE]))
    [grounding] = list(robot.store)
    assert (grounding.x, grounding.y, grounding.refcount) == (1.5, 0.0, 1)  # KB-6
    assert robot.stats["grounded_feature"] == 1
    robot.step(_obs(0.1, [FEATURE]))  # the same place again: already grounded
    assert list(robot.store) == [grounding] and robot.stats["grounded_feature"] == 1


def test_no_grounding_while_a_conversation_is_held() -> None:
    robot = RobotAgent(1, np.random.default_rng(0), RobotConfig(strategy="environment_feature"))
    robot.core.invite(2, 0.0)  # a meeting of its own is under way
    robot.step(_obs(0.0, [FEATURE]))
    assert robot.core.conversation is not None
    assert len(robot.store) == 0 and robot.stats["grounded_feature"] == 0


def test_goal_seen_with_a_feature_refers_to_the_new_grounding() -> None:
    # the strategy grounds first, then the goal is announced (as the simulator orders them)
    robot = RobotAgent(1, np.random.default_rng(0), RobotConfig(strategy="environment_feature"))
    goal = {"id": 0, "kind": "goal", "x": 1.0, "y": 0.5}
    action = robot.step(_obs(0.0, [goal, FEATURE]))
    [grounding] = list(robot.store)
    [message] = [m for m in action["messages"] if m["type"] == "GOAL"]
    assert message["body"]["ref"] == {"kind": "indexical", "label": grounding.label}


class _Rogue:
    """Breaks the rule chosen by `fault` (for the error tests)."""

    name = "rogue_test"
    opens_meetings = False
    fault = "talking"

    def __init__(self, config: RobotConfig, rng: np.random.Generator) -> None:
        pass

    def places_to_ground(self, context: StrategyContext) -> Iterable[Any]:
        if _Rogue.fault == "map":
            context.grid.mark_free_disk(0.0, 0.0, 0.5)
            return ()
        if _Rogue.fault == "nan":
            return [(float("nan"), 0.0, "rogue")]
        if _Rogue.fault == "shape":
            return [(1.0, 2.0)]
        if _Rogue.fault == "how":
            return [(1.0, 2.0, "Rogue Place")]
        return [(1.0, 2.0, "rogue")]  # also while talking


@pytest.fixture
def rogue() -> Iterator[Callable[[str], RobotAgent]]:
    register_strategy("rogue_test", _Rogue)

    def make(fault: str) -> RobotAgent:
        _Rogue.fault = fault
        return RobotAgent(1, np.random.default_rng(0), RobotConfig(strategy="rogue_test"))

    yield make
    unregister_strategy("rogue_test")


def test_grounding_while_talking_is_refused(rogue: Callable[[str], RobotAgent]) -> None:
    robot = rogue("talking")
    robot.step(_obs(0.0, [], peers=False))  # not talking (no one in sight): grounded
    assert robot.stats["grounded_rogue"] == 1 and robot.core.conversation is None
    robot.core.invite(2, 0.1)
    with pytest.raises(StrategyError, match=r"'rogue_test' asked to ground while .* \(LM-5\)"):
        robot.step(_obs(0.1, []))
    assert len(robot.store) == 1  # nothing changed


@pytest.mark.parametrize(
    ("fault", "message"),
    [
        ("map", "changed the robot's map"),
        ("nan", "x, y are not finite numbers"),
        ("shape", r"returned \(1.0, 2.0\), not a place \(x, y, how\)"),
        ("how", "how='Rogue Place'; it must be lowercase"),
    ],
)
def test_a_broken_rule_is_named(
    rogue: Callable[[str], RobotAgent], fault: str, message: str
) -> None:
    robot = rogue(fault)
    with pytest.raises(StrategyError, match=message):
        robot.step(_obs(0.0, []))
    assert len(robot.store) == 0


def test_places_are_given_as_floats() -> None:
    class Ints:
        name = "ints"
        opens_meetings = False

        def places_to_ground(self, context: StrategyContext) -> list[tuple[Any, Any, str]]:
            return [(1, np.float32(2.5), "ints")]

    robot = RobotAgent(1, np.random.default_rng(0))
    context = StrategyContext(0.0, (0.0, 0.0, 0.0), robot.grid, (), False, robot.config)
    [place] = places_to_ground(Ints(), context)
    assert place == (1.0, 2.5, "ints") and type(place.x) is float and type(place.y) is float
