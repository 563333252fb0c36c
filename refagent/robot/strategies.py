"""Grounding strategies: when a robot makes a grounding on its own or opens meetings.

A strategy is an object made once per robot by a factory ``(config, rng) -> strategy``
(a class whose ``__init__`` takes those two arguments is such a factory). It has

- ``name``: the name it is registered under (the robot's ``RobotConfig.strategy``);
- ``opens_meetings``: whether the robot invites peers to label-at-meeting
  conversations (LM-1); the robot's `OpeningPolicy` is built with it;
- ``places_to_ground(context)``: called once at every step of the robot with a
  read-only `StrategyContext`; returns the places to ground now, as
  `GroundingPlace` values ``(x, y, how)`` in the robot's own frame.

The robot makes each place a grounding through the knowledge base only
(``GroundingStore.make`` then a ``Grounded(how, None, grounding)`` event, KB-6/KB-7), in
the order given, before it handles a goal seen in the same step. A strategy keeps these
rules, which `places_to_ground` (the function the robot calls) enforces with a
`StrategyError`:

- it returns no place while a conversation is held (``context.in_conversation``), since
  a conversation may hold labels the new grounding must not take (GS-1, LM-5); it is still
  called then, so that a timer of its own can run on;
- it does not change the map (``context.grid``) or anything else in the context;
- each ``how`` is a short lowercase name (it becomes the robot's ``grounded_<how>``
  counter); each place is finite.

Randomness: the factory receives the robot's generator. The built-in strategies draw
nothing from it (a made grounding draws its label inside ``store.make``); a strategy
that draws shares the robot's stream, so its draws are as repeatable as the robot's.

The registry maps names to factories: the built-in `STRATEGIES` are always registered:
"none" (the control group), "label_at_meeting" (LM-1), "spatial_entropy" (GS-2) and
"environment_feature" (GS-3). `register_strategy` adds one of your own, after which a
`RobotConfig` accepts its name.
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

from refagent.brain import OccupancyGrid
from refagent.brain.entropy import spatial_entropy

if TYPE_CHECKING:  # config imports this module for its validation
    from .config import RobotConfig

__all__ = [
    "STRATEGIES",
    "EnvironmentFeature",
    "GroundingPlace",
    "GroundingStrategy",
    "LabelAtMeeting",
    "NoGrounding",
    "SeenMarker",
    "SpatialEntropy",
    "StrategyContext",
    "StrategyError",
    "StrategyFactory",
    "make_strategy",
    "places_to_ground",
    "register_strategy",
    "seen_markers",
    "strategy_names",
    "unregister_strategy",
]

STRATEGIES = ("none", "label_at_meeting", "spatial_entropy", "environment_feature")
"""The built-in strategies, in the order the experiments list them."""

_NAME_RE = re.compile(r"^[a-z][a-z0-9_]*$")


class StrategyError(ValueError):
    """A strategy name is unknown or taken, or a strategy broke one of its rules."""


class SeenMarker(NamedTuple):
    """A marker perceived this step (PORT-4), in the robot's own frame."""

    id: int
    kind: str  # "feature" or "goal"
    x: float
    y: float


class GroundingPlace(NamedTuple):
    """A place a strategy asks to ground now; ``how`` names the trigger."""

    x: float
    y: float
    how: str


@dataclass(frozen=True, slots=True)
class StrategyContext:
    """What a strategy sees at one step of its robot. Read-only: a strategy must not
    change the grid (its version is checked) or the config.

    Attributes:
        now: the robot's time, s.
        pose: the robot's own pose (x, y, theta) in its frame.
        grid: the robot's occupancy grid as of this step: a reading is fused every
            `map_period` seconds, and skipped while the robot has not moved.
        markers: the markers seen this step, in the order the host listed them.
        in_conversation: whether the robot holds a conversation (then ground nothing).
        config: the robot's configuration.
    """

    now: float
    pose: tuple[float, float, float]
    grid: OccupancyGrid
    markers: tuple[SeenMarker, ...]
    in_conversation: bool
    config: RobotConfig


