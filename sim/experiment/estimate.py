"""What a whole preset will cost, measured on a stratified sample of its trials.

``python -m groundsim.experiment estimate PRESET [--iterations K] [--cores N]`` runs the
first K iterations (default 3) of a sample of the preset's trials in this process, one
after another on one core, and prints the core-hours of the whole preset with a 95 %
interval and the wall time on N cores (default: this machine's). ``--save-samples FILE``
keeps the timed sample and ``--load-samples FILE`` reuses it (``sample_file``);
``--against RUN_DIR`` sets the estimate beside the CPU time of the trials of a real run
(``estimate_check``).

The sample. The preset's configurations are its (team size, arena, layout) triples;
its arms the (strategy, reference, robot variant if any) of its cells, the control
among them. The sample takes one cell of every configuration, each time the arm (of
those the configuration has) sampled least so far with that team size, arena and
layout, so that no arm follows another factor; then one cell for any arm still
missing, and more cells while the effects cannot all be told apart; each cell runs
with one of the preset's seeds, in turn. So every team size, arena, layout, arm and
configuration is timed (33 cells for ``paper``, 3 for ``quick``).

The model. A trial costs the set-up of its world and team, then its iterations; an
iteration costs the CPU time of simulating every robot while it is in the arena (it
leaves when it has found the goal; the iteration ends when all have, or at the give-up
time), plus the checkpoint made after it. So iterations differ in length, and the cost
of one is modelled as

    CPU seconds = robots x (seconds a robot stays in the arena) x (CPU seconds per
                  simulated robot-second),

where the stay is the mean over the robots of the time to the goal (the give-up time
for one that gave up) and is read from the iteration's own rows. The stay and the CPU
per robot-second are measured on every sampled trial, and each is fitted on a log scale
with main effects of team size, arena, layout and arm (least squares), so a cell not
sampled gets the effects of its team size, arena, layout and arm. The whole preset is
the sum over its trials of set-up (per robot, measured) plus iterations x the modelled
cost of an iteration. The interval is a bootstrap: the sampled iterations of each trial
are resampled, the fits redone and the total recomputed, 2000 times.

What it does not see: without ``--calibrate``, the first K iterations stand for all of a
trial's iterations (later ones may be shorter, once maps and groundings carry over, or
dearer, with larger maps; in one 16-robot trial in the 11 x 11 m office, iterations 4 to
12 took 0.43 times the wall time of the first 3 on average). With it, the iterations
after the first K are priced by how they declined in finished runs (``decline``), one
curve pooled over all their trials. Either way, CPU time on a busy machine is inflated
by the other processes sharing its cores and caches (the machine's load when the sample
was timed is printed beside the estimate): the same estimator gave 88.7 core-hours for
``paper`` on one day and 118.3 at load 10 on another. Times are CPU seconds of this
process, which other processes' load inflates far less than wall time.

The wall time on N cores is the runner's own schedule replayed on the modelled trial
costs: largest teams first, each trial to the core free first.
"""

from __future__ import annotations

import argparse
import heapq
import math
import os
import sys
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from groundsim.collector import quiet_collector
from groundspec.version import add_version_option, command_name

from .decline import Decline
from .spec import Cell, ExperimentSpec, SpecError, TrialKey, load_spec
from .trial import TrialRun, TrialTask

__all__ = [
    "Estimate", "Sample", "estimate", "factors", "fit", "levels_of", "main", "sample_cells",
    "time_sample",
]  # fmt: skip

_BOOTSTRAP = 2000


def _arm(cell: Cell) -> tuple[str, ...]:
    """What a cell runs, apart from where and with how many: strategy, reference and
    robot variant (if any)."""
    return (cell.strategy, cell.reference, cell.variant) if cell.variant else (
        cell.strategy, cell.reference)  # fmt: skip


def factors(cell: Cell) -> tuple[object, ...]:
    """The factors of the model, in order: team size, arena, layout, arm."""
    return (cell.team_size, cell.arena, cell.layout, _arm(cell))


FACTOR_NAMES = ("team size", "arena", "layout", "arm")


