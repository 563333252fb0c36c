"""How a run shows its progress: rich bars on a terminal, plain lines in a batch log.

``Tally`` counts what the coordinator knows: trials stored (earlier sessions included),
trials failed in this session, and the iterations done of every unfinished trial that
reported (a trial resumed from a checkpoint counts the iterations it holds). Two
displays read it:

- ``BarDisplay`` (stderr is a terminal): a bar for the grid, in iterations, with an
  ETA, and one bar for each running trial; ``rich`` redraws them in place.
- ``LineDisplay`` (stderr is not a terminal: a batch job, a cluster log, a pipe): rich
  would draw nothing until the end, so it prints one plain line at most every
  ``every`` seconds (and a last one when the run ends), e.g.
  ``progress: 1210 of 91200 iterations, 3 of 456 trials stored, 0 failed, 2 running;
  elapsed 0:12:34, eta 3:21:07``.

Both show the same ETA: the work left over the rate of work done in this session so far,
where an iteration's work is its team size. The cost of an iteration grows with the
robots in it, about in proportion (the paper grid's estimate: 5.1, 4.1, 4.2 and 4.9
core-hours per robot of team size for teams of 2, 4, 8 and 16), and a run starts its
largest teams first, so counting plain iterations would promise the end too late while
the big trials run and too early once only small ones seem to be left.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from types import TracebackType
from typing import Protocol

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
)

__all__ = ["PROGRESS_EVERY", "BarDisplay", "Display", "LineDisplay", "Tally", "make_display"]

PROGRESS_EVERY = 30.0
"""Seconds between two progress lines in a batch log, by default."""


@dataclass
class Tally:
    """What a run has done so far (see the module docstring)."""

    total_trials: int
    iterations: int
    stored: int
    failed: int = 0
    running: dict[str, int] = field(default_factory=dict)
    started: float = field(default_factory=time.monotonic)
    ran: int = 0
    """Iterations run in this session (of failed trials too)."""
    robots: dict[str, int] = field(default_factory=dict)
    """The team size of every trial left to run when the run began, which weighs its
    iterations in the ETA; without it every iteration weighs the same."""
    work_ran: int = 0
    """Robot-iterations run in this session: the rate of the ETA."""
    closed: set[str] = field(default_factory=set)
    """Trials stored or failed in this session."""

    def report(self, trial_id: str, done: int) -> None:
        """A trial reports ``done`` iterations (after one more, or on resuming)."""
        ran = max(0, done - self.running.get(trial_id, 0))
        self.ran += ran
        self.work_ran += ran * self.robots.get(trial_id, 1)
        self.running[trial_id] = done

    def finish(self, trial_id: str, stored: bool) -> None:
        """A trial ended: its results stored, or failed (it waits for the next run)."""
        if stored:
            self.stored += 1
        else:
            self.failed += 1
        self.running.pop(trial_id, None)
        self.closed.add(trial_id)

    @property
    def total_iterations(self) -> int:
        return self.total_trials * self.iterations

    @property
    def done_iterations(self) -> int:
        return self.stored * self.iterations + sum(self.running.values())

    @property
    def left_iterations(self) -> int:
        """Iterations still to run in this session (a failed trial waits for the next)."""
        open_trials = self.total_trials - self.stored - self.failed
        return max(0, open_trials * self.iterations - sum(self.running.values()))

    @property
    def left_work(self) -> int:
        """Robot-iterations still to run in this session (iterations, without ``robots``)."""
        if not self.robots:
            return self.left_iterations
        return sum(
            robots * max(0, self.iterations - self.running.get(trial_id, 0))
            for trial_id, robots in self.robots.items()
            if trial_id not in self.closed
        )

    def eta(self, now: float | None = None) -> float | None:
        """Seconds left at this session's rate so far; None before any iteration."""
        elapsed = (now if now is not None else time.monotonic()) - self.started
        done = self.work_ran if self.robots else self.ran
        if done <= 0 or elapsed <= 0:
            return None
        return self.left_work * elapsed / done

    def line(self, now: float | None = None) -> str:
        now = now if now is not None else time.monotonic()
        eta = self.eta(now)
        return (
            f"progress: {self.done_iterations} of {self.total_iterations} iterations, "
            f"{self.stored} of {self.total_trials} trials stored, {self.failed} failed, "
            f"{len(self.running)} running; elapsed {_clock(now - self.started)}, "
            f"eta {_clock(eta) if eta is not None else 'unknown'}"
        )


