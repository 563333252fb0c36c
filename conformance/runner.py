"""Run the suite against one agent and reach a verdict per case: `run_suite`, `check_agent`.

The runner drives the scenarios of `groundconformance.scheduler` with hypothesis, seeded so a
run is repeatable (`seed`; the example database is off). Hypothesis stops at the first
failing example and shrinks it; the runner then records a failure for each case that
example violated (with its violations, the rendered message trace and the replay:
seed, the schedule's steps and the reproduce blob) and runs the scenario again with
those cases muted, so that one run gives a verdict on every case. Verdicts:

- `pass`: exercised at least once and never violated;
- `fail`: violated (details in `CaseResult.failure`);
- `inconclusive`: never exercised (the scenarios did not reach it);
- `n/a`: an optional case never exercised (the agent never chose that behaviour), or
  a case of a newer port version than the agent speaks (PORT-16);
- `xfail` / `xpass`: the case is in the known-failing list and failed / passed; an
  `xpass` is a failure of the run (the list is stale).

Exit code (`SuiteResult.exit_code`): 3 when the agent broke the port (crashed, hung,
wrote garbage, or behaved differently when a schedule was replayed with the same
seeds), else 1 for any `fail` or `xpass`, else 2 for any `inconclusive`, when no case
ran at all or when the run's budget ran out, else 0. The first port error ends the
run: it is neither replayed nor shrunk (a replay of a hung agent would wait out its
timeout again).

A run ends within its budget (`groundconformance.budget`: 300 s by default on the command
line, none by default here; shrinking at most 60 s and 300 schedules per failure)
whatever the agent does. Each failure records the
hypothesis choices of its (shrunk) schedule as a reproduce blob, so that
`groundconformance.replay` can run exactly that schedule again.
"""

from __future__ import annotations

import contextlib
import datetime
import functools
import platform
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import hypothesis
from hypothesis import HealthCheck, Phase, Verbosity, given, settings
from hypothesis import seed as hypothesis_seed
from hypothesis import strategies as st
from hypothesis.errors import Flaky
from hypothesis.reporting import with_reporter
from hypothesis.stateful import run_state_machine_as_test

from groundconformance.adapters import AgentFactory, AgentHandle, HandleFactory, in_process
from groundconformance.bounds import BOUNDS_CASES, bounds_test
from groundconformance.budget import (
    DEFAULT_BUDGET,
    DEFAULT_SHRINK_EXAMPLES,
    DEFAULT_SHRINK_SECONDS,
    BudgetExhausted,
    RunBudget,
    budgeted,
)
from groundconformance.cases import CASES, DOCS_URL, select_cases
from groundconformance.checks import Violation
from groundconformance.coverage import coverage_rows
from groundconformance.defaults import (
    DEFAULT_BOUNDS_EXAMPLES,
    DEFAULT_CONVERGENCE_EXAMPLES,
    DEFAULT_EXAMPLES,
    DEFAULT_STEPS,
)
from groundconformance.errors import AdapterError
from groundconformance.exit_codes import (
    EXIT_ADAPTER_ERROR,
    EXIT_INCONCLUSIVE,
    EXIT_OK,
    EXIT_VIOLATION,
)
from groundconformance.machines import agreed_protocol
from groundconformance.scheduler import (
    PROBE_EVENTS,
    AdapterAbort,
    RunConfig,
    ScheduleReplayed,
    Sink,
    ViolationFound,
    chaos_machine,
    convergence_test,
)
from groundconformance.schemas import PORT_VERSION

__all__ = [
    "DEFAULT_BUDGET",
    "DEFAULT_CONVERGENCE_EXAMPLES",
    "DEFAULT_EXAMPLES",
    "DEFAULT_SHRINK_EXAMPLES",
    "DEFAULT_SHRINK_SECONDS",
    "DEFAULT_STEPS",
    "CaseFailure",
    "CaseResult",
    "ConformanceFailure",
    "Progress",
    "SuiteResult",
    "agreed_protocol",
    "check_agent",
    "hypothesis_settings",
    "read_known_failing",
    "run_scenario",
    "run_suite",
]

_MAX_RERUNS = 12


