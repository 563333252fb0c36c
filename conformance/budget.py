"""The wall-clock budget of a run: a run ends within its budget whatever the agent does.

A conformance run is hypothesis searching for a failing schedule and then shrinking
it, against an agent that may be slow, hang or fail everywhere. Three bounds keep it
finite, all measured on a monotonic wall clock (they bound real waiting and never feed
the harness's virtual time):

- **the run's budget** (`DEFAULT_BUDGET`, 300 s): once it is spent, the run stops at
  the next schedule or agent call, keeps every verdict reached so far, and reports the
  cases it had not judged as inconclusive, naming the budget;
- **shrinking, in time** (`DEFAULT_SHRINK_SECONDS`, 60 s per failure, and never more
  than half of what is left of the run's budget): then the smallest failing schedule
  found so far is reported, with a replay blob like a fully shrunk one;
- **shrinking, in schedules** (`DEFAULT_SHRINK_EXAMPLES`, 300 per failure).

One agent call in flight when a bound passes is not interrupted, but each answer is
bounded by the port timeout (`--timeout`, 5 s by default), so a run ends at most one
timeout after its budget (plus the time to stop the agents).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from typing import Any

from groundconformance.adapters import AgentHandle, HandleFactory

__all__ = [
    "DEFAULT_BUDGET",
    "DEFAULT_SHRINK_EXAMPLES",
    "DEFAULT_SHRINK_SECONDS",
    "BudgetExhausted",
    "RunBudget",
    "budgeted",
]

DEFAULT_BUDGET = 300.0
"""Seconds a whole run may take (a failing run ends within 5 minutes by default)."""
DEFAULT_SHRINK_SECONDS = 60.0
"""Seconds spent shrinking one failure, at most."""
DEFAULT_SHRINK_EXAMPLES = 300
"""Schedules tried while shrinking one failure, at most."""


class BudgetExhausted(BaseException):
    """A bound of the run passed; `what` is "run" (the whole budget) or "shrink".

    A BaseException, as `groundconformance.scheduler.AdapterAbort` is: hypothesis must let
    it through instead of taking it for a failing example to replay and shrink.
    """

    def __init__(self, what: str, detail: str) -> None:
        self.what = what
        self.detail = detail
        super().__init__(detail)


class RunBudget:
    """The bounds of one run (see the module docstring); `budget` None or 0: no bound
    on the whole run (shrinking stays bounded). `clock` is for tests."""

    def __init__(
        self,
        budget: float | None = DEFAULT_BUDGET,
        *,
        shrink_seconds: float = DEFAULT_SHRINK_SECONDS,
        shrink_examples: int = DEFAULT_SHRINK_EXAMPLES,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if budget is not None and budget < 0:
            raise ValueError(f"a budget is a non-negative number of seconds, not {budget}")
        if shrink_seconds < 0 or shrink_examples < 0:
            raise ValueError("shrinking bounds are non-negative")
        self.budget = float(budget) if budget else math.inf
        self.shrink_seconds = float(shrink_seconds)
        self.shrink_examples = int(shrink_examples)
        self._clock = clock
        self.started = clock()
        self.deadline = self.started + self.budget
        self._shrink_deadline = math.inf
        self._shrink_left: int | None = None
        self.exhausted: BudgetExhausted | None = None
        """The bound of the whole run that stopped it, once one has."""
        self.shrinks_cut = 0
        """How many failures were reported before shrinking had finished."""

    def elapsed(self) -> float:
        return self._clock() - self.started

    def remaining(self) -> float:
        return self.deadline - self._clock()

    def start_shrinking(self) -> None:
        """A failure was found: from now on the shrinking bounds apply (once per failure)."""
        if self._shrink_left is not None:
            return
        now = self._clock()
        span = min(self.shrink_seconds, max(0.0, self.deadline - now) / 2.0)
        self._shrink_deadline = now + span
        self._shrink_left = self.shrink_examples

    def stop_shrinking(self) -> None:
        """The failure is recorded: the shrinking bounds no longer apply."""
        self._shrink_deadline = math.inf
        self._shrink_left = None

    @property
    def shrinking(self) -> bool:
        return self._shrink_left is not None

    def shrink_status(self) -> str:
        """While shrinking: how much of its bounds is left, for a progress line."""
        if self._shrink_left is None:
            return ""
        seconds = max(0.0, min(self._shrink_deadline, self.deadline) - self._clock())
        return f"at most {seconds:.0f} s or {self._shrink_left} schedules more"

    def check(self) -> None:
        """Raise `BudgetExhausted` when a bound has passed."""
        now = self._clock()
        if now > self.deadline:
            self.exhausted = BudgetExhausted(
                "run", f"the run's budget of {self.budget:g} s ran out"
            )
            raise self.exhausted
        if now > self._shrink_deadline:
            raise BudgetExhausted(
                "shrink",
                f"shrinking stopped after {self.shrink_seconds:g} s (or half the budget left)",
            )

    def next_example(self) -> None:
        """A schedule is about to start: check the bounds and count it while shrinking."""
        self.check()
        if self._shrink_left is not None:
            if self._shrink_left <= 0:
                raise BudgetExhausted(
                    "shrink", f"shrinking stopped after {self.shrink_examples} schedules"
                )
            self._shrink_left -= 1


class _BudgetedHandle(AgentHandle):
    """A handle that checks the budget before every call it passes on."""

    def __init__(self, inner: AgentHandle, budget: RunBudget) -> None:
        self.inner = inner
        self.budget = budget
        self.agent_id = inner.agent_id
        self.name = inner.name
        self.port_version = inner.port_version

    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        self.budget.check()
        return self.inner.step(obs)

    def hook(self, request: dict[str, Any]) -> dict[str, Any]:
        self.budget.check()
        return self.inner.hook(request)

    def close(self) -> None:
        self.inner.close()

    @property
    def closed(self) -> bool:
        return self.inner.closed


def budgeted(
    factory: HandleFactory,
    budget: RunBudget,
    on_start: Callable[[AgentHandle], None] | None = None,
) -> HandleFactory:
    """`factory` whose handles check `budget` before each call; `on_start` sees each
    new handle (the runner reads the agent's handshake name from the first)."""

    def make(agent_id: int, seed: int, params: Mapping[str, Any]) -> AgentHandle:
        budget.check()
        handle = factory(agent_id, seed, params)
        if on_start is not None:
            on_start(handle)
        return _BudgetedHandle(handle, budget)

    return make