def sample_cells(spec: ExperimentSpec) -> list[TrialKey]:
    """The stratified sample of ``spec``'s trials (see the module docstring)."""
    cells = sorted(set(spec.cells), key=lambda c: (not c.is_control, c))
    by_configuration: dict[tuple[int, int, str], list[Cell]] = {}
    for cell in cells:
        by_configuration.setdefault(cell.configuration, []).append(cell)
    picked: list[Cell] = []
    pairs: Counter[tuple[int, object, tuple[str, ...]]] = Counter()

    def take(cell: Cell) -> None:
        picked.append(cell)
        for f, value in enumerate(factors(cell)[:-1]):
            pairs[f, value, _arm(cell)] += 1

    def spread(cell: Cell) -> tuple[int, int]:
        """How often the cell's arm was taken with its team size, arena and layout, and
        in all: the least first, so that arms do not follow the other factors."""
        arm = _arm(cell)
        with_levels = sum(pairs[f, v, arm] for f, v in enumerate(factors(cell)[:-1]))
        return (with_levels, sum(1 for p in picked if _arm(p) == arm))

    for configuration in sorted(by_configuration):
        options = by_configuration[configuration]
        take(min(options, key=lambda c: (*spread(c), options.index(c))))
    for cell in cells:
        if all(_arm(p) != _arm(cell) for p in picked):
            take(min((c for c in cells if _arm(c) == _arm(cell)), key=lambda c: (*spread(c), c)))
    # then cells until every effect can be told apart from the others (full rank)
    levels = levels_of(cells)
    while np.linalg.matrix_rank(_design(levels, picked)) < len(_design_row(levels, cells[0])):
        rank = np.linalg.matrix_rank(_design(levels, picked))
        take(next(c for c in cells if c not in picked
                  and np.linalg.matrix_rank(_design(levels, [*picked, c])) > rank))  # fmt: skip
    return [TrialKey(c, spec.seeds[i % len(spec.seeds)]) for i, c in enumerate(picked)]


@dataclass(frozen=True)
class Sample:
    """One sampled trial: CPU seconds of its set-up and of each iteration (checkpoint
    included), and each iteration's robot-seconds in the arena."""

    key: TrialKey
    setup: float
    cpu: tuple[float, ...]
    robot_seconds: tuple[float, ...]
    wall: float

    @property
    def team(self) -> int:
        return self.key.cell.team_size


Report = Callable[[str], None]


def time_sample(
    spec: ExperimentSpec, key: TrialKey, iterations: int, report: Report | None = None
) -> Sample:
    """Run the first ``iterations`` iterations of one trial, timing each."""
    started = time.perf_counter()
    task = TrialTask(key, spec.iterations, spec.robot_for(key.cell), dict(spec.world))
    c0 = time.process_time()
    run = TrialRun(task)
    setup = time.process_time() - c0
    cpu: list[float] = []
    robot_seconds: list[float] = []
    with quiet_collector():
        for i in range(iterations):
            c0 = time.process_time()
            run.run_iteration()
            run.checkpoint()  # as a run makes one after every iteration but the last
            cpu.append(time.process_time() - c0)
            rows = run.robot_rows[-key.cell.team_size :]
            robot_seconds.append(sum(float(r["time"]) for r in rows))
            if report is not None:
                report(f"    iteration {i + 1} of {iterations}: {cpu[-1]:.1f} s CPU, "
                       f"{robot_seconds[-1]:.0f} robot-seconds simulated")  # fmt: skip
    return Sample(key, setup, tuple(cpu), tuple(robot_seconds), time.perf_counter() - started)


@dataclass(frozen=True)
class Fit:
    """Main-effects fits of log(stay) and log(CPU per robot-second), and the set-up
    CPU seconds per robot."""

    levels: tuple[tuple[object, ...], ...]
    stay: np.ndarray
    rate: np.ndarray
    setup_per_robot: float
    stay_smear: float
    rate_smear: float

    def row(self, cell: Cell) -> np.ndarray:
        return _design_row(self.levels, cell)

    def iteration_cost(self, cell: Cell) -> float:
        """Modelled CPU seconds of one iteration of ``cell``."""
        x = self.row(cell)
        stay = math.exp(float(x @ self.stay)) * self.stay_smear
        rate = math.exp(float(x @ self.rate)) * self.rate_smear
        return cell.team_size * stay * rate

    def trial_cost(self, cell: Cell, iterations: int, decline: float = 1.0) -> float:
        """Modelled CPU seconds of a trial; ``decline`` is what a mean iteration costs
        relative to the first ones (``decline.Decline.mean_factor``)."""
        return (self.setup_per_robot * cell.team_size
                + iterations * self.iteration_cost(cell) * decline)  # fmt: skip

    def cost_of(self, trials: Sequence[tuple[Cell, int, float]]) -> float:
        """Modelled CPU seconds of ``trials``: (cell, iterations, decline factor) each."""
        return sum(self.trial_cost(c, n, x) for c, n, x in trials)