@dataclass
class CaseFailure:
    """Why a case failed: its violations, the message trace and how to replay.

    `trace` is the rendered message sequence, `events` the same stretch of the trace as
    event dicts (`groundconformance.trace.TraceEvent.to_dict`). `blob` is the hypothesis
    reproduce blob of the failing schedule (None when it could not be read), made with
    hypothesis `hypothesis_version`, in the attempt in which the cases `active` were
    checked; `shrunk` is False when a bound of the budget cut shrinking short.
    """

    violations: list[Violation]
    trace: str
    replay: str
    scenario: str
    events: list[dict[str, Any]] = field(default_factory=list)
    blob: str | None = None
    active: list[str] = field(default_factory=list)
    shrunk: bool = True
    hypothesis_version: str = hypothesis.__version__


@dataclass
class CaseResult:
    """The verdict on one case; `reason` says in one line why it did not pass."""

    id: str
    title: str
    verdict: str
    exercised: int
    failure: CaseFailure | None = None
    reason: str = ""
    schedules: int = 0
    """In how many schedules the case applied (a hook for measuring spec coverage)."""

    @property
    def clause(self) -> str:
        return self.id.split(".", 1)[0]


@dataclass(frozen=True)
class Progress:
    """Where a run stands, for a progress display: schedules started of those planned
    (reruns after a failure and shrinking add to the plan), cases reached and failed so
    far, the phase (`searching`, `shrinking CASE`, `convergence`) and seconds spent and,
    when it can be told, left (`eta`, None while shrinking)."""

    schedules: int
    planned: int
    cases: int
    reached: int
    failed: int
    phase: str
    elapsed: float
    eta: float | None
    budget: float


@dataclass
class SuiteResult:
    """The verdicts of one run, and what is needed to report it."""

    agent: str
    cases: list[CaseResult]
    seed: int
    examples: int
    seconds: float
    adapter_error: str | None = None
    settings: dict[str, Any] = field(default_factory=dict)
    agent_stderr: list[str] = field(default_factory=list)
    """The last lines the agent wrote on standard error before it broke the port."""
    handshake: dict[str, str] = field(default_factory=dict)
    """What the agent said of itself: `name` and `version` (from `ready` over stdio)."""
    started_at: str = ""
    """When the run began, ISO 8601 in UTC."""
    budget_note: str | None = None
    """Why the run stopped before it had finished (its budget ran out), or None."""
    environment: dict[str, str] = field(default_factory=dict)
    """Python and hypothesis versions and the platform the run ran on."""
    clause_schedules: dict[str, int] = field(default_factory=dict)
    """Per spec clause, in how many schedules a case checking it applied (coverage)."""

    def coverage(self, docs: str = DOCS_URL) -> list[dict[str, Any]]:
        """The spec coverage of this run, linked into `docs`
        (`groundconformance.coverage.coverage_rows`)."""
        reached = {c.id: c.schedules for c in self.cases}
        return coverage_rows(reached, self.clause_schedules, [c.id for c in self.cases], docs)

    def by_id(self, case_id: str) -> CaseResult:
        return next(c for c in self.cases if c.id == case_id)

    def verdicts(self) -> dict[str, str]:
        return {c.id: c.verdict for c in self.cases}

    @property
    def failed(self) -> list[str]:
        return [c.id for c in self.cases if c.verdict in ("fail", "xpass")]

    @property
    def exit_code(self) -> int:
        if self.adapter_error is not None:
            return EXIT_ADAPTER_ERROR
        if self.failed:
            return EXIT_VIOLATION
        if not self.cases or self.examples == 0 or self.budget_note is not None:
            return EXIT_INCONCLUSIVE
        if any(c.verdict == "inconclusive" for c in self.cases):
            return EXIT_INCONCLUSIVE
        return EXIT_OK

    def summary(self, stderr_lines: int = 12) -> str:
        """The run in a few lines: the counts, then every case that did not pass with
        its clause and a one-line reason, then (when the agent broke the port) the
        error and the last `stderr_lines` lines of the agent's standard error."""
        counts: dict[str, int] = {}
        for c in self.cases:
            counts[c.verdict] = counts.get(c.verdict, 0) + 1
        parts = ", ".join(f"{n} {v}" for v, n in sorted(counts.items()))
        lines = [
            f"{self.agent}: {len(self.cases)} cases ({parts}), {self.examples} schedules"
            f" in {self.seconds:.1f} s, seed {self.seed}"
        ]
        if self.budget_note:
            lines.append(f"stopped early: {self.budget_note}")
        if self.adapter_error:
            first = self.adapter_error.splitlines()[0]
            if not first.startswith("adapter error"):  # not "adapter error: adapter error"
                first = "adapter error: " + first
            lines.append(first)
        for c in self.cases:
            if c.verdict != "pass":
                lines.append(f"  {c.verdict.upper():12s} {c.id} ({c.clause}): {c.reason}")
        if self.adapter_error and self.agent_stderr:
            tail = self.agent_stderr[-stderr_lines:]
            lines.append(f"the agent's last {len(tail)} line(s) on stderr:")
            lines += [f"  | {line}" for line in tail]
        return "\n".join(lines)


