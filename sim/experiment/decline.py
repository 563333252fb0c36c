"""How iterations get shorter as a trial goes on, measured on finished runs.

A trial's robots keep their maps and groundings from one iteration to the next
(PORT-12), so they find the goal sooner in later iterations: in a whole 200-iteration
trial of ``paper`` (8 robots, 8 x 8 m split) robots stayed 89 s in the arena in the
first three iterations and 36 s on average over all 200. The estimate times only the
first K iterations of a trial, so it needs this decline to price the rest.

``Decline.from_runs(run_dirs, k)`` reads every stored trial of the runs: for each one,
the mean time robots stayed in the arena in each iteration (``robot_iterations.time``,
the give-up time for one that gave up) divided by the mean over its first k
iterations. The curve is the mean of those ratios over the trials that reached each
iteration. ``mean_factor(n)`` is the mean of the curve over iterations 1..n, which
multiplies the modelled cost of an iteration; beyond the longest calibration trial the
curve stays at the mean of its last ten iterations (it is still falling there, so this
errs high). Without calibration runs the factor is 1, the first iterations standing for
all of them, as before.

The decline is pooled over every calibrated trial, whatever its team size, arena or
arm: it is one correction, not a model of each cell, and its spread over trials is
shown beside it (``spread``).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .store import ResultStore

__all__ = ["Decline"]

_TAIL = 10  # iterations averaged to extend the curve past the longest trial


@dataclass(frozen=True)
class Decline:
    """Per-trial curves of stay relative to the first ``k`` iterations, by trial."""

    k: int
    curves: dict[str, np.ndarray] = field(default_factory=dict)  # "run/trial id" -> curve

    @classmethod
    def from_runs(cls, run_dirs: Iterable[str | Path], k: int) -> Decline:
        """The curves of every stored trial of ``run_dirs`` with more than ``k``
        iterations. Raises StoreError for a directory that holds no run."""
        curves: dict[str, np.ndarray] = {}
        for run_dir in run_dirs:
            run_dir = Path(run_dir).resolve()  # one name per run, however it was spelt
            with ResultStore(run_dir / "results.sqlite") as store:
                rows = store.rows("robot_iterations")
            stays: dict[str, dict[int, list[float]]] = {}
            for r in rows:
                stays.setdefault(r["trial_id"], {}).setdefault(int(r["iteration"]), []).append(
                    float(r["time"])
                )
            for trial_id, by_iteration in sorted(stays.items()):
                means = np.array([np.mean(by_iteration[i]) for i in sorted(by_iteration)])
                first = float(means[:k].mean())
                if len(means) > k and first > 0:
                    curves[f"{run_dir}:{trial_id}"] = means / first
        return cls(k, curves)

    def without(self, run_dir: str | Path, trial_id: str) -> Decline:
        """The decline with one trial left out (to check a trial against a curve it
        did not help to make)."""
        key = f"{Path(run_dir).resolve()}:{trial_id}"
        return Decline(self.k, {n: c for n, c in self.curves.items() if n != key})

    def curve(self, n: int) -> np.ndarray:
        """The pooled curve over iterations 1..n."""
        if not self.curves:
            return np.ones(n)
        longest = max(len(c) for c in self.curves.values())
        out = np.empty(n)
        for i in range(min(n, longest)):
            out[i] = np.mean([c[i] for c in self.curves.values() if len(c) > i])
        if n > longest:
            out[longest:] = out[max(0, longest - _TAIL) : longest].mean()
        return out

    def mean_factor(self, n: int) -> float:
        """What an iteration of an n-iteration trial costs, on average, relative to
        one of its first k (1 without calibration)."""
        return float(self.curve(n).mean()) if n > 0 else 1.0

    def spread(self, n: int) -> tuple[float, float]:
        """The lowest and highest mean factor of the single calibrated trials, each
        extended like the pooled curve: how far one trial can be from the pool."""
        factors = [Decline(self.k, {name: c}).mean_factor(n) for name, c in self.curves.items()]
        return (min(factors), max(factors)) if factors else (1.0, 1.0)

    @property
    def trials(self) -> int:
        return len(self.curves)

    @property
    def longest(self) -> int:
        return max((len(c) for c in self.curves.values()), default=0)
