"""Benchmark: the whole reference robot stack on 16 robots in the 11 x 11 m office.

Each robot runs `refagent.robot.RobotAgent` (sonar mapping, quad-tree planning,
behaviours, the label-at-meeting strategy and both protocols) inside the simulated
world. Prints the real-time factor per CPU second (one core) and per wall-clock second,
and how the CPU time splits between the agents and the world. The project's target is
at least 100x real time.

Run ``python -m groundsim.bench_stack`` (options: ``--robots``, ``--seconds``, ``--layout``,
``--strategy``, ``--seed``, ``--repeat``, ``--numpy``: the brain's numpy kernels even where
numba is installed, see refagent.brain.kernels). ``--breakdown`` adds one more run under
cProfile and prints how its CPU time splits over mapping, planning, behaviours, the
protocol and the world (`groundsim.cpu_breakdown`), and the functions that take the most.
``--digest`` runs the scenario once, untimed, and prints the sha256 of every observation and
action that crossed the port and of every robot's final map (`stack_digest`): a change to
the stack that is meant to be exact must leave both as they were.
"""

from __future__ import annotations

import argparse
import cProfile
import hashlib
import io
import json
import pstats
import time
from typing import Any

import numpy as np

from groundspec.version import add_version_option
from refagent.brain import kernels
from refagent.robot import STRATEGIES, make_robot_agent

from .collector import quiet_collector
from .cpu_breakdown import PARTS, breakdown
from .world import World

__all__ = ["main", "profile_stack", "run_stack_bench", "stack_digest"]

TARGET_REAL_TIME_FACTOR = 100.0


class _Wrapper:
    """An agent's stand-in on the port: the hooks pass through; subclasses watch steps."""

    def __init__(self, agent: Any) -> None:
        self.agent = agent

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        action: dict[str, Any] = self.agent.step(obs)
        return action

    def hook(self, request: dict[str, Any]) -> dict[str, Any]:
        result: dict[str, Any] = self.agent.hook(request)
        return result


class _Timed(_Wrapper):
    """Wraps an agent to add up the time its steps take, by the wall clock: reading the
    process's CPU clock is a system call of several microseconds here (about 3 % of a
    run at 192000 reads), while the wall clock costs a tenth of one. The agents' CPU
    time is then their share of the run's wall time applied to its CPU time, which a
    busy machine's other load leaves unbiased, since it interrupts all parts alike."""

    def __init__(self, agent: Any, clock: list[float]) -> None:
        super().__init__(agent)
        self.clock = clock

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        start = time.perf_counter()
        action: dict[str, Any] = self.agent.step(obs)
        self.clock[0] += time.perf_counter() - start
        return action


def run_stack_bench(
    robots: int = 16,
    seconds: float = 600.0,
    layout: str = "office_11",
    strategy: str = "label_at_meeting",
    seed: int = 1,
    repeat: int = 1,
) -> dict[str, float]:
    """Run the scenario ``repeat`` times from scratch; returns the figures of the quickest
    run by CPU time (as ``timeit`` does: other load on the machine only ever slows a run
    down, and every run simulates exactly the same thing)."""
    _check_scenario(robots, seconds, repeat)
    best: tuple[float, float, float] | None = None
    for _ in range(repeat):
        run = _run_once(robots, seconds, layout, strategy, seed)
        if best is None or run[1] < best[1]:
            best = run
    assert best is not None
    wall, cpu, agent_cpu = best
    return {
        "robots": robots,
        "seconds": seconds,
        "wall": wall,
        "cpu": cpu,
        "agent_cpu": agent_cpu,
        "cpu_factor": seconds / cpu,
        "wall_factor": seconds / wall,
    }


def profile_stack(
    robots: int = 16,
    seconds: float = 600.0,
    layout: str = "office_11",
    strategy: str = "label_at_meeting",
    seed: int = 1,
) -> pstats.Stats:
    """One run of the scenario under cProfile (slower than an unprofiled run)."""
    _check_scenario(robots, seconds)
    profiler = cProfile.Profile()
    _run_once(robots, seconds, layout, strategy, seed, profiler)
    return pstats.Stats(profiler, stream=io.StringIO())


class _Recorded(_Wrapper):
    """Wraps an agent and folds every observation and action into a digest."""

    def __init__(self, agent: Any, digest: Any) -> None:
        super().__init__(agent)
        self.digest = digest

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        action: dict[str, Any] = self.agent.step(obs)
        self.digest.update(json.dumps([obs, action], sort_keys=True).encode())
        return action


