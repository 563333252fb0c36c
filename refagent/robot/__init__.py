"""The reference robot: the protocol core driven by a behaviour-based brain with sonar
mapping and quad-tree planning, on the agent port (drive commands), with pluggable
grounding strategies (refagent.robot.strategies)."""

from .agent import RobotAgent, make_robot_agent
from .config import REFERENCES, STRATEGIES, RobotConfig, RobotConfigError
from .strategies import (
    EnvironmentFeature,
    GroundingPlace,
    GroundingStrategy,
    LabelAtMeeting,
    NoGrounding,
    SeenMarker,
    SpatialEntropy,
    StrategyContext,
    StrategyError,
    StrategyFactory,
    make_strategy,
    places_to_ground,
    register_strategy,
    strategy_names,
    unregister_strategy,
)

__all__ = [
    "REFERENCES",
    "STRATEGIES",
    "EnvironmentFeature",
    "GroundingPlace",
    "GroundingStrategy",
    "LabelAtMeeting",
    "NoGrounding",
    "RobotAgent",
    "RobotConfig",
    "RobotConfigError",
    "SeenMarker",
    "SpatialEntropy",
    "StrategyContext",
    "StrategyError",
    "StrategyFactory",
    "make_robot_agent",
    "make_strategy",
    "places_to_ground",
    "register_strategy",
    "strategy_names",
    "unregister_strategy",
]
