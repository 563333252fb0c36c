"""The seed paper's claims (the digest's "result shape"), each tested on a run.

``claims(analysis)`` gives one row per claim: the claim, a verdict and the evidence.
Every verdict rests on a 95 % interval over seeds of a *paired* quantity: the arms of
one seed run the same start poses and goals (trial.py), so a comparison of two arms is
made seed by seed and the interval is taken over the per-seed differences.

- **held**: the interval lies wholly on the claim's side (above 0 for "A beats B");
- **not held**: it lies wholly on the other side;
- **inconclusive**: it spans the boundary, or there is a single seed (no interval);
- **not tested**: the run has no data for it (missing cells, or no paired control).

A claim that is a conjunction ("label-at-meeting beats each of the others") is held
when every part is held, not held when any part is not held, inconclusive otherwise.
Only the base robot's cells count here; a variant's cells (``[variants]``) are shown
beside their base cells in the report, not mixed into the claims.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from .analysis import Analysis
from .metrics import Interval, confidence_interval
from .spec import TREATMENT_STRATEGIES, Cell

__all__ = [
    "ABOUT_EQUAL",
    "CLAIM_IDS",
    "VERDICTS",
    "Claim",
    "claims",
    "fmt_interval",
    "strategy_name",
]

ABOUT_EQUAL = 5.0
"""Improvements within this many percentage points count as "about equal" / "flat"."""

VERDICTS = ("held", "not held", "inconclusive", "not tested")

Claim = tuple[str, str, str]  # (claim, verdict, evidence)

_NAMES = {
    "label_at_meeting": "label-at-meeting",
    "spatial_entropy": "spatial entropy",
    "environment_feature": "environment feature",
    "none": "control",
}

CLAIM_IDS = (
    "premise-indexical",
    "premise-symbolic",
    "team-rises",
    "team-16-flat",
    "lam-best",
    "entropy-second",
    "entropy-most-groundings",
    "feature-last",
    "symbolic-feature-best",
    "symbolic-lam-equal",
)
"""A short stable id for each claim, in the order ``claims`` gives them."""


def strategy_name(strategy: str) -> str:
    """A strategy as the report writes it ("label-at-meeting")."""
    return _NAMES.get(strategy, strategy)


def fmt_interval(iv: Interval, unit: str = "") -> str:
    """``mean [low, high]`` with the unit, or what stands in for a missing interval."""
    if not math.isfinite(iv.mean):
        return "n/a"
    if not math.isfinite(iv.low):
        return f"{iv.mean:.1f}{unit} (one seed, no CI)"
    return f"{iv.mean:.1f}{unit} [{iv.low:.1f}, {iv.high:.1f}]"


# ---------------------------------------------------------------- verdicts


def _above(iv: Interval, bound: float = 0.0) -> str:
    """The verdict on "the quantity exceeds ``bound``"."""
    if iv.n == 0 or not math.isfinite(iv.mean):
        return "not tested"
    if iv.n == 1 or not math.isfinite(iv.low):
        return "inconclusive"
    if iv.low > bound:
        return "held"
    if iv.high < bound:
        return "not held"
    return "inconclusive"


def _at_most(iv: Interval, bound: float) -> str:
    """The verdict on "the quantity is at most ``bound``"."""
    if iv.n == 0 or not math.isfinite(iv.mean):
        return "not tested"
    if iv.n == 1 or not math.isfinite(iv.low):
        return "inconclusive"
    if iv.high <= bound:
        return "held"
    if iv.low > bound:
        return "not held"
    return "inconclusive"


def _within(iv: Interval, bound: float) -> str:
    """The verdict on "the quantity lies within +-``bound``" (an equivalence test: the
    whole interval must fit inside, and lies wholly outside for "not held")."""
    if iv.n == 0 or not math.isfinite(iv.mean):
        return "not tested"
    if iv.n == 1 or not math.isfinite(iv.low):
        return "inconclusive"
    if -bound <= iv.low and iv.high <= bound:
        return "held"
    if iv.low > bound or iv.high < -bound:
        return "not held"
    return "inconclusive"


def _all(verdicts: Sequence[str]) -> str:
    """The verdict on a conjunction of claims."""
    if not verdicts or "not tested" in verdicts:
        return "not tested"
    if "not held" in verdicts:
        return "not held"
    if all(v == "held" for v in verdicts):
        return "held"
    return "inconclusive"


@dataclass(frozen=True)
class _Comparison:
    """One paired comparison inside a claim: its label, interval and verdict."""

    text: str
    interval: Interval
    verdict: str

    def evidence(self, unit: str) -> str:
        return f"{self.text} {fmt_interval(self.interval, unit)}"


def _slope(per_seed: dict[int, dict[int, float]], teams: Sequence[int]) -> Interval:
    """Per seed, the least-squares slope of a measure against log2(team size), in units
    per doubling of the team; then a CI over the seeds that have every team size."""
    xs = [math.log2(t) for t in teams]
    mx = sum(xs) / len(xs)
    sxx = sum((x - mx) ** 2 for x in xs)
    slopes = []
    for values in per_seed.values():
        if any(t not in values for t in teams):
            continue
        ys = [values[t] for t in teams]
        my = sum(ys) / len(ys)
        slopes.append(sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / sxx)
    return confidence_interval(slopes)


# ---------------------------------------------------------------- the claims


def claims(data: Analysis) -> list[Claim]:
    """The digest's "result shape", each marked held / not held / inconclusive / not
    tested, with the evidence (see the module docstring)."""
    cells = data.treatment_cells()
    ind = [c for c in cells if c.reference == "indexical"]
    out: list[Claim] = []

    # 1-2. the premise: grounded communication beats the control arm
    for reference in ("indexical", "symbolic"):
        arm = [c for c in cells if c.reference == reference]
        claim = f"grounded goal communication improves on the control arm ({reference})"
        iv = data.group("improvement", arm)
        if not arm:
            out.append((claim, "not tested", f"no {reference} treatment cells"))
        elif iv.n == 0:
            # treatment trials but none paired with its control yet (a partial run):
            # nothing was measured, which is not evidence against the claim
            out.append((claim, "not tested", "no treatment trial with its control stored"))
        else:
            out.append((claim, _above(iv), f"improvement {fmt_interval(iv, ' %')} over "
                                           f"{iv.n} seed(s)"))  # fmt: skip

    # 3-4. the team-size shape
    teams = sorted({c.team_size for c in ind})
    by_team = {t: data.group("improvement", ind, t) for t in teams}
    team_text = "; ".join(f"{t} robots {fmt_interval(by_team[t], ' %')}" for t in teams)
    upto8 = [t for t in teams if t <= 8]
    claim = "improvement rises with team size up to 8 robots"
    if len(upto8) >= 2:
        per_seed: dict[int, dict[int, float]] = {}
        for t in upto8:
            for seed, v in data.per_seed("improvement", ind, t).items():
                per_seed.setdefault(seed, {})[t] = v
        slope = _slope(per_seed, upto8)
        out.append((claim, _above(slope), f"slope {fmt_interval(slope, ' pp')} per doubling "
                                          f"of the team ({upto8}); {team_text}"))  # fmt: skip
    else:
        out.append((claim, "not tested", f"team sizes in the run: {teams}"))
    claim = "improvement flat or falling from 8 to 16 robots"
    if 8 in teams and 16 in teams:
        d = data.difference("improvement", ind, ind, 16, 8)
        out.append((claim, _at_most(d, ABOUT_EQUAL),
                    f"16 minus 8 robots {fmt_interval(d, ' pp')} (flat: at most "
                    f"+{ABOUT_EQUAL:g} pp); {team_text}"))  # fmt: skip
    else:
        out.append((claim, "not tested", f"team sizes in the run: {teams}"))

    # 5-8. the ranking of the strategies (indexical)
    strategies = [s for s in TREATMENT_STRATEGIES if any(c.strategy == s for c in ind)]

    def of(strategy: str, pool: Iterable[Cell] = ind) -> list[Cell]:
        return [c for c in pool if c.strategy == strategy]

    def beats(measure: str, a: str, b: str, pool: list[Cell]) -> _Comparison:
        """"a's measure exceeds b's", paired by seed."""
        iv = data.difference(measure, of(a, pool), of(b, pool))
        return _Comparison(f"{strategy_name(a)} minus {strategy_name(b)}", iv, _above(iv))

    def others(s: str) -> list[str]:
        return [o for o in strategies if o != s]

    def ranked(claim: str, needed: bool, parts: Callable[[], list[_Comparison]],
               unit: str, means: str) -> None:  # fmt: skip
        if not needed:
            out.append((claim, "not tested", f"strategies in the run: {strategies}"))
            return
        comparisons = parts()
        verdict = _all([c.verdict for c in comparisons])
        evidence = "; ".join(c.evidence(unit) for c in comparisons)
        out.append((claim, verdict, f"{evidence} (means: {means})"))

    imp = {s: data.group("improvement", of(s)) for s in strategies}
    den = {s: data.group("density", of(s)) for s in strategies}
    imp_means = ", ".join(f"{strategy_name(s)} {fmt_interval(imp[s], ' %')}" for s in strategies)
    den_means = ", ".join(f"{strategy_name(s)} {fmt_interval(den[s])}" for s in strategies)
    lam, se, ef = "label_at_meeting", "spatial_entropy", "environment_feature"
    ranked("label-at-meeting gives the largest improvement (indexical)",
           lam in strategies and len(strategies) >= 2,
           lambda: [beats("improvement", lam, o, ind) for o in others(lam)],
           " pp", imp_means)  # fmt: skip
    ranked("spatial entropy is second (indexical)", len(strategies) == 3,
           lambda: [beats("improvement", lam, se, ind),
                    beats("improvement", se, ef, ind)], " pp", imp_means)  # fmt: skip
    ranked("spatial entropy makes the most groundings",
           se in strategies and len(strategies) >= 2,
           lambda: [beats("density", se, o, ind) for o in others(se)], "", den_means)
    ranked("environment feature gives the smallest improvement (indexical)",
           ef in strategies and len(strategies) >= 2,
           lambda: [beats("improvement", o, ef, ind) for o in others(ef)],
           " pp", imp_means)  # fmt: skip

    # 9-10. symbolic references in the split 11 x 11 arena
    sym = [c for c in cells if c.reference == "symbolic" and c.layout == "split" and c.arena == 11]
    sym_strats = [s for s in TREATMENT_STRATEGIES if any(c.strategy == s for c in sym)]
    sym_imp = {s: data.group("improvement", of(s, sym)) for s in sym_strats}
    sym_means = ", ".join(f"{strategy_name(s)} {fmt_interval(v, ' %')}"
                          for s, v in sym_imp.items())  # fmt: skip
    claim = "symbolic, split 11x11: environment feature is best"
    if ef in sym_strats and len(sym_strats) >= 2:
        parts = [beats("improvement", ef, o, sym) for o in sym_strats if o != ef]
        out.append((claim, _all([p.verdict for p in parts]),
                    "; ".join(p.evidence(" pp") for p in parts) + f" (means: {sym_means})"))
    else:
        out.append((claim, "not tested", "needs symbolic cells of several strategies in "
                                         "split 11x11"))  # fmt: skip
    claim = "symbolic, split 11x11: label-at-meeting about equal to its indexical result"
    split_ind = [c for c in ind if c.layout == "split" and c.arena == 11 and c.strategy == lam]
    lam_sym = of(lam, sym)
    if split_ind and lam_sym:
        d = data.difference("improvement", lam_sym, split_ind)
        a, b = data.group("improvement", lam_sym), data.group("improvement", split_ind)
        out.append((claim, _within(d, ABOUT_EQUAL),
                    f"symbolic minus indexical {fmt_interval(d, ' pp')} (about equal: within "
                    f"+-{ABOUT_EQUAL:g} pp); symbolic {fmt_interval(a, ' %')}, indexical "
                    f"{fmt_interval(b, ' %')}"))  # fmt: skip
    else:
        out.append((claim, "not tested",
                    "needs label-at-meeting in split 11x11 with both references"))
    return out
