"""Run the suite against one agent and reach a verdict per case: `run_suite`, `check_agent`.

The runner drives the scenarios of `conformance.scheduler` with hypothesis, seeded so a
run is repeatable (`seed`; the example database is off). Hypothesis stops at the first
failing example and shrinks it; the runner then records a failure for each case that
example violated (with its violations, the rendered message trace and the replay:
seed, the schedule's steps and the reproduce blob) and runs the scenario again with
those cases muted, so that one run gives a verdict on every case. Verdicts:

- `pass`: exercised at least once and never violated;
- `fail`: violated (details in `CaseResult.failure`);
- `inconclusive`: never exercised (the scenarios did not reach it);
- `n/a`: an optional case never exercised (the agent never chose that behaviour);
- `xfail` / `xpass`: the case is in the known-failing list and failed / passed; an
  `xpass` is a failure of the run (the list is stale).

Exit code (`SuiteResult.exit_code`): 3 when the agent broke the port (crashed, hung,
wrote garbage, or behaved differently when a schedule was replayed with the same
seeds), else 1 for any `fail` or `xpass`, else 2 for any `inconclusive` or when no case
ran at all, else 0. The first port error ends the run: it is neither replayed nor
shrunk (a replay of a hung agent would wait out its timeout again).
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, Phase, Verbosity, given, settings
from hypothesis import seed as hypothesis_seed
from hypothesis import strategies as st
from hypothesis.errors import Flaky
from hypothesis.reporting import with_reporter
from hypothesis.stateful import run_state_machine_as_test

from conformance.adapters import AgentFactory, HandleFactory, in_process
from conformance.cases import CASES, select_cases
from conformance.checks import Violation
from conformance.errors import AdapterError
from conformance.exit_codes import EXIT_ADAPTER_ERROR, EXIT_INCONCLUSIVE, EXIT_OK, EXIT_VIOLATION
from conformance.machines import spec_parameters
from conformance.scheduler import (
    AdapterAbort,
    RunConfig,
    Sink,
    ViolationFound,
    chaos_machine,
    convergence_test,
)

__all__ = [
    "DEFAULT_EXAMPLES",
    "CaseFailure",
    "CaseResult",
    "ConformanceFailure",
    "SuiteResult",
    "agreed_protocol",
    "check_agent",
    "read_known_failing",
    "run_suite",
]

DEFAULT_EXAMPLES = 100
"""Schedules the chaos scenario tries by default (enough to catch the quality set)."""
DEFAULT_STEPS = 40
"""Rules per schedule."""
DEFAULT_CONVERGENCE_EXAMPLES = 4
_MAX_RERUNS = 12


@dataclass
class CaseFailure:
    """Why a case failed: its violations, the message trace and how to replay."""

    violations: list[Violation]
    trace: str
    replay: str
    scenario: str


@dataclass
class CaseResult:
    """The verdict on one case."""

    id: str
    title: str
    verdict: str
    exercised: int
    failure: CaseFailure | None = None

    @property
    def clause(self) -> str:
        return self.id.split(".", 1)[0]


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
        if not self.cases or self.examples == 0:
            return EXIT_INCONCLUSIVE
        if any(c.verdict == "inconclusive" for c in self.cases):
            return EXIT_INCONCLUSIVE
        return EXIT_OK

    def summary(self) -> str:
        counts: dict[str, int] = {}
        for c in self.cases:
            counts[c.verdict] = counts.get(c.verdict, 0) + 1
        parts = ", ".join(f"{n} {v}" for v, n in sorted(counts.items()))
        head = f"{self.agent}: {len(self.cases)} cases ({parts}), {self.examples} schedules"
        head += f" in {self.seconds:.1f} s, seed {self.seed}"
        if self.adapter_error:
            first = self.adapter_error.splitlines()[0]
            if not first.startswith("adapter error"):  # not "adapter error: adapter error"
                first = "adapter error: " + first
            head += "\n" + first
        for c in self.cases:
            if c.verdict in ("fail", "xpass"):
                first = c.failure.violations[0].detail if c.failure else "passed but listed"
                head += f"\n  {c.verdict.upper()} {c.id}: {first[:300]}"
        return head


class ConformanceFailure(AssertionError):
    """Raised by `check_agent` when the agent fails the suite; `result` has the detail."""

    def __init__(self, result: SuiteResult) -> None:
        self.result = result
        super().__init__(result.summary())


_NOT_REPEATABLE = (
    "agent not repeatable: a schedule replayed with the same seeds made it behave "
    "differently, so no failure of it can be replayed or shrunk; an agent must draw "
    "all its randomness from the seed it is given (PORT-10), and not depend on the "
    "wall clock or on other runs"
)


def _flatten(exc: BaseException) -> list[BaseException]:
    """The exceptions inside a (nested) exception group, or the exception itself."""
    if isinstance(exc, BaseExceptionGroup):
        return [leaf for sub in exc.exceptions for leaf in _flatten(sub)]
    return [exc]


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
    `sim.collector` first changed a run of the reference agent from 111 schedules to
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


def _settings(examples: int, steps: int, shrink: bool) -> settings:
    phases = [Phase.explicit, Phase.generate] + ([Phase.shrink] if shrink else [])
    return settings(
        max_examples=examples,
        stateful_step_count=steps,
        deadline=None,
        database=None,
        phases=phases,
        suppress_health_check=list(HealthCheck),
        print_blob=True,
        report_multiple_bugs=False,
        verbosity=Verbosity.normal,
    )


def _replay(
    exc: BaseException, seed: int, scenario: str, attempt: int, reported: list[object]
) -> str:
    """How to replay a failure: the seed, the shrunk schedule hypothesis reported (its
    steps as code), and the reproduce blob from the exception's notes."""
    notes = [str(n) for n in getattr(exc, "__notes__", []) or []]
    steps = [str(r) for r in reported if "Trying example" not in str(r)]
    head = (
        f"scenario {scenario}, seed {seed}, rerun {attempt} (each rerun mutes the cases "
        "that failed before it); replay with the same seed and options"
    )
    return "\n".join([head, *steps, *notes])


