"""Progress in a batch log: with stderr not a terminal, a run prints plain lines
(iterations and trials done of the total, failures, elapsed, ETA) instead of bars."""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from exp_testkit import write_tiny
from rich.console import Console

from groundsim.experiment import load_spec, run_experiment
from groundsim.experiment.__main__ import main
from groundsim.experiment.progress import Tally


def test_a_batch_log_gets_plain_progress_lines(tmp_path: Path) -> None:
    spec = load_spec(write_tiny(tmp_path))
    log = io.StringIO()
    console = Console(file=log, force_terminal=False, width=60)
    summary = run_experiment(spec, tmp_path / "run", workers=1, console=console,
                             progress_every=0.5)  # fmt: skip
    assert summary.complete
    lines = [line for line in log.getvalue().splitlines() if line.startswith("progress: ")]
    assert lines, log.getvalue()
    # one line each, however narrow the log: no wrapping, no bar characters
    assert all(" iterations, " in line and ", eta " in line for line in lines)
    assert "━" not in log.getvalue()
    assert lines[-1].startswith("progress: 8 of 8 iterations, 4 of 4 trials stored, 0 failed, "
                                "0 running; elapsed ")  # fmt: skip


def test_the_tally_counts_resumed_iterations_and_estimates_from_this_session() -> None:
    tally = Tally(total_trials=4, iterations=10, stored=1, started=100.0)
    tally.running["a"] = 4  # resumed from a checkpoint of 4 iterations
    assert tally.eta(now=110.0) is None
    assert "eta unknown" in tally.line(now=110.0)
    for done in (5, 6):
        tally.report("a", done)
    for done in range(1, 5):
        tally.report("b", done)  # 6 iterations run in this session in 60 s: 10 s each
    assert tally.done_iterations == 20
    assert tally.left_iterations == 20
    assert tally.eta(now=160.0) == pytest.approx(200.0)
    tally.failed += 1
    del tally.running["b"]  # a failed trial waits for the next run; its work still counts
    assert tally.left_iterations == 14
    assert tally.line(now=160.0) == (
        "progress: 16 of 40 iterations, 1 of 4 trials stored, 1 failed, 1 running; "
        "elapsed 0:01:00, eta 0:02:20"
    )


def test_the_eta_weighs_an_iteration_by_its_team_size() -> None:
    # a 2-robot trial ran 5 iterations in 50 s, 5 s a robot-iteration; the 16-robot
    # trial, all of it still to run, will cost 8 times as much per iteration
    tally = Tally(total_trials=2, iterations=10, stored=0, started=0.0,
                  robots={"big": 16, "small": 2})  # fmt: skip
    for done in range(1, 6):
        tally.report("small", done)
    assert tally.left_work == 16 * 10 + 2 * 5
    assert tally.eta(now=50.0) == pytest.approx(170 * 5.0)
    tally.report("big", 4)
    tally.finish("small", stored=False)  # failed: it leaves the work of this run
    assert (tally.failed, tally.stored, tally.left_work) == (1, 0, 16 * 6)
    tally.finish("big", stored=True)
    assert (tally.stored, tally.left_work, tally.running) == (1, 0, {})
    assert tally.eta(now=100.0) == 0.0


@pytest.mark.parametrize("every", ["0", "-5", "nan", "inf"])
def test_a_bad_progress_interval_is_a_usage_error(
    every: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = write_tiny(tmp_path)
    assert main(["run", str(spec), "--out", str(tmp_path / "r"), "--progress-every", every]) == 2
    assert "--progress-every must be a positive number of seconds" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
