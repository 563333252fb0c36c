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

Progress and checkpoints: after every iteration a worker sends the trial's checkpoint
(``groundsim.experiment.checkpoint``) and its count of iterations done through a queue (a
multiprocessing manager queue locally, a ``distributed.Queue`` on Dask); the
coordinator keeps the latest checkpoint of each trial in the store and shows the
progress (``groundsim.experiment.progress``: bars on a terminal, plain lines in a batch log).
A trial is always submitted with its latest checkpoint, so one that is run again (the
next start after Ctrl-C, SIGTERM or kill -9, a local pool restarted after a worker
died) continues from its last finished iteration. On Dask the scheduler itself
reschedules the task of a lost worker, without the coordinator: so a worker there also
keeps the trial's latest checkpoint in a ``distributed.Variable`` on the scheduler,
and a task that starts looks there first. A trial that raises is recorded in the
store's failures table and stays pending, so the next start retries it.

Local workers (and the manager process holding the queue) exit on their own when the
coordinator dies (kill -9), rather than computing on for a run that is gone.
"""

from __future__ import annotations

import contextlib
import dataclasses
import multiprocessing
import os
import signal
import threading
import time
import traceback
import uuid
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import astuple, dataclass, field
from multiprocessing.managers import SyncManager
from pathlib import Path
from typing import Any, Protocol

from rich.console import Console

from .checkpoint import Checkpoint, CheckpointError, check, code_fingerprint
from .progress import PROGRESS_EVERY, Tally, make_display
from .provenance import source_commit
from .spec import ExperimentSpec, TrialKey
from .store import ResultStore
from .trial import TrialRun, TrialTask, drive_trial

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
    resumed: dict[str, int] = field(default_factory=dict)
    """Trials continued from a checkpoint: trial id -> iterations it held (the last
    resume of the trial in this call)."""
    refused: list[str] = field(default_factory=list)
    """Why checkpoints were not used (another source version, damage)."""

    @property
    def complete(self) -> bool:
        return self.already_done + self.ran == self.total


def work(task: TrialTask, queue: Any = None, variable: str | None = None) -> dict[str, Any]:
    """The worker's entry point: run one trial, reporting to ``queue``.

    ``queue`` is anything with ``put``; a ``str`` is the name of a Dask queue. Events
    put on it (plain tuples, see ``_checkpoint_event``): ``("progress", trial id,
    iterations done)``, ``("checkpoint", ...)`` after every iteration but the last,
    ``("resumed", trial id, iterations)`` and ``("refused", trial id, why)`` when the
    trial starts from a checkpoint or cannot. ``variable`` (Dask only) names the
    ``distributed.Variable`` that keeps the trial's latest checkpoint on the scheduler:
    a rescheduled task resumes from it when it is newer than ``task.resume``.
    """
    if isinstance(queue, str):
        queue = _distributed().Queue(queue)
    put: Callable[[Any], Any] = queue.put if queue is not None else (lambda _: None)
    trial_id = task.trial.trial_id
    box = _distributed().Variable(variable) if variable else None
    latest = task.resume
    if box is not None:
        with contextlib.suppress(Exception):  # nothing kept yet: a timeout
            kept = _checkpoint_of(box.get(timeout=0.2))
            if latest is None or kept.iterations > latest.iterations:
                latest = kept
    run = None
    if latest is not None:
        try:
            run = TrialRun(task, latest)
        except CheckpointError as exc:
            put(("refused", trial_id, str(exc)))
        else:
            put(("resumed", trial_id, run.done))
    if run is None:
        run = TrialRun(task)
        put(("progress", trial_id, 0))

    def saved(checkpoint: Checkpoint) -> None:
        event = _checkpoint_event(checkpoint)
        if box is not None:
            box.set(event)
        put(event)

    result = drive_trial(run, lambda tid, done: put(("progress", tid, done)), saved)
    result["wall_seconds"] = run.wall_seconds()  # measurements, not logic
    result["cpu_seconds"] = run.cpu_seconds()
    return result


def _checkpoint_event(checkpoint: Checkpoint) -> tuple[Any, ...]:
    """A checkpoint as a plain tuple (a Dask queue or variable carries plain data)."""
    return ("checkpoint", *astuple(checkpoint))


def _checkpoint_of(event: Any) -> Checkpoint:
    kind, trial_id, iterations, fingerprint, task, digest, state = event
    if kind != "checkpoint":
        raise ValueError(f"not a checkpoint event: {kind!r}")
    return Checkpoint(str(trial_id), int(iterations), str(fingerprint), str(task),
                      str(digest), bytes(state))  # fmt: skip


class Handle(Protocol):
    def done(self) -> bool: ...

    def result(self) -> Any: ...


class Backend(Protocol):
    def submit(self, task: TrialTask) -> Handle: ...

    def events(self) -> list[Any]: ...

    def forget(self, trial_id: str) -> None: ...

    def recover(self) -> bool: ...

    def close(self) -> None: ...


class LocalBackend:
    """Trials in local worker processes (spawn start method)."""

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or os.cpu_count() or 1
        self._context = multiprocessing.get_context("spawn")
        # helpers ignore Ctrl-C: the coordinator alone handles it, and stops them
        self._manager = SyncManager(ctx=self._context)
        self._manager.start(_worker_setup, (os.getpid(),))
        self._queue = self._manager.Queue()
        self._pool = self._new_pool()
        self.restarts = 0

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=self._context,
            initializer=_worker_setup,
            initargs=(os.getpid(),),
        )

    def submit(self, task: TrialTask) -> Future[dict[str, Any]]:
        return self._pool.submit(work, task, self._queue)

    def events(self) -> list[Any]:
        items = []
        with contextlib.suppress(Exception):
            while not self._queue.empty():
                items.append(self._queue.get_nowait())
        return items

    def forget(self, trial_id: str) -> None:
        pass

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
        # a broken pool has already dropped its table of processes (None)
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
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
        session = uuid.uuid4().hex
        self._name = f"groundcomm-progress-{session}"
        self._queue: Any = distributed.Queue(self._name, client=self.client)
        self._variables: dict[str, str] = {}
        self._prefix = f"groundcomm-checkpoint-{session}-"

    def submit(self, task: TrialTask) -> Any:
        variable = self._variables.setdefault(
            task.trial.trial_id, f"{self._prefix}{len(self._variables)}"
        )
        return self.client.submit(work, task, self._name, variable, pure=False, retries=1)

    def events(self) -> list[Any]:
        with contextlib.suppress(Exception):
            return list(self._queue.get(batch=True))
        return []

    def forget(self, trial_id: str) -> None:
        """Drop a finished trial's checkpoint from the scheduler's memory."""
        name = self._variables.pop(trial_id, None)
        if name is not None:
            with contextlib.suppress(Exception):
                _distributed().Variable(name, client=self.client).delete()

    def recover(self) -> bool:
        return False  # Dask reschedules tasks of a lost worker itself (retries=1)

    def close(self) -> None:
        for trial_id in list(self._variables):
            self.forget(trial_id)
        self.client.close()


def _worker_setup(coordinator: int) -> None:
    """In a local worker or the manager: ignore Ctrl-C (the coordinator handles it and
    stops them), and exit when the coordinator is gone (kill -9), whose results could
    no longer be stored."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while os.getppid() == coordinator:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="coordinator-watch", daemon=True).start()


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
    progress_every: float = PROGRESS_EVERY,
    limit: int | None = None,
) -> RunSummary:
    """Run every trial of ``spec`` not yet stored in ``out_dir/results.sqlite``,
    unfinished ones from their latest checkpoint. Progress goes to ``console`` (stderr):
    bars on a terminal, else a plain line at most every ``progress_every`` seconds.
    With ``limit``, only the first ``limit`` trials of ``spec.trials()`` (controls
    first) belong to this call, and the summary counts those only; the store is the
    whole run's, so a later call without it runs the rest."""
    if not progress_every > 0:
        raise ValueError(f"progress_every must be positive, got {progress_every!r}")
    if limit is not None and limit < 1:
        raise ValueError(f"limit must be at least 1, got {limit!r}")
    out = Path(out_dir)
    database = out / "results.sqlite"
    console = console or Console(stderr=True)
    with ResultStore(database, spec) as store:
        trials = spec.trials()[:limit]
        done = store.done_ids()
        pending = [t for t in trials if t.trial_id not in done]
        summary = RunSummary(out, database, len(trials), len(trials) - len(pending))
        if not pending:
            return summary
        summary.code_changed = store.note_code(code_fingerprint(), source_commit())
        # biggest teams first: the longest trials start early, so the grid ends sooner
        pending.sort(key=lambda t: (-t.cell.team_size, t))
        backend: Backend | None = None
        try:
            if scheduler:
                backend = DaskBackend(scheduler)
            else:
                with _signals_held():
                    backend = LocalBackend(workers)
            shown = _Shown(show_progress, console, progress_every)
            _drive(spec, pending, backend, store, summary, shown)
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