def stack_digest(
    robots: int = 16,
    seconds: float = 600.0,
    layout: str = "office_11",
    strategy: str = "label_at_meeting",
    seed: int = 1,
) -> dict[str, str]:
    """The sha256 of one run's port traffic (every observation and action, in order) and
    of the robots' final maps (log-odds and window), for telling an exact change to the
    stack from one that changes behaviour."""
    _check_scenario(robots, seconds)
    world = World(layout, np.random.default_rng(seed))
    port = hashlib.sha256()
    agents: list[Any] = []

    def factory(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Any:
        agent = make_robot_agent(agent_id, rng, params)
        agents.append(agent)
        return _Recorded(agent, port)

    world.add_agents(factory, list(range(1, robots + 1)), {"strategy": strategy})
    with quiet_collector():
        world.run(seconds)
    maps = hashlib.sha256()
    for agent in agents:
        maps.update(agent.grid.logodds.tobytes() + repr(agent.grid.origin_cell).encode())
    return {"port": port.hexdigest(), "maps": maps.hexdigest()}


def _check_scenario(robots: int, seconds: float, repeat: int = 1) -> None:
    if robots < 1 or seconds <= 0 or repeat < 1:
        raise ValueError("robots and repeat must be at least 1, seconds positive")


def _run_once(
    robots: int,
    seconds: float,
    layout: str,
    strategy: str,
    seed: int,
    profiler: cProfile.Profile | None = None,
) -> tuple[float, float, float]:
    """Wall time, CPU time and the agents' CPU time of one run (profiled over the
    simulation only, when a profiler is given: then the agents are not timed, so that
    the profile holds the stack alone)."""
    world = World(layout, np.random.default_rng(seed))
    agent_wall = [0.0]

    def factory(agent_id: int, rng: np.random.Generator, params: dict[str, Any]) -> Any:
        agent = make_robot_agent(agent_id, rng, params)
        return agent if profiler is not None else _Timed(agent, agent_wall)

    world.add_agents(factory, list(range(1, robots + 1)), {"strategy": strategy})
    wall0, cpu0 = time.perf_counter(), time.process_time()
    with quiet_collector():  # as the experiment runner does (groundsim.experiment.trial)
        if profiler is None:
            world.run(seconds)
        else:
            profiler.runcall(world.run, seconds)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    return wall, cpu, cpu * min(1.0, agent_wall[0] / max(wall, 1e-12))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_version_option(parser)
    parser.add_argument("--robots", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=600.0)
    parser.add_argument("--layout", default="office_11")
    parser.add_argument("--strategy", default="label_at_meeting", choices=STRATEGIES)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--repeat", type=int, default=1, help="runs; the quickest counts")
    parser.add_argument(
        "--numpy",
        action="store_true",
        help="use the brain's numpy kernels even where the compiled ones are installed",
    )
    parser.add_argument(
        "--digest",
        action="store_true",
        help="instead of timing, print the sha256 of one run's port traffic and final maps",
    )
    parser.add_argument(
        "--breakdown",
        action="store_true",
        help="add a profiled run and print where its CPU time goes",
    )
    args = parser.parse_args(argv)
    compiled = kernels.COMPILED
    if args.numpy:
        kernels.select(False)
    try:
        _report(parser, args)
    finally:
        kernels.select(compiled)  # as it was: main may be called in a longer process
    return 0


def _report(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Run the benchmark as asked and print its figures."""
    if args.digest:  # a check of exactness, not a timing
        try:
            d = stack_digest(args.robots, args.seconds, args.layout, args.strategy, args.seed)
        except ValueError as exc:
            parser.error(str(exc))
        which = "compiled (numba)" if kernels.COMPILED else "numpy"
        print(f"{args.robots} robots ({args.strategy}), {args.layout}, {args.seconds:g} s, "
              f"seed {args.seed}; {which} brain kernels")
        print(f"sha256 of the port traffic: {d['port']}")
        print(f"sha256 of the final maps:   {d['maps']}")
        return
    try:
        r = run_stack_bench(
            args.robots, args.seconds, args.layout, args.strategy, args.seed, args.repeat
        )
    except ValueError as exc:
        parser.error(str(exc))
    verdict = "meets" if r["cpu_factor"] >= TARGET_REAL_TIME_FACTOR else "misses"
    which = "compiled (numba)" if kernels.COMPILED else "numpy"
    print(
        f"{r['robots']:.0f} robots ({args.strategy}), {args.layout}, {r['seconds']:.0f} s "
        f"simulated in {r['wall']:.1f} s wall, {r['cpu']:.1f} s CPU; {which} brain kernels"
    )
    print(
        f"real-time factor: {r['cpu_factor']:.1f}x per CPU second ({verdict} the "
        f"{TARGET_REAL_TIME_FACTOR:.0f}x target); {r['wall_factor']:.1f}x by wall clock"
    )
    share = 100.0 * r["agent_cpu"] / r["cpu"]
    print(
        f"CPU split: agents {share:.0f} %, world {100.0 - share:.0f} %; the agents alone "
        f"run at {r['seconds'] / max(r['agent_cpu'], 1e-9):.1f}x"
    )
    if args.breakdown:
        _print_breakdown(
            profile_stack(args.robots, args.seconds, args.layout, args.strategy, args.seed)
        )


def _print_breakdown(stats: pstats.Stats, top: int = 12) -> None:
    """The parts' shares, then the functions with the most own time."""
    seconds = breakdown(stats)
    total = sum(seconds.values())
    print(f"profiled run: {total:.1f} s CPU under cProfile (numpy counts for its caller)")
    for part in [name for name, _ in PARTS] + ["other"]:
        if part in seconds:
            print(f"  {part:<11} {100.0 * seconds[part] / total:5.1f} %")
    print(f"the {top} functions with the most own time:")
    table = stats.stats  # type: ignore[attr-defined]
    ranked = sorted(table.items(), key=lambda item: -item[1][2])[:top]
    for (path, line, name), (_, calls, own, _, _) in ranked:
        where = f"{path.replace(chr(92), '/').rsplit('/', 1)[-1]}:{line}" if line else "~"
        print(f"  {100.0 * own / total:5.1f} %  {calls:8d} calls  {name} ({where})")


if __name__ == "__main__":
    raise SystemExit(main())
