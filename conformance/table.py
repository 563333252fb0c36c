"""What the decision table (spec/decision_table.yaml) says must happen, for the checks.

The suite's own interpreter of the table, independent of any agent: `observer_outcome`
classifies a demonstration from the observer's knowledge base before THIS_IS_LOC (CR-2:
A held within epsilon of P first, then the same-place rule KB-5), picks the row and
applies its observer operations (with the flooding guard KB-7 on `ground`), giving the
knowledge base the observer must hold afterwards and the reply it must send.
`demonstrator_outcome` does the same for the demonstrator's section (CR-9). Knowledge
bases are `{label: (x, y, refcount)}`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

import groundspec

__all__ = ["KB", "Outcome", "demonstrator_outcome", "kb_from_listing", "observer_outcome"]

KB = dict[int, tuple[float, float, int]]


def kb_from_listing(groundings: Sequence[Mapping[str, Any]]) -> KB:
    """A `list_groundings` result as `{label: (x, y, refcount)}` (the last of a repeated
    label wins; KB-2 is checked elsewhere)."""
    return {int(g["label"]): (float(g["x"]), float(g["y"]), int(g["refcount"])) for g in groundings}


@dataclass(frozen=True)
class Outcome:
    """A row's verdict: the row id, case, comparison, the reply and the resulting KB."""

    row: str
    case: str
    comparison: str
    clause: str
    reply: dict[str, Any]
    kb: KB
    shadowed: bool = False
    """Case 3, same grounding, with another grounding nearer to P than A (CR-2)."""


@cache
def _table() -> dict[str, Any]:
    table: dict[str, Any] = groundspec.decision_table()
    return table


def _dist(entry: tuple[float, float, int], p: tuple[float, float]) -> float:
    return math.hypot(entry[0] - p[0], entry[1] - p[1])


def _at(kb: KB, p: tuple[float, float], epsilon: float) -> int | None:
    """The label of the grounding at P (KB-5): nearest within epsilon, ties smaller label."""
    best: tuple[float, int] | None = None
    for label, entry in kb.items():
        d = _dist(entry, p)
        if d <= epsilon and (best is None or (d, label) < best):
            best = (d, label)
    return None if best is None else best[1]


def _count(expr: str, terms: Mapping[str, int | None]) -> int:
    if expr in ("c1+1", "cB+1"):
        base = terms[expr[:2]]
        assert base is not None
        return base + 1
    if expr == "max(c1,cA)":
        c1, ca = terms["c1"], terms["cA"]
        assert c1 is not None and ca is not None
        return max(c1, ca)
    value = terms[expr]
    if value is None:
        raise ValueError(f"decision table names {expr}, undefined here")
    return value


def _insert(kb: KB, label: int, x: float, y: float, count: int, flood_radius: float) -> None:
    kb[label] = (x, y, count)
    for other, (ox, oy, oc) in list(kb.items()):
        if other != label and oc == 1 and math.hypot(ox - x, oy - y) <= flood_radius:
            del kb[other]  # KB-7


def observer_outcome(
    kb: KB,
    label: int,
    c1: int,
    p: tuple[float, float],
    params: Mapping[str, float],
) -> Outcome:
    """The observer's row for THIS_IS_LOC(label, c1) shown at P, and the KB it leaves."""
    eps, flood = float(params["epsilon"]), float(params["flood_radius"])
    held = label in kb
    # CR-2: a grounding of A within epsilon of P is the one at P, whatever lies nearer
    nearest = _at(kb, p, eps)
    b = label if held and _dist(kb[label], p) <= eps else nearest
    if b is None:
        case = "case2" if held else "none"
    elif b == label:
        case = "case3_same"
    else:
        case = "case3_diff" if held else "case1"
    terms: dict[str, int | None] = {
        "c1": c1,
        "cA": kb[label][2] if held else None,
        "cB": kb[b][2] if b is not None else None,
    }
    labels = {"A": label, "B": b}
    spec = _table()["cases"][case]
    other = terms.get(spec["compare"]) if spec["compare"] else None
    comparison = (
        "any" if other is None else "higher" if c1 > other else "lower" if c1 < other else "tie"
    )
    row = next(
        r for r in _table()["rows"] if r["case"] == case and r["comparison"] in (comparison, "any")
    )
    after = dict(kb)
    for op in row["observer"]:
        ((name, arg),) = op.items()
        if name == "drop":
            after.pop(labels[arg], None)  # type: ignore[arg-type]
        elif name == "ground":
            lab = labels[arg["label"]]
            assert lab is not None
            _insert(after, lab, p[0], p[1], _count(arg["count"], terms), flood)
        elif name == "set_count":
            lab = labels[arg["label"]]
            assert lab is not None
            x, y, _ = after[lab]
            after[lab] = (x, y, _count(arg["count"], terms))
        else:
            raise ValueError(f"unknown observer operation {name!r}")
    r = row["reply"]
    reply: dict[str, Any] = {"type": r["type"], "label": labels[r["label"]]}
    if "refcount" in r:
        reply["refcount"] = _count(r["refcount"], terms)
    shadowed = case == "case3_same" and nearest != label
    return Outcome(row["id"], case, comparison, spec["clause"], reply, after, shadowed)


def demonstrator_outcome(
    kb: KB, label: int, c1: int, reply: Mapping[str, Any]
) -> tuple[KB, str] | None:
    """The demonstrator's KB after `reply` to THIS_IS_LOC(label, c1) (CR-9), and the
    clause; None when the table has no entry for the reply (the observer's error)."""
    rlabel = reply.get("body", {}).get("label")
    for entry in _table()["demonstrator"]:
        if entry["reply"] != reply["type"]:
            continue
        if (entry["when"] == "label == A") != (rlabel == label):
            continue
        after = dict(kb)
        if label not in after:
            return after, entry["clause"]
        terms: dict[str, int | None] = {"c1": c1, "c": reply.get("body", {}).get("refcount")}
        names = {"A": label, "label": rlabel}
        for op in entry["ops"]:
            ((name, arg),) = op.items()
            if name == "drop":
                after.pop(names[arg], None)
            elif name == "set_count":
                x, y, _ = after[names[arg["label"]]]
                after[names[arg["label"]]] = (x, y, _count(arg["count"], terms))
            elif name == "relabel":
                x, y, _ = after.pop(names[arg["from"]])
                after.pop(names[arg["to"]], None)  # KB-2
                after[names[arg["to"]]] = (x, y, _count(arg["count"], terms))
            else:
                raise ValueError(f"unknown demonstrator operation {name!r}")
        return after, entry["clause"]
    return None
