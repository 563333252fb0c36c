"""Every number of the reference robot, in one place, validated on load.

`RobotConfig.from_mapping` takes a nested mapping (say from a TOML experiment file):
top-level brain keys, and the sections `protocol` (spec/parameters.yaml), `grid`
(refagent.brain.GridConfig) and `planner` (refagent.brain.PlannerConfig). Unknown keys
and bad values raise `RobotConfigError` naming the key. Defaults are the seed paper's
values where it gives one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

from refagent.brain import GridConfig, PlannerConfig
from refagent.brain.entropy import DEFAULT_READING, ENTROPY_READINGS
from refagent.protocol import ProtocolParams

from .strategies import STRATEGIES, strategy_names

__all__ = ["REFERENCES", "STRATEGIES", "RobotConfig", "RobotConfigError"]

REFERENCES = ("indexical", "symbolic")


class RobotConfigError(ValueError):
    """A robot configuration key is unknown or its value is not allowed."""


@dataclass(frozen=True)
class RobotConfig:
    """The reference robot's parameters.

    Attributes:
        strategy: the grounding strategy: a built-in one of STRATEGIES ("none" is the
            control group: it makes no groundings and sends no goal messages) or any
            name registered with `register_strategy` (refagent.robot.strategies).
        reference: how the goal is told, "indexical" or "symbolic" (GR-2, GR-3).
        entropy_threshold: spatial entropy above which the spot is grounded (paper: 0.75).
        entropy_period: seconds between two entropy checks (paper: 10 s).
        entropy_box_cells: side of the entropy box in cells (paper: 15).
        entropy_min_known_share: share of the box that must be known for a reading.
        entropy_reading: how the box's free, occupied and unknown cells make the entropy,
            one of ENTROPY_READINGS (refagent.brain.entropy; GS-2 names the default).
        feature_range: a feature marker this close is grounded (paper: 2 m).
        give_up_time: seconds after which a robot stops searching (paper: 10 min).
        max_speed: forward speed limit, m/s (Pioneer default 0.5).
        max_turn: turn-rate limit, rad/s.
        robot_radius: half the robot's width, m.
        avoid_distance: an echo closer than this ahead makes the robot turn away, m.
        waypoint_tolerance: a waypoint counts as reached this close, m.
        follow_distance: how far behind a demonstrator the follower keeps, m.
        tow_distance: a demonstrator drives on only while it sees its follower this
            close, and waits for it otherwise, m.
        goal_sight: how close the goal must be to be seen, m (the world's laser reads the
            goal marker within 1 m); the search counts a spot as looked at from this close.
        goal_search_radius: within this distance of a told goal the robot has arrived
            and starts searching around it, m.
        goal_search_time: seconds the search around a told goal may last.
        tell_radius: None (the default, the seed paper's rule): a finder always
            broadcasts its indexical reference, the label of its grounding nearest the
            goal, wherever that grounding lies. A distance in m: it sends an indexical
            reference only when that grounding lies within this distance of the goal
            (GR-1 allows the silence; a symbolic reference, which locates the goal
            itself, is always sent).
        stuck_time: a robot that has not moved 0.2 m in this many seconds while heading
            somewhere gives that place up, s.
        replan_period: seconds between checks of the current path and exploration target.
        map_period: seconds between two sonar fusions into the map.
        map_min_travel: a robot that has moved less than this (m) and turned less than
            `map_min_turn` (rad) since its last fusion skips the next one: standing still
            it would hear the same echoes again.
        map_min_turn: see `map_min_travel`.
        peer_echo_radius: sonar echoes this close to a perceived robot are not mapped, m.
        autonomous: True (the default): the robot opens meetings and demonstrations by
            their triggers (LM-1, LX-1); False: only when the `initiate` hook asks
            (PORT-10).
    """

    strategy: str = "label_at_meeting"
    reference: str = "indexical"
    entropy_threshold: float = 0.75
    entropy_period: float = 10.0
    entropy_box_cells: int = 15
    entropy_min_known_share: float = 0.5
    entropy_reading: str = DEFAULT_READING
    feature_range: float = 2.0
    give_up_time: float = 600.0
    max_speed: float = 0.5
    max_turn: float = 1.5
    robot_radius: float = 0.2
    avoid_distance: float = 0.4
    waypoint_tolerance: float = 0.15
    follow_distance: float = 1.0
    tow_distance: float = 2.5
    goal_sight: float = 1.0
    goal_search_radius: float = 2.0
    goal_search_time: float = 300.0
    tell_radius: float | None = None
    stuck_time: float = 8.0
    replan_period: float = 3.0
    map_period: float = 0.5
    map_min_travel: float = 0.05
    map_min_turn: float = 0.1
    peer_echo_radius: float = 0.35
    autonomous: bool = True
    protocol: ProtocolParams = field(default_factory=ProtocolParams.default)
    grid: GridConfig = field(default_factory=GridConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)

    def __post_init__(self) -> None:
        if self.strategy not in strategy_names():  # the built-ins and any registered
            raise RobotConfigError(
                f"strategy must be one of {strategy_names()}, got {self.strategy!r}"
            )
        if self.reference not in REFERENCES:
            raise RobotConfigError(f"reference must be one of {REFERENCES}, got {self.reference!r}")
        if not isinstance(self.autonomous, bool):
            raise RobotConfigError(f"autonomous must be true or false, got {self.autonomous!r}")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type in ("float", "int"):
                if isinstance(value, bool) or not isinstance(value, int | float):
                    raise RobotConfigError(f"{f.name} must be a number, got {value!r}")
                if not math.isfinite(value) or value < 0:
                    raise RobotConfigError(f"{f.name} must be finite and >= 0, got {value!r}")
        radius = self.tell_radius
        if radius is not None and (
            isinstance(radius, bool)
            or not isinstance(radius, int | float)
            or not math.isfinite(radius)
            or radius < 0
        ):
            raise RobotConfigError(
                f"tell_radius must be a finite number >= 0 (m), or absent for the paper's "
                f"rule (always tell), got {radius!r}"
            )
        if not 0.0 <= self.entropy_threshold <= 1.0:
            raise RobotConfigError("entropy_threshold must lie in [0, 1]")
        if not 0.0 <= self.entropy_min_known_share <= 1.0:
            raise RobotConfigError("entropy_min_known_share must lie in [0, 1]")
        if self.entropy_box_cells < 1 or self.entropy_box_cells % 2 == 0:
            raise RobotConfigError("entropy_box_cells must be an odd number of at least 1")
        if not isinstance(self.entropy_reading, str) or (
            self.entropy_reading not in ENTROPY_READINGS
        ):
            raise RobotConfigError(
                f"entropy_reading must be one of {list(ENTROPY_READINGS)}, "
                f"got {self.entropy_reading!r}"
            )
        for name in ("max_speed", "max_turn", "entropy_period", "map_period", "replan_period"):
            if getattr(self, name) <= 0:
                raise RobotConfigError(f"{name} must be greater than 0")

    @property
    def makes_groundings(self) -> bool:
        return self.strategy != "none"

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> RobotConfig:
        """Build from nested plain data; raises RobotConfigError naming the bad key."""
        if not isinstance(data, Mapping):
            raise RobotConfigError("robot configuration must be a table of keys")
        own = {f.name for f in fields(cls)} - {"protocol", "grid", "planner"}
        kwargs: dict[str, Any] = {}
        for key, value in data.items():
            if key in own:
                kwargs[key] = value
            elif key == "protocol":
                try:
                    kwargs[key] = ProtocolParams.from_mapping(_table(key, value))
                except ValueError as exc:
                    raise RobotConfigError(f"protocol: {exc}") from None
            elif key in ("grid", "planner"):
                section_cls = GridConfig if key == "grid" else PlannerConfig
                table = _table(key, value)
                allowed = {f.name for f in fields(section_cls)}
                unknown = sorted(set(table) - allowed)
                if unknown:
                    raise RobotConfigError(
                        f"{key}: unknown key(s) {unknown}; allowed: {sorted(allowed)}"
                    )
                try:
                    kwargs[key] = section_cls(**table)
                except (TypeError, ValueError) as exc:
                    raise RobotConfigError(f"{key}: {exc}") from None
            else:
                allowed_keys = sorted(own | {"protocol", "grid", "planner"})
                raise RobotConfigError(f"unknown robot key {key!r}; allowed: {allowed_keys}")
        try:
            return cls(**kwargs)
        except TypeError as exc:
            raise RobotConfigError(str(exc)) from None

    def with_(self, **changes: Any) -> RobotConfig:
        return replace(self, **changes)


def _table(key: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise RobotConfigError(f"{key} must be a table of keys, got {type(value).__name__}")
    return value