@runtime_checkable
class GroundingStrategy(Protocol):
    """The interface of a grounding strategy (see the module docstring)."""

    name: str
    opens_meetings: bool

    def places_to_ground(self, context: StrategyContext) -> Iterable[tuple[float, float, str]]:
        """The places to ground now, as `GroundingPlace` values or plain ``(x, y, how)``
        tuples; nothing while ``context.in_conversation``."""
        ...


StrategyFactory = Callable[["RobotConfig", np.random.Generator], GroundingStrategy]
"""Makes one robot's strategy from its configuration and random generator."""


def seen_markers(markers: Iterable[Mapping[str, Any]]) -> tuple[SeenMarker, ...]:
    """The port's marker readings (``{"id", "kind", "x", "y"}``) as `SeenMarker` values."""
    return tuple(
        SeenMarker(int(m["id"]), str(m["kind"]), float(m["x"]), float(m["y"])) for m in markers
    )


# ---- the built-in strategies -------------------------------------------------------


class NoGrounding:
    """The control group ("none"): no groundings, no meetings. (The robot also sends
    no goal messages and opens no demonstrations: `RobotConfig.makes_groundings`.)"""

    name = "none"
    opens_meetings = False

    def __init__(self, config: RobotConfig, rng: np.random.Generator) -> None:
        del config, rng  # nothing to set up

    def places_to_ground(self, context: StrategyContext) -> tuple[GroundingPlace, ...]:
        return ()


class LabelAtMeeting:
    """Label-at-meeting: groundings are made only in meetings (LM-1 opens them, the
    protocol core makes the grounding), so it never grounds on its own."""

    name = "label_at_meeting"
    opens_meetings = True

    def __init__(self, config: RobotConfig, rng: np.random.Generator) -> None:
        del config, rng

    def places_to_ground(self, context: StrategyContext) -> tuple[GroundingPlace, ...]:
        return ()


class SpatialEntropy:
    """Label-spatial-entropy: every ``entropy_period`` seconds, ground the robot's spot
    when the entropy of the map box around it, computed under the named
    ``entropy_reading`` (GS-2), exceeds ``entropy_threshold``.

    A check due while a conversation is held is skipped, not postponed: the period
    restarts from it. The first check is at the robot's first step.
    """

    name = "spatial_entropy"
    opens_meetings = False

    def __init__(self, config: RobotConfig, rng: np.random.Generator) -> None:
        del config, rng
        self.last_check = -math.inf

    def places_to_ground(self, context: StrategyContext) -> tuple[GroundingPlace, ...]:
        cfg = context.config
        if context.now - self.last_check < cfg.entropy_period:
            return ()
        self.last_check = context.now
        if context.in_conversation:
            return ()
        x, y, _ = context.pose
        entropy = spatial_entropy(
            context.grid,
            x,
            y,
            box_cells=cfg.entropy_box_cells,
            min_known_share=cfg.entropy_min_known_share,
            reading=cfg.entropy_reading,
        )
        if entropy > cfg.entropy_threshold:
            return (GroundingPlace(x, y, "entropy"),)
        return ()


class EnvironmentFeature:
    """Label-environment-feature: ground each feature marker seen within
    ``feature_range`` (a marker already grounded within epsilon is left as it is by
    ``store.make``)."""

    name = "environment_feature"
    opens_meetings = False

    def __init__(self, config: RobotConfig, rng: np.random.Generator) -> None:
        del config, rng

    def places_to_ground(self, context: StrategyContext) -> tuple[GroundingPlace, ...]:
        if context.in_conversation:
            return ()
        x, y, _ = context.pose
        reach = context.config.feature_range
        return tuple(
            GroundingPlace(m.x, m.y, "feature")
            for m in context.markers
            if m.kind == "feature" and math.hypot(m.x - x, m.y - y) <= reach
        )


# ---- the registry ----------------------------------------------------------------

