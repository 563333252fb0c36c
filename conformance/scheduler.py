"""The scheduler: hypothesis chooses the interleavings and faults; the checks judge them.

Two scenarios, both driven by hypothesis data and both stepping agents only through a
`groundconformance.checks.Checker`:

- `chaos_machine(config, sink)` builds a `RuleBasedStateMachine` over a world of 2..8
  agents placed close enough that their own triggers fire. Its rules run the clock in
  small and large steps (so timers fire), deliver what is due, drop, duplicate, delay
  and reorder messages in flight, move agents into and out of range and hide them,
  crash and restart them, inject malformed and unknown messages (bad JSON, wrong
  types, unknown types, wrong conversations, strangers), create groundings through
  the hooks (also under a label a proposal in flight is about to name, so LM-7 is
  exercised), start meetings and demonstrations with the `initiate` hook, also two
  agents inviting each other in the same step, set up each case of the decision table
  before a demonstration, and show agents the goal. After every rule an invariant
  raises `ViolationFound` for any violation of an active case.
- `convergence_test(config, sink)` is a `@given` test of clause CV-1: n agents hold
  one grounding at each of k places, every agent but a hub demonstrates each place to
  the hub three times over (CV-1's bound), fault-free, and then all must agree.

Failures shrink (hypothesis) to a short schedule; `ViolationFound` carries the
violations and the rendered message trace of the failing run; hypothesis adds the
steps of the schedule and, with `print_blob`, the reproduce blob to its notes. An
agent that breaks the port (an `AdapterError`: it crashed, hung, wrote garbage) stops
a scenario at once with `AdapterAbort`, which hypothesis does not replay or shrink.
"""

from __future__ import annotations

import functools
import math
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from hypothesis import strategies as st
from hypothesis.stateful import (
    RuleBasedStateMachine,
    initialize,
    invariant,
    precondition,
    rule,
)

from groundconformance.adapters import HandleFactory
from groundconformance.cases import CASES
from groundconformance.checks import Checker, Violation
from groundconformance.errors import AdapterError
from groundconformance.harness import HarnessWorld

__all__ = [
    "PROBE_EVENTS",
    "AdapterAbort",
    "RunConfig",
    "ScheduleReplayed",
    "Sink",
    "ViolationFound",
    "chaos_machine",
    "convergence_test",
]

_STRANGER = 900_000  # ids of agents that are not in the world
_INJECTED_ID = 10**15  # msg_ids of injected messages: far above any real agent's


@dataclass
class RunConfig:
    """What the scenarios need: the agent, the parameters, which cases raise."""

    factory: HandleFactory
    protocol: Mapping[str, float]
    agent_params: Mapping[str, Any] = field(default_factory=dict)
    active: frozenset[str] = frozenset()
    max_agents: int = 8
    tolerance: float = 0.05
    grace: float = 0.5
    trace_lines: int = 120


@dataclass
class Sink:
    """What the scenarios hand back across examples: coverage, every violation, the
    latest failing example, and the runner's hooks.

    `on_example` is called as each example (schedule) starts, before it starts any
    agent; the runner's budget raises from it, and its progress display counts there.
    `latest` is the last `ViolationFound` raised, so that a run stopped while
    shrinking still reports the smallest failing schedule found so far.
    """

    exercised: Counter[str] = field(default_factory=Counter)
    reached: Counter[str] = field(default_factory=Counter)
    """In how many schedules each case applied at least once (for spec coverage)."""
    clauses: Counter[str] = field(default_factory=Counter)
    """In how many schedules any case checking each clause applied (`Case.clauses`),
    of the cases in `selected` (None: every case)."""
    selected: frozenset[str] | None = None
    probe: tuple[tuple[Any, ...], str] | None = None
    """The choices and the full rendered trace of the first schedule whose trace held
    at least `PROBE_EVENTS` events: the schedule replayed for PORT-10.repeatable."""
    replaying: bool = False
    """Set for that replay: the schedule's end raises `ScheduleReplayed` with its trace."""
    seen: list[Violation] = field(default_factory=list)
    examples: int = 0
    latest: ViolationFound | None = None
    on_example: Callable[[], None] | None = None
    on_violation: Callable[[ViolationFound], None] | None = None

    def example_starts(self) -> None:
        if self.on_example is not None:
            self.on_example()
        self.examples += 1

    def schedule_ends(self, exercised: Mapping[str, int]) -> None:
        """Count what one schedule reached: its cases, and the clauses they check."""
        self.exercised.update(exercised)
        self.schedule_reached({c for c, k in exercised.items() if k > 0})

    def schedule_reached(self, hit: set[str]) -> None:
        """Count the cases one schedule reached, and the clauses they check."""
        self.reached.update(hit)
        mine = [c for c in hit if c in CASES and (self.selected is None or c in self.selected)]
        self.clauses.update({clause for c in mine for clause in CASES[c].clauses})

    def schedule_trace(self, world: HarnessWorld) -> None:
        """At a schedule's end: keep it as the probe, or hand the replay's trace back."""
        if self.replaying:
            raise ScheduleReplayed(world.trace.render(steps=True))
        if self.probe is None and len(world.trace) >= PROBE_EVENTS:
            choices = current_choices()
            if choices is not None:
                self.probe = (choices, world.trace.render(steps=True))

    def found(self, exc: ViolationFound) -> None:
        self.latest = exc
        if self.on_violation is not None:
            self.on_violation(exc)