class Display(Protocol):
    """What the coordinator tells a display; it reads the numbers from the tally."""

    def __enter__(self) -> Display: ...

    def __exit__(self, *exc: object) -> None: ...

    def update(self, trial_id: str) -> None:
        """A running trial reported (its count is in the tally)."""

    def finished(self, trial_id: str) -> None:
        """A trial ended (stored or failed) or went back to the queue."""

    def tick(self) -> None:
        """Called every turn of the coordinator's loop."""


class BarDisplay:
    """Rich progress bars: the grid, in iterations, and one bar per running trial."""

    def __init__(self, tally: Tally, console: Console, enabled: bool = True) -> None:
        self.tally = tally
        self.progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            # the tally's ETA, weighted by team size (rich's own counts plain iterations)
            TextColumn("{task.fields[eta]}"),
            console=console,
            disable=not enabled,
            transient=False,
        )
        self._bars: dict[str, TaskID] = {}
        self._stored_at_start = tally.stored
        pending = tally.total_trials - tally.stored
        self._grid = self.progress.add_task(
            self._label(), total=pending * tally.iterations, completed=self._completed(),
            eta=self._eta(),
        )  # fmt: skip

    def _eta(self) -> str:
        eta = self.tally.eta()
        return f"eta {_clock(eta)}" if eta is not None else "eta unknown"

    def _label(self) -> str:
        return f"grid ({self.tally.stored} of {self.tally.total_trials} trials stored)"

    def _completed(self) -> int:
        """Iterations done of the trials that were pending when the run began."""
        return self.tally.done_iterations - self._stored_at_start * self.tally.iterations

    def __enter__(self) -> BarDisplay:
        self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.stop()

    def update(self, trial_id: str) -> None:
        if trial_id not in self._bars:
            self._bars[trial_id] = self.progress.add_task(
                f"  {trial_id}", total=self.tally.iterations, eta=""
            )
        self.progress.update(self._bars[trial_id], completed=self.tally.running[trial_id])
        self._refresh()

    def finished(self, trial_id: str) -> None:
        if trial_id in self._bars:
            self.progress.remove_task(self._bars.pop(trial_id))
        self._refresh()

    def _refresh(self) -> None:
        self.progress.update(self._grid, completed=self._completed(), description=self._label(),
                             eta=self._eta())  # fmt: skip

    def tick(self) -> None:
        self.progress.update(self._grid, eta=self._eta())


class LineDisplay:
    """A plain line at most every ``every`` seconds, and one at the end."""

    def __init__(self, tally: Tally, console: Console, every: float = PROGRESS_EVERY) -> None:
        if not every > 0:
            raise ValueError(f"the progress interval must be positive, got {every!r}")
        self.tally = tally
        self.console = console
        self.every = every
        self._next = tally.started + every

    def __enter__(self) -> LineDisplay:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._print()

    def update(self, trial_id: str) -> None:
        pass

    def finished(self, trial_id: str) -> None:
        pass

    def tick(self) -> None:
        now = time.monotonic()
        if now >= self._next:
            self._print(now)
            self._next = now + self.every

    def _print(self, now: float | None = None) -> None:
        self.console.print(
            self.tally.line(now), markup=False, highlight=False, soft_wrap=True
        )
        self.console.file.flush()


def make_display(
    tally: Tally, console: Console, show: bool, every: float = PROGRESS_EVERY
) -> BarDisplay | LineDisplay:
    """Bars on a terminal, lines elsewhere; nothing (a disabled bar) if not ``show``."""
    if show and not console.is_terminal:
        return LineDisplay(tally, console, every)
    return BarDisplay(tally, console, enabled=show)


def _clock(seconds: float) -> str:
    s = max(0, round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"
