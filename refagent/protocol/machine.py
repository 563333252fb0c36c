"""Transition tables and the protocol errors they raise (AG-10).

Each protocol module declares its own table of `Transition`s; a test checks that the
table equals the one in spec/machines/, transition for transition, so the code can
hold no transition the specification lacks, nor lack one it holds.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

__all__ = [
    "LocalProtocolError",
    "Machine",
    "ProtocolError",
    "RemoteProtocolError",
    "Transition",
]


@dataclass(frozen=True, slots=True)
class Transition:
    """One row of a protocol's state table (spec/machines/*.yaml)."""

    id: str
    role: str
    source: str
    input: str
    guard: str | None
    target: str
    clause: str
    outputs: tuple[str, ...]


class ProtocolError(Exception):
    """A (state, input) pair the table does not allow. `who` broke the protocol:
    "remote" when the input was a peer's message, "local" otherwise (AG-10)."""

    who: Literal["local", "remote"]

    def __init__(self, protocol: str, role: str, state: str, input: str, detail: str = "") -> None:
        self.protocol = protocol
        self.role = role
        self.state = state
        self.input = input
        side = "the peer" if self.who == "remote" else "this agent"
        message = f"{protocol}/{role}: {input} is not allowed in {state}; {side} broke the protocol"
        super().__init__(f"{message} ({detail})" if detail else message)


class LocalProtocolError(ProtocolError):
    """This agent's own decision or perception was not allowed in its state."""

    who = "local"


class RemoteProtocolError(ProtocolError):
    """A peer's message was not allowed in this agent's state."""

    who = "remote"


class Machine:
    """The transition table of one protocol, indexed for lookup."""

    def __init__(self, protocol: str, timers: dict[str, str], transitions: Sequence[Transition]):
        self.protocol = protocol
        self.timers = dict(timers)
        self.transitions = tuple(transitions)
        self._index: dict[tuple[str, str, str], list[Transition]] = {}
        for t in self.transitions:
            self._index.setdefault((t.role, t.source, t.input), []).append(t)

    def accepts(self, role: str, state: str, input: str) -> bool:
        """Whether the table has any transition for (role, state, input)."""
        return (role, state, input) in self._index

    def select(self, role: str, state: str, input: str, holds: Callable[[str], bool]) -> Transition:
        """The transition taken for `input` in `state`: the first whose guard holds.

        Raises RemoteProtocolError for a message, LocalProtocolError otherwise, when
        none applies.
        """
        candidates = self._index.get((role, state, input), [])
        for t in candidates:
            if t.guard is None or holds(t.guard):
                return t
        error = RemoteProtocolError if input.startswith("msg:") else LocalProtocolError
        detail = (
            "no guard holds: " + ", ".join(str(t.guard) for t in candidates) if candidates else ""
        )
        raise error(self.protocol, role, state, input, detail)
