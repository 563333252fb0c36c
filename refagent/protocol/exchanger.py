"""The location exchanger (LX-*): a demonstrator shows a grounding to an observer who
follows it there; the decision table settles conflicts (CR-*).

The table below mirrors spec/machines/location_exchanger.yaml transition for
transition (a test holds them equal).
"""

from __future__ import annotations

from typing import ClassVar

from .conversation import Conversation, CoreServices, MotionRequest
from .events import Grounded, Resolved, VerdictApplied
from .machine import Machine, Transition
from .messages import (
    DemoDecline,
    DemoLoc,
    LocForget,
    LocLabelled,
    LocOverride,
    ThisIsLoc,
    WillFollow,
)
from .resolution import Resolution, apply_verdict, resolve_demonstration
from .store import Grounding

__all__ = ["EXCHANGER", "Demonstration", "choose_demonstrated"]

_T = Transition
_RESUME_ENGAGED = ("motion:resume", "end:engaged")
_RESUME_UNENGAGED = ("motion:resume", "end:unengaged")
_VERDICT = ("kb:apply_verdict", *_RESUME_ENGAGED)

EXCHANGER = Machine(
    "location_exchanger",
    {
        "offer": "offer_timeout",
        "drive": "demo_drive_timeout",
        "verdict": "verdict_timeout",
        "follow": "follow_timeout",
    },
    [
        _T(
            "LX.D01",
            "demonstrator",
            "IDLE",
            "decision:offer",
            "may_offer",
            "OFFERING",
            "LX-2",
            ("motion:stop", "send:DEMO_LOC", "timer:offer"),
        ),
        _T(
            "LX.D02",
            "demonstrator",
            "OFFERING",
            "msg:WILL_FOLLOW",
            None,
            "LEADING",
            "LX-5",
            ("motion:goto_grounding", "timer:drive"),
        ),
        _T(
            "LX.D03",
            "demonstrator",
            "OFFERING",
            "msg:DEMO_DECLINE",
            None,
            "IDLE",
            "LX-3",
            ("backoff:location_exchanger", *_RESUME_UNENGAGED),
        ),
        _T(
            "LX.D04",
            "demonstrator",
            "OFFERING",
            "timer:offer",
            None,
            "IDLE",
            "LX-9",
            _RESUME_UNENGAGED,
        ),
        _T(
            "LX.D05",
            "demonstrator",
            "OFFERING",
            "decision:abort",
            None,
            "IDLE",
            "AG-12",
            _RESUME_UNENGAGED,
        ),
        _T(
            "LX.D06",
            "demonstrator",
            "LEADING",
            "perception:arrived",
            "grounding_held",
            "SHOWING",
            "LX-6",
            ("motion:stop", "send:THIS_IS_LOC", "timer:verdict"),
        ),
        _T(
            "LX.D07",
            "demonstrator",
            "LEADING",
            "perception:arrived",
            "grounding_lost",
            "IDLE",
            "LX-6",
            _RESUME_ENGAGED,
        ),
        _T(
            "LX.D08",
            "demonstrator",
            "LEADING",
            "timer:drive",
            None,
            "IDLE",
            "LX-9",
            _RESUME_ENGAGED,
        ),
        _T(
            "LX.D09",
            "demonstrator",
            "LEADING",
            "decision:abort",
            None,
            "IDLE",
            "AG-12",
            _RESUME_ENGAGED,
        ),
        _T(
            "LX.D10",
            "demonstrator",
            "SHOWING",
            "msg:LOC_LABELLED",
            "label_is_shown",
            "IDLE",
            "CR-9",
            _VERDICT,
        ),
        _T("LX.D11", "demonstrator", "SHOWING", "msg:LOC_OVERRIDE", None, "IDLE", "CR-9", _VERDICT),
        _T(
            "LX.D12",
            "demonstrator",
            "SHOWING",
            "msg:LOC_FORGET",
            "label_is_shown",
            "IDLE",
            "CR-9",
            _VERDICT,
        ),
        _T(
            "LX.D13",
            "demonstrator",
            "SHOWING",
            "timer:verdict",
            None,
            "IDLE",
            "LX-9",
            _RESUME_ENGAGED,
        ),
        _T(
            "LX.D14",
            "demonstrator",
            "SHOWING",
            "decision:abort",
            None,
            "IDLE",
            "AG-12",
            _RESUME_ENGAGED,
        ),
        _T(
            "LX.O01",
            "observer",
            "IDLE",
            "msg:DEMO_LOC",
            "available",
            "FOLLOWING",
            "LX-4",
            ("send:WILL_FOLLOW", "motion:follow_peer", "timer:follow"),
        ),
        _T(
            "LX.O02",
            "observer",
            "IDLE",
            "msg:DEMO_LOC",
            "unavailable",
            "IDLE",
            "LX-3",
            ("send:DEMO_DECLINE",),
        ),
        _T(
            "LX.O03",
            "observer",
            "FOLLOWING",
            "msg:THIS_IS_LOC",
            "peer_perceived",
            "IDLE",
            "LX-7",
            ("kb:resolve_demonstration", "send:verdict", *_RESUME_ENGAGED),
        ),
        _T(
            "LX.O04",
            "observer",
            "FOLLOWING",
            "msg:THIS_IS_LOC",
            "peer_unperceived",
            "IDLE",
            "LX-7",
            _RESUME_ENGAGED,
        ),
        _T(
            "LX.O05", "observer", "FOLLOWING", "timer:follow", None, "IDLE", "LX-9", _RESUME_ENGAGED
        ),
        _T(
            "LX.O06",
            "observer",
            "FOLLOWING",
            "decision:abort",
            None,
            "IDLE",
            "AG-12",
            _RESUME_ENGAGED,
        ),
    ],
)