def levels_of(cells: Sequence[Cell]) -> tuple[tuple[object, ...], ...]:
    """The levels of every factor that ``cells`` take, in a fixed order."""
    return tuple(
        tuple(sorted({factors(c)[f] for c in cells}, key=repr)) for f in range(len(FACTOR_NAMES))
    )


def _design(levels: tuple[tuple[object, ...], ...], cells: Sequence[Cell]) -> np.ndarray:
    return np.array([_design_row(levels, c) for c in cells])


def _design_row(levels: tuple[tuple[object, ...], ...], cell: Cell) -> np.ndarray:
    """Intercept, then one indicator per level of each factor but its first."""
    values = [1.0]
    for f, value in enumerate(factors(cell)):
        values.extend(1.0 if value == level else 0.0 for level in levels[f][1:])
    return np.array(values)


def fit(
    samples: Sequence[Sample], levels: tuple[tuple[object, ...], ...],
    pick: Sequence[Sequence[int]] | None = None,
) -> Fit:  # fmt: skip
    """Fit the model on ``samples`` (``pick[s]``: which of sample s's iterations to use,
    for the bootstrap; default all)."""
    x = _design(levels, [s.key.cell for s in samples])
    stay, rate = [], []
    for index, s in enumerate(samples):
        chosen = pick[index] if pick is not None else range(len(s.cpu))
        robot_seconds = sum(s.robot_seconds[i] for i in chosen)
        cpu = sum(s.cpu[i] for i in chosen)
        stay.append(math.log(robot_seconds / (len(chosen) * s.team)))
        rate.append(math.log(cpu / robot_seconds))
    b_stay, smear_stay = _least_squares(x, np.array(stay))
    b_rate, smear_rate = _least_squares(x, np.array(rate))
    setup = sum(s.setup for s in samples) / sum(s.team for s in samples)
    return Fit(levels, b_stay, b_rate, setup, smear_stay, smear_rate)