def current_choices() -> tuple[Any, ...] | None:
    """The choices hypothesis has made so far in the running example, or None.

    Replaying them (`hypothesis.reproduce_failure`) reruns exactly this example up to
    here; a failure raised now needs no more. Read through hypothesis internals, so
    anything unexpected gives None (the failure is then reported without a replay blob).
    """
    try:
        from hypothesis.control import current_build_context

        return tuple(current_build_context().data.choices)
    except Exception:
        return None


PROBE_EVENTS = 200
"""Trace events a schedule needs to be the one replayed for PORT-10.repeatable."""


class ScheduleReplayed(Exception):
    """The end of the replay of the probe schedule, with its full rendered trace."""

    def __init__(self, trace: str) -> None:
        self.trace = trace
        super().__init__("schedule replayed")


class ViolationFound(AssertionError):
    """An active case was violated; carries the violations, the trace (rendered, and
    its events as dicts) and the choices that made the example (see `current_choices`).
    """

    def __init__(
        self,
        violations: list[Violation],
        trace: str,
        events: list[dict[str, Any]] | None = None,
        choices: tuple[Any, ...] | None = None,
    ) -> None:
        self.violations = violations
        self.trace = trace
        self.events = list(events or [])
        self.choices = choices
        lines = [f"{v.case} at t={v.t:.2f}: {v.detail}" for v in violations]
        super().__init__("\n".join(lines) + "\n\nmessage trace:\n" + trace)


class AdapterAbort(BaseException):
    """An agent broke the port (`error`, an `AdapterError`): the scenario stops at once.

    A BaseException, so that hypothesis lets it through as it does KeyboardInterrupt,
    instead of taking it for a failing example to replay and shrink: every replay of a
    hung agent would wait out its timeout again (a hundred replays of a 5 s timeout
    are minutes), and a crash needs no shrunk schedule to be reported. `trace` is the
    end of the message trace before it.
    """

    def __init__(self, error: AdapterError, trace: str) -> None:
        self.error = error
        self.trace = trace
        super().__init__(error.report())


_ABORT_TRACE_LINES = 30
# steps of 0.1 s `late_accept` waits for the initiator to accept the responder's label
_LATE_ACCEPT_WAIT = 10
_FINE_STEP = 0.1  # seconds: the step with which timers are approached and passed
_REACH_STEP = 0.5  # seconds: the step while a held-back conversation reaches its state
_REACH_TICKS = 16  # steps it may take (the demonstrator drives 1.5 m at 0.5 m/s)
_NEVER = 1e6  # seconds: an arrival held back this long does not happen in a schedule

_Method = TypeVar("_Method", bound=Callable[..., None])


def _stops_on_adapter_error(method: _Method) -> _Method:
    """A rule of the chaos machine that raises `AdapterAbort` for an `AdapterError`."""

    @functools.wraps(method)
    def rule_body(self: Any, *args: Any, **kwargs: Any) -> None:
        try:
            method(self, *args, **kwargs)
        except AdapterError as exc:
            world = getattr(self, "world", None)
            trace = "" if world is None else world.trace.render(last=_ABORT_TRACE_LINES)
            raise AdapterAbort(exc, trace) from exc

    return rule_body  # type: ignore[return-value]


def _raise_new(checker: Checker, config: RunConfig, done: int, sink: Sink) -> int:
    new = checker.violations[done:]
    sink.seen.extend(new)
    active = [v for v in new if v.case in config.active]
    if active:
        trace = checker.world.trace
        exc = ViolationFound(
            active,
            trace.render(last=config.trace_lines),
            trace.window(config.trace_lines),
            current_choices(),
        )
        sink.found(exc)
        raise exc
    return len(checker.violations)


_BAD_JSON = ['{"v": 1, "type": "LABEL_MEETING_START", "sender": ', "not json at all", "[1, 2"]
_WRONG_TYPES: list[dict[str, Any]] = [
    {"sender": "seven"},
    {"msg_id": -3},
    {"body": {"label": "17"}},
    {"v": 2},
    {"in_reply_to": "x"},
]
_REPLY_TYPES = [
    ("WILL_FOLLOW", {}),
    ("LOC_LABELLED", {"label": 17}),
    ("LOC_OVERRIDE", {"label": 17, "refcount": 4}),
    ("LOC_FORGET", {"label": 17}),
    ("LABEL_MEETING_ACCEPT", {"label": 17}),
    ("LABEL_MEETING_LOC_NAME", {"label": 17}),
    ("THIS_IS_LOC", {"label": 17, "refcount": 2}),
    ("DEMO_DECLINE", {}),
    ("LABEL_MEETING_DECLINE", {}),
]