def choose_demonstrated(core: CoreServices) -> Grounding | None:
    """The grounding to demonstrate by LX-1: the nearest within demo_grounding_radius;
    ties to the higher refcount, then the smaller label."""
    x, y = core.position()
    nearby = core.store.within(x, y, core.params.demo_grounding_radius)
    if not nearby:
        return None
    return min(nearby, key=lambda g: (g.distance_to(x, y), -g.refcount, g.label))


class Demonstration(Conversation):
    """One location-exchanger conversation, as demonstrator or observer."""

    MACHINE: ClassVar[Machine] = EXCHANGER
    PROTOCOL: ClassVar[str] = "location_exchanger"
    INITIATOR: ClassVar[str] = "demonstrator"
    OPENING_STATE: ClassVar[str] = "OFFERING"

    def __init__(self, core: CoreServices, role: str, peer: int, conv_id: str) -> None:
        super().__init__(core, role, peer, conv_id)
        self.shown: Grounding | None = None  # demonstrator: the grounding fixed by LX-1
        self.sent_count: int | None = None  # demonstrator: the refcount sent in THIS_IS_LOC
        self.resolution: Resolution | None = None  # observer: the decision taken

    # ---- guards ----------------------------------------------------------------
    def guard_may_offer(self) -> bool:
        if not self.core.may_initiate(self.PROTOCOL):
            return False
        self.shown = choose_demonstrated(self.core)
        return self.shown is not None

    def guard_grounding_held(self) -> bool:
        assert self.shown is not None
        now = self.core.store.get(self.shown.label)
        return now is not None and (now.x, now.y) == (self.shown.x, self.shown.y)

    def guard_grounding_lost(self) -> bool:
        return not self.guard_grounding_held()

    def guard_label_is_shown(self) -> bool:
        assert isinstance(self.message, LocLabelled | LocForget) and self.shown is not None
        return self.message.label == self.shown.label

    def guard_peer_perceived(self) -> bool:
        return self.core.peer_position(self.peer, self.core.params.perception_max_age) is not None

    def guard_peer_unperceived(self) -> bool:
        return not self.guard_peer_perceived()

    # ---- outputs ---------------------------------------------------------------
    def out_send_DEMO_LOC(self) -> None:
        self.send(DemoLoc)

    def out_send_DEMO_DECLINE(self) -> None:
        self.send(DemoDecline)

    def out_send_WILL_FOLLOW(self) -> None:
        self.send(WillFollow)

    def out_motion_goto_grounding(self) -> None:
        assert self.shown is not None
        self.core.request_motion(MotionRequest("goto", x=self.shown.x, y=self.shown.y))

    def out_motion_follow_peer(self) -> None:
        self.core.request_motion(MotionRequest("follow", peer=self.peer))

    def out_send_THIS_IS_LOC(self) -> None:
        assert self.shown is not None
        current = self.core.store.get(self.shown.label)
        assert current is not None  # guard_grounding_held
        self.sent_count = current.refcount
        self.send(ThisIsLoc, label=current.label, refcount=current.refcount)

    def out_kb_resolve_demonstration(self) -> None:
        assert isinstance(self.message, ThisIsLoc)
        place = self.core.peer_position(self.peer, self.core.params.perception_max_age)
        assert place is not None  # guard_peer_perceived
        label, count = self.message.label, self.message.refcount
        before = self.core.store.get(label)
        self.resolution = resolve_demonstration(self.core.store, label, count, place)
        self.core.record(Resolved(self.peer, label, count, self.resolution))
        after = self.core.store.get(label)
        if (
            after is not None
            and after != before
            and (before is None or after.x != before.x or after.y != before.y)
        ):
            self.core.record(Grounded("demonstration", self.peer, after))

    def out_send_verdict(self) -> None:
        r = self.resolution
        assert r is not None
        if r.reply_type == "LOC_LABELLED":
            self.send(LocLabelled, label=r.reply_label)
        elif r.reply_type == "LOC_OVERRIDE":
            assert r.reply_refcount is not None
            self.send(LocOverride, label=r.reply_label, refcount=r.reply_refcount)
        else:
            self.send(LocForget, label=r.reply_label)

    def out_kb_apply_verdict(self) -> None:
        verdict = self.message
        assert self.shown is not None and self.sent_count is not None
        assert isinstance(verdict, LocLabelled | LocOverride | LocForget)
        refcount = verdict.refcount if isinstance(verdict, LocOverride) else None
        apply_verdict(
            self.core.store,
            self.shown.label,
            self.sent_count,
            verdict.TYPE,  # type: ignore[arg-type]
            verdict.label,
            refcount,
        )
        self.core.record(VerdictApplied(self.peer, self.shown.label, verdict))