class ConformanceFailure(AssertionError):
    """Raised by `check_agent` when the agent fails the suite; `result` has the detail."""

    def __init__(self, result: SuiteResult) -> None:
        self.result = result
        super().__init__(result.summary())


_NOT_REPEATABLE = (
    "agent not repeatable: a schedule replayed with the same seeds made it behave "
    "differently, so no failure of it can be replayed or shrunk; an agent must draw "
    "all its randomness from the seed it is given (PORT-10), and not depend on the "
    "wall clock or on other runs (over stdio, nor on the agent its process held before "
    "a reset, PORT-14: --no-reset starts a process for every agent)"
)


def _flatten(exc: BaseException) -> list[BaseException]:
    """The exceptions inside a (nested) exception group, or the exception itself."""
    if isinstance(exc, BaseExceptionGroup):
        return [leaf for sub in exc.exceptions for leaf in _flatten(sub)]
    return [exc]


def _stop_inside(exc: BaseException) -> BaseException | None:
    """The `BudgetExhausted` or `AdapterAbort` that hypothesis wrapped in `exc`, if any.

    Stopping an example part-way makes hypothesis see it draw less than an earlier
    example with the same start did, and it reports that as flaky data generation,
    with the stop as the exception's context: the stop is what happened.
    """
    seen: set[int] = set()
    todo: list[BaseException] = [exc]
    while todo:
        e = todo.pop()
        if id(e) in seen:
            continue
        seen.add(id(e))
        if isinstance(e, BudgetExhausted | AdapterAbort):
            return e
        if isinstance(e, BaseExceptionGroup):
            todo.extend(e.exceptions)
        todo.extend(x for x in (e.__cause__, e.__context__) if x is not None)
    return None


def _scenario_stops(run: Callable[[], None]) -> None:
    """Run a scenario; a stop (budget, adapter) wrapped in a Flaky is raised as itself."""
    try:
        run()
    except Flaky as exc:
        stop = _stop_inside(exc)
        if stop is None:
            raise
        raise stop from None


def _indent(text: str) -> str:
    return "\n".join("    " + line for line in text.splitlines())


def read_known_failing(path: str | Path) -> list[str]:
    """Case IDs from a known-failing file: one per line, `#` starts a comment.

    ValueError naming the line when an entry is not a case ID.
    """
    out = []
    for n, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), 1):
        entry = line.split("#", 1)[0].strip()
        if not entry:
            continue
        if entry not in CASES:
            raise ValueError(f"{path}:{n}: {entry!r} is not a case ID")
        out.append(entry)
    return out


@contextlib.contextmanager
def _no_local_constants() -> Iterator[None]:
    """Keep hypothesis from drawing constants out of the modules loaded in the process.

    Hypothesis (since 6.131) now and then draws a literal found in the source of any
    non-library module imported so far, in place of a random choice. The schedules of a
    seed would then depend on which modules happen to be loaded: the agent's own, or
    those a test runner collected before the suite ran (measured: importing
    `groundsim.collector` first changed a run of the reference agent from 111 schedules to
    114, and a case to inconclusive). A conformance run must be repeatable from its
    seed alone, so while it runs the pool of local constants is empty and the cache of
    permitted constants is cleared on the way in and out. Older hypothesis versions have
    no such pool, and nothing is patched.
    """
    from hypothesis.internal.conjecture import providers

    original = getattr(providers, "_get_local_constants", None)
    cache = getattr(providers, "CONSTANTS_CACHE", None)
    if original is None or cache is None:
        yield
        return
    empty = type(providers.GLOBAL_CONSTANTS)()  # the pool's own type, with nothing in it

    def clear() -> None:
        inner = getattr(cache, "cache", cache)
        inner.clear()

    providers._get_local_constants = lambda: empty
    clear()
    try:
        yield
    finally:
        providers._get_local_constants = original
        clear()