@dataclass(frozen=True)
class _Shown:
    """How to show a run's progress (see ``groundsim.experiment.progress``)."""

    show: bool
    console: Console
    every: float


def _usable_checkpoints(
    tasks: dict[str, TrialTask], store: ResultStore, summary: RunSummary, console: Console
) -> dict[str, Checkpoint]:
    """The stored checkpoints of pending trials (``tasks``) that may be resumed; the
    others are deleted, each with a message saying why (other sources, damage)."""
    usable: dict[str, Checkpoint] = {}
    for trial_id, checkpoint in store.checkpoints().items():
        task = tasks.get(trial_id)
        if task is None:
            continue
        try:
            check(checkpoint, trial_id, task.digest)
        except CheckpointError as exc:
            _refused(store, summary, console, trial_id, str(exc))
        else:
            usable[trial_id] = checkpoint
    return usable


def _refused(
    store: ResultStore, summary: RunSummary, console: Console, trial_id: str, why: str
) -> None:
    store.drop_checkpoint(trial_id)
    summary.refused.append(why)
    console.print(f"[yellow]{why}; trial {trial_id} starts again from its first "
                  "iteration[/yellow]", soft_wrap=True)  # fmt: skip


def _drive(
    spec: ExperimentSpec,
    pending: list[TrialKey],
    backend: Backend,
    store: ResultStore,
    summary: RunSummary,
    shown: _Shown,
) -> None:
    console = shown.console
    tasks = {k.trial_id: TrialTask.of(spec, k) for k in pending}
    latest = _usable_checkpoints(tasks, store, summary, console)

    def task_of(key: TrialKey) -> TrialTask:
        """The trial's task, with its latest checkpoint."""
        return dataclasses.replace(tasks[key.trial_id], resume=latest.get(key.trial_id))

    tally = Tally(summary.total, spec.iterations, summary.already_done,
                  robots={k.trial_id: k.cell.team_size for k in pending})  # fmt: skip
    tally.running.update({tid: c.iterations for tid, c in latest.items()})
    running: dict[str, tuple[TrialKey, Handle]] = {
        k.trial_id: (k, backend.submit(task_of(k))) for k in pending
    }
    with make_display(tally, console, shown.show, shown.every) as display:
        while running:
            for event in backend.events():
                _take_event(event, running, latest, store, summary, tally, display, console)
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
                    tally.finish(trial_id, stored=False)
                    console.print(f"[red]trial {trial_id} failed[/red]: {exc!r}")
                else:
                    store.write_trial(result)  # deletes its checkpoint in the same commit
                    latest.pop(trial_id, None)
                    backend.forget(trial_id)
                    summary.ran += 1
                    tally.finish(trial_id, stored=True)
                display.finished(trial_id)
            if broken:
                if not backend.recover():
                    summary.failed.extend(running)
                    console.print("[red]worker processes keep dying; stopping[/red]")
                    return
                console.print("[yellow]a worker process died; restarting the pool; its "
                              "trials continue from their checkpoints[/yellow]")  # fmt: skip
                for trial_id, (key, _) in list(running.items()):
                    # back to what its checkpoint holds, until it reports again
                    tally.running.pop(trial_id, None)
                    if trial_id in latest:
                        tally.running[trial_id] = latest[trial_id].iterations
                    display.finished(trial_id)
                    running[trial_id] = (key, backend.submit(task_of(key)))
            display.tick()
            if not finished:
                time.sleep(0.2)


