"""The registry of conformance cases: each an ID tied to the spec clause it tests.

A case ID is `<clause>.<aspect>` (`CR-4.case1`, `LX-9.timeout`); the clause part is the
anchor of the clause in the protocol reference (`clause_anchor`: the published site's
`reference/protocol/#CR-4`).
Every check the suite runs reports its findings under one of these IDs. A case is
**optional** when the behaviour it tests is the agent's choice (a symbolic goal
reference, say): never seeing it is "not applicable" rather than inconclusive. A case
may check more clauses than its own (`also`): only where its check really fails when
such a clause is broken; the spec coverage (`groundconformance.coverage`) counts them.
A case that needs a newer port version than 1 (`port_version`: the `goal_understood`
hook of version 2, PORT-15) is "not applicable" to an agent of an older version.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Iterable
from dataclasses import dataclass

__all__ = ["CASES", "DOCS_URL", "Case", "case", "clause_anchor", "select_cases"]


@dataclass(frozen=True)
class Case:
    """One conformance case."""

    id: str
    title: str
    optional: bool = False
    also: tuple[str, ...] = ()
    """Further clauses the case checks: its check fails when one of them is broken
    (AG-8.invalid also checks PORT-6's MUST). Read by `groundconformance.coverage`."""
    port_version: int = 1
    """The port version an agent must speak for the case to apply (PORT-16)."""

    @property
    def clause(self) -> str:
        """The spec clause this case tests (the part of the ID before the first dot)."""
        return self.id.split(".", 1)[0]

    @property
    def clauses(self) -> tuple[str, ...]:
        """Every clause the case checks: its own, then those of `also`."""
        return (self.clause, *self.also)


DOCS_URL = "https://groundcomm.github.io/groundcomm/"
"""The published documentation site; reports link every clause into its reference."""


def clause_anchor(clause: str, base: str = DOCS_URL) -> str:
    """Where the clause is documented on the published site:
    `https://groundcomm.github.io/groundcomm/reference/protocol/#LM-6`. The anchor is the
    clause ID (docs/reference/anchors.md); PORT clauses live on the port page."""
    page = "port" if clause.startswith("PORT-") else "protocol"
    return f"{base.rstrip('/')}/reference/{page}/#{clause}"


_ALL = [
    Case(
        "MSG-1.schema",
        "every message an agent sends validates against the message schema",
        also=("PORT-9",),
    ),
    Case("MSG-4.conv", "a conversation id is fresh when opened and carried by every reply"),
    Case("MSG-5.msg_id", "msg_id strictly increases over the sender's life, across restarts"),
    Case("MSG-6.reply", "in_reply_to is null when opening, else the peer's last msg_id"),
    Case("KB-2.unique", "one location per label in list_groundings"),
    Case("KB-3.range", "labels are integers in label_min..label_max"),
    Case("KB-4.count", "refcounts are integers of at least 1"),
    Case("KB-7.flood", "after an insertion no other count-1 grounding lies within flood_radius"),
    Case("KB-8.unchanged", "the knowledge base changes only in a conversation's final step"),
    Case("AG-2.open", "no conversation is opened while one is held"),
    Case("AG-3.busy", "an invitation that arrives while busy is refused in its conversation"),
    Case("AG-4.crossing", "crossing invitations: the smaller id goes ahead"),
    Case(
        "AG-5.cooldown",
        "while cooling down an agent refuses invitations and opens none",
        also=("AG-2",),
    ),
    Case(
        "AG-6.backoff",
        "no invitation of a protocol within reinvite_backoff of a refusal",
        also=("AG-2",),
    ),
    Case("AG-7.stray", "a message of no held conversation, or from a stranger, is ignored"),
    Case(
        "AG-8.invalid",
        "an invalid inbox item (not JSON, failing the schema) changes nothing",
        also=("PORT-6", "MSG-8"),
    ),
    Case("AG-9.duplicate", "a message already processed is discarded"),
    Case("AG-10.machine", "every message and motion request is explained by the state machines"),
    Case("AG-11.motion", "during a conversation the motion is the conversation's"),
    Case(
        "AG-15.order",
        "an acceptance that arrives in the step of the meeting timeout still grounds the label",
    ),
    Case("LM-5.fresh", "a proposal carries a label neither held nor proposed before"),
    Case("LM-6.place", "a meeting grounds the label at the midpoint with meeting_refcount"),
    Case("LM-6.agree", "after a fault-free meeting both hold the label at one world place"),
    Case("LM-7.taken", "a proposal of a held or reserved label is answered by a counter-proposal"),
    Case(
        "LM-8.timeout",
        "a meeting ends at meeting_timeout: not before it is due, at most one step after",
        also=("AG-13",),
    ),
    Case("LX-6.shown", "THIS_IS_LOC names the LX-1 grounding with its current refcount"),
    Case(
        "LX-7.age",
        "the observer answers THIS_IS_LOC only with a perception at most perception_max_age old",
    ),
    Case(
        "LX-9.timeout",
        "each waiting state of the location exchanger ends at its timer: not before, "
        "at most one step after",
        also=("AG-13",),
    ),
    Case(
        "CR-2.nearer",
        "A held within epsilon of P is the grounding at P, even with another grounding nearer",
    ),
    Case(
        "CR-3.none",
        "no conflict: the observer adopts A at P with c1+1, LOC_LABELLED",
        also=("CR-1", "LX-8"),
    ),
    Case(
        "CR-4.case1",
        "case 1 (place known under B) resolved as the table says, cB+1 if B wins",
        also=("CR-1", "LX-8"),
    ),
    Case(
        "CR-5.case2",
        "case 2 (A known elsewhere) resolved as the table says",
        also=("CR-1", "LX-8"),
    ),
    Case("CR-6.tie", "ties go to the observer in every case"),
    Case(
        "CR-7.case3_same",
        "case 3, same grounding: both take the higher count",
        also=("CR-1", "LX-8"),
    ),
    Case(
        "CR-8.case3_diff",
        "case 3, different groundings: decided by c1 against cA",
        also=("CR-1", "LX-8"),
    ),
    Case("CR-9.demonstrator", "the demonstrator applies the reply as the table's section says"),
    Case("CR-10.agree", "after a fault-free demonstration both hold one label for the place"),
    Case(
        "GR-2.indexical", "an indexical goal reference names the grounding nearest the goal", True
    ),
    Case("GR-3.symbolic", "a symbolic goal reference decodes to the goal's place", True),
    # The receiving side (groundconformance.understanding), through the goal_understood
    # hook of port version 2.
    Case(
        "GR-5.understood",
        "a receiver understands a reference exactly when it holds its label, or both "
        "labels at distinct places; one it does not understand changes nothing",
        also=("PORT-15",),
        port_version=2,
    ),
    Case(
        "GR-5.place",
        "an understood reference decodes, across private frames, to the place the "
        "receiver's own groundings give it",
        also=("PORT-15",),
        port_version=2,
    ),
    Case("CV-1.converge", "fault-free demonstrations reach full consistency within the bound"),
    # The openings (groundconformance.openings). LM-1 and LX-1 are SHOULD clauses: an
    # agent that never opens on its own (autonomous false, or refused) leaves the cases
    # of its own openings not applicable; every opening it makes is judged.
    Case("LM-1.range", "an agent invites on its own only a peer within meeting_range", True),
    Case("LM-1.place", "no meeting opened where the agent already holds a grounding", True),
    Case("LM-1.demo", "no meeting opened with a peer that LX-1 says to show a grounding", True),
    Case("LX-1.range", "an agent offers on its own only to a peer within demo_range", True),
    Case("LX-1.radius", "only a grounding within demo_grounding_radius is offered and shown"),
    Case("LX-1.nearest", "the grounding shown is the nearest such (higher count, smaller label)"),
    Case("AG-14.nearest", "an agent opens with the nearest peer that qualifies (smaller id)", True),
    Case("GR-4.pair", "a symbolic reference names the pair GR-4 chooses", True),
    Case(
        "PORT-10.repeatable",
        "a schedule replayed with the same seeds goes exactly as the first time",
        also=("PORT-14",),
    ),
]

CASES: dict[str, Case] = {c.id: c for c in _ALL}
"""Every case, by ID, in report order."""


def case(case_id: str) -> Case:
    """The case of an ID; KeyError naming it when there is none."""
    try:
        return CASES[case_id]
    except KeyError:
        raise KeyError(f"no conformance case {case_id!r}") from None


def select_cases(patterns: Iterable[str] | None) -> list[str]:
    """The case IDs matching any of `patterns` (exact IDs or shell wildcards like `CR-*`),
    in registry order; every case when `patterns` is None or empty. ValueError when a
    pattern matches nothing."""
    pats = [p.strip() for p in patterns or [] if p.strip()]
    if not pats:
        return list(CASES)
    chosen: set[str] = set()
    for pat in pats:
        hit = [cid for cid in CASES if fnmatch.fnmatchcase(cid, pat)]
        if not hit:
            raise ValueError(f"no case matches {pat!r}")
        chosen.update(hit)
    return [cid for cid in CASES if cid in chosen]
