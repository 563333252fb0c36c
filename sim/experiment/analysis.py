"""From a run's store to the numbers of the report: per trial, per cell, per group.

``analyse(store)`` reads every stored trial and returns an ``Analysis``: per trial the
mean time to goal, consistency, density and counters; per treatment cell the paired
improvement over its control arm with a 95 % CI over seeds; and learning curves. An
aggregate over layouts (a paper figure "averaged over all 11x11 environments") first
averages each seed over the layouts, then takes the CI over seeds.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from .metrics import (
    Interval,
    confidence_interval,
    density,
    global_consistency,
    improvement,
    mean_time,
)
from .spec import Cell
from .store import ResultStore

__all__ = [
    "Analysis",
    "CellSummary",
    "TrialSummary",
    "analyse",
    "analysis_from_summary",
    "assemble",
    "cell_of",
    "summary_document",
]


def cell_of(key: str) -> Cell:
    """The Cell of a stored cell key (``strategy/reference/team/arena/layout[/variant]``)."""
    return Cell.from_key(key)


@dataclass
class TrialSummary:
    """The measures of one stored trial."""

    trial_id: str
    cell: Cell
    seed: int
    iterations: int
    mean_time: float
    found_share: float
    learnt: dict[str, float]
    consistency: float
    density: int
    made: int
    held_mean: float
    per_iteration: dict[str, float]
    curve: list[float]
    wall_seconds: float
    cpu_seconds: float | None = None  # None: not measured (stored by an older runner)
    improvement: float = math.nan
    curve_improvement: list[float] = field(default_factory=list)


@dataclass
class CellSummary:
    """A cell's measures over its seeds."""

    cell: Cell
    trials: list[TrialSummary]
    improvement: Interval
    consistency: Interval
    density: Interval
    mean_time: Interval
    control_time: Interval


@dataclass
class Analysis:
    """Everything the report shows."""

    meta: dict[str, str]
    trials: dict[str, TrialSummary]
    cells: dict[Cell, CellSummary]

    def treatment_cells(self) -> list[Cell]:
        """The treatment cells of the base robot: what the paper's figures and claims
        are about (a variant's cells are compared with these, `variant_cells`)."""
        return sorted(c for c in self.cells if not c.is_control and not c.variant)

    def variant_cells(self) -> list[Cell]:
        """The cells of robot variants (``[variants]`` of the experiment file)."""
        return sorted(c for c in self.cells if c.variant)

    def per_seed(
        self, measure: str, cells: Iterable[Cell], team: int | None = None
    ) -> dict[int, float]:
        """A measure averaged over ``cells`` (those of ``team`` robots, if given) for
        each seed that has a finite value; seeds in ascending order."""
        values: dict[int, list[float]] = defaultdict(list)
        for cell in cells:
            if team is not None and cell.team_size != team:
                continue
            summary = self.cells.get(cell)
            if summary is None:
                continue
            for t in summary.trials:
                value = float(getattr(t, measure))
                if math.isfinite(value):
                    values[t.seed].append(value)
        return {seed: sum(v) / len(v) for seed, v in sorted(values.items())}

    def group(
        self, measure: str, cells: Iterable[Cell], team: int | None = None
    ) -> Interval:
        """A measure averaged over ``cells`` per seed, then a CI over seeds."""
        return confidence_interval(self.per_seed(measure, cells, team).values())

    def difference(
        self,
        measure: str,
        cells: Iterable[Cell],
        others: Iterable[Cell],
        team: int | None = None,
        other_team: int | None = None,
    ) -> Interval:
        """The paired difference ``cells - others`` of a measure: per seed (over the
        seeds both have), then a CI over seeds. The arms of one seed share their start
        poses and goals, so the pairing removes what the seed alone decides."""
        mine = self.per_seed(measure, cells, team)
        theirs = self.per_seed(measure, others, team if other_team is None else other_team)
        return confidence_interval(mine[s] - theirs[s] for s in mine if s in theirs)