def hypothesis_settings(examples: int, steps: int, shrink: bool) -> settings:
    """The hypothesis settings of a scenario: seeded by the runner, no example
    database (a run depends on its seed alone), no deadline (the budget and the port
    timeout bound time instead), and shrinking only when asked."""
    phases = [Phase.explicit, Phase.generate] + ([Phase.shrink] if shrink else [])
    return settings(
        max_examples=examples,
        stateful_step_count=steps,
        deadline=None,
        database=None,
        phases=phases,
        suppress_health_check=list(HealthCheck),
        print_blob=False,
        report_multiple_bugs=False,
        verbosity=Verbosity.normal,
    )


def _blob(choices: tuple[Any, ...] | None) -> str | None:
    """The reproduce blob of a schedule's choices (what `@reproduce_failure` reads)."""
    if choices is None:
        return None
    from hypothesis.core import encode_failure

    return encode_failure(choices).decode("ascii")


def _replay(seed: int, scenario: str, attempt: int, reported: list[object]) -> str:
    """How hypothesis printed the failing schedule (its steps as code), after a line
    saying where it came from; the command that reruns it is in the reports."""
    steps = [
        str(r)
        for r in reported
        if "Trying example" not in str(r) and not str(r).startswith("WARNING: Hypothesis")
    ]
    head = (
        f"scenario {scenario}, seed {seed}, rerun {attempt} (each rerun mutes the cases "
        "that failed before it)"
    )
    return "\n".join([head, *steps])


def run_scenario(
    scenario: str,
    cfg: RunConfig,
    sink: Sink,
    seed: int,
    examples: int,
    steps: int,
    shrink: bool,
    convergence_examples: int,
    reproduce: tuple[str, str] | None = None,
    bounds_examples: int = DEFAULT_BOUNDS_EXAMPLES,
) -> None:
    """Run one scenario under hypothesis, seeded; raises what its failing example raised.

    With `reproduce` (hypothesis version, blob) it runs exactly that one schedule, as
    `@hypothesis.reproduce_failure` does: it raises what the schedule raises, or
    `hypothesis.errors.DidNotReproduce` when the schedule passes now.
    """
    blob = None if reproduce is None else (reproduce[0], reproduce[1].encode("ascii"))
    with _no_local_constants():
        if scenario == "chaos":
            machine = chaos_machine(cfg, sink)
            machine._hypothesis_internal_use_seed = seed  # read by run_state_machine_as_test
            if blob is not None:
                machine._hypothesis_internal_use_reproduce_failure = blob
            chosen = hypothesis_settings(examples, steps, shrink)
            run_state_machine_as_test(machine, settings=chosen)
            return
        if scenario == "convergence":
            body, count = convergence_test(cfg, sink), convergence_examples
        elif scenario == "bounds":
            body, count = bounds_test(cfg, sink), bounds_examples
        else:
            raise ValueError(f"no scenario {scenario!r}")
        test = settings(hypothesis_settings(count, steps, shrink))(given(st.data())(body))
        if blob is not None:
            test = hypothesis.reproduce_failure(*blob)(test)
        hypothesis_seed(seed)(test)()


def _environment() -> dict[str, str]:
    return {
        "python": platform.python_version(),
        "hypothesis": hypothesis.__version__,
        "platform": platform.platform(),
    }


