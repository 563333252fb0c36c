"""Conflict resolution after a demonstration: one interpreter of spec/decision_table.yaml.

The observer calls `resolve_demonstration` when THIS_IS_LOC arrives (CR-1); the
demonstrator calls `apply_verdict` when the reply arrives (CR-9). Both read the rows
of the specification's table and carry out their operations; no rule of the table is
restated here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any, Literal

import groundspec

from .store import Grounding, GroundingStore

__all__ = [
    "Case",
    "Comparison",
    "Resolution",
    "apply_verdict",
    "classify",
    "resolve_demonstration",
]

Case = Literal["none", "case1", "case2", "case3_same", "case3_diff"]
Comparison = Literal["any", "higher", "lower", "tie"]
ReplyType = Literal["LOC_LABELLED", "LOC_OVERRIDE", "LOC_FORGET"]


@dataclass(frozen=True, slots=True)
class Resolution:
    """What the observer decided: the table row, and the reply to send."""

    row: str
    case: Case
    comparison: Comparison
    reply_type: ReplyType
    reply_label: int
    reply_refcount: int | None


@dataclass(frozen=True, slots=True)
class _Terms:
    """The decision table's terms for one demonstration (its header defines them)."""

    A: int
    c1: int
    P: tuple[float, float]
    B: int | None
    cB: int | None
    cA: int | None
    c: int | None = None  # the count LOC_OVERRIDE carries (demonstrator side only)
    label: int | None = None  # the label of the reply (demonstrator side only)

    def label_of(self, term: str) -> int:
        value = {"A": self.A, "B": self.B, "label": self.label}[term]
        if value is None:
            raise AssertionError(f"decision table names {term}, which is undefined here")
        return value

    def count_of(self, expr: str) -> int:
        values = {"c1": self.c1, "cA": self.cA, "cB": self.cB, "c": self.c}
        if expr == "c1+1":
            return self.c1 + 1
        if expr == "cB+1":
            assert self.cB is not None
            return self.cB + 1
        if expr == "max(c1,cA)":
            assert self.cA is not None
            return max(self.c1, self.cA)
        value = values[expr]
        if value is None:
            raise AssertionError(f"decision table names {expr}, which is undefined here")
        return value


@cache
def _table() -> dict[str, Any]:
    table: dict[str, Any] = groundspec.decision_table()
    return table


def _compare(c1: int, other: int | None) -> Comparison:
    if other is None:
        return "any"
    return "higher" if c1 > other else "lower" if c1 < other else "tie"


def classify(
    store: GroundingStore, label: int, c1: int, place: tuple[float, float]
) -> tuple[Case, Comparison, _Terms]:
    """Which case of the table holds for the observer `store` (CR-2), and the comparison."""
    held = store.get(label)
    # CR-2: the observer's grounding of A within epsilon of P is the one at P (case 3,
    # same grounding), even when another of its groundings lies nearer to P
    if held is not None and held.distance_to(*place) <= store.params.epsilon:
        here: Grounding | None = held
    else:
        here = store.at(*place)
    terms = _Terms(
        A=label,
        c1=c1,
        P=place,
        B=here.label if here is not None else None,
        cB=here.refcount if here is not None else None,
        cA=held.refcount if held is not None else None,
    )
    case: Case
    if here is None:
        case = "none" if held is None else "case2"
    elif here.label == label:
        case = "case3_same"
    else:
        case = "case1" if held is None else "case3_diff"
    compare = _table()["cases"][case]["compare"]
    other = {"cA": terms.cA, "cB": terms.cB, None: None}[compare]
    return case, _compare(c1, other), terms


def _row(case: Case, comparison: Comparison) -> Mapping[str, Any]:
    for row in _table()["rows"]:
        if row["case"] == case and row["comparison"] in (comparison, "any"):
            return dict(row)
    raise AssertionError(f"decision table has no row for {case}/{comparison}")


def _run(store: GroundingStore, ops: Sequence[Mapping[str, Any]], terms: _Terms) -> None:
    for op in ops:
        ((name, arg),) = op.items()
        if name == "drop":
            store.drop(terms.label_of(arg))
        elif name == "ground":
            store.insert(terms.label_of(arg["label"]), *terms.P, terms.count_of(arg["count"]))
        elif name == "set_count":
            store.set_count(terms.label_of(arg["label"]), terms.count_of(arg["count"]))
        elif name == "relabel":
            store.relabel(
                terms.label_of(arg["from"]), terms.label_of(arg["to"]), terms.count_of(arg["count"])
            )
        else:
            raise AssertionError(f"unknown decision-table operation {name!r}")


def resolve_demonstration(
    store: GroundingStore, label: int, c1: int, place: tuple[float, float]
) -> Resolution:
    """The observer's side (CR-1): classify, apply the row's operations, give the reply.

    `label` and `c1` come from THIS_IS_LOC; `place` is the demonstrated place P in the
    observer's frame (LX-7).
    """
    case, comparison, terms = classify(store, label, c1, place)
    row = _row(case, comparison)
    _run(store, row["observer"], terms)
    reply = row["reply"]
    refcount = terms.count_of(reply["refcount"]) if "refcount" in reply else None
    return Resolution(
        row=row["id"],
        case=case,
        comparison=comparison,
        reply_type=reply["type"],
        reply_label=terms.label_of(reply["label"]),
        reply_refcount=refcount,
    )


def apply_verdict(
    store: GroundingStore,
    shown_label: int,
    shown_count: int,
    reply_type: ReplyType,
    reply_label: int,
    reply_refcount: int | None,
) -> None:
    """The demonstrator's side (CR-9): apply what the reply tells it.

    `shown_label` and `shown_count` are what it sent in THIS_IS_LOC. Raises
    ValueError when the reply cannot answer that demonstration (the observer's
    protocol error).
    """
    same = reply_label == shown_label
    if shown_label not in store:
        # Only a test hook can remove it mid-conversation (KB-8); nothing left to update.
        return
    for entry in _table()["demonstrator"]:
        if entry["reply"] == reply_type and (entry["when"] == "label == A") == same:
            terms = _Terms(
                A=shown_label,
                c1=shown_count,
                P=(0.0, 0.0),
                B=None,
                cB=None,
                cA=None,
                c=reply_refcount,
                label=reply_label,
            )
            _run(store, entry["ops"], terms)
            return
    raise ValueError(f"{reply_type} naming label {reply_label} cannot answer label {shown_label}")
