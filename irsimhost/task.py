"""One task on the IR-SIM host: the team maps and grounds, then a goal appears.

The run has two phases, as an iteration of the project's experiments has:

1. ``mapping_time`` seconds with no goal in the arena: the robots explore, map with
   their sonar, meet (label-at-meeting) and demonstrate groundings to each other;
2. the goal marker appears at the world file's place (every agent first gets the
   ``begin_iteration`` hook, PORT-12) and the run goes on for ``task_time`` seconds or
   until every robot has found it. A robot that sees the goal stops there and tells
   the others (GR-1); a robot that understands the reference (GR-5) drives to it.

The result says, per robot, when it was told (the agent's ``told_at``: when it understood
a reference, which the port does not show) and when it found the goal (when the host
first showed it the goal marker), and so how it learnt where the goal was:
``found_itself``, ``told_and_reached``, ``told_not_reached`` or ``not_learnt`` (the
project's experiment runner's categories). ``muted`` robots never
hear the goal broadcast (``RadioConfig.goal_muted``): the untold control of a robot.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .host import HostConfig, IrsimHost

__all__ = ["RobotOutcome", "TaskResult", "run_task"]


@dataclass(frozen=True)
class RobotOutcome:
    """How one robot did in the task phase; times are seconds since the goal appeared."""

    robot: int
    told_at: float | None
    found_at: float | None

    @property
    def learnt(self) -> str:
        """``found_itself``, ``told_and_reached``, ``told_not_reached`` or ``not_learnt``."""
        if self.found_at is not None:
            told_first = self.told_at is not None and self.told_at <= self.found_at
            return "told_and_reached" if told_first else "found_itself"
        return "told_not_reached" if self.told_at is not None else "not_learnt"


@dataclass
class TaskResult:
    """The host at the end of the run and the outcome of every robot."""

    host: IrsimHost
    goal_shown_at: float
    outcomes: dict[int, RobotOutcome]

    def told_and_reached(self) -> list[int]:
        """Robots that were told the goal before they found it, and then found it."""
        return [r for r, o in self.outcomes.items() if o.learnt == "told_and_reached"]


def run_task(
    seed: int,
    mapping_time: float = 150.0,
    task_time: float = 150.0,
    world: str = "office",
    params: dict[str, Any] | None = None,
    config: HostConfig | None = None,
    muted: frozenset[int] = frozenset(),
    goal_at: tuple[float, float] | None = None,
) -> TaskResult:
    """Run the two phases on a fresh host seeded with ``seed``; see the module
    docstring. ``params`` go to every agent (``refagent.robot.RobotConfig`` keys);
    ``goal_at`` puts the goal elsewhere than the world file says (world metres)."""
    config = config or HostConfig()
    if muted:
        config = replace(config, radio=replace(config.radio, goal_muted=frozenset(muted)))
    host = IrsimHost(world, np.random.default_rng(seed), params=params, config=config)
    host.run(mapping_time)
    for robot_id in host.ids:
        host.agent(robot_id).hook({"hook": "begin_iteration"})
    host.show_goal(goal_at)
    start = host.t
    told: dict[int, float] = {}
    found: dict[int, float] = {}

    def watch(h: IrsimHost) -> bool:
        for robot_id in h.ids:
            agent = h.agent(robot_id)
            told_at = getattr(agent, "told_at", None)
            if told_at is not None and robot_id not in told:
                told[robot_id] = round(float(told_at) - start, 9)
            if robot_id in h.goal_seen_at and robot_id not in found:
                found[robot_id] = round(h.goal_seen_at[robot_id] - start, 9)
        return len(found) == len(h.ids)

    host.run(task_time, until=watch)
    outcomes = {r: RobotOutcome(r, told.get(r), found.get(r)) for r in host.ids}
    return TaskResult(host, start, outcomes)