_TABLE_CELLS = [
    (case, cmp)
    for cmp in ("tie", "lower", "higher")
    for case in ("case2", "case1", "case3_diff", "case3_same", "none", "case3_nearer")
]
"""Every (case, comparison) cell of the decision table the scheduler sets up;
"case3_nearer" is case 3 with the same grounding where another of the observer's
groundings lies nearer to P than A (CR-2)."""


def _populations(max_agents: int) -> list[int]:
    """Population sizes 2..max_agents, small ones more often: every size is tried, and a
    small world is cheap (an agent over stdio is a process to start)."""
    sizes = [2, 2, 3, 3, 4, 4, 5, 6, 7, 8]
    return [n for n in sizes if n <= max_agents] or [2]


def chaos_machine(config: RunConfig, sink: Sink) -> type[RuleBasedStateMachine]:
    """The scheduler's state machine class for `config` (see the module docstring)."""

    agent_index = st.integers(0, 7)
    low, high = _label_range(config)

    class ChaosWorld(RuleBasedStateMachine):
        def __init__(self) -> None:
            super().__init__()
            self.world: HarnessWorld | None = None
            self.checker: Checker | None = None
            self.reported = 0
            self.spot = 0
            self.injected = 0
            self.goal = 0
            self.demos = 0

        # -- setup ----------------------------------------------------------------
        @initialize(
            n=st.sampled_from(_populations(config.max_agents)),
            seed=st.integers(0, 2**31 - 1),
            arena=st.sampled_from([4.0, 7.0, 12.0]),
        )
        @_stops_on_adapter_error
        def start(self, n: int, seed: int, arena: float) -> None:
            sink.example_starts()
            self.world = HarnessWorld(
                config.factory,
                np.random.default_rng(seed),
                n,
                params=config.agent_params,
                arena=arena,
            )
            self.checker = Checker(
                self.world, config.protocol, tolerance=config.tolerance, grace=config.grace
            )

        def teardown(self) -> None:
            try:
                if self.checker is not None:
                    sink.schedule_ends(self.checker.exercised)
                if self.world is not None:
                    sink.schedule_trace(self.world)
            finally:
                if self.world is not None:
                    self.world.close()

        @invariant()
        def no_violation(self) -> None:
            if self.checker is not None:
                self.reported = _raise_new(self.checker, config, self.reported, sink)

        # -- helpers ----------------------------------------------------------------
        @property
        def c(self) -> Checker:
            assert self.checker is not None
            return self.checker

        @property
        def w(self) -> HarnessWorld:
            assert self.world is not None
            return self.world

        def agent(self, i: int) -> int:
            ids = self.w.agent_ids
            return ids[i % len(ids)]

        def pair(self, i: int, j: int) -> tuple[int, int]:
            ids = self.w.agent_ids
            a = ids[i % len(ids)]
            b = ids[(i + 1 + j % (len(ids) - 1)) % len(ids)]
            return a, b

        def fresh_spot(self) -> tuple[float, float]:
            self.spot += 1
            return (40.0 * self.spot, -40.0)

        def move(self, a: int, x: float, y: float) -> None:
            """Put an agent somewhere: its running conversation is no longer fault-free."""
            self.w.place(a, x, y)
            self.c.disturb(a)

        def near(self, a: int, b: int, d: float, angle: float) -> None:
            bx, by = self.w.world_position(b)
            self.move(a, bx + d * math.cos(angle), by + d * math.sin(angle))
            self.c.disturb(b)

        def in_flight_seq(self, i: int) -> int | None:
            flight = self.w.in_flight()
            return flight[i % len(flight)].seq if flight else None

        def ready(self) -> bool:
            return self.world is not None

        # -- time ---------------------------------------------------------------------
        @precondition(lambda self: self.ready())
        @rule(ticks=st.integers(1, 12), dt=st.sampled_from([0.1, 0.25, 0.5, 1.0]))
        @_stops_on_adapter_error
        def run(self, ticks: int, dt: float) -> None:
            for _ in range(ticks):
                self.c.tick(dt)

        @precondition(lambda self: self.ready())
        @rule(dt=st.sampled_from([5.5, 16.0, 31.0, 45.0]))
        @_stops_on_adapter_error
        def leap(self, dt: float) -> None:
            self.c.leap(dt)
            self.c.tick(0.1)

        # -- the network ------------------------------------------------------------
        @precondition(lambda self: self.ready() and bool(self.w.in_flight()))
        @rule(i=st.integers(0, 50))
        def drop(self, i: int) -> None:
            seq = self.in_flight_seq(i)
            assert seq is not None
            self.c.network_fault(seq)
            self.w.drop(seq)

        @precondition(lambda self: self.ready() and bool(self.w.in_flight()))
        @rule(i=st.integers(0, 50))
        def duplicate(self, i: int) -> None:
            seq = self.in_flight_seq(i)
            assert seq is not None
            self.c.network_fault(seq)
            self.w.duplicate(seq)

        @precondition(lambda self: self.ready() and bool(self.w.in_flight()))
        @rule(i=st.integers(0, 50), seconds=st.sampled_from([0.3, 2.0, 8.0]))
        def delay(self, i: int, seconds: float) -> None:
            seq = self.in_flight_seq(i)
            assert seq is not None
            self.c.network_fault(seq)
            self.w.delay(seq, seconds)

        @precondition(lambda self: self.ready() and len(self.w.in_flight()) > 1)
        @rule(perm_seed=st.integers(0, 2**16))
        def reorder(self, perm_seed: int) -> None:
            seqs = [m.seq for m in self.w.in_flight()]
            order = list(np.random.default_rng(perm_seed).permutation(seqs))
            self.c.network_fault(None)
            self.w.reorder([int(s) for s in order])

        # -- motion and perception -------------------------------------------------------
        @precondition(lambda self: self.ready())
        @rule(
            i=agent_index,
            j=agent_index,
            d=st.floats(0.8, 5.0),
            angle=st.floats(-math.pi, math.pi),
        )
        def approach(self, i: int, j: int, d: float, angle: float) -> None:
            a, b = self.pair(i, j)
            self.near(a, b, d, angle)

        @precondition(lambda self: self.ready())
        @rule(i=agent_index)
        def scatter(self, i: int) -> None:
            a = self.agent(i)
            x, y = self.fresh_spot()
            self.move(a, x, y + 20.0)
            self.c.disturb(a)

        @precondition(lambda self: self.ready())
        @rule(i=agent_index, hidden=st.booleans())
        def hide(self, i: int, hidden: bool) -> None:
            a = self.agent(i)
            self.w.hide(a, hidden)
            self.c.disturb(a)

        # -- crash and restart --------------------------------------------------------
        @precondition(lambda self: self.ready())
        @rule(i=agent_index)
        @_stops_on_adapter_error
        def crash_or_restart(self, i: int) -> None:
            a = self.agent(i)
            if self.w.alive(a):
                self.c.crash(a)
            else:
                self.c.restart(a)

        # -- bad input --------------------------------------------------------------
        @precondition(lambda self: self.ready())
        @rule(
            i=agent_index,
            kind=st.sampled_from(
                [
                    "bad_json",
                    "wrong_types",
                    "unknown_type",
                    "wrong_conv",
                    "stranger",
                    "self_sent",
                    "misaddressed",
                ]
            ),
            k=st.integers(0, 50),
        )
        def inject(self, i: int, kind: str, k: int) -> None:
            a = self.agent(i)
            if not self.w.alive(a):
                return
            self.injected += 1
            others = [b for b in self.w.agent_ids if b != a]
            mtype, body = _REPLY_TYPES[k % len(_REPLY_TYPES)]
            item: Any = {
                "v": 1,
                "type": mtype,
                "sender": others[k % len(others)],
                "receiver": a,
                "conv": f"x{self.injected}.0.{k}",
                "msg_id": _INJECTED_ID + self.injected,
                "in_reply_to": k,
                "body": dict(body),
            }
            if kind == "bad_json":
                item = _BAD_JSON[k % len(_BAD_JSON)]
            elif kind == "wrong_types":
                item.update(_WRONG_TYPES[k % len(_WRONG_TYPES)])
            elif kind == "unknown_type":
                item["type"] = "HELLO_THERE"
            elif kind in ("self_sent", "misaddressed"):
                # an invitation, which a careless agent would answer: from the agent
                # itself, or meant for another (AG-8 has both dropped unanswered)
                item.update(type="LABEL_MEETING_START", in_reply_to=None, body={})
                if kind == "self_sent":
                    item["sender"] = a
                else:
                    item["receiver"] = others[(k + 1) % len(others)]
            elif kind == "stranger":
                item["sender"] = _STRANGER + k
                # a stranger may even guess a conversation id that is running
                live = [m.message for m in self.w.in_flight(a)]
                if live:
                    item["conv"] = live[k % len(live)]["conv"]
            self.c.inject(a, item)

        # -- hooks ----------------------------------------------------------------------
        @precondition(lambda self: self.ready())
        @rule(
            i=agent_index,
            dx=st.floats(-3.0, 3.0),
            dy=st.floats(-3.0, 3.0),
            refcount=st.integers(1, 3),
            label=st.none() | st.integers(low, high),
        )
        @_stops_on_adapter_error
        def ground(self, i: int, dx: float, dy: float, refcount: int, label: int | None) -> None:
            a = self.agent(i)
            x, y = self.w.world_position(a)
            self.c.create_grounding(a, x + dx, y + dy, label=label, refcount=refcount)

        @precondition(lambda self: self.ready())
        @rule()
        @_stops_on_adapter_error
        def ground_proposed(self) -> None:
            """Give the recipient of a proposal in flight its label first (LM-7)."""
            for item in self.w.in_flight():
                m = item.message
                if m["type"] == "LABEL_MEETING_LOC_NAME" and self.w.alive(item.receiver):
                    x, y = self.w.world_position(item.receiver)
                    self.c.create_grounding(
                        item.receiver, x + 3.0, y + 3.0, label=int(m["body"]["label"])
                    )
                    return

        @precondition(lambda self: self.ready())
        @rule(
            i=agent_index,
            j=agent_index,
            d=st.floats(1.0, 3.8),
            isolate=st.booleans(),
            taken=st.booleans(),
            twice=st.booleans(),
            ticks=st.integers(0, 10),
        )
        @_stops_on_adapter_error
        def meet(
            self, i: int, j: int, d: float, isolate: bool, taken: bool, twice: bool, ticks: int
        ) -> None:
            a, b = self.pair(i, j)
            if isolate:
                x, y = self.fresh_spot()
                self.move(b, x, y)
            self.near(a, b, d, 0.0)
            self.c.initiate(a, "label_at_meeting", b)
            for k in range(ticks):
                self.c.tick(0.5)
                if taken and k == 1:
                    self.ground_proposed()
                if twice and k in (0, 1):
                    for item in self.w.in_flight(b) + self.w.in_flight(a):
                        self.c.network_fault(item.seq)
                        self.w.duplicate(item.seq)  # AG-9: each must be handled once

        @precondition(lambda self: self.ready())
        @rule(i=agent_index, j=agent_index, d=st.floats(1.0, 3.8))
        @_stops_on_adapter_error
        def late_accept(self, i: int, j: int, d: float) -> None:
            """A meeting whose acceptance is held back until the step in which the
            responder's meeting timer expires: a step's messages come before its timers,
            so the label still counts (AG-15). Random delays hardly ever hit that step."""
            a, b = self.pair(i, j)
            x, y = self.fresh_spot()
            self.move(b, x, y)
            self.near(a, b, d, 0.0)
            if not self.c.initiate(a, "label_at_meeting", b):
                return
            accept = None
            for _ in range(_LATE_ACCEPT_WAIT):
                self.c.tick(0.1)
                accept = next(
                    (
                        m
                        for m in self.w.in_flight(b)
                        if m.sender == a and m.message["type"] == "LABEL_MEETING_ACCEPT"
                    ),
                    None,
                )
                if accept is not None:
                    break
            conv = self.c.monitors[b].certain_conv() if accept is not None else None
            if accept is None or conv is None or conv.deadline is None:
                return  # no acceptance to hold, or no one timer to hold it against
            deadline = conv.deadline
            self.w.delay(accept.seq, max(0.0, deadline - self.w.t))
            # straight to the deadline with no step in between (as `leap` does, so every
            # conversation counts as disturbed); the next step delivers the acceptance
            # in the very step in which the timer expires
            if deadline > self.w.t:
                self.c.leap(deadline - self.w.t)
            self.c.tick(0.1)

        # -- timers reached: a peer held back ---------------------------------------
        def _hold_tick(
            self, a: int, b: int, hold: Callable[[dict[str, Any]], bool], dt: float = _FINE_STEP
        ) -> None:
            """Drop what `hold` picks of the messages between a and b, then tick `dt`
            (every agent steps: the others go on with what they were doing)."""
            for item in self.w.in_flight():
                if {item.sender, item.receiver} == {a, b} and hold(item.message):
                    self.c.network_fault(item.seq)
                    self.w.drop(item.seq)
            self.c.tick(dt)

        def _reach(
            self,
            a: int,
            b: int,
            targets: Mapping[int, str],
            hold: Callable[[dict[str, Any]], bool],
            on_state: Callable[[int, str], None] | None = None,
        ) -> bool:
            """Tick (holding back what `hold` picks) until each agent of `targets` is
            certainly in its target state; False when that did not happen."""
            for _ in range(_REACH_TICKS):
                self._hold_tick(a, b, hold, _REACH_STEP)
                states = {}
                for agent in targets:
                    conv = self.c.monitors[agent].certain_conv()
                    states[agent] = None if conv is None else conv.state
                    if on_state is not None and conv is not None:
                        on_state(agent, conv.state)
                if all(states[k] == v for k, v in targets.items()):
                    return True
            return False

        def _pair_apart(self, i: int, j: int, gap: float) -> tuple[int, int]:
            """Two live agents, in view of each other, idle and free to open a
            conversation (every timer, cooldown and back-off waited out), alone at a
            fresh spot `gap` metres apart (beyond meeting_range and within demo_range,
            so that neither opens a meeting on its own, LM-1), each stepped once there
            so that it knows where it stands."""
            a, b = self.pair(i, j)
            for k in (a, b):
                if not self.w.alive(k):
                    self.c.restart(k)
                self.w.hide(k, False)
            x, y = self.fresh_spot()
            self.move(a, x, y)
            self.move(b, x + gap, y)
            self.settle()  # the two end what they held elsewhere, and open nothing here
            return a, b

        @precondition(lambda self: self.ready())
        @rule(
            i=agent_index,
            j=agent_index,
            which=st.sampled_from(["invite", "answer"]),
            before=st.sampled_from([0.2, 0.7]),
        )
        @_stops_on_adapter_error
        def hold_meeting(self, i: int, j: int, which: str, before: float) -> None:
            """`hold_back` for a meeting (LM-8)."""
            self.hold_back(i, j, which, before)

        @precondition(lambda self: self.ready())
        @rule(
            i=agent_index,
            j=agent_index,
            which=st.sampled_from(["offer", "drive", "verdict"]),
            before=st.sampled_from([0.2, 0.7]),
        )
        @_stops_on_adapter_error
        def hold_demonstration(self, i: int, j: int, which: str, before: float) -> None:
            """`hold_back` for a demonstration (LX-9)."""
            self.hold_back(i, j, which, before)

        def hold_back(self, i: int, j: int, which: str, before: float) -> None:
            """Hold a peer back so that a waiting state's timer is reached, and judge it
            on both sides (LM-8, LX-9): its invitation never arrives (`invite`, `offer`),
            its answer never arrives (`answer`: both wait for the meeting timer), the
            demonstrator never arrives at its grounding (`drive`: its drive timer, then
            the observer's follow timer), or THIS_IS_LOC never arrives (`verdict`: the
            verdict timer, then the follow timer). Once there, the clock leaps to
            `before` seconds ahead of the first due time and steps by 0.1 s past it: an
            expiry earlier than that shows at the first step after the leap."""
            a, b = self._pair_apart(i, j, 4.5)
            ax, ay = self.w.world_position(a)
            meeting = which in ("invite", "answer")
            if not meeting:
                self.c.create_grounding(a, ax + 1.5, ay, refcount=1)
            protocol = "label_at_meeting" if meeting else "location_exchanger"
            if not self.c.initiate(a, protocol, b):
                return

            def everything(m: dict[str, Any]) -> bool:
                return True

            hold: Callable[[dict[str, Any]], bool] = everything
            targets: dict[int, str] = {}
            held_arrival: list[int] = []

            def hold_arrival(agent: int, state: str) -> None:
                if which != "drive":
                    return
                if agent == a and state == "LEADING" and not held_arrival:
                    request, status = self.w.motion(a)
                    goto = request is not None and request.get("kind") == "goto"
                    if goto and status == "moving":
                        self.w.set_arrival(a, self.w.t + _NEVER)
                        held_arrival.append(a)

            if which == "invite":
                targets = {a: "INVITING"}
            elif which == "answer":

                def hold(m: dict[str, Any]) -> bool:
                    return bool(m["sender"] == b)

                targets = {a: "INVITING", b: "NEGOTIATING"}
            elif which == "offer":
                targets = {a: "OFFERING"}
            elif which == "drive":

                def hold(m: dict[str, Any]) -> bool:
                    return False

                targets = {a: "LEADING", b: "FOLLOWING"}
            else:

                def hold(m: dict[str, Any]) -> bool:
                    return bool(m["type"] == "THIS_IS_LOC")

                targets = {a: "SHOWING", b: "FOLLOWING"}
            if not self._reach(a, b, targets, hold, hold_arrival):
                return
            for agent in targets:
                self.c.watch_timer(agent)
            for _ in range(len(targets)):
                due = [self.c.watched[k].deadline for k in targets if k in self.c.watched]
                if not due:
                    break
                first = min(d for d in due if d is not None)
                if first - before > self.w.t:
                    self.c.leap(first - before - self.w.t)
                for _ in range(math.ceil(before / _FINE_STEP) + 3):
                    self._hold_tick(a, b, everything)
                    if not any(self.c.watched.get(k) is not None for k in targets):
                        break

        @precondition(lambda self: self.ready())
        @rule(i=agent_index, j=agent_index, off=st.sampled_from([-0.3, -0.05, 0.05, 0.4]))
        @_stops_on_adapter_error
        def stale_perception(self, i: int, j: int, off: float) -> None:
            """THIS_IS_LOC arrives `off` seconds before or after the observer's last
            perception of the demonstrator turns perception_max_age old (LX-7): the
            demonstrator is hidden from the moment it sends it, and the message is held
            back until then."""
            d, o = self._pair_apart(i, j, 4.5)
            dx, dy = self.w.world_position(d)
            self.c.create_grounding(d, dx + 1.0, dy, refcount=1)
            if not self.c.initiate(d, "location_exchanger", o):
                return

            def this_is_loc(m: dict[str, Any]) -> bool:
                return bool(m["type"] == "THIS_IS_LOC" and m["sender"] == d)

            shown = None
            for _ in range(_REACH_TICKS):
                self.c.tick(_REACH_STEP)
                shown = next((m for m in self.w.in_flight(o) if this_is_loc(m.message)), None)
                if shown is not None:
                    break
            seen = self.c.last_seen.get(o, {}).get(d)
            if shown is None or seen is None:
                return
            self.w.hide(d)
            self.c.disturb(d)
            at = seen[0] + float(config.protocol["perception_max_age"]) + off
            if at < self.w.t:
                self.w.hide(d, False)
                return
            self.c.network_fault(shown.seq)
            self.w.delay(shown.seq, at - self.w.t)
            self.c.leap(at - self.w.t)
            self.c.tick(_FINE_STEP)
            self.w.hide(d, False)
            for _ in range(3):
                self.c.tick(_FINE_STEP)

        @precondition(lambda self: self.ready())
        @rule(
            i=agent_index,
            j=agent_index,
            pa=st.sampled_from(["label_at_meeting", "location_exchanger"]),
            pb=st.sampled_from(["label_at_meeting", "location_exchanger"]),
            ticks=st.integers(0, 10),
        )
        @_stops_on_adapter_error
        def cross(self, i: int, j: int, pa: str, pb: str, ticks: int) -> None:
            """Two agents invite each other in the same step (AG-4)."""
            a, b = self.pair(i, j)
            x, y = self.fresh_spot()
            self.move(a, x, y)
            self.move(b, x + 3.0, y)
            self.c.disturb(a, b)
            if pa == "location_exchanger":
                self.c.create_grounding(a, x + 0.5, y + 1.0)
            if pb == "location_exchanger":
                self.c.create_grounding(b, x + 2.5, y - 1.0)
            self.c.initiate(a, pa, b)
            self.c.initiate(b, pb, a)
            for _ in range(ticks):
                self.c.tick(0.5)

        @precondition(lambda self: self.ready())
        @rule(
            i=agent_index,
            j=agent_index,
            k=st.integers(0, len(_TABLE_CELLS) - 1),
            c1=st.integers(1, 3),
            wait=st.sampled_from([True, True, False]),
            ticks=st.sampled_from([12, 16, 12, 3]),
        )
        @_stops_on_adapter_error
        def demonstrate(self, i: int, j: int, k: int, c1: int, wait: bool, ticks: int) -> None:
            """Set up one cell of the decision table, then have d show it to o.

            The cells rotate (a counter plus the drawn offset `k`), so that every
            schedule with a few demonstrations visits several cells of the table."""
            case, cmp = _TABLE_CELLS[(self.demos + k) % len(_TABLE_CELLS)]
            self.demos += 1
            d, o = self.pair(i, j)
            for a in (d, o):
                if not self.w.alive(a):
                    self.c.restart(a)
            x, y = self.fresh_spot()
            self.move(d, x, y)
            self.move(o, x, y + 25.0)  # out of everyone's sight while waiting
            self.c.disturb(d, o)
            if wait:
                self.settle()
            # Within demo_range but beyond meeting_range, so that o's own triggers
            # do not open a meeting first (LM-1); o holds nothing near itself.
            self.move(o, x - 4.5, y)
            other = {"tie": c1, "higher": max(1, c1 - 1), "lower": c1 + 1}[cmp]
            if cmp == "higher" and c1 == 1:
                c1 = 2
            if case == "case3_nearer" and other == 1:
                # both of the observer's groundings must outlive the other's insertion
                # (KB-7 deletes count-1 groundings nearby)
                c1, other = c1 + 1, other + 1
            place = (x + 0.8, y)
            elsewhere = (x + 0.8, y + 2.6)
            shown = self.c.create_grounding(d, *place, refcount=c1)
            if shown is None:
                return
            if case in ("case1", "case3_diff"):
                self.c.create_grounding(o, *place, refcount=other)
            if case in ("case2", "case3_diff"):
                self.c.create_grounding(o, *elsewhere, label=shown.label, refcount=other)
            if case == "case3_same":
                self.c.create_grounding(o, *place, label=shown.label, refcount=other)
            if case == "case3_nearer":
                # B nearest to P, then A within epsilon of P but farther: A is still the
                # one at P. B's label is named (a label o does not hold), since KB-6
                # would refuse a fresh one next to A and a small label range may have
                # no fresh one to spare.
                eps = float(config.protocol["epsilon"])
                held = {int(g["label"]) for g in self.c.refresh(o)} | {shown.label}
                spare = next((b for b in range(low, high + 1) if b not in held), None)
                if spare is not None:
                    self.c.create_grounding(
                        o, place[0] + 0.1 * eps, place[1], label=spare, refcount=other
                    )
                self.c.create_grounding(
                    o, place[0] - 0.7 * eps, place[1], label=shown.label, refcount=other
                )
            if not self.c.initiate(d, "location_exchanger", o):
                self.move(o, x, y + 25.0)
                self.settle()  # d was busy: let it finish, then offer again
                self.move(o, x - 4.5, y)
                self.c.initiate(d, "location_exchanger", o)
            for _ in range(ticks):
                self.c.tick(0.5)

        def settle(self) -> None:
            """Leap past every timer (the longest is follow_timeout), then past the
            cooldown that a conversation ended by its timer starts (AG-5)."""
            self.c.leap(float(config.protocol["follow_timeout"]) + 1.0)
            self.c.tick(0.1)
            self.c.leap(float(config.protocol["cooldown"]) + 1.0)
            self.c.tick(0.1)

        @precondition(lambda self: self.ready())
        @rule(i=agent_index, dx=st.floats(-1.5, 1.5), dy=st.floats(-1.5, 1.5))
        @_stops_on_adapter_error
        def show_goal(self, i: int, dx: float, dy: float) -> None:
            a = self.agent(i)
            if not self.w.alive(a):
                return
            x, y = self.fresh_spot()
            self.move(a, x, y)
            self.c.disturb(a)
            self.c.create_grounding(a, x + 1.0, y + 1.0, refcount=2)
            self.c.create_grounding(a, x - 1.5, y + 0.5, refcount=3)
            if self.goal:
                self.w.remove_marker(self.goal)
            self.goal = 700 + self.spot
            self.w.place_marker(self.goal, "goal", x + dx, y + dy)
            self.c.tick(0.1)
            self.c.tick(0.1)

    return ChaosWorld


