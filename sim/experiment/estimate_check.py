"""The cost estimate set beside a real run: does the model predict what trials cost?

``estimate PRESET --against RUN_DIR`` takes the trials stored in RUN_DIR that belong to
the preset's model (their team size, arena, layout and arm are among the preset's) and
that recorded their CPU time (``trials.cpu_seconds``), predicts each one's CPU time from
the estimate's fit with the number of iterations it ran, and prints predicted against
measured, trial by trial and in total, with the bootstrap interval of the predicted
total. The ``paper_slice`` preset is made for this: four whole trials of ``paper``.
When the estimate is calibrated (``--calibrate``, module ``decline``) on the same run,
each trial is priced by the decline of the other calibration trials, so that no trial
checks a curve it helped to make.

Agreement here means the measured total inside the interval, which the output says.
The interval covers only the noise of the timed sample; a trial's own randomness (how
long its robots take to find the goals) adds spread the interval does not hold, so a
small slice can miss the interval while the model is right. The per-trial ratios show
where the model is off.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .estimate import Estimate, factors, levels_of
from .spec import Cell, ExperimentSpec
from .store import ResultStore

__all__ = ["Comparison", "TrialCost", "compare_with_run", "format_comparison"]


@dataclass(frozen=True)
class TrialCost:
    """One stored trial: predicted and measured CPU seconds."""

    trial_id: str
    iterations: int
    predicted: float
    measured: float


@dataclass(frozen=True)
class Comparison:
    """The stored trials the model covers, their totals and what was left out."""

    run_dir: Path
    trials: list[TrialCost]
    predicted: float
    low: float
    high: float
    measured: float
    skipped: dict[str, str]  # trial id -> why it is not compared
    same_sources: bool | None  # the run's sources are this code's (None: not recorded)

    @property
    def ratio(self) -> float:
        """Measured over predicted: above 1, the estimate is low."""
        return self.measured / self.predicted if self.predicted > 0 else float("nan")


def compare_with_run(
    spec: ExperimentSpec, result: Estimate, run_dir: str | Path, sources: str
) -> Comparison:
    """Predicted against measured CPU time for the trials stored in ``run_dir``.
    ``sources`` is this code's fingerprint, to say whether the run ran the same code.
    Raises StoreError for a directory that holds no run, ValueError when no stored
    trial can be compared."""
    run_dir = Path(run_dir)
    levels = levels_of(sorted(set(spec.cells)))
    with ResultStore(run_dir / "results.sqlite") as store:
        meta = store.meta()
        rows = store.rows("trials")
    codes = {v for k, v in meta.items() if k.startswith("code:")}
    same = None if not codes else codes == {sources}
    compared: list[TrialCost] = []
    cells: list[tuple[Cell, int, float]] = []
    skipped: dict[str, str] = {}
    for row in rows:
        cell = Cell.from_key(row["cell"])
        unknown = [str(v) for f, v in enumerate(factors(cell)) if v not in levels[f]]
        if unknown:
            skipped[row["trial_id"]] = f"not in {spec.name}'s model ({', '.join(unknown)})"
        elif row.get("cpu_seconds") is None:
            skipped[row["trial_id"]] = "its CPU time was not recorded"
        else:
            n = int(row["iterations"])
            # a trial is never priced by a decline it helped to measure
            factor = result.decline.without(run_dir, row["trial_id"]).mean_factor(n)
            compared.append(TrialCost(row["trial_id"], n, result.fit.trial_cost(cell, n, factor),
                                      float(row["cpu_seconds"])))  # fmt: skip
            cells.append((cell, n, factor))
    if not compared:
        why = "; ".join(f"{t}: {w}" for t, w in sorted(skipped.items())) or "no trials stored"
        raise ValueError(f"{run_dir}: no stored trial can be compared with the estimate ({why})")
    predicted, low, high = result.predict(cells)
    measured = sum(t.measured for t in compared)
    return Comparison(run_dir, compared, predicted, low, high, measured, skipped, same)


def format_comparison(c: Comparison) -> list[str]:
    """The comparison as lines for the console."""
    lines = [f"against the run in {c.run_dir}: {len(c.trials)} stored trial(s) with their "
             "CPU time"]  # fmt: skip
    for t in sorted(c.trials, key=lambda t: t.trial_id):
        lines.append(f"  {t.trial_id} ({t.iterations} iterations): predicted "
                     f"{t.predicted / 60:.1f} min, measured {t.measured / 60:.1f} min "
                     f"(measured/predicted {t.measured / t.predicted:.2f})")  # fmt: skip
    inside = c.low <= c.measured <= c.high
    lines.append(f"  total: predicted {c.predicted / 3600:.2f} core-hours (95 % interval "
                 f"{c.low / 3600:.2f} to {c.high / 3600:.2f}), measured "
                 f"{c.measured / 3600:.2f}: measured/predicted {c.ratio:.2f}, "
                 f"{'inside' if inside else 'outside'} the interval")  # fmt: skip
    for trial_id, why in sorted(c.skipped.items()):
        lines.append(f"  not compared: {trial_id}: {why}")
    if c.same_sources is False:
        lines.append("  note: the run was made by other sources than this estimate's, so "
                     "the two measure different code")  # fmt: skip
    return lines
