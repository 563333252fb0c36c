"""The paper's measures (section 14.5), as pure functions of plain data.

- time to goal: per robot and iteration, the time it saw the goal, or the give-up time
  if it gave up (the digest's "a robot that gave up counts 600 s");
- improvement over control: ``100 (control mean - treated mean) / control mean`` over
  every robot and iteration of a paired pair of trials (same configuration and seed);
- a 95 % confidence interval over seeds: Student's t on the per-seed values;
- global consistency: pool every robot's groundings (world coordinates), merge entries
  within 80 cm into one place, keep the label most robots hold there as the global
  set; a robot's score is the share of the global set it holds with the same label,
  and the consistency is the mean score over all robots of the team;
- density: the number of distinct grounded places, the size of that global set;
- learning curves: the mean time to goal per iteration.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "MERGE_DISTANCE",
    "Interval",
    "confidence_interval",
    "density",
    "global_consistency",
    "global_set",
    "improvement",
    "mean_time",
    "merge_places",
    "t_quantile_975",
]

MERGE_DISTANCE = 0.8
"""Two pooled groundings this close (m, two robot widths) are the same place (14.5)."""

# Two-sided 95 % critical values of Student's t for 1..30 degrees of freedom.
_T975 = (
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
    2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
)  # fmt: skip
_Z975 = 1.959964


@dataclass(frozen=True)
class Interval:
    """A mean with its 95 % confidence interval (low == high == mean for one value)."""

    mean: float
    low: float
    high: float
    n: int

    @property
    def half_width(self) -> float:
        return (self.high - self.low) / 2.0


def t_quantile_975(df: int) -> float:
    """The 0.975 quantile of Student's t with ``df`` degrees of freedom."""
    if df < 1:
        raise ValueError("degrees of freedom must be at least 1")
    if df <= len(_T975):
        return _T975[df - 1]
    z = _Z975  # Cornish-Fisher expansion, accurate to 1e-4 beyond 30 df
    return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)


def confidence_interval(values: Iterable[float]) -> Interval:
    """Mean and 95 % t interval of the finite values (NaN interval if there are none)."""
    data = [float(v) for v in values if v is not None and math.isfinite(v)]
    n = len(data)
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    mean = sum(data) / n
    if n == 1:
        return Interval(mean, math.nan, math.nan, 1)
    sd = math.sqrt(sum((v - mean) ** 2 for v in data) / (n - 1))
    half = t_quantile_975(n - 1) * sd / math.sqrt(n)
    return Interval(mean, mean - half, mean + half, n)


def mean_time(times: Iterable[float]) -> float:
    """Mean time to goal (gave-up robots already count the give-up time)."""
    data = list(times)
    return sum(data) / len(data) if data else math.nan


def improvement(control_mean: float, treated_mean: float) -> float:
    """Percentage improvement of the treated arm over its control (positive = faster)."""
    if not control_mean > 0:
        return math.nan
    return 100.0 * (control_mean - treated_mean) / control_mean


def merge_places(
    points: Sequence[tuple[float, float]], distance: float = MERGE_DISTANCE
) -> list[int]:
    """Cluster index of each point: points closer than ``distance`` share a place.

    Single linkage (connected components of the "within distance" graph), so the result
    does not depend on the order of the points; clusters are numbered by their first
    point.
    """
    n = len(points)
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    if n:
        xy = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
        rows, cols = np.nonzero(np.triu(d <= distance, k=1))
        for i, j in zip(rows.tolist(), cols.tolist(), strict=True):
            ri, rj = find(i), find(j)
            if ri != rj:
                parent[max(ri, rj)] = min(ri, rj)
    roots = [find(i) for i in range(n)]
    numbering: dict[int, int] = {}
    return [numbering.setdefault(r, len(numbering)) for r in roots]


def global_set(
    groundings: Sequence[tuple[int, int, float, float]], distance: float = MERGE_DISTANCE
) -> tuple[dict[int, int], dict[int, set[tuple[int, int]]]]:
    """The global grounding set of pooled ``(robot, label, world x, world y)`` entries.

    Returns ``(label of each place, {place: {(robot, label), ...}})``: the label of a
    place is the one held there by the most robots (ties: the smallest label, so the
    choice is deterministic).
    """
    places = merge_places([(g[2], g[3]) for g in groundings], distance)
    holders: dict[int, set[tuple[int, int]]] = defaultdict(set)
    for place, (robot, label, _, _) in zip(places, groundings, strict=True):
        holders[place].add((robot, label))
    chosen = {}
    for place, pairs in holders.items():
        votes = Counter(label for _, label in pairs)
        chosen[place] = min(votes, key=lambda lab: (-votes[lab], lab))
    return chosen, dict(holders)


def global_consistency(
    groundings: Sequence[tuple[int, int, float, float]],
    robots: Iterable[int],
    distance: float = MERGE_DISTANCE,
) -> float:
    """The paper's global consistency in [0, 1] (NaN when nobody grounded anything).

    ``robots`` is the whole team: a robot holding nothing scores 0.
    """
    team = list(robots)
    chosen, holders = global_set(groundings, distance)
    if not chosen or not team:
        return math.nan
    scores = []
    for robot in team:
        held = sum(1 for place, label in chosen.items() if (robot, label) in holders[place])
        scores.append(held / len(chosen))
    return sum(scores) / len(scores)


def density(
    groundings: Sequence[tuple[int, int, float, float]], distance: float = MERGE_DISTANCE
) -> int:
    """The number of distinct grounded places in the pool (after the 80 cm merge)."""
    return len(global_set(groundings, distance)[0])