_REGISTRY: dict[str, StrategyFactory] = {
    "none": NoGrounding,
    "label_at_meeting": LabelAtMeeting,
    "spatial_entropy": SpatialEntropy,
    "environment_feature": EnvironmentFeature,
}


def strategy_names() -> tuple[str, ...]:
    """The registered strategy names: the built-ins first, then in registration order."""
    return tuple(_REGISTRY)


def register_strategy(name: str, factory: StrategyFactory, *, replace: bool = False) -> None:
    """Register `factory` under `name`, so that ``RobotConfig(strategy=name)`` is valid.

    `name` is lowercase letters, digits and underscores, starting with a letter. A name
    already registered raises `StrategyError` unless `replace` is true; the built-in
    names can never be replaced (the experiments and the control group rely on them).
    """
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise StrategyError(
            f"strategy name must be lowercase letters, digits and '_', starting with a "
            f"letter; got {name!r}"
        )
    if not callable(factory):
        raise StrategyError(f"the factory of strategy {name!r} is not callable: {factory!r}")
    if name in STRATEGIES:
        raise StrategyError(f"{name!r} is a built-in strategy and cannot be replaced")
    if name in _REGISTRY and not replace:
        raise StrategyError(
            f"strategy {name!r} is already registered; pass replace=True to replace it"
        )
    _REGISTRY[name] = factory


def unregister_strategy(name: str) -> None:
    """Remove a strategy registered with `register_strategy` (not a built-in)."""
    if name in STRATEGIES:
        raise StrategyError(f"{name!r} is a built-in strategy and cannot be removed")
    if name not in _REGISTRY:
        raise StrategyError(f"unknown strategy {name!r}; registered: {list(_REGISTRY)}")
    del _REGISTRY[name]


def make_strategy(name: str, config: RobotConfig, rng: np.random.Generator) -> GroundingStrategy:
    """One robot's strategy: the factory registered under `name`, called with
    `config` and `rng`. Raises `StrategyError` for an unknown name (listing the
    registered ones) or a factory whose result lacks the interface."""
    factory = _REGISTRY.get(name)
    if factory is None:
        raise StrategyError(f"unknown strategy {name!r}; registered: {list(_REGISTRY)}")
    strategy = factory(config, rng)
    problems = []
    if getattr(strategy, "name", None) != name:
        problems.append(f"its name is {getattr(strategy, 'name', None)!r}, not {name!r}")
    if not isinstance(getattr(strategy, "opens_meetings", None), bool):
        problems.append("opens_meetings is not a bool")
    if not callable(getattr(strategy, "places_to_ground", None)):
        problems.append("it has no places_to_ground method")
    if problems:
        raise StrategyError(
            f"the factory of strategy {name!r} made a bad strategy: " + "; ".join(problems)
        )
    return strategy


def places_to_ground(strategy: GroundingStrategy, context: StrategyContext) -> list[GroundingPlace]:
    """Ask `strategy` for this step's places and check its rules (module docstring);
    a broken rule raises `StrategyError` naming the strategy and the rule."""
    version = context.grid.version
    asked = strategy.places_to_ground(context)
    if context.grid.version != version:
        raise StrategyError(f"strategy {strategy.name!r} changed the robot's map")
    places: list[GroundingPlace] = []
    for item in asked:
        try:
            x, y, how = item
        except (TypeError, ValueError):
            raise StrategyError(
                f"strategy {strategy.name!r} returned {item!r}, not a place (x, y, how)"
            ) from None
        if not all(
            isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)
            for v in (x, y)
        ):
            raise StrategyError(
                f"strategy {strategy.name!r} returned a place whose x, y are not finite "
                f"numbers: {item!r}"
            )
        if not isinstance(how, str) or not _NAME_RE.match(how):
            raise StrategyError(
                f"strategy {strategy.name!r} returned how={how!r}; it must be lowercase "
                "letters, digits and '_', starting with a letter"
            )
        places.append(GroundingPlace(float(x), float(y), how))
    if places and context.in_conversation:
        raise StrategyError(
            f"strategy {strategy.name!r} asked to ground while a conversation is held (LM-5)"
        )
    return places
