"""Each stored trial records the CPU time it cost, so that the cost estimate can be
checked against a real run; stores written before that are read and upgraded."""

from __future__ import annotations

import shutil
import sqlite3
from pathlib import Path

from exp_testkit import write_tiny

from groundsim.experiment import ResultStore, load_spec, run_experiment
from groundsim.experiment.report import write_report


def test_every_trial_stores_its_cpu_time_within_its_wall_time(finished_run: Path) -> None:
    with ResultStore(finished_run / "results.sqlite") as store:
        trials = store.rows("trials")
    assert len(trials) == 4
    for t in trials:
        # one thread ran the trial: its CPU time cannot exceed the time that passed
        assert 0 < t["cpu_seconds"] <= t["wall_seconds"] * 1.01 + 0.05, t


def _as_version_1(path: Path) -> None:
    """Turn a store into what the runner wrote before CPU time was stored."""
    db = sqlite3.connect(path)
    with db:
        db.execute("ALTER TABLE trials DROP COLUMN cpu_seconds")
        db.execute("UPDATE meta SET value = '1' WHERE key = 'schema_version'")
    db.close()


def test_a_version_1_store_is_read_and_upgraded_when_a_run_continues_in_it(
    finished_run: Path, tmp_path: Path
) -> None:
    spec = load_spec(write_tiny(tmp_path))  # the finished run's grid
    old = tmp_path / "old"
    shutil.copytree(finished_run, old, ignore=shutil.ignore_patterns("*.lock", "report*"))
    db = sqlite3.connect(old / "results.sqlite")
    with db:  # as if the run had been stopped before its last trial was stored
        last = max(r[0] for r in db.execute("SELECT trial_id FROM trials"))
        for table in ("trials", "robot_iterations", "iterations", "groundings", "maps"):
            db.execute(f"DELETE FROM {table} WHERE trial_id = ?", (last,))
    db.close()
    _as_version_1(old / "results.sqlite")
    with ResultStore(old / "results.sqlite") as store:
        before = list(store.iter_dump())
        assert "cpu_seconds" not in store.rows("trials")[0]

    page = write_report(old, tmp_path / "report-old")
    assert "their CPU time was not measured" in page.read_text()

    summary = run_experiment(spec, old, workers=1, show_progress=False)
    assert summary.complete and summary.already_done == 3 and summary.ran == 1
    with ResultStore(old / "results.sqlite") as store:
        assert store.meta()["schema_version"] == "2"
        trials = {t["trial_id"]: t for t in store.rows("trials")}
        after = list(store.iter_dump())
    assert [tid for tid, t in trials.items() if t["cpu_seconds"] is not None] == [last]
    assert trials[last]["cpu_seconds"] > 0
    assert set(before) < set(after)  # nothing stored before was lost or changed
    page = write_report(old, tmp_path / "report-new")
    assert "(measured on 1 of the 4 trials)" in page.read_text()
