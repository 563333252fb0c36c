"""The reference robot: the protocol core driven by a behaviour-based brain with sonar
mapping and quad-tree planning, on the agent port (drive commands)."""

from .agent import RobotAgent, make_robot_agent
from .config import REFERENCES, STRATEGIES, RobotConfig, RobotConfigError

__all__ = [
    "REFERENCES",
    "STRATEGIES",
    "RobotAgent",
    "RobotConfig",
    "RobotConfigError",
    "make_robot_agent",
]
