"""One trial as in the paper (section 14.5), run in the simulated world.

A trial is one arm (a cell of the grid) and one seed. It keeps one world and one team
for all its iterations, so maps and groundings carry over (the private frames stay
fixed, as the digest resolves). Each iteration:

1. every robot is taken out and re-placed at its start pose, a fresh goal marker is
   placed, and every agent gets the ``begin_iteration`` hook (PORT-12);
2. the world runs until every robot found the goal or the give-up time has passed; a
   robot that sees the goal leaves the arena for the rest of the iteration;
3. per robot: time to the goal (the give-up time if it gave up), whether it found it,
   and how it learnt where it was; per iteration: the deltas of the agents' counters
   (messages by type, groundings made, conflicts by case) and the groundings held.

Pairing: start poses and goals come from ``placements(layout, team, seed, iteration)``,
a generator seeded by (seed, iteration) only, so the control arm and every treatment
arm of a configuration run the same starts and goals, iteration by iteration. The
world's and the agents' generators are seeded by the seed only (common random numbers
across arms). The result is plain data (lists, dicts, numbers, bytes), so it pickles
to any worker and back.
"""

from __future__ import annotations

import math
import time
import zlib
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from groundsim.collector import quiet_collector
from groundsim.layout import Layout, load_layout
from groundsim.world import World
from refagent.robot import RobotAgent, make_robot_agent

from .checkpoint import Checkpoint, make_checkpoint, restore, task_digest
from .recording import IterationRecorder, RecordPlan
from .spec import Cell, ExperimentSpec, TrialKey, world_config

__all__ = [
    "LEARNT",
    "MAP_ROBOTS",
    "Placement",
    "TrialRun",
    "TrialTask",
    "drive_trial",
    "placements",
    "run_trial",
]

_PLACEMENT_STREAM = 2
_WORLD_STREAM = 1
_AGENT_STREAM = 3
MAP_ROBOTS = 2
"""How many robots' own maps a trial keeps at its end (for the Fig 14.2 analogue)."""

LEARNT = ("found_itself", "told_and_reached", "told_not_reached", "not_learnt")
"""How a robot learnt the goal in an iteration: it saw the goal without having been
told; it was told by a peer and then reached it; it was told but gave up; it gave up
without being told."""

Progress = Callable[[str, int], None]


@dataclass(frozen=True)
class Placement:
    """Start poses (robot id -> world x, y, theta) and the goal of one iteration."""

    poses: dict[int, tuple[float, float, float]]
    goal: tuple[float, float]


@dataclass(frozen=True)
class TrialTask:
    """Everything a worker needs to run one trial: plain, picklable data; ``resume`` is
    the trial's latest checkpoint, if it has one."""

    trial: TrialKey
    iterations: int
    robot: dict[str, Any] = field(default_factory=dict)
    world: dict[str, Any] = field(default_factory=dict)
    resume: Checkpoint | None = None
    record: RecordPlan | None = None
    """Which iterations to record for replay (``groundsim.experiment.recording``); None: none."""

    @classmethod
    def of(cls, spec: ExperimentSpec, key: TrialKey) -> TrialTask:
        """The task of trial ``key`` of the run ``spec``: its robot (with its cell's
        variant), the world, and what it records for replay."""
        return cls(key, spec.iterations, spec.robot_for(key.cell), dict(spec.world),
                   record=spec.record_plan(key))  # fmt: skip

    @property
    def digest(self) -> str:
        """What the trial's state depends on besides the sources (``task_digest``): a
        recorded trial's checkpoint holds its recording so far, so the plan counts too."""
        record = None if self.record is None else self.record.to_json()
        return task_digest(self.trial.trial_id, self.robot, self.world, record)


