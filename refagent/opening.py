"""When an agent opens a conversation: the triggers LM-1 and LX-1 and the choice of
peer AG-14, in one place for every reference agent (protocol-level and robot)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

from .protocol import (
    LocLabelled,
    LocOverride,
    ProtocolCore,
    Resolved,
    VerdictApplied,
)
from .protocol.exchanger import choose_demonstrated

__all__ = ["OpeningPolicy"]

Point = tuple[float, float]


class OpeningPolicy:
    """Decides, each step, whether to offer a demonstration or invite to a meeting.

    `meetings` is True when the agent's grounding strategy is label-at-meeting. The
    policy remembers which labels it already shares with which peer (LX-1) from the
    core's events, which the agent passes to `observe`.
    """

    def __init__(self, meetings: bool) -> None:
        self.meetings = meetings
        self.shared: set[tuple[int, int]] = set()  # (peer, label)
        self.pending: tuple[str, int] | None = None  # asked for by the initiate hook

    def observe(self, events: Iterable[object]) -> None:
        for event in events:
            if isinstance(event, VerdictApplied) and isinstance(
                event.verdict, LocLabelled | LocOverride
            ):
                self.shared.add((event.peer, event.verdict.label))
            elif isinstance(event, Resolved) and event.resolution.reply_type != "LOC_FORGET":
                self.shared.add((event.peer, event.resolution.reply_label))

    def request(self, core: ProtocolCore, protocol: str, peer: int) -> bool:
        """The initiate hook (PORT-11): whether the agent will open it at its next step."""
        accepted = core.may_initiate(protocol) and (
            protocol == "label_at_meeting" or choose_demonstrated(core) is not None
        )
        if accepted:
            self.pending = (protocol, peer)
        return accepted

    def open(
        self, core: ProtocolCore, peers: Mapping[int, Point], now: float, autonomous: bool = True
    ) -> str | None:
        """Open a conversation if one is due; returns its protocol, or None."""
        if core.conversation is not None:
            return None
        if self.pending is not None:
            protocol, peer = self.pending
            self.pending = None
            if core.may_initiate(protocol) and peer in peers:
                if protocol == "label_at_meeting":
                    core.invite(peer, now)
                    return protocol
                if choose_demonstrated(core) is not None:
                    core.offer(peer, now)
                    return protocol
            return None
        if not autonomous:
            return None
        x, y = core.position()
        by_distance = sorted((math.hypot(px - x, py - y), pid) for pid, (px, py) in peers.items())
        demo_range = core.params.demo_range
        # the grounding to show is looked for only with a peer in range: most steps have
        # none, and the search runs over the whole store
        if (
            by_distance
            and by_distance[0][0] <= demo_range
            and core.may_initiate("location_exchanger")
        ):
            shown = choose_demonstrated(core)
            if shown is not None:
                for distance, pid in by_distance:  # AG-14: nearest first, then smaller id
                    if distance <= demo_range and (pid, shown.label) not in self.shared:
                        core.offer(pid, now)  # LX-1
                        return "location_exchanger"
        if self.meetings and core.may_initiate("label_at_meeting"):
            for distance, pid in by_distance:
                if distance > core.params.meeting_range:
                    break
                px, py = peers[pid]
                if core.store.at((x + px) / 2, (y + py) / 2) is None:  # LM-1
                    core.invite(pid, now)
                    return "label_at_meeting"
        return None