def _take_event(
    event: Any,
    running: dict[str, tuple[TrialKey, Handle]],
    latest: dict[str, Checkpoint],
    store: ResultStore,
    summary: RunSummary,
    tally: Tally,
    display: Any,
    console: Console,
) -> None:
    """Act on one worker event (see ``work``); events of trials no longer running
    (a late report of a finished trial) are ignored."""
    kind, trial_id = str(event[0]), str(event[1])
    if trial_id not in running:
        return
    if kind == "checkpoint":
        checkpoint = _checkpoint_of(event)
        if trial_id not in latest or checkpoint.iterations > latest[trial_id].iterations:
            latest[trial_id] = checkpoint
            store.write_checkpoint(checkpoint)
        return
    if kind == "refused":
        latest.pop(trial_id, None)
        _refused(store, summary, console, trial_id, str(event[2]))
        tally.running[trial_id] = 0
    elif kind == "resumed":
        summary.resumed[trial_id] = int(event[2])
        tally.running[trial_id] = int(event[2])  # held by the checkpoint, not run now
        console.print(f"trial {trial_id} resumed after {int(event[2])} iterations",
                      markup=False, highlight=False, soft_wrap=True)  # fmt: skip
    elif kind == "progress":
        tally.report(trial_id, int(event[2]))
    display.update(trial_id)
