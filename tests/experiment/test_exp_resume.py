"""Resuming inside a trial: a run killed with kill -9 in the middle of a trial continues
from the trial's last finished iteration, to results bit for bit those of a run never
interrupted; checkpoints of other sources, other settings or damaged ones are refused
with a message and never used."""

from __future__ import annotations

import dataclasses
import os
import pickle
import signal
import sqlite3
import subprocess
import sys
import time
import zlib
from pathlib import Path

import pytest
from exp_testkit import write_tiny

from groundsim.experiment import ResultStore, load_spec, run_experiment
from groundsim.experiment.checkpoint import CheckpointError, make_checkpoint, task_digest
from groundsim.experiment.spec import Cell, TrialKey
from groundsim.experiment.trial import TrialRun, TrialTask, run_trial

CELL = Cell("label_at_meeting", "indexical", 2, 8, "open")


def _task(iterations: int, seed: int = 0) -> TrialTask:
    return TrialTask(TrialKey(CELL, seed), iterations, {"give_up_time": 20.0})


def test_a_trial_resumed_from_any_iteration_equals_the_uninterrupted_trial() -> None:
    saved = []
    whole = run_trial(_task(3), on_checkpoint=saved.append)
    assert [c.iterations for c in saved] == [1, 2]  # none after the last iteration
    for checkpoint in saved:
        # through bytes, as it travels from a worker to the store and back
        again = pickle.loads(pickle.dumps(checkpoint))
        resumed = run_trial(_task(3), resume=again)
        # repr: every float to its last bit (and -0.0 apart from 0.0), in order
        assert repr(resumed) == repr(whole)


def test_other_sources_other_settings_and_damage_are_refused() -> None:
    run = TrialRun(_task(2))
    run.run_iteration()
    good = run.checkpoint()
    bad = {
        "written by other sources": dataclasses.replace(good, fingerprint="0" * 16),
        "other robot or world settings": dataclasses.replace(good, task="f" * 16),
        "damaged \\(its digest differs\\)": dataclasses.replace(
            good, state=good.state[:-1] + bytes([good.state[-1] ^ 1])
        ),
    }
    for words, checkpoint in bad.items():
        with pytest.raises(CheckpointError, match=words):
            TrialRun(_task(2), checkpoint)
    other_trial = TrialTask(TrialKey(CELL, 1), 2, {"give_up_time": 20.0})
    with pytest.raises(CheckpointError, match="was given to"):
        TrialRun(other_trial, good)
    # a digest that matches a state that does not load: damage caught on unpickling
    junk = make_checkpoint(good.trial_id, 1, good.task, None)
    junk = dataclasses.replace(junk, state=zlib.compress(b"not a pickle"))
    junk = dataclasses.replace(junk, digest=_sha(junk.state))
    with pytest.raises(CheckpointError, match="does not load"):
        TrialRun(_task(2), junk)


def _sha(blob: bytes) -> str:
    import hashlib

    return hashlib.sha256(blob).hexdigest()


def test_a_stored_checkpoint_is_resumed_and_a_refused_one_restarts_the_trial(
    finished_run: Path, tmp_path: Path
) -> None:
    spec = load_spec(write_tiny(tmp_path))
    trials = spec.trials()
    keys = {k.trial_id: k for k in trials}
    good_id, stale_id, junk_id = trials[0].trial_id, trials[1].trial_id, trials[2].trial_id
    made = {}
    for trial_id in (good_id, stale_id, junk_id):
        key = keys[trial_id]
        run = TrialRun(TrialTask.of(spec, key))
        run.run_iteration()
        made[trial_id] = run.checkpoint()
    stale = dataclasses.replace(made[stale_id], fingerprint="0123456789abcdef")
    junk = dataclasses.replace(made[junk_id], state=zlib.compress(b"junk"))
    junk = dataclasses.replace(junk, digest=_sha(junk.state))
    out = tmp_path / "run"
    with ResultStore(out / "results.sqlite", spec) as store:
        for checkpoint in (made[good_id], stale, junk):
            assert store.write_checkpoint(checkpoint)
    summary = run_experiment(spec, out, workers=1, show_progress=False)
    assert summary.complete and not summary.failed
    assert summary.resumed == {good_id: 1}
    assert len(summary.refused) == 2
    assert any("written by other sources" in why and stale_id in why for why in summary.refused)
    assert any("does not load" in why and junk_id in why for why in summary.refused)
    with ResultStore(out / "results.sqlite") as a, ResultStore(
        finished_run / "results.sqlite"
    ) as b:
        assert list(a.iter_dump()) == list(b.iter_dump())
        assert a.checkpoints() == {}  # each deleted with its trial's results


def test_the_store_keeps_only_the_latest_checkpoint_and_none_of_a_stored_trial(
    tmp_path: Path,
) -> None:
    spec = load_spec(write_tiny(tmp_path, iterations=3))
    key = spec.trials()[0]
    task = TrialTask(key, 3, spec.robot_for(key.cell), dict(spec.world))
    saved = []
    result = run_trial(task, on_checkpoint=saved.append)
    with ResultStore(tmp_path / "run" / "results.sqlite", spec) as store:
        assert store.write_checkpoint(saved[1])
        assert not store.write_checkpoint(saved[0])  # older: kept the later one
        assert store.checkpoints()[key.trial_id].iterations == 2
        store.write_trial(result)
        assert store.checkpoints() == {}
        assert not store.write_checkpoint(saved[1])  # a late one of a stored trial


