"""The preset estimate: its sample covers every team size, arena, layout, arm and
configuration, its model recovers known costs, and the command prints the estimate."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from exp_testkit import write_tiny

from groundsim.experiment import load_spec
from groundsim.experiment.estimate import Sample, estimate, main, sample_cells


def test_the_paper_sample_covers_every_level_and_configuration() -> None:
    spec = load_spec("paper")
    keys = sample_cells(spec)
    cells = [k.cell for k in keys]
    every = set(spec.cells)
    assert {c.configuration for c in cells} == {c.configuration for c in every}
    assert {(c.strategy, c.reference) for c in cells} == {(c.strategy, c.reference) for c in every}
    assert 32 <= len(keys) <= 36 and set(cells) <= every  # one cell per configuration, and a few
    assert {k.seed for k in keys} == set(spec.seeds)
    # every arm's effect rests on more than one trial (symbolic arms exist only in the
    # 8 split configurations, so they are sampled less than the others)
    counts = [sum((c.strategy, c.reference) == arm for c in cells)
              for arm in {(c.strategy, c.reference) for c in cells}]  # fmt: skip
    assert min(counts) >= 2


def test_every_arm_of_a_single_configuration_is_sampled_variants_too() -> None:
    cells = [k.cell for k in sample_cells(load_spec("quick"))]
    assert sorted((c.strategy, c.reference, c.variant) for c in cells) == [
        ("label_at_meeting", "indexical", ""), ("label_at_meeting", "indexical", "tell1.5"),
        ("label_at_meeting", "symbolic", ""), ("none", "indexical", ""),
    ]  # fmt: skip


def _true_cost(team: int, arena: int, layout: str, strategy: str) -> tuple[float, float]:
    """A multiplicative model: (seconds a robot stays, CPU per robot-second)."""
    stay = 30.0 * (1.5 if arena == 11 else 1.0) * {"open": 1.0, "office": 2.0}[layout]
    stay *= 0.8 if strategy != "none" else 1.0
    rate = 0.004 * (1 + 0.1 * math.log2(team)) * (1.2 if strategy != "none" else 1.0)
    return stay, rate


def test_the_model_recovers_known_costs_of_cells_it_did_not_sample(tmp_path: Path) -> None:
    text = write_tiny(tmp_path).read_text().replace('team_sizes = [2]', 'team_sizes = [2, 4]')
    text = text.replace('arenas = [8]', 'arenas = [8, 11]')
    text = text.replace('layouts = ["open"]', 'layouts = ["open", "office"]')
    (tmp_path / "grid.toml").write_text(text)
    spec = load_spec(tmp_path / "grid.toml")
    keys = sample_cells(spec)
    assert len(keys) < len(spec.cells)  # 8 configurations x 2 arms, 8 sampled
    samples = []
    for key in keys:
        c = key.cell
        stay, rate = _true_cost(c.team_size, c.arena, c.layout, c.strategy)
        robot_seconds = (stay * c.team_size,) * 3
        cpu = tuple(r * rate for r in robot_seconds)
        samples.append(Sample(key, 0.5 * c.team_size, cpu, robot_seconds, wall=1.0))
    result = estimate(spec, samples)
    expected = 0.0
    for key in spec.trials():
        c = key.cell
        stay, rate = _true_cost(c.team_size, c.arena, c.layout, c.strategy)
        cost = 0.5 * c.team_size + spec.iterations * c.team_size * stay * rate
        assert result.trial_seconds[key.trial_id] == pytest.approx(cost)
        expected += cost
    assert result.core_hours == pytest.approx(expected / 3600)
    # identical iterations: nothing for the bootstrap to vary
    assert result.low == pytest.approx(result.core_hours)
    assert result.high == pytest.approx(result.core_hours)
    # one core runs everything; many cores wait for the longest trial
    assert result.wall_hours(spec, 1) == pytest.approx(expected / 3600)
    longest = max(result.trial_seconds.values()) / 3600
    assert result.wall_hours(spec, 1000) == pytest.approx(longest)


def test_a_sample_that_misses_a_level_is_refused(tmp_path: Path) -> None:
    spec = load_spec(write_tiny(tmp_path))
    key = sample_cells(spec)[0]
    with pytest.raises(ValueError, match="the sample misses arm"):
        estimate(spec, [Sample(key, 1.0, (1.0,), (10.0,), 1.0)])


def test_the_command_samples_and_prints_the_estimate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = write_tiny(tmp_path, iterations=5, give_up=10.0)
    assert main([str(spec), "--iterations", "1", "--cores", "2"]) == 0
    captured = capsys.readouterr()
    assert "[1/2] none/indexical/2/8/open/seed0" in captured.err
    assert "[2/2] label_at_meeting/indexical/2/8/open/seed1" in captured.err
    assert "iteration 1 of 1: " in captured.err
    out = captured.out
    assert "tiny: 4 trials of 5 iterations (2 cells x 2 seeds)" in out
    assert "estimate: " in out and "core-hours (95 % interval " in out
    assert "wall time on 2 core(s): " in out


@pytest.mark.parametrize("argv", [["quick", "--iterations", "0"], ["quick", "--cores", "0"]])
def test_bad_estimate_arguments_are_usage_errors(argv: list[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2


def test_the_runner_command_hands_estimate_its_arguments(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from groundsim.experiment.__main__ import main as runner_main

    assert runner_main(["estimate", "no_such_preset"]) == 2
    assert "no preset named 'no_such_preset'" in capsys.readouterr().err


def test_a_saved_sample_gives_the_same_estimate_and_is_checked_against_a_run(
    tmp_path: Path, finished_run: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = str(write_tiny(tmp_path))  # the finished run's grid
    saved = tmp_path / "samples.json"
    assert main([spec, "--iterations", "1", "--save-samples", str(saved)]) == 0
    first = capsys.readouterr()
    assert f"the sample is saved in {saved}" in first.err
    argv = [spec, "--iterations", "1", "--load-samples", str(saved), "--against", str(finished_run)]
    assert main(argv) == 0
    again = capsys.readouterr()
    assert "[1/2]" not in again.err  # nothing was timed
    estimate_line = [ln for ln in first.out.splitlines() if ln.startswith("estimate: ")]
    assert estimate_line and estimate_line[0] in again.out.splitlines()
    lines = again.out.splitlines()
    assert f"against the run in {finished_run}: 4 stored trial(s) with their CPU time" in lines
    assert sum("(2 iterations): predicted " in ln and "measured/predicted" in ln
               for ln in lines) == 4  # fmt: skip
    assert any(ln.startswith("  total: predicted ") for ln in lines)


def test_a_sample_file_of_another_setting_or_damaged_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = str(write_tiny(tmp_path))
    saved = tmp_path / "samples.json"
    assert main([spec, "--iterations", "1", "--save-samples", str(saved)]) == 0
    capsys.readouterr()
    assert main([spec, "--iterations", "2", "--load-samples", str(saved)]) == 2
    assert "timed for another setting: iterations 1 (here 2)" in capsys.readouterr().err
    saved.write_text(saved.read_text()[:200])
    assert main([spec, "--iterations", "1", "--load-samples", str(saved)]) == 2
    assert "not a samples file (not JSON" in capsys.readouterr().err
    assert main([spec, "--iterations", "1", "--load-samples", str(tmp_path / "none.json")]) == 2
    assert "cannot read the samples file" in capsys.readouterr().err


def test_the_comparison_finds_a_run_that_cost_what_the_model_says(tmp_path: Path) -> None:
    from exp_testkit import hand_made_result

    from groundsim.experiment import ResultStore
    from groundsim.experiment.estimate_check import compare_with_run

    text = write_tiny(tmp_path).read_text().replace("team_sizes = [2]", "team_sizes = [2, 4]")
    (tmp_path / "grid.toml").write_text(text)
    spec = load_spec(tmp_path / "grid.toml")
    samples = []
    for key in sample_cells(spec):
        c = key.cell
        stay, rate = _true_cost(c.team_size, c.arena, c.layout, c.strategy)
        robot_seconds = (stay * c.team_size,) * 3
        samples.append(Sample(key, 0.5 * c.team_size, tuple(r * rate for r in robot_seconds),
                              robot_seconds, wall=1.0))  # fmt: skip
    result = estimate(spec, samples)
    run = tmp_path / "run"
    measured = 0.0
    with ResultStore(run / "results.sqlite", spec) as store:
        for key in spec.trials()[:3]:
            c = key.cell
            stay, rate = _true_cost(c.team_size, c.arena, c.layout, c.strategy)
            trial = hand_made_result(c.key, key.seed, 1.0, 1)
            trial["cpu_seconds"] = 0.5 * c.team_size + c.team_size * stay * rate  # 1 iteration
            measured += trial["cpu_seconds"]
            store.write_trial(trial)
        no_cpu = hand_made_result(spec.trials()[3].cell.key, spec.trials()[3].seed, 1.0, 1)
        store.write_trial(no_cpu)
    comparison = compare_with_run(spec, result, run, "other sources")
    assert len(comparison.trials) == 3 and comparison.measured == pytest.approx(measured)
    assert comparison.ratio == pytest.approx(1.0)
    assert comparison.low == pytest.approx(comparison.predicted)  # nothing to resample
    assert comparison.skipped == {spec.trials()[3].trial_id: "its CPU time was not recorded"}
    assert comparison.same_sources is None  # hand-written: no session noted its sources


def _store_with_stays(run: Path, spec_path: Path, stays: dict[int, list[float]]) -> None:
    """A run whose one trial's robots stayed ``stays[i]`` seconds in iteration i."""
    from exp_testkit import hand_made_result

    from groundsim.experiment import ResultStore

    spec = load_spec(spec_path)
    key = spec.trials()[1]
    trial = hand_made_result(key.cell.key, key.seed, 1.0, 1)
    trial["iterations"] = [dict(trial["iterations"][0], iteration=i) for i in stays]
    trial["robots"] = [dict(trial["robots"][0], iteration=i, robot=r + 1, time=t)
                       for i, ts in stays.items() for r, t in enumerate(ts)]  # fmt: skip
    with ResultStore(run / "results.sqlite", spec) as store:
        store.write_trial(trial)


