"""The benchmark runs end to end and reports its figures (no wall-clock assertions)."""

from __future__ import annotations

from typing import Any

import pytest

from groundsim.bench import main, run_bench
from groundsim.bench_stack import main as stack_main
from groundsim.bench_stack import profile_stack, run_stack_bench, stack_digest
from groundsim.cpu_breakdown import breakdown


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


def test_stack_digest_tells_runs_apart_and_repeats(capsys: pytest.CaptureFixture[str]) -> None:
    first = stack_digest(robots=2, seconds=3.0, layout="open_8", seed=1)
    assert stack_digest(robots=2, seconds=3.0, layout="open_8", seed=1) == first
    other = stack_digest(robots=2, seconds=3.0, layout="open_8", seed=2)
    assert other["port"] != first["port"] and other["maps"] != first["maps"]
    argv = ["--robots", "2", "--seconds", "3", "--layout", "open_8", "--digest"]
    assert stack_main(argv) == 0
    out = capsys.readouterr().out
    assert f"port traffic: {first['port']}" in out and f"final maps:   {first['maps']}" in out
    assert "real-time factor" not in out  # a check, not a timing


def test_stack_bench_runs_on_the_numpy_kernels_when_asked(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from refagent.brain import kernels

    before = kernels.COMPILED
    assert stack_main(["--robots", "2", "--seconds", "2", "--layout", "open_8", "--numpy"]) == 0
    assert "numpy brain kernels" in capsys.readouterr().out
    assert before == kernels.COMPILED  # the selection is restored afterwards


def test_stack_bench_breakdown_prints_every_part(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["--robots", "2", "--seconds", "3", "--layout", "open_8", "--breakdown"]
    assert stack_main(argv) == 0
    out = capsys.readouterr().out
    assert "profiled run" in out and "functions with the most own time" in out
    for part in ("mapping", "planning", "behaviours", "protocol", "world"):
        assert f"  {part} " in out


def test_profiled_stack_time_is_charged_to_the_parts() -> None:
    stats = profile_stack(robots=2, seconds=5.0, layout="office_8")
    seconds = breakdown(stats)
    own_total = sum(row[2] for row in stats.stats.values())  # type: ignore[attr-defined]
    # every second of own time lands in exactly one part
    assert sum(seconds.values()) == pytest.approx(own_total)
    # the robots map, plan, behave and step a world; numpy called by them is theirs
    for part in ("mapping", "planning", "behaviours", "world"):
        assert seconds[part] > 0.0
    assert seconds.get("other", 0.0) < 0.05 * own_total


class _FakeStats:
    """The one attribute of pstats.Stats that `breakdown` reads."""

    def __init__(self, table: dict[tuple[str, int, str], tuple[Any, ...]]) -> None:
        self.stats = table


def test_breakdown_charges_shared_code_to_its_callers_in_proportion() -> None:
    grid = ("/x/refagent/brain/grid.py", 1, "fuse")
    plan = ("/x/refagent/brain/planner.py", 1, "plan")
    wrapper = ("/x/numpy/_core/fromnumeric.py", 1, "clip")
    builtin = ("~", 0, "<built-in method numpy.array>")
    lonely = ("~", 0, "<built-in method time.sleep>")
    table: dict[tuple[str, int, str], tuple[Any, ...]] = {
        grid: (1, 1, 2.0, 6.0, {}),
        plan: (1, 1, 1.0, 3.0, {}),
        # the wrapper's 3 s: 2 s from the map, 1 s from the planner
        wrapper: (2, 2, 3.0, 4.0, {grid: (1, 1, 2.0, 3.0), plan: (1, 1, 1.0, 1.0)}),
        # called only through the wrapper, so it splits as the wrapper does
        builtin: (1, 1, 1.5, 1.5, {wrapper: (1, 1, 1.5, 1.5)}),
        lonely: (1, 1, 0.5, 0.5, {}),
    }
    seconds = breakdown(_FakeStats(table))  # type: ignore[arg-type]
    assert seconds["mapping"] == pytest.approx(2.0 + 2.0 + 1.0)
    assert seconds["planning"] == pytest.approx(1.0 + 1.0 + 0.5)
    assert seconds["other"] == pytest.approx(0.5)


def test_breakdown_ends_on_a_cycle_of_calls() -> None:
    a = ("/usr/lib/python3/copy.py", 1, "deepcopy")
    b = ("/usr/lib/python3/copy.py", 2, "_reconstruct")
    top = ("/x/sim/world.py", 1, "step")
    table: dict[tuple[str, int, str], tuple[Any, ...]] = {
        top: (1, 1, 1.0, 4.0, {}),
        a: (2, 1, 1.0, 3.0, {top: (1, 1, 0.5, 3.0), b: (1, 1, 0.5, 1.0)}),
        b: (1, 1, 2.0, 2.5, {a: (1, 1, 2.0, 2.5)}),
    }
    seconds = breakdown(_FakeStats(table))  # type: ignore[arg-type]
    assert seconds == {"world": pytest.approx(4.0)}