CV1_ROUNDS = 3
"""Rounds of demonstrations to the hub that CV-1 says reach full consistency: the
second gives every agent the hub's label, the third its refcount."""


def _label_range(config: RunConfig) -> tuple[int, int]:
    """The labels the agents may hold (label_min..label_max of the run's parameters)."""
    return int(config.protocol["label_min"]), int(config.protocol["label_max"])


def convergence_test(config: RunConfig, sink: Sink) -> Callable[[st.DataObject], None]:
    """The body of the CV-1 scenario, for `hypothesis.given(st.data())`."""

    low, high = _label_range(config)
    size = high - low + 1

    def converge(data: st.DataObject) -> None:
        # every agent holds its own label at every place: the label range bounds both
        n = data.draw(st.integers(2, max(2, min(config.max_agents, size))), label="agents")
        k = data.draw(st.integers(1, max(1, min(3, size // n))), label="places")
        if n * k > size:
            return  # a range of one label: no population to converge (CV-1 stays untried)
        seed = data.draw(st.integers(0, 2**31 - 1), label="seed")
        counts = data.draw(
            st.lists(st.integers(1, 4), min_size=n * k, max_size=n * k), label="refcounts"
        )
        hub_index = data.draw(st.integers(0, n - 1), label="hub")
        rng = np.random.default_rng(seed)
        home = [(60.0 * i, 300.0) for i in range(n)]
        sink.example_starts()
        try:
            world = HarnessWorld(config.factory, rng, n, positions=home, params=config.agent_params)
        except AdapterError as exc:
            raise AdapterAbort(exc, "") from exc
        checker = Checker(world, config.protocol, tolerance=config.tolerance, grace=config.grace)
        reported = 0
        try:
            ids = world.agent_ids
            hub = ids[hub_index]
            places = [(14.0 * j, 0.0) for j in range(k)]
            labels = [low + int(v) for v in rng.choice(size, size=n * k, replace=False)]
            for ai, a in enumerate(ids):
                for j, p in enumerate(places):
                    checker.create_grounding(
                        a, *p, label=labels[ai * k + j], refcount=counts[ai * k + j]
                    )
            reported = _raise_new(checker, config, reported, sink)
            gap = float(config.protocol["cooldown"]) + 1.0
            for p in places:
                for _ in range(CV1_ROUNDS):
                    for d in ids:
                        if d == hub:
                            continue
                        checker.leap(gap)
                        world.place(d, *p)
                        world.place(hub, p[0] + 4.5, p[1])
                        # One step apart first, so that d knows where it stands when
                        # asked (the initiate hook checks LX-1's grounding near it).
                        world.set_visible(d, hub, False)
                        checker.tick(0.1)
                        world.set_visible(d, hub, None)
                        checker.initiate(d, "location_exchanger", hub)
                        for _ in range(14):
                            checker.tick(0.5)
                        reported = _raise_new(checker, config, reported, sink)
                        world.place(d, *home[ids.index(d)])
                        world.place(hub, *home[ids.index(hub)])
            checker.tick(0.1)
            checker.exercise("CV-1.converge")
            for p in places:
                held = {}
                for a in ids:
                    near = [
                        g
                        for g in checker.world.groundings_in_world(a)
                        if math.hypot(g.x - p[0], g.y - p[1]) <= float(config.protocol["epsilon"])
                    ]
                    held[a] = [(g.label, g.refcount) for g in near]
                if len({tuple(v) for v in held.values()}) != 1 or any(
                    len(v) != 1 for v in held.values()
                ):
                    checker.violation(
                        "CV-1.converge",
                        None,
                        f"after {CV1_ROUNDS} x {n - 1} fault-free demonstrations of the place "
                        f"({p[0]:.1f}, {p[1]:.1f}) to hub A{hub}, the agents hold "
                        f"(label, refcount) there: {held}",
                    )
            _raise_new(checker, config, reported, sink)
        except AdapterError as exc:
            raise AdapterAbort(exc, world.trace.render(last=_ABORT_TRACE_LINES)) from exc
        finally:
            sink.schedule_ends(checker.exercised)
            world.close()

    return converge
