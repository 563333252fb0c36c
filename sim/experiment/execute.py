"""Running a grid: local processes (the default) or a Dask distributed cluster.

``run_experiment(spec, out_dir)`` opens the run's store, works out which trials are not
stored yet, runs them on a backend and writes each one as it finishes. Workers compute;
only this process writes the database. Two backends share one loop:

- ``LocalBackend``: a ``concurrent.futures.ProcessPoolExecutor`` with the "spawn" start
  method (safe everywhere, no fork of a process holding threads or a database). A worker
  that dies (segfault, OOM kill) breaks the pool; the backend starts a new pool and
  submits the unfinished trials again, a few times at most.
- ``DaskBackend``: ``distributed.Client(address)``; the same trial function is
  submitted to the cluster.

Progress: each worker reports ``(trial id, iterations done)`` after every iteration
through a queue (a multiprocessing manager queue locally, a ``distributed.Queue`` on
Dask); the coordinator shows a bar for the grid (in iterations, with an ETA) and one
for each running trial. A trial that raises is recorded in the store's failures table
and stays pending, so the next start retries it.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import time
import traceback
import uuid
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from multiprocessing.managers import SyncManager
from pathlib import Path
from typing import Any, Protocol

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from .spec import ExperimentSpec, TrialKey
from .store import ResultStore
from .trial import TrialTask, run_trial

__all__ = ["BackendError", "DaskBackend", "LocalBackend", "RunSummary", "run_experiment", "work"]

_MAX_POOL_RESTARTS = 3


class BackendError(RuntimeError):
    """The workers cannot be reached: no Dask scheduler at the address, a malformed
    address, or the ``distributed`` package missing."""


@dataclass
class RunSummary:
    """What a call of ``run_experiment`` did."""

    out_dir: Path
    database: Path
    total: int
    already_done: int
    ran: int = 0
    failed: list[str] = field(default_factory=list)
    code_changed: bool = False

    @property
    def complete(self) -> bool:
        return self.already_done + self.ran == self.total


def code_fingerprint() -> str:
    """A hash of the sources that determine results: refagent/, sim/ (outside this
    package) and spec/. A run resumed on other sources mixes results of two versions."""
    import hashlib

    import groundspec

    import refagent
    import sim

    digest = hashlib.sha256()
    roots = [Path(m.__file__).parent for m in (refagent, sim, groundspec) if m.__file__]
    here = Path(__file__).parent
    for root in roots:
        for path in sorted(root.rglob("*")):
            if path.suffix in (".py", ".yaml", ".json") and here not in path.parents:
                digest.update(str(path.relative_to(root.parent)).encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def work(task: TrialTask, queue: Any = None) -> dict[str, Any]:
    """The worker's entry point: run one trial, reporting progress to ``queue``.

    ``queue`` is anything with ``put``; a ``str`` is the name of a Dask queue.
    """
    if isinstance(queue, str):
        queue = _distributed().Queue(queue)
    put: Callable[[Any], Any] | None = queue.put if queue is not None else None
    if put is not None:
        put((task.trial.trial_id, 0))
    started = time.perf_counter()
    progress = (lambda tid, done: put((tid, done))) if put is not None else None
    result = run_trial(task, progress)
    result["wall_seconds"] = time.perf_counter() - started  # a measurement, not logic
    return result


class Handle(Protocol):
    def done(self) -> bool: ...

    def result(self) -> Any: ...


class Backend(Protocol):
    def submit(self, task: TrialTask) -> Handle: ...

    def progress(self) -> list[tuple[str, int]]: ...

    def recover(self) -> bool: ...

    def close(self) -> None: ...


class LocalBackend:
    """Trials in local worker processes (spawn start method)."""

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or os.cpu_count() or 1
        self._context = multiprocessing.get_context("spawn")
        # helpers ignore Ctrl-C: the coordinator alone handles it, and stops them
        self._manager = SyncManager(ctx=self._context)
        self._manager.start(_ignore_interrupt)
        self._queue = self._manager.Queue()
        self._pool = self._new_pool()
        self.restarts = 0

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=self.workers, mp_context=self._context, initializer=_ignore_interrupt
        )

    def submit(self, task: TrialTask) -> Future[dict[str, Any]]:
        return self._pool.submit(work, task, self._queue)

    def progress(self) -> list[tuple[str, int]]:
        items = []
        with contextlib.suppress(Exception):
            while not self._queue.empty():
                items.append(self._queue.get_nowait())
        return items

    def recover(self) -> bool:
        """After a broken pool: start a new one, unless it broke too often."""
        self._pool.shutdown(wait=False, cancel_futures=True)
        self.restarts += 1
        if self.restarts > _MAX_POOL_RESTARTS:
            return False
        self._pool = self._new_pool()
        return True

    def close(self) -> None:
        # stop running trials too (after Ctrl-C): their results would be lost anyway
        processes = list(getattr(self._pool, "_processes", {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            with contextlib.suppress(Exception):
                process.terminate()
        with contextlib.suppress(Exception):
            self._manager.shutdown()


class DaskBackend:
    """Trials on a Dask distributed cluster at ``address`` (``tcp://host:port``)."""

    def __init__(self, address: str) -> None:
        try:
            distributed = _distributed()
        except ImportError as exc:
            raise BackendError(f"--scheduler needs the Dask distributed package: {exc}") from None
        try:
            self.client: Any = distributed.Client(address, timeout=30)
        except (OSError, ValueError, TypeError) as exc:
            # OSError: nothing answers (a timeout is one); ValueError / TypeError: the
            # address is malformed ("missing port number", an unknown protocol)
            raise BackendError(f"cannot reach the Dask scheduler {address!r}: {exc}") from None
        self._name = f"groundcomm-progress-{uuid.uuid4().hex}"
        self._queue: Any = distributed.Queue(self._name, client=self.client)

    def submit(self, task: TrialTask) -> Any:
        return self.client.submit(work, task, self._name, pure=False, retries=1)

    def progress(self) -> list[tuple[str, int]]:
        with contextlib.suppress(Exception):
            return [(str(a), int(b)) for a, b in self._queue.get(batch=True)]
        return []

    def recover(self) -> bool:
        return False  # Dask reschedules tasks of a lost worker itself (retries=1)

    def close(self) -> None:
        self.client.close()


def _ignore_interrupt() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _distributed() -> Any:
    """The ``distributed`` module, imported only when a cluster is used."""
    import importlib

    return importlib.import_module("distributed")


def run_experiment(
    spec: ExperimentSpec,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    show_progress: bool = True,
    console: Console | None = None,
) -> RunSummary:
    """Run every trial of ``spec`` not yet stored in ``out_dir/results.sqlite``."""
    out = Path(out_dir)
    database = out / "results.sqlite"
    console = console or Console(stderr=True)
    with ResultStore(database, spec) as store:
        trials = spec.trials()
        done = store.done_ids()
        pending = [t for t in trials if t.trial_id not in done]
        summary = RunSummary(out, database, len(trials), len(trials) - len(pending))
        if not pending:
            return summary
        summary.code_changed = store.note_code(code_fingerprint())
        # biggest teams first: the longest trials start early, so the grid ends sooner
        pending.sort(key=lambda t: (-t.cell.team_size, t))
        backend: Backend | None = None
        try:
            if scheduler:
                backend = DaskBackend(scheduler)
            else:
                with _signals_held():
                    backend = LocalBackend(workers)
            _drive(spec, pending, backend, store, summary, show_progress, console)
        finally:
            if backend is not None:
                backend.close()
    return summary


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold Ctrl-C and SIGTERM while the local backend starts its helper processes.

    Interrupted there, the coordinator would go without the backend it could close,
    and the half-started manager process would die on a broken pipe with a traceback
    of its own. Held, the signal is delivered again as soon as the backend exists (and
    so is closed by the caller's ``finally``). Only the handlers of this process are
    swapped, not the signal mask, which the worker processes would inherit."""
    pending: list[int] = []

    def hold(signum: int, frame: object) -> None:
        pending.append(signum)

    held = (signal.SIGINT, signal.SIGTERM)
    try:
        previous = {s: signal.signal(s, hold) for s in held}
    except ValueError:  # not the main thread: signals are not ours to handle
        yield
        return
    try:
        yield
    finally:
        for held_signal, handler in previous.items():
            signal.signal(held_signal, handler)
        for signum in dict.fromkeys(pending):
            signal.raise_signal(signum)


def _drive(
    spec: ExperimentSpec,
    pending: list[TrialKey],
    backend: Backend,
    store: ResultStore,
    summary: RunSummary,
    show_progress: bool,
    console: Console,
) -> None:
    def task_of(key: TrialKey) -> TrialTask:
        return TrialTask(key, spec.iterations, spec.robot_for(key.cell), dict(spec.world))

    running: dict[str, tuple[TrialKey, Handle]] = {
        k.trial_id: (k, backend.submit(task_of(k))) for k in pending
    }
    progress = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("eta"),
        TimeRemainingColumn(),
        console=console,
        disable=not show_progress,
        transient=False,
    )
    total_iterations = len(pending) * spec.iterations
    with progress:
        label = f"grid ({summary.already_done} of {summary.total} trials stored)"
        grid = progress.add_task(label, total=total_iterations)
        bars: dict[str, TaskID] = {}
        seen: dict[str, int] = {}
        while running:
            for trial_id, count in backend.progress():
                if trial_id not in running:
                    continue
                if trial_id not in bars:
                    bars[trial_id] = progress.add_task(f"  {trial_id}", total=spec.iterations)
                progress.update(bars[trial_id], completed=count)
                progress.advance(grid, count - seen.get(trial_id, 0))
                seen[trial_id] = count
            finished = [tid for tid, (_, h) in running.items() if h.done()]
            broken = False
            for trial_id in finished:
                key, handle = running.pop(trial_id)
                try:
                    result = handle.result()
                except BrokenProcessPool:
                    broken = True
                    running[trial_id] = (key, handle)
                    continue
                except Exception as exc:
                    store.write_failure(trial_id, "".join(traceback.format_exception(exc)))
                    summary.failed.append(trial_id)
                    console.print(f"[red]trial {trial_id} failed[/red]: {exc!r}")
                else:
                    store.write_trial(result)
                    summary.ran += 1
                if trial_id in bars:
                    progress.remove_task(bars.pop(trial_id))
                progress.advance(grid, spec.iterations - seen.pop(trial_id, 0))
                progress.update(
                    grid,
                    description=(
                        f"grid ({summary.already_done + summary.ran} of {summary.total} "
                        "trials stored)"
                    ),
                )
            if broken:
                if not backend.recover():
                    summary.failed.extend(running)
                    console.print("[red]worker processes keep dying; stopping[/red]")
                    return
                console.print("[yellow]a worker process died; restarting the pool[/yellow]")
                for trial_id, (key, _) in list(running.items()):
                    if trial_id in bars:
                        progress.remove_task(bars.pop(trial_id))
                    progress.advance(grid, -seen.pop(trial_id, 0))
                    running[trial_id] = (key, backend.submit(task_of(key)))
            if not finished:
                time.sleep(0.2)
