"""The benchmark runs end to end and reports its figures (no wall-clock assertions)."""

from __future__ import annotations

import pytest

from sim.bench import main, run_bench
from sim.bench_stack import main as stack_main
from sim.bench_stack import run_stack_bench


def test_bench_reports_figures() -> None:
    result = run_bench(robots=4, seconds=5.0, layout="office_8", trace_memory=True)
    assert result.simulated_seconds == pytest.approx(5.0)
    assert result.real_time_factor > 0.0
    assert result.peak_traced_mib > 0.0 and result.peak_rss_mib > 0.0


def test_bench_command_prints_the_real_time_factor(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--robots", "2", "--seconds", "3", "--layout", "open_8"]) == 0
    out = capsys.readouterr().out
    assert "real-time factor" in out and "peak memory" in out


def test_stack_bench_reports_the_quickest_of_its_runs() -> None:
    r = run_stack_bench(robots=2, seconds=5.0, layout="office_8", repeat=2)
    assert r["robots"] == 2 and r["seconds"] == 5.0
    assert 0.0 < r["agent_cpu"] <= r["cpu"]
    assert r["cpu_factor"] == pytest.approx(5.0 / r["cpu"])
    assert r["wall_factor"] == pytest.approx(5.0 / r["wall"])


def test_stack_bench_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert stack_main(["--robots", "2", "--seconds", "3", "--layout", "open_8"]) == 0
    out = capsys.readouterr().out
    assert "real-time factor" in out and "the agents alone run at" in out
    with pytest.raises(SystemExit):
        stack_main(["--repeat", "0"])
    assert "repeat must be at least 1" in capsys.readouterr().err