def test_the_decline_prices_later_iterations_by_a_calibration_run(tmp_path: Path) -> None:
    from groundsim.experiment.decline import Decline

    spec_path = write_tiny(tmp_path, iterations=30)
    # robots stay 100 s in the first 3 iterations, then 50 s
    stays = {i: [100.0, 100.0] if i < 3 else [40.0, 60.0] for i in range(20)}
    _store_with_stays(tmp_path / "run", spec_path, stays)
    decline = Decline.from_runs([tmp_path / "run"], 3)
    assert decline.trials == 1 and decline.longest == 20
    curve = decline.curve(30)
    assert curve[:3] == pytest.approx([1.0] * 3) and curve[3:] == pytest.approx([0.5] * 27)
    assert decline.mean_factor(30) == pytest.approx((3 + 27 * 0.5) / 30)
    assert decline.without(tmp_path / "run", load_spec(spec_path).trials()[1].trial_id).trials == 0
    assert Decline(3).mean_factor(30) == 1.0  # uncalibrated: as the timed iterations

    spec = load_spec(spec_path)
    samples = [Sample(key, 1.0, (2.0, 2.0, 2.0), (200.0, 200.0, 200.0), 1.0)
               for key in sample_cells(spec)]  # fmt: skip
    plain = estimate(spec, samples)
    priced = estimate(spec, samples, decline=decline)
    setup = 4 * 1.0 / 2 * 2  # 4 trials, set-up 0.5 s per robot, 2 robots
    assert (priced.core_hours * 3600 - setup) == pytest.approx(
        (plain.core_hours * 3600 - setup) * decline.mean_factor(30))


def test_calibrate_needs_a_run_with_more_iterations_than_the_timed_ones(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec_path = write_tiny(tmp_path)
    _store_with_stays(tmp_path / "run", spec_path, {0: [5.0, 5.0]})
    argv = [str(spec_path), "--iterations", "1", "--calibrate", str(tmp_path / "run")]
    assert main(argv) == 2
    assert "has more than 1 iterations to calibrate with" in capsys.readouterr().err
    assert main([str(spec_path), "--calibrate", str(tmp_path / "nothing")]) == 2
    assert "no results database here" in capsys.readouterr().err


def test_a_trial_is_left_out_of_its_own_decline_however_its_run_is_named(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from groundsim.experiment.decline import Decline

    spec_path = write_tiny(tmp_path, iterations=30)
    _store_with_stays(tmp_path / "run", spec_path, {i: [10.0, 10.0] for i in range(8)})
    monkeypatch.chdir(tmp_path)
    decline = Decline.from_runs(["./run"], 3)
    trial_id = load_spec(spec_path).trials()[1].trial_id
    assert decline.without(tmp_path / "run", trial_id).trials == 0