def placements(
    layout: Layout, team_size: int, seed: int, iteration: int, radius: float, separation: float
) -> Placement:
    """The start poses and goal of one iteration, independent of the arm.

    Robots are drawn one by one from the layout's spawn regions, at least
    ``separation`` apart; the goal is drawn from the same free space afterwards.
    """
    rng = np.random.default_rng([seed, _PLACEMENT_STREAM, iteration])
    poses: dict[int, tuple[float, float, float]] = {}
    for robot_id in range(1, team_size + 1):
        for _ in range(1000):
            x, y = layout.sample_free_point(rng, radius)
            if all(math.hypot(x - p[0], y - p[1]) >= separation for p in poses.values()):
                break
        else:
            raise ValueError(
                f"{layout.name}: cannot place {team_size} robots {separation} m apart"
            )
        poses[robot_id] = (x, y, float(rng.uniform(-math.pi, math.pi)))
    goal = layout.sample_free_point(rng, radius)
    return Placement(poses, goal)


def _run_iteration(
    world: World,
    agents: dict[int, RobotAgent],
    place: Placement,
    iteration: int,
    steps_limit: int,
    give_up: float,
    recorder: IterationRecorder | None = None,
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Place the team and the goal, run until every robot found the goal or gave up;
    returns the robots' rows and the iteration's row. A ``recorder`` watches it (it
    only reads; see ``groundsim.experiment.recording``)."""
    ids = sorted(agents)
    rate = world.config.control_rate
    for robot_id in world.active_ids:
        world.remove_robot(robot_id)
    # messages of the last iteration (a finder's goal broadcast above all) must not
    # reach robots that have begun the next one
    world.radio.clear()
    for robot_id in ids:
        world.place_robot(robot_id, place.poses[robot_id])
        agents[robot_id].hook({"hook": "begin_iteration"})
    world.place_goal(*place.goal)
    if recorder is not None:
        recorder.begin(world, agents, place.goal)
    before = {i: Counter(agents[i].stats) for i in ids}
    start = world.step_index
    found_at: dict[int, float] = {}
    told_at: dict[int, float] = {}
    while world.active_ids and world.step_index - start < steps_limit:
        world.step()
        elapsed = (world.step_index - start) / rate
        for robot_id in world.active_ids:
            agent = agents[robot_id]
            if agent.told_at is not None and robot_id not in told_at:
                told_at[robot_id] = elapsed
            if agent.found_goal:
                found_at[robot_id] = elapsed
                world.remove_robot(robot_id)
        if recorder is not None:
            recorder.after_step(world, agents, world.step_index - start, told_at, found_at)
    duration = (world.step_index - start) / rate
    if recorder is not None:
        recorder.end(world, agents, world.step_index - start, steps_limit)
    world.clear_goal()
    delta: Counter[str] = Counter()
    for robot_id in ids:
        d = Counter(agents[robot_id].stats)
        d.subtract(before[robot_id])
        delta.update({k: v for k, v in d.items() if v})
    robot_rows: list[dict[str, Any]] = []
    for robot_id in ids:
        found = robot_id in found_at
        told = told_at.get(robot_id)
        if found:
            told_first = told is not None and told <= found_at[robot_id]
            learnt = "told_and_reached" if told_first else "found_itself"
        else:
            learnt = "told_not_reached" if told is not None else "not_learnt"
        sx, sy, st = place.poses[robot_id]
        robot_rows.append(
            {
                "iteration": iteration,
                "robot": robot_id,
                "time": found_at.get(robot_id, give_up),
                "found": found,
                "learnt": learnt,
                "told_at": told,
                "start_x": sx,
                "start_y": sy,
                "start_theta": st,
            }
        )
    held = [len(agents[i].store) for i in ids]
    summary = {
        "iteration": iteration,
        "duration": duration,
        "goal_x": place.goal[0],
        "goal_y": place.goal[1],
        "groundings_held": sum(held),
        "groundings_mean": sum(held) / len(held),
        "made": sum(v for k, v in delta.items() if k.startswith("grounded_")),
        "meetings": delta.get("grounded_meeting", 0) // 2,
        "meeting_invitations": delta.get("sent_LABEL_MEETING_START", 0),
        "demonstrations": delta.get("sent_THIS_IS_LOC", 0),
        "demonstration_invitations": delta.get("sent_DEMO_LOC", 0),
        "conflicts": {k[5:]: v for k, v in sorted(delta.items()) if k.startswith("case_")},
        "stats": dict(sorted(delta.items())),
    }
    return robot_rows, summary


class TrialRun:
    """A trial in progress: its world, its team and the rows of the iterations run.

    ``TrialRun(task)`` builds the trial afresh; ``TrialRun(task, resume=checkpoint)``
    continues it from a checkpoint (``groundsim.experiment.checkpoint``), or raises
    ``CheckpointError`` if the checkpoint is refused. ``run_iteration()`` runs the next
    iteration, ``checkpoint()`` saves the state between two iterations and ``result()``
    is the trial's result once every iteration has run.
    """

    def __init__(self, task: TrialTask, resume: Checkpoint | None = None) -> None:
        # both clocks include the set-up; CPU time is this thread's, not the process's,
        # since a Dask worker runs trials in threads
        self._started = time.perf_counter()
        self._cpu_started = time.thread_time()
        self.task = task
        cell: Cell = task.trial.cell
        self.config = world_config(task.world)
        self.layout = load_layout(cell.layout_name)
        self.ids = list(range(1, cell.team_size + 1))
        self.give_up = float(task.robot.get("give_up_time", 600.0))
        self.steps_limit = round(self.give_up * self.config.control_rate)
        self.digest = task.digest
        self.resumed_from = 0
        if resume is not None:
            state = restore(resume, task.trial.trial_id, self.digest)
            self.world: World = state["world"]
            self.agents: dict[int, RobotAgent] = state["agents"]
            self.robot_rows: list[dict[str, Any]] = state["robot_rows"]
            self.iteration_rows: list[dict[str, Any]] = state["iteration_rows"]
            self.wall_before: float = state["wall_seconds"]
            # None: the checkpoint predates CPU accounting, so the trial's total is unknown
            self.cpu_before: float | None = state.get("cpu_seconds")
            self.recordings: dict[int, bytes] = state.get("recordings", {})
            self.resumed_from = len(self.iteration_rows)
            return
        seed = task.trial.seed
        params = dict(task.robot)
        params["strategy"] = cell.strategy
        params["reference"] = cell.reference
        self.world = World(self.layout, np.random.default_rng([seed, _WORLD_STREAM]), self.config)
        agent_rngs = np.random.default_rng([seed, _AGENT_STREAM]).spawn(cell.team_size)
        first = self._placement(0)
        self.agents = {}
        for robot_id, rng in zip(self.ids, agent_rngs, strict=True):
            self.agents[robot_id] = make_robot_agent(robot_id, rng, params)
            self.world.add_robot(robot_id, self.agents[robot_id], pose=first.poses[robot_id])
        self.robot_rows = []
        self.iteration_rows = []
        self.recordings = {}
        self.wall_before = 0.0
        self.cpu_before = 0.0

    @property
    def done(self) -> int:
        """Iterations finished."""
        return len(self.iteration_rows)

    def _placement(self, iteration: int) -> Placement:
        cell = self.task.trial.cell
        return placements(
            self.layout, cell.team_size, self.task.trial.seed, iteration,
            self.config.robot.radius, self.config.spawn_separation,
        )  # fmt: skip

    def run_iteration(self) -> None:
        """Run the next iteration and keep its rows."""
        iteration = self.done
        plan = self.task.record
        recorder = None
        if plan is not None and iteration in plan.iterations:
            recorder = IterationRecorder(plan, iteration)
        rows, summary = _run_iteration(
            self.world, self.agents, self._placement(iteration), iteration,
            self.steps_limit, self.give_up, recorder,
        )  # fmt: skip
        self.robot_rows.extend(rows)
        self.iteration_rows.append(summary)
        if recorder is not None:
            self.recordings[iteration] = recorder.encoded()

    def wall_seconds(self) -> float:
        """Wall time spent on the trial so far, earlier sessions of a resumed trial
        included (a measurement, never part of a result)."""
        return self.wall_before + time.perf_counter() - self._started

    def cpu_seconds(self) -> float | None:
        """CPU time of the thread that ran the trial, its set-up and earlier sessions
        included (a measurement, never part of a result); None when an earlier session
        did not count it."""
        if self.cpu_before is None:
            return None
        return self.cpu_before + time.thread_time() - self._cpu_started

    def checkpoint(self) -> Checkpoint:
        """The trial's state now, between two iterations."""
        state = {
            "world": self.world,
            "agents": self.agents,
            "robot_rows": self.robot_rows,
            "iteration_rows": self.iteration_rows,
            "wall_seconds": self.wall_seconds(),
            "cpu_seconds": self.cpu_seconds(),
        }
        if self.task.record is not None:
            state["recordings"] = self.recordings
        return make_checkpoint(self.task.trial.trial_id, self.done, self.digest, state)

    def result(self) -> dict[str, Any]:
        """The trial's results as plain data (see the module docstring)."""
        world, agents, ids = self.world, self.agents, self.ids
        groundings = []
        for robot_id in ids:
            frame = world.frame(robot_id)
            for g in agents[robot_id].store:
                wx, wy = frame.to_world(g.x, g.y)
                groundings.append(
                    {
                        "robot": robot_id,
                        "label": g.label,
                        "x": wx,
                        "y": wy,
                        "own_x": g.x,
                        "own_y": g.y,
                        "refcount": g.refcount,
                    }
                )
        maps = []
        for robot_id in ids[:MAP_ROBOTS]:
            grid = agents[robot_id].grid
            states = np.ascontiguousarray(grid.states(), dtype=np.int8)
            frame = world.frame(robot_id)
            maps.append(
                {
                    "robot": robot_id,
                    "shape": list(states.shape),
                    "states": zlib.compress(states.tobytes()),
                    "origin_cell": list(grid.origin_cell),
                    "resolution": grid.resolution,
                    "frame": [frame.ox, frame.oy, frame.phi],
                }
            )
        return {
            "trial_id": self.task.trial.trial_id,
            "cell": self.task.trial.cell.key,
            "seed": self.task.trial.seed,
            "iterations": self.iteration_rows,
            "robots": self.robot_rows,
            "groundings": groundings,
            "maps": maps,
            "dropped_messages": sum(world.dropped_messages.values()),
            "invalid_actions": sum(world.invalid_actions.values()),
            "recordings": dict(sorted(self.recordings.items())),
        }


def run_trial(
    task: TrialTask,
    progress: Progress | None = None,
    on_checkpoint: Callable[[Checkpoint], None] | None = None,
    resume: Checkpoint | None = None,
) -> dict[str, Any]:
    """Run one trial; returns its results as plain data (see the module docstring).

    ``progress(trial_id, iterations_done)`` is called after every iteration (and once
    at the start of a resumed trial). With ``on_checkpoint``, the trial's checkpoint is
    made after every iteration but the last and handed to it before ``progress``.
    ``resume`` continues the trial from a checkpoint (``CheckpointError`` if refused).
    """
    return drive_trial(TrialRun(task, resume), progress, on_checkpoint)


def drive_trial(
    run: TrialRun,
    progress: Progress | None = None,
    on_checkpoint: Callable[[Checkpoint], None] | None = None,
) -> dict[str, Any]:
    """Run the remaining iterations of ``run`` (see ``run_trial``); its result."""
    trial_id = run.task.trial.trial_id
    total = run.task.iterations
    if run.resumed_from and progress is not None:
        progress(trial_id, run.done)
    # the world and the team are built: from here on the loop's own churn is all the
    # collector need watch (groundsim.collector)
    with quiet_collector():
        while run.done < total:
            run.run_iteration()
            if on_checkpoint is not None and run.done < total:
                on_checkpoint(run.checkpoint())
            if progress is not None:
                progress(trial_id, run.done)
    return run.result()