def _checkpointed(db: Path) -> dict[str, int]:
    """Iterations held by each stored checkpoint, read while a run writes."""
    try:
        with sqlite3.connect(f"{db.resolve().as_uri()}?mode=ro", uri=True, timeout=1.0) as conn:
            return dict(conn.execute("SELECT trial_id, iterations FROM checkpoints").fetchall())
    except sqlite3.Error:
        return {}


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (Linux /proc; empty elsewhere)."""
    found = []
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_kill_9_in_the_middle_of_a_trial_resumes_from_its_last_iteration(
    tmp_path: Path,
) -> None:
    spec_file = write_tiny(tmp_path, iterations=6, seeds=1)
    spec = load_spec(spec_file)
    out = tmp_path / "killed"
    command = [sys.executable, "-m", "groundsim.experiment", "run", str(spec_file),
               "--out", str(out),
               "--workers", "1", "--no-report", "--progress-every", "1"]  # fmt: skip
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)  # fmt: skip
    db = out / "results.sqlite"
    deadline = time.monotonic() + 120
    held: dict[str, int] = {}
    helpers: list[int] = []
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            held = _checkpointed(db)
            if any(n >= 2 for n in held.values()):
                break
            time.sleep(0.05)
        helpers = _children(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)  # the coordinator alone, in the middle of a trial
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert any(n >= 2 for n in held.values()), f"no checkpoint before the deadline: {held}"
    # stderr is a pipe: the run printed plain progress lines, not bars
    assert "progress: " in err and " iterations, 0 of 2 trials stored" in err
    # its worker and its manager notice and exit rather than compute on
    stop = time.monotonic() + 30
    while any(_alive(p) for p in helpers) and time.monotonic() < stop:
        time.sleep(0.1)
    assert not any(_alive(p) for p in helpers)
    with ResultStore(db) as store:
        at_kill = store.checkpoints()
        assert at_kill and not store.done_ids() & set(at_kill)
    resumed = run_experiment(spec, out, workers=1, show_progress=False)
    assert resumed.complete and not resumed.failed
    assert resumed.resumed == {tid: c.iterations for tid, c in at_kill.items()}
    assert all(n >= 2 for n in resumed.resumed.values())
    with ResultStore(tmp_path / "whole" / "results.sqlite", spec) as whole:
        for key in spec.trials():  # uninterrupted, in this process
            whole.write_trial(run_trial(TrialTask.of(spec, key)))
    with ResultStore(db) as a, ResultStore(tmp_path / "whole" / "results.sqlite") as b:
        dump = list(a.iter_dump())
        assert dump == list(b.iter_dump())
        assert len(dump) == len(set(dump))
        assert a.checkpoints() == {}
        # the killed trial's recording (seed 0 records by default) is the uninterrupted one's
        recorded = a.recorded_trials()
        assert recorded == b.recorded_trials() and set(recorded) >= set(at_kill)
        for trial_id in recorded:
            assert a.recordings(trial_id) == b.recordings(trial_id)
            assert sorted(a.recordings(trial_id)) == list(range(spec.iterations))


def test_task_digest_ignores_the_number_of_iterations_only() -> None:
    a = task_digest("t", {"give_up_time": 20.0}, {})
    assert a == task_digest("t", {"give_up_time": 20.0}, {})
    assert a != task_digest("t", {"give_up_time": 30.0}, {})
    assert a != task_digest("t", {"give_up_time": 20.0}, {"control_rate": 5.0})


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_a_local_worker_killed_in_a_trial_is_replaced_and_the_trial_resumes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import threading

    from groundsim.experiment import execute

    spec = load_spec(write_tiny(tmp_path, iterations=6, seeds=1))
    out = tmp_path / "run"
    killed: dict[str, int] = {}
    backends: list[execute.LocalBackend] = []

    class Recorded(execute.LocalBackend):
        def __init__(self, workers: int | None = None) -> None:
            super().__init__(workers)
            backends.append(self)

    monkeypatch.setattr(execute, "LocalBackend", Recorded)

    def kill_the_worker() -> None:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            held = _checkpointed(out / "results.sqlite")
            if backends and any(n >= 2 for n in held.values()):
                # the pool's own worker: the process that runs the trial, never the
                # manager or a process left over by another test
                workers = list(backends[0]._pool._processes or {})
                assert len(workers) == 1, workers
                killed["at"] = max(held.values())
                os.kill(workers[0], signal.SIGKILL)
                return
            time.sleep(0.05)

    killer = threading.Thread(target=kill_the_worker)
    killer.start()
    summary = run_experiment(spec, out, workers=1, show_progress=False)
    killer.join()
    assert killed, "no checkpoint before the deadline"
    assert summary.complete and not summary.failed
    assert summary.resumed and min(summary.resumed.values()) >= killed["at"] >= 2
    with ResultStore(tmp_path / "whole.sqlite", spec) as whole:
        for key in spec.trials():
            whole.write_trial(run_trial(TrialTask.of(spec, key)))
    with ResultStore(out / "results.sqlite") as a, ResultStore(tmp_path / "whole.sqlite") as b:
        assert list(a.iter_dump()) == list(b.iter_dump())