def run_suite(
    factory: HandleFactory,
    *,
    name: str = "agent",
    cases: Iterable[str] | None = None,
    known_failing: Iterable[str] = (),
    examples: int = DEFAULT_EXAMPLES,
    steps: int = DEFAULT_STEPS,
    convergence_examples: int = DEFAULT_CONVERGENCE_EXAMPLES,
    bounds_examples: int = DEFAULT_BOUNDS_EXAMPLES,
    seed: int = 0,
    max_agents: int = 8,
    agent_params: Mapping[str, Any] | None = None,
    protocol_overrides: Mapping[str, float] | None = None,
    shrink: bool = True,
    tolerance: float = 0.05,
    grace: float = 0.5,
    budget: float | None = None,
    shrink_seconds: float = DEFAULT_SHRINK_SECONDS,
    shrink_examples: int = DEFAULT_SHRINK_EXAMPLES,
    progress: Callable[[Progress], None] | None = None,
) -> SuiteResult:
    """Run the selected cases (IDs or wildcards; all by default) against `factory`.

    The checks use the protocol parameters the agents run with: `parameters.yaml` with
    the overrides of `agent_params["protocol"]` (PORT-10) and of `protocol_overrides`,
    which are also handed to the agents in that key. The run ends within `budget`
    seconds plus one port timeout (None or 0, the default here: unbounded, so that a
    test's verdicts never depend on the machine's load; the command line's default is
    `DEFAULT_BUDGET`), shrinking each failure for at most `shrink_seconds` and
    `shrink_examples` schedules (`groundconformance.budget`);
    `progress` is called as each schedule starts. Raises ``ValueError`` for an unknown
    parameter name or a ``protocol`` key that is not an object."""
    t0 = time.perf_counter()
    started_at = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    selected = select_cases(list(cases) if cases is not None else None)
    known = set(known_failing)
    agent_params, protocol = agreed_protocol(agent_params, protocol_overrides)
    clock = RunBudget(budget, shrink_seconds=shrink_seconds, shrink_examples=shrink_examples)
    failures: dict[str, CaseFailure] = {}
    sink = Sink(selected=frozenset(selected))
    adapter_error: str | None = None
    agent_stderr: list[str] = []
    handshake: dict[str, str] = {}
    phase = ["searching"]
    run_bounds = bounds_examples > 0 and any(cid.startswith(BOUNDS_CASES) for cid in selected)
    planned = [
        examples
        + (convergence_examples if convergence_examples > 0 else 0)
        + (bounds_examples if run_bounds else 0)
    ]

    def seen_agent(handle: AgentHandle) -> None:
        if not handshake:
            handshake["name"] = str(getattr(handle, "name", "") or name)
            handshake["version"] = str(getattr(handle, "version", "") or "")
            handshake["port_version"] = str(getattr(handle, "port_version", 1))

    guarded = budgeted(factory, clock, seen_agent)

    def tell() -> None:
        if progress is None:
            return
        done = sink.examples
        elapsed = clock.elapsed()
        eta: float | None = None
        if not clock.shrinking and done > 0:
            eta = max(0.0, planned[0] - done) * elapsed / done
            eta = min(eta, max(0.0, clock.remaining()))
        failed = {c for c in failures} | {v.case for v in sink.seen if v.case in selected}
        reached = {c for c in selected if sink.exercised.get(c, 0) > 0} | failed
        shown = phase[0]
        if clock.shrinking:
            shown += f" ({clock.shrink_status()})"
        progress(
            Progress(
                schedules=done,
                planned=max(planned[0], done),
                cases=len(selected),
                reached=len(reached & set(selected)),
                failed=len(failed & set(selected)),
                phase=shown,
                elapsed=elapsed,
                eta=eta,
                budget=clock.budget,
            )
        )

    def example_starts() -> None:
        clock.next_example()
        tell()

    def violation_found(exc: ViolationFound) -> None:
        if not clock.shrinking and shrink:
            clock.start_shrinking()
            phase[0] = "shrinking " + ", ".join(sorted({v.case for v in exc.violations}))
            planned[0] += 1  # at least the rerun after it

    sink.on_example = example_starts
    sink.on_violation = violation_found

    def config(active: set[str]) -> RunConfig:
        return RunConfig(
            factory=guarded,
            protocol=protocol,
            agent_params=dict(agent_params or {}),
            active=frozenset(active),
            max_agents=max_agents,
            tolerance=tolerance,
            grace=grace,
        )

    def record(
        exc: ViolationFound,
        scenario: str,
        attempt: int,
        reported: list[object],
        active: set[str],
        shrunk: bool,
    ) -> bool:
        replay = _replay(seed, scenario, attempt, reported)
        new = False
        for v in exc.violations:
            if v.case not in failures:
                mine = [x for x in exc.violations if x.case == v.case]
                failures[v.case] = CaseFailure(
                    mine,
                    exc.trace,
                    replay,
                    scenario,
                    events=exc.events,
                    blob=_blob(exc.choices),
                    active=sorted(active),
                    shrunk=shrunk,
                )
                new = True
        return new

    budget_note: str | None = None
    # The bounds scenario (groundconformance.bounds: openings, goal references) is the
    # shortest, so it goes first: a case it fails is muted in the longer ones.
    scenarios = ["bounds"] if run_bounds else []
    if examples > 0:
        scenarios.append("chaos")
    if convergence_examples > 0:
        scenarios.append("convergence")
    for scenario in scenarios:
        if adapter_error is not None or budget_note is not None:
            break
        phase[0] = {
            "convergence": "convergence (CV-1)",
            "bounds": "bounds (openings, goal references)",
        }.get(scenario, "searching")
        for attempt in range(_MAX_RERUNS):
            active = set(selected) - set(failures)
            if not active:
                break
            cfg = config(active)
            reported: list[object] = []
            sink.latest = None
            try:
                with with_reporter(reported.append):
                    _scenario_stops(
                        functools.partial(
                            run_scenario,
                            scenario,
                            cfg,
                            sink,
                            seed,
                            examples,
                            steps,
                            shrink,
                            convergence_examples,
                            bounds_examples=bounds_examples,
                        )
                    )
            except ViolationFound as exc:
                if not record(exc, scenario, attempt, reported, active, True):
                    break  # nothing new: a muted case raised through; stop here
                continue
            except BudgetExhausted as exc:
                if sink.latest is not None:  # the smallest failing schedule so far
                    clock.shrinks_cut += 1
                    new = record(sink.latest, scenario, attempt, [], active, False)
                    if exc.what == "shrink" and new:
                        continue
                if exc.what == "run":
                    budget_note = (
                        f"{exc.detail} after {sink.examples} schedules; the cases it had "
                        "not judged are inconclusive (raise it with --budget)"
                    )
                break
            except AdapterAbort as exc:
                adapter_error = exc.error.report()
                agent_stderr = list(exc.error.stderr_tail)
                if exc.trace:
                    adapter_error += "\n  message trace before it:\n" + _indent(exc.trace)
                break
            except AdapterError as exc:
                adapter_error = exc.report()
                agent_stderr = list(exc.stderr_tail)
                break
            except Flaky as exc:
                # Replaying the same schedule with the same seeds made the agent behave
                # differently (hypothesis checks each failure, and the choices that led
                # to it, on a replay). What it did the first time is still evidence.
                for found in _flatten(exc):
                    if isinstance(found, ViolationFound):
                        record(found, scenario, attempt, reported, active, True)
                adapter_error = _NOT_REPEATABLE + "\n  hypothesis: " + str(exc).splitlines()[0]
                break
            finally:
                clock.stop_shrinking()
                if phase[0].startswith("shrinking"):
                    phase[0] = "searching"
            break
    if (
        _REPEATABLE in selected
        and _REPEATABLE not in failures
        and adapter_error is None
        and budget_note is None
        and sink.probe is not None
    ):
        try:
            replayed = _check_repeatable(sink, config(set()), seed, steps, convergence_examples)
        except (AdapterAbort, AdapterError) as exc:
            error = exc.error if isinstance(exc, AdapterAbort) else exc
            adapter_error = error.report()
            agent_stderr = list(error.stderr_tail)
        except BudgetExhausted as exc:
            budget_note = f"{exc.detail} while replaying a schedule for {_REPEATABLE}"
        else:
            if replayed is not None:
                failures[_REPEATABLE] = replayed
    results = []
    # the agent's port version (PORT-16); before any agent started, as new as the suite's
    speaks = int(handshake.get("port_version", PORT_VERSION))
    for cid in selected:
        c = CASES[cid]
        fail = failures.get(cid)
        n = sink.exercised.get(cid, 0)
        if fail is not None:
            verdict = "xfail" if cid in known else "fail"
        elif cid in known:
            verdict = "xpass"
        elif n > 0:
            verdict = "pass"
        else:
            verdict = "n/a" if c.optional or c.port_version > speaks else "inconclusive"
        if adapter_error is not None and fail is None and verdict not in ("xpass",):
            verdict = "inconclusive" if verdict != "pass" else verdict
        reason = _reason(verdict, fail, sink.examples, adapter_error, budget_note)
        if verdict == "n/a" and c.port_version > speaks:
            reason = (
                f"the agent speaks port version {speaks}; this case needs version "
                f"{c.port_version} (the goal_understood hook, PORT-15)"
            )
        results.append(CaseResult(cid, c.title, verdict, n, fail, reason, sink.reached.get(cid, 0)))
    return SuiteResult(
        agent=name,
        cases=results,
        seed=seed,
        examples=sink.examples,
        seconds=time.perf_counter() - t0,
        adapter_error=adapter_error,
        settings={
            "examples": examples,
            "steps": steps,
            "convergence_examples": convergence_examples,
            "bounds_examples": bounds_examples,
            "max_agents": max_agents,
            "shrink": shrink,
            "tolerance": tolerance,
            "grace": grace,
            "agent_params": dict(agent_params or {}),
            "budget": budget or None,
            "shrink_seconds": shrink_seconds,
            "shrink_examples": shrink_examples,
        },
        agent_stderr=agent_stderr,
        handshake=handshake,
        started_at=started_at,
        budget_note=budget_note,
        environment=_environment(),
        clause_schedules=dict(sink.clauses),
    )