def _least_squares(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """Coefficients, and the smearing factor (mean of exp(residual)) that turns a fit
    of logs back into a fit of means."""
    beta, *_ = np.linalg.lstsq(x, y, rcond=None)
    residual = y - x @ beta
    return beta, float(np.mean(np.exp(residual)))


@dataclass(frozen=True)
class Estimate:
    """Core-hours of a whole preset, its 95 % interval, and the modelled trial costs;
    ``resampled`` are the bootstrap's fits, for intervals on other sets of trials."""

    core_hours: float
    low: float
    high: float
    trial_seconds: dict[str, float]
    fit: Fit
    resampled: tuple[Fit, ...] = ()
    decline: Decline = field(default_factory=lambda: Decline(1))

    def predict(self, trials: Sequence[tuple[Cell, int, float]]) -> tuple[float, float, float]:
        """CPU seconds of ``trials`` (cell, iterations, decline factor) by the model,
        with the 95 % interval of the bootstrap."""

        totals = [f.cost_of(trials) for f in self.resampled]
        low, high = np.percentile(totals, [2.5, 97.5]) if totals else (math.nan, math.nan)
        return self.fit.cost_of(trials), float(low), float(high)

    def wall_hours(self, spec: ExperimentSpec, cores: int) -> float:
        """Hours on ``cores`` cores, by the runner's schedule (largest teams first)."""
        order = sorted(spec.trials(), key=lambda t: (-t.cell.team_size, t))
        free = [0.0] * cores
        for key in order:
            heapq.heappush(free, heapq.heappop(free) + self.trial_seconds[key.trial_id])
        return max(free) / 3600.0


def estimate(
    spec: ExperimentSpec, samples: Sequence[Sample], seed: int = 0,
    decline: Decline | None = None,
) -> Estimate:  # fmt: skip
    """The whole preset's cost from ``samples`` (see the module docstring), with the
    iterations after the timed ones priced by ``decline`` (none: as the timed ones)."""
    decline = decline if decline is not None else Decline(1)
    factor = decline.mean_factor(spec.iterations)
    cells = sorted(set(spec.cells))
    levels = levels_of(cells)
    sampled = levels_of([s.key.cell for s in samples])
    missing = [
        f"{FACTOR_NAMES[f]} {value!r}"
        for f in range(len(FACTOR_NAMES))
        for value in levels[f]
        if value not in sampled[f]
    ]
    if missing:
        raise ValueError(f"the sample misses {', '.join(missing)}: it cannot model them")
    x = _design(levels, [s.key.cell for s in samples])
    if np.linalg.matrix_rank(x) < x.shape[1]:
        raise ValueError("the sample cannot tell the effects of team size, arena, layout and "
                         "arm apart (use sample_cells)")  # fmt: skip
    # every cell runs once per seed, so the grid's trials are the cells, each len(seeds) times
    grid = [(c, spec.iterations, factor) for c in cells]

    def total(model: Fit) -> float:
        return len(spec.seeds) * model.cost_of(grid)

    model = fit(samples, levels)
    rng = np.random.default_rng(seed)
    resampled = []
    for _ in range(_BOOTSTRAP):
        pick = [rng.integers(0, len(s.cpu), size=len(s.cpu)).tolist() for s in samples]
        resampled.append(fit(samples, levels, pick))
    low, high = np.percentile([total(f) for f in resampled], [2.5, 97.5])
    trial_seconds = {t.trial_id: model.trial_cost(t.cell, spec.iterations, factor)
                     for t in spec.trials()}  # fmt: skip
    return Estimate(total(model) / 3600.0, float(low) / 3600.0, float(high) / 3600.0,
                    trial_seconds, model, tuple(resampled), decline)  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog=f"{command_name('python -m groundsim.experiment')} estimate",
        description="Estimate a preset's core-hours from a timed, stratified sample.",
    )
    add_version_option(parser)
    parser.add_argument("experiment", help="a preset name (quick, paper) or a TOML file")
    parser.add_argument("--iterations", type=int, default=3,
                        help="iterations timed per sampled trial (default 3)")  # fmt: skip
    parser.add_argument("--cores", type=int, default=None,
                        help="cores for the wall time (default: this machine's)")  # fmt: skip
    parser.add_argument("--save-samples", metavar="FILE", default=None,
                        help="write the timed sample to FILE (JSON), to reuse it")  # fmt: skip
    parser.add_argument("--load-samples", metavar="FILE", default=None,
                        help="use the sample saved in FILE instead of timing one")  # fmt: skip
    parser.add_argument("--calibrate", metavar="RUN_DIR", action="append", default=[],
                        help="price the iterations after the timed ones by how iterations "
                             "got shorter in the trials of RUN_DIR (repeatable)")  # fmt: skip
    parser.add_argument("--against", metavar="RUN_DIR", default=None,
                        help="set the estimate beside the CPU time of the trials stored in "
                             "RUN_DIR (e.g. a run of the paper_slice preset)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.iterations < 1:
        parser.error(f"--iterations must be at least 1, got {args.iterations}")
    cores = args.cores if args.cores is not None else (os.cpu_count() or 1)
    if cores < 1:
        parser.error(f"--cores must be at least 1, got {cores}")
    try:
        spec = load_spec(args.experiment)
    except SpecError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    keys = sample_cells(spec)
    k = min(args.iterations, spec.iterations)
    n_trials = len(spec.trials())

    def say(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    # imported here: they import this module
    from .sample_file import SampleFileError, load_samples, save_samples
    from .store import ResultStore, StoreError

    try:  # before the sample is timed: a bad directory should not cost its minutes
        decline = Decline.from_runs(args.calibrate, k)
    except StoreError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.calibrate and not decline.trials:
        print(f"error: no trial of {', '.join(args.calibrate)} has more than {k} iterations "
              "to calibrate with", file=sys.stderr)  # fmt: skip
        return 2
    if args.against is not None:
        try:
            ResultStore(Path(args.against) / "results.sqlite").close()
        except StoreError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2

    if args.load_samples is not None:
        try:
            samples, load = load_samples(args.load_samples, spec, k, keys)
        except SampleFileError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        say(f"using the sample saved in {args.load_samples}")
    else:
        samples = _time_all(spec, keys, k, say)
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
        if args.save_samples is not None:
            try:
                save_samples(args.save_samples, spec, k, samples)
            except OSError as exc:
                print(f"error: cannot write {args.save_samples}: {exc.strerror}",
                      file=sys.stderr)  # fmt: skip
                return 2
            say(f"the sample is saved in {args.save_samples}")
    result = estimate(spec, samples, decline=decline)
    took = sum(s.wall for s in samples)
    cpu = sum(sum(s.cpu) + s.setup for s in samples)
    longest = max(result.trial_seconds.values()) / 3600.0
    print(f"{spec.name}: {n_trials} trials of {spec.iterations} iterations "
          f"({len(spec.cells)} cells x {len(spec.seeds)} seeds)")  # fmt: skip
    loaded = "unknown" if load is None else f"{load:.1f}"
    print(f"sample: {len(keys)} trials x {k} iteration(s) (every team size, arena, layout "
          f"and arm), {cpu:.0f} s CPU in {took:.0f} s wall; load average {loaded} on "
          f"{os.cpu_count()} cores when timed")  # fmt: skip
    print(f"estimate: {_hours(result.core_hours)} core-hours (95 % interval "
          f"{_hours(result.low)} to {_hours(result.high)})")  # fmt: skip
    print(f"wall time on {cores} core(s): {_hours(result.wall_hours(spec, cores))} h "
          f"(the longest trial: {_hours(longest)} h)")  # fmt: skip
    _print_breakdown(spec, result)
    if decline.trials:
        low, high = decline.spread(spec.iterations)
        print(f"  (iterations after the first {k} priced by their decline in {decline.trials} "
              f"calibration trial(s) of up to {decline.longest} iterations: a mean iteration "
              f"of a {spec.iterations}-iteration trial costs "
              f"{decline.mean_factor(spec.iterations):.2f} of one of the first {k}; single "
              f"trials {low:.2f} to {high:.2f})")  # fmt: skip
    else:
        print(f"  (the first {k} iteration(s) of a trial stand for all of its iterations; "
              "later ones are shorter, once maps and groundings carry over: --calibrate "
              "RUN_DIR prices them; see python -m groundsim.experiment.estimate's "
              "docstring)")  # fmt: skip
    if args.against is not None:
        from .checkpoint import code_fingerprint
        from .estimate_check import compare_with_run, format_comparison

        try:
            comparison = compare_with_run(spec, result, args.against, code_fingerprint())
        except (StoreError, ValueError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        print("\n".join(format_comparison(comparison)))
    return 0


def _time_all(spec: ExperimentSpec, keys: Sequence[TrialKey], k: int,
              say: Callable[[str], None]) -> list[Sample]:  # fmt: skip
    """Time every sampled trial, one after another, saying how far it has got."""
    say(f"sampling {len(keys)} of the {len(spec.trials())} trials of {spec.name}, {k} "
        "iteration(s) each, on one core:")  # fmt: skip
    started = time.perf_counter()
    samples = []
    for index, key in enumerate(keys, 1):
        say(f"[{index}/{len(keys)}] {key.trial_id}")
        samples.append(time_sample(spec, key, k, say))
        say(f"    {sum(samples[-1].cpu) + samples[-1].setup:.1f} s CPU; "
            f"{time.perf_counter() - started:.0f} s elapsed")  # fmt: skip
    return samples


def _print_breakdown(spec: ExperimentSpec, result: Estimate) -> None:
    """Core-hours by team size and by arm: where the time goes."""
    by: dict[str, dict[str, float]] = {"team size": {}, "arm": {}}
    for key in sorted(spec.trials(), key=lambda t: (t.cell.team_size, t)):
        seconds = result.trial_seconds[key.trial_id]
        for name, value in (("team size", f"{key.cell.team_size} robots"),
                            ("arm", "/".join(_arm(key.cell)))):  # fmt: skip
            by[name][value] = by[name].get(value, 0.0) + seconds
    for name, counts in by.items():
        parts = ", ".join(f"{k} {_hours(v / 3600)}" for k, v in counts.items())
        print(f"  core-hours by {name}: {parts}")


def _hours(hours: float) -> str:
    return f"{hours:.1f}" if hours >= 10 else f"{hours:.2f}"


if __name__ == "__main__":
    sys.exit(main())
