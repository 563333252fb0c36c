"""Events the protocol core records for its host: what happened, for traces and metrics.

Events carry no obligations: an agent behaves the same whether or not anyone reads them.
"""

from __future__ import annotations

from dataclasses import dataclass

from .machine import ProtocolError, Transition
from .messages import GoalReference, Message
from .resolution import Resolution
from .store import Grounding

__all__ = [
    "ConversationEnded",
    "Discarded",
    "Event",
    "GoalHeard",
    "Grounded",
    "Resolved",
    "Sent",
    "TransitionTaken",
    "VerdictApplied",
    "Violation",
]


@dataclass(frozen=True, slots=True)
class TransitionTaken:
    protocol: str
    role: str
    peer: int
    transition: Transition


@dataclass(frozen=True, slots=True)
class ConversationEnded:
    protocol: str
    role: str
    peer: int
    conv: str
    last_transition: str
    engaged: bool


@dataclass(frozen=True, slots=True)
class Grounded:
    """A grounding was inserted: at a meeting, by adoption, or made by the agent."""

    how: str
    peer: int | None
    grounding: Grounding


@dataclass(frozen=True, slots=True)
class Resolved:
    """The observer resolved a demonstration (CR-1)."""

    peer: int
    label: int
    demonstrator_count: int
    resolution: Resolution


@dataclass(frozen=True, slots=True)
class VerdictApplied:
    """The demonstrator applied a verdict (CR-9)."""

    peer: int
    shown_label: int
    verdict: Message


@dataclass(frozen=True, slots=True)
class Sent:
    message: Message


@dataclass(frozen=True, slots=True)
class Discarded:
    """An input was dropped: invalid (AG-8), duplicate (AG-9) or stray (AG-7)."""

    reason: str
    detail: str


@dataclass(frozen=True, slots=True)
class Violation:
    """A peer's message broke the protocol and was ignored (AG-10)."""

    error: ProtocolError


@dataclass(frozen=True, slots=True)
class GoalHeard:
    """A goal broadcast arrived; `point` is where it says, or None if not understood."""

    sender: int
    ref: GoalReference
    point: tuple[float, float] | None


Event = (
    TransitionTaken
    | ConversationEnded
    | Grounded
    | Resolved
    | VerdictApplied
    | Sent
    | Discarded
    | Violation
    | GoalHeard
)