_REPEATABLE = "PORT-10.repeatable"


def _check_repeatable(
    sink: Sink, cfg: RunConfig, seed: int, steps: int, convergence_examples: int
) -> CaseFailure | None:
    """PORT-10 (and PORT-14 over stdio, where the replay runs in processes reset for
    it): run the probe schedule of `sink` again, exactly, and compare the two traces
    event by event. Returns the failure when they differ; counts the case as reached."""
    assert sink.probe is not None
    choices, first = sink.probe
    blob = _blob(choices)
    assert blob is not None
    replay_sink = Sink(selected=frozenset(), replaying=True)
    replay_sink.on_example = sink.on_example
    again: str | None = None
    try:
        with with_reporter(lambda _: None):
            run_scenario(
                "chaos",
                cfg,
                replay_sink,
                seed,
                1,
                steps,
                False,
                convergence_examples,
                reproduce=(hypothesis.__version__, blob),
            )
    except ScheduleReplayed as done:
        again = done.trace
    except Exception as exc:  # the schedule did not run through the same way
        again = f"(the replay stopped: {type(exc).__name__}: {exc})"
    sink.exercised[_REPEATABLE] += 1
    sink.reached[_REPEATABLE] += 1
    sink.clauses.update(CASES[_REPEATABLE].clauses)
    if again == first:
        return None
    old, new = first.splitlines(), (again or "").splitlines()
    at = next((k for k, (x, y) in enumerate(zip(old, new, strict=False)) if x != y), None)
    if at is None:
        at = min(len(old), len(new))
    shown = old[max(0, at - 20) : at + 1]
    detail = (
        f"a schedule replayed with the same seeds went differently from event line {at + 1}"
        f": first {old[at] if at < len(old) else '(the end)'!r}, then "
        f"{new[at] if at < len(new) else '(the end)'!r}; an agent must draw all its "
        "randomness from the seed it is given and depend on nothing else (PORT-10), and "
        "a reset agent must behave as a new one (PORT-14)"
    )
    return CaseFailure(
        [Violation(_REPEATABLE, 0.0, None, detail)],
        "\n".join(shown),
        f"scenario chaos, seed {seed}: the first schedule of at least {PROBE_EVENTS} events",
        "chaos",
        blob=blob,
    )