def _run_scenario(
    scenario: str,
    cfg: RunConfig,
    sink: Sink,
    seed: int,
    examples: int,
    steps: int,
    shrink: bool,
    convergence_examples: int,
) -> None:
    """Run one scenario under hypothesis, seeded; raises what its failing example raised."""
    with _no_local_constants():
        if scenario == "chaos":
            machine = chaos_machine(cfg, sink)
            machine._hypothesis_internal_use_seed = seed  # read by run_state_machine_as_test
            run_state_machine_as_test(machine, settings=_settings(examples, steps, shrink))
            return
        body = convergence_test(cfg, sink)
        test = settings(_settings(convergence_examples, steps, shrink))(given(st.data())(body))
        hypothesis_seed(seed)(test)()


def run_suite(
    factory: HandleFactory,
    *,
    name: str = "agent",
    cases: Iterable[str] | None = None,
    known_failing: Iterable[str] = (),
    examples: int = DEFAULT_EXAMPLES,
    steps: int = DEFAULT_STEPS,
    convergence_examples: int = DEFAULT_CONVERGENCE_EXAMPLES,
    seed: int = 0,
    max_agents: int = 8,
    agent_params: Mapping[str, Any] | None = None,
    protocol_overrides: Mapping[str, float] | None = None,
    shrink: bool = True,
    tolerance: float = 0.05,
    grace: float = 0.5,
) -> SuiteResult:
    """Run the selected cases (IDs or wildcards; all by default) against `factory`.

    The checks use the protocol parameters the agents run with: `parameters.yaml` with
    the overrides of `agent_params["protocol"]` (PORT-10) and of `protocol_overrides`,
    which are also handed to the agents in that key. Raises ``ValueError`` for an
    unknown parameter name or a ``protocol`` key that is not an object."""
    t0 = time.perf_counter()
    selected = select_cases(list(cases) if cases is not None else None)
    known = set(known_failing)
    agent_params, protocol = agreed_protocol(agent_params, protocol_overrides)
    failures: dict[str, CaseFailure] = {}
    sink = Sink()
    adapter_error: str | None = None

    def config(active: set[str]) -> RunConfig:
        return RunConfig(
            factory=factory,
            protocol=protocol,
            agent_params=dict(agent_params or {}),
            active=frozenset(active),
            max_agents=max_agents,
            tolerance=tolerance,
            grace=grace,
        )

    def record(exc: ViolationFound, scenario: str, attempt: int, reported: list[object]) -> bool:
        replay = _replay(exc, seed, scenario, attempt, reported)
        new = False
        for v in exc.violations:
            if v.case not in failures:
                mine = [x for x in exc.violations if x.case == v.case]
                failures[v.case] = CaseFailure(mine, exc.trace, replay, scenario)
                new = True
        return new

    scenarios = ["chaos"]
    if convergence_examples > 0:
        scenarios.append("convergence")
    for scenario in scenarios:
        if adapter_error is not None:
            break
        for attempt in range(_MAX_RERUNS):
            active = set(selected) - set(failures)
            if not active:
                break
            cfg = config(active)
            reported: list[object] = []
            try:
                with with_reporter(reported.append):
                    _run_scenario(
                        scenario, cfg, sink, seed, examples, steps, shrink, convergence_examples
                    )
            except ViolationFound as exc:
                if not record(exc, scenario, attempt, reported):
                    break  # nothing new: a muted case raised through; stop here
                continue
            except AdapterAbort as exc:
                adapter_error = exc.error.report()
                if exc.trace:
                    adapter_error += "\n  message trace before it:\n" + _indent(exc.trace)
                break
            except AdapterError as exc:
                adapter_error = exc.report()
                break
            except Flaky as exc:
                # Replaying the same schedule with the same seeds made the agent behave
                # differently (hypothesis checks each failure, and the choices that led
                # to it, on a replay). What it did the first time is still evidence.
                for found in _flatten(exc):
                    if isinstance(found, ViolationFound):
                        record(found, scenario, attempt, reported)
                adapter_error = _NOT_REPEATABLE + "\n  hypothesis: " + str(exc).splitlines()[0]
                break
            break
    results = []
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
            verdict = "n/a" if c.optional else "inconclusive"
        if adapter_error is not None and fail is None and verdict not in ("xpass",):
            verdict = "inconclusive" if verdict != "pass" else verdict
        results.append(CaseResult(cid, c.title, verdict, n, fail))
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
            "max_agents": max_agents,
            "shrink": shrink,
            "tolerance": tolerance,
            "grace": grace,
            "agent_params": dict(agent_params or {}),
        },
    )


def agreed_protocol(
    agent_params: Mapping[str, Any] | None, overrides: Mapping[str, Any] | None
) -> tuple[dict[str, Any], dict[str, float]]:
    """The agents' parameter object and the checker's protocol parameters, built from
    the same overrides, so that no agent is judged by numbers it was not given."""
    params = dict(agent_params or {})
    given = params.get("protocol", {})
    if not isinstance(given, Mapping):
        raise ValueError(f"the parameter object's 'protocol' must be an object, got {given!r}")
    merged = {**given, **(overrides or {})}
    protocol = spec_parameters(merged)  # refuses unknown names
    if merged:
        params["protocol"] = merged
    return params, protocol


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
    (`conformance.adapters.InProcessHandle`); `options` are those of `run_suite`.
    """
    name = options.pop("name", getattr(factory, "__name__", "agent"))
    result = run_suite(in_process(factory, name=name, timeout=timeout), name=name, **options)
    if raise_on_failure and result.exit_code != EXIT_OK:
        raise ConformanceFailure(result)
    return result