def analyse(store: ResultStore) -> Analysis:
    """Read every stored trial and compute the report's measures."""
    trials: dict[str, TrialSummary] = {}
    robot_rows: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for row in store.rows("robot_iterations", "ORDER BY trial_id, iteration, robot"):
        robot_rows[row["trial_id"]].append(row)
    iter_rows: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for row in store.rows("iterations", "ORDER BY trial_id, iteration"):
        iter_rows[row["trial_id"]].append(row)
    pooled: dict[str, list[tuple[int, int, float, float]]] = defaultdict(list)
    for g in store.rows("groundings", "ORDER BY trial_id, robot, label"):
        pooled[g["trial_id"]].append((g["robot"], g["label"], g["x"], g["y"]))
    for t in store.rows("trials", "ORDER BY trial_id"):
        tid = t["trial_id"]
        cell = cell_of(t["cell"])
        rows = robot_rows[tid]
        its = iter_rows[tid]
        by_iter: dict[int, list[float]] = defaultdict(list)
        learnt: dict[str, float] = defaultdict(float)
        for r in rows:
            by_iter[r["iteration"]].append(r["time"])
            learnt[r["learnt"]] += 1.0 / len(rows)
        n_it = max(1, len(its))
        totals: dict[str, float] = defaultdict(float)
        for it in its:
            for k in ("meetings", "demonstrations", "meeting_invitations",
                      "demonstration_invitations"):  # fmt: skip
                totals[k] += it[k] / n_it
            for k, v in json.loads(it["stats"]).items():
                if k.startswith("sent_"):
                    totals["messages"] += v / n_it
                    totals[k] += v / n_it
                elif k.startswith("case_"):
                    totals[k] += v / n_it
        team = range(1, cell.team_size + 1)
        trials[tid] = TrialSummary(
            trial_id=tid,
            cell=cell,
            seed=t["seed"],
            iterations=t["iterations"],
            mean_time=mean_time(r["time"] for r in rows),
            found_share=sum(r["found"] for r in rows) / max(1, len(rows)),
            learnt=dict(learnt),
            consistency=global_consistency(pooled[tid], team) if not cell.is_control else math.nan,
            density=density(pooled[tid]),
            made=sum(it["made"] for it in its),
            held_mean=its[-1]["groundings_mean"] if its else 0.0,
            per_iteration=dict(totals),
            curve=[mean_time(by_iter[i]) for i in sorted(by_iter)],
            wall_seconds=t["wall_seconds"],
            cpu_seconds=t.get("cpu_seconds"),
        )
    return assemble(store.meta(), trials)


def assemble(meta: dict[str, str], trials: dict[str, TrialSummary]) -> Analysis:
    """An Analysis from per-trial summaries: each treatment trial paired with its
    seed's control (improvement, per-iteration improvement), then the cells' intervals.
    `analyse` reads the summaries from a store; `summary_document` and
    `analysis_from_summary` carry them through a small JSON document instead."""
    by_cell: dict[Cell, list[TrialSummary]] = defaultdict(list)
    for summary in trials.values():
        by_cell[summary.cell].append(summary)
    for cell, group in by_cell.items():
        if cell.is_control:
            continue
        for summary in group:
            control = trials.get(f"{cell.control().key}/seed{summary.seed}")
            if control is None:
                continue
            summary.improvement = improvement(control.mean_time, summary.mean_time)
            summary.curve_improvement = [
                improvement(c, x) for c, x in zip(control.curve, summary.curve, strict=False)
            ]
    cells = {}
    for cell, group in sorted(by_cell.items()):
        group.sort(key=lambda s: s.seed)
        controls = [trials.get(f"{cell.control().key}/seed{s.seed}") for s in group]
        cells[cell] = CellSummary(
            cell,
            group,
            confidence_interval(s.improvement for s in group),
            confidence_interval(s.consistency for s in group),
            confidence_interval(float(s.density) for s in group),
            confidence_interval(s.mean_time for s in group),
            confidence_interval(c.mean_time for c in controls if c is not None),
        )
    return Analysis(dict(meta), trials, cells)


_DERIVED = ("improvement", "curve_improvement")
"""TrialSummary fields that `assemble` computes from the pairing, so a summary
document leaves them out."""


_OPTIONAL = ("cpu_seconds",)
"""TrialSummary fields that documents written before they existed lack."""


def summary_document(data: Analysis) -> dict[str, Any]:
    """The per-trial summaries of an Analysis and its run's meta, as plain JSON data:
    all that the claims, the tables and the figures other than the maps need."""
    rows = []
    for tid in sorted(data.trials):
        row = {k: v for k, v in asdict(data.trials[tid]).items() if k not in _DERIVED}
        row["cell"] = data.trials[tid].cell.key
        rows.append(row)
    return {"meta": dict(sorted(data.meta.items())), "trials": rows}


def analysis_from_summary(document: dict[str, Any]) -> Analysis:
    """The Analysis of a `summary_document`: the same numbers as from the store."""
    names = {f.name for f in fields(TrialSummary)} - set(_DERIVED)
    trials = {}
    for row in document["trials"]:
        missing = sorted(names - set(row) - set(_OPTIONAL))
        if missing:
            raise ValueError(f"summary trial {row.get('trial_id')!r} lacks {missing}")
        values = {k: row[k] for k in names if k in row}
        values["cell"] = Cell.from_key(row["cell"])
        trials[row["trial_id"]] = TrialSummary(**values)
    return assemble(dict(document["meta"]), trials)