def _reason(
    verdict: str,
    failure: CaseFailure | None,
    schedules: int,
    adapter_error: str | None,
    budget_note: str | None,
) -> str:
    """Why a case did not pass, in one line ("" for a pass)."""
    if failure is not None:
        first = " ".join(failure.violations[0].detail.split())
        first = first if len(first) <= 200 else first[:197] + "..."
        note = "" if failure.shrunk else " (shrinking cut short by the budget)"
        return ("known failing: " if verdict == "xfail" else "") + first + note
    if verdict == "xpass":
        return "listed as known failing, but passed: the list is stale"
    if verdict == "n/a":
        return f"optional behaviour the agent never showed in {schedules} schedules"
    if verdict == "inconclusive":
        if adapter_error is not None:
            return "not judged: the run stopped when the agent broke the port"
        if budget_note is not None:
            return "not reached before the run's budget ran out"
        return f"never reached in {schedules} schedules"
    return ""


def check_agent(
    factory: AgentFactory,
    *,
    raise_on_failure: bool = True,
    timeout: float | None = None,
    **options: Any,
) -> SuiteResult:
    """Check an in-process agent factory `factory(agent_id, rng, params)` against the suite.

    For use inside any test suite: returns the `SuiteResult`, and raises
    `ConformanceFailure` (an AssertionError) when its exit code is not 0 unless
    `raise_on_failure` is false. `timeout` bounds each call of an agent in seconds
    (`groundconformance.adapters.InProcessHandle`); `options` are those of `run_suite`.
    """
    name = options.pop("name", getattr(factory, "__name__", "agent"))
    result = run_suite(in_process(factory, name=name, timeout=timeout), name=name, **options)
    if raise_on_failure and result.exit_code != EXIT_OK:
        raise ConformanceFailure(result)
    return result
