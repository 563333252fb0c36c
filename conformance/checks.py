"""The checks: everything the suite verifies after each agent step, as case violations.

A `Checker` wraps a `HarnessWorld` and is the only way the scheduler steps agents and
calls hooks, so that it sees every step whole: the observation (with the inbox), the
action, the knowledge base before and after (the `list_groundings` hook, called after
every step in which something happened, every `idle_listing`-th idle step, and every
hook that may change it), the motion status and the time. After each step it runs,
each under its case ID (`groundconformance.cases`):

- the spec-built monitor (`groundconformance.monitor`): every message and motion request is
  explained by a path through the machines, waiting states end within their timers;
- the message rules: fresh `conv` ids (MSG-4), strictly increasing `msg_id`s across
  restarts (MSG-5); schema failures the adapter reports are MSG-1 (messages) or
  KB-3/KB-4 (groundings) violations;
- the knowledge-base rules: one location per label, the flooding guard after every
  insertion, no change the machines do not allow (KB-8; a change after a step whose
  inbox held only bad input is blamed on AG-7/AG-8);
- the decision table after every THIS_IS_LOC the observer answers, and the
  demonstrator's section after every verdict it applies (`groundconformance.table`);
- agreement after fault-free meetings (LM-6) and demonstrations (CR-10), in world
  coordinates; the meeting place and count (LM-6);
- goal references (GR-2, GR-3, GR-4) against the goal marker the sender perceived;
- the openings: triggers, peer and demonstrated grounding (LM-1, LX-1, AG-14), by
  `groundconformance.openings`;
- the observer's use of its perception of the demonstrator when THIS_IS_LOC arrives:
  it answers exactly when that perception is at most `perception_max_age` old (LX-7);
- timers on both sides of their value, for the conversations the scheduler watches
  (`watch_timer`: it holds the peer back, so only the timer can end the conversation):
  the conversation does not end before its timer is due, and it has ended at the
  first step after the due time (LM-8, LX-9). Unwatched conversations are only held to
  the monitor's `grace`.

A conversation is **fault-free** when none of its messages was dropped, duplicated,
delayed or reordered and neither party was moved, hidden, crashed, hooked into or
leapt over in time while it ran; the agreement checks only judge those.

`exercised` counts how often each case actually applied, so a runner can tell a case
that passed from one that was never put to the test (inconclusive).
"""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from groundconformance.errors import AdapterError, AgentSchemaInvalid
from groundconformance.harness import HarnessWorld, WorldGrounding
from groundconformance.machines import INVITATIONS, load_machines
from groundconformance.monitor import VERDICTS, AgentMonitor, Conv, StepView, classify_item
from groundconformance.openings import OpeningChecks
from groundconformance.table import demonstrator_outcome, kb_from_listing, observer_outcome

__all__ = ["CASE_OF_TABLE_CASE", "Checker", "Violation"]

CASE_OF_TABLE_CASE = {
    "none": "CR-3.none",
    "case1": "CR-4.case1",
    "case2": "CR-5.case2",
    "case3_same": "CR-7.case3_same",
    "case3_diff": "CR-8.case3_diff",
}
"""The case ID judging each case of the decision table."""

_TIMER_ROWS_CASE = {"label_at_meeting": "LM-8.timeout", "location_exchanger": "LX-9.timeout"}
_TIMER_EPS = 1e-6  # seconds: float slack on a timer's due time


@dataclass(frozen=True)
class Violation:
    """A rule broken: the case, when, by whom, and what happened."""

    case: str
    t: float
    agent: int | None
    detail: str

    def to_dict(self) -> dict[str, Any]:
        return {"case": self.case, "t": self.t, "agent": self.agent, "detail": self.detail}


def _canon(value: Any) -> str:
    return json.dumps(value, sort_keys=True)


def _dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


# with more free labels than this in the checker's last listing, an agent surely has a
# fresh one: no more groundings than this appear between two listings
FRESH_LABEL_MARGIN = 8


class Checker:
    """Steps a world's agents and checks every step (see the module docstring).

    `params` are the protocol parameters; `tolerance` bounds location differences the
    exact checks accept (metres); `grace` is how late a timer may fire (seconds);
    `idle_listing` is how many idle steps may pass between two listings.
    """

    def __init__(
        self,
        world: HarnessWorld,
        params: Mapping[str, float],
        *,
        tolerance: float = 0.05,
        grace: float = 0.5,
        idle_listing: int = 5,
    ) -> None:
        self.world = world
        self.params = dict(params)
        self.tolerance = tolerance
        machines = load_machines(self.params)
        self.monitors = {a: AgentMonitor(a, self.params, machines, grace) for a in world.agent_ids}
        self.violations: list[Violation] = []
        self.exercised: Counter[str] = Counter()
        self.kb: dict[int, list[dict[str, Any]]] = {}
        self.last_seen: dict[int, dict[int, tuple[float, tuple[float, float]]]] = {}
        self._injected: dict[int, list[str]] = {}
        self._last_msg_id: dict[int, int] = {}
        self._opened: dict[int, set[str]] = {}
        self._disturbed: Counter[int] = Counter()
        self._tainted: set[str] = set()
        self._meta: dict[str, tuple[int, int, int, int]] = {}
        self._meeting: dict[str, tuple[int, int]] = {}
        self._observed: dict[str, int] = {}
        self._proposal_mid: dict[tuple[int, str, int], tuple[float, float]] = {}
        self._idle: dict[int, int] = {}
        self.idle_listing = idle_listing
        self.openings = OpeningChecks(self)
        self.watched: dict[int, Conv] = {}
        self.last_sent: dict[int, list[dict[str, Any]]] = {}
        for a in world.agent_ids:
            self.refresh(a)

    # -- recording ----------------------------------------------------------------

    def violation(self, case: str, agent: int | None, detail: str) -> None:
        """Record a violation of `case`."""
        self.violations.append(Violation(case, self.world.t, agent, detail))

    def exercise(self, case: str, n: int = 1) -> None:
        self.exercised[case] += n

    # -- faults the scheduler reports -----------------------------------------------

    def disturb(self, *agents: int) -> None:
        """The scheduler moved, hid, crashed or hooked into these agents."""
        for a in agents:
            self._disturbed[a] += 1

    def network_fault(self, seq: int | None = None) -> None:
        """A message (or, with None, every message in flight) was dropped, duplicated,
        delayed or reordered: its conversation is no longer fault-free."""
        for item in self.world.in_flight():
            if seq is None or item.seq == seq:
                self._tainted.add(str(item.message.get("conv")))

    def fault_free(self, conv: str) -> bool:
        """Whether conversation `conv` ran without any fault so far (and its two agents
        still perceive each other: a hidden agent is a fault that outlasts its rule)."""
        meta = self._meta.get(conv)
        if meta is None or conv in self._tainted:
            return False
        a, b, da, db = meta
        return (
            self._disturbed[a] == da
            and self._disturbed[b] == db
            and self.world.sees(a, b)
            and self.world.sees(b, a)
        )

    # -- hooks and lifetime -----------------------------------------------------------

    def _adapter_error(self, agent: int, exc: AdapterError, where: str) -> None:
        """Turn a schema failure of an agent's answer into a violation; re-raise the rest."""
        if isinstance(exc, AgentSchemaInvalid):
            cases = []
            for p in exc.problems:
                if p.startswith("at messages"):
                    cases.append("MSG-1.schema")
                elif p.startswith("at groundings") or p.startswith("at grounding"):
                    cases.append("KB-4.count" if "refcount" in p else "KB-3.range")
            if cases:
                for case in sorted(set(cases)):
                    self.violation(case, agent, f"{where}: {exc.detail}")
                self.monitors[agent].desynced = True
                return
        raise exc

    def refresh(self, agent: int) -> list[dict[str, Any]]:
        """Read the agent's groundings (list_groundings) and check KB-2."""
        if not self.world.alive(agent):
            self.kb[agent] = []
            return []
        try:
            result = self.world.handle(agent).hook({"hook": "list_groundings"})
        except AdapterError as exc:
            self._adapter_error(agent, exc, "list_groundings")
            self.kb[agent] = []
            return []
        listing = list(result["groundings"])
        labels = [int(g["label"]) for g in listing]
        self.exercise("KB-2.unique")
        self.exercise("KB-3.range", len(listing))  # the adapter checked the schema
        self.exercise("KB-4.count", len(listing))
        dup = sorted({x for x in labels if labels.count(x) > 1})
        if dup:
            self.violation("KB-2.unique", agent, f"A{agent} lists label(s) {dup} more than once")
        self.kb[agent] = listing
        return listing

    def crash(self, agent: int) -> None:
        self.world.crash(agent)
        self.disturb(agent)
        self.watched.pop(agent, None)
        self.kb[agent] = []

    def restart(self, agent: int) -> None:
        self.world.restart(agent)
        self.disturb(agent)
        self.watched.pop(agent, None)
        self.monitors[agent].restart()
        self.openings.restarted(agent)
        self.last_seen.pop(agent, None)
        self.refresh(agent)

    def create_grounding(
        self,
        agent: int,
        x: float,
        y: float,
        *,
        label: int | None = None,
        refcount: int | None = None,
    ) -> WorldGrounding | None:
        """The create_grounding hook at world point (x, y); checks KB-7 on the insertion.

        Refuses (returns None) a label the agent already holds, and a new place when the
        agent may have no fresh label left (KB-3): the hook would fail, and a harness
        that caused that would report the agent as crashed.
        """
        if not self.world.alive(agent):
            return None
        if label is not None and any(int(g["label"]) == label for g in self.kb[agent]):
            return None
        if (
            label is None
            and self._may_lack_fresh_label(agent)
            and not self._grounded_at(agent, x, y)
        ):
            return None
        before = kb_from_listing(self.kb[agent])
        self.disturb(agent)
        try:
            made = self.world.create_grounding(agent, x, y, label=label, refcount=refcount)
        except AdapterError as exc:
            self._adapter_error(agent, exc, "create_grounding")
            return None
        after = kb_from_listing(self.refresh(agent))
        self._check_flood(agent, before, after)
        return made

    def _may_lack_fresh_label(self, agent: int) -> bool:
        """Whether every label of label_min..label_max is held by the agent or may be
        reserved by a meeting it holds (a label it proposed, LM-5). The listing the
        checker keeps may miss the latest groundings, so it is read afresh when few
        labels seem left."""
        low, high = int(self.params["label_min"]), int(self.params["label_max"])

        def taken() -> int:
            labels = {int(g["label"]) for g in self.kb[agent]}
            for hypothesis in self.monitors[agent].hyps:
                if hypothesis.conv is not None:
                    labels.update(hypothesis.conv.proposed)
            return sum(1 for label in labels if low <= label <= high)

        size = high - low + 1
        if size - taken() > FRESH_LABEL_MARGIN:
            return False
        self.refresh(agent)
        return taken() >= size

    def _grounded_at(self, agent: int, x: float, y: float) -> bool:
        """Whether the agent holds a grounding at world point (x, y) by the same-place
        rule (KB-5), so that a grounding there needs no fresh label (KB-6)."""
        ax, ay = self.world.to_agent(agent, x, y)
        epsilon = float(self.params["epsilon"])
        return any(
            math.hypot(float(g["x"]) - ax, float(g["y"]) - ay) <= epsilon for g in self.kb[agent]
        )

    def initiate(self, agent: int, protocol: str, peer: int) -> bool:
        if not self.world.alive(agent):
            return False
        accepted = self.world.initiate(agent, protocol, peer)
        if accepted:
            self.openings.requested(agent, protocol, peer)
        return accepted

    def inject(self, agent: int, item: Any) -> None:
        """Put a bad item into an agent's inbox, remembering it was injected."""
        if not self.world.alive(agent):
            return
        self.world.inject(agent, item)
        self._injected.setdefault(agent, []).append(_canon(item))
        if isinstance(item, dict) and isinstance(item.get("conv"), str):
            self._tainted.add(item["conv"])

    def watch_timer(self, agent: int) -> Conv | None:
        """Judge the timer of the agent's current waiting state strictly (see the module
        docstring); the scheduler calls it once it holds the peer back, so that nothing
        but the timer can end the conversation (an abort, AG-12, would read as an early
        expiry: the suite's schedules give an agent no reason for one). Returns the
        conversation watched, or None when the agent is in no one waiting state."""
        conv = self.monitors[agent].certain_conv() if self.world.alive(agent) else None
        if conv is None or conv.deadline is None or conv.timer is None:
            return None
        self.watched[agent] = conv
        return conv

    def _check_watched(self, a: int, t: float) -> None:
        conv = self.watched.get(a)
        if conv is None or conv.deadline is None:
            return
        case = _TIMER_ROWS_CASE[conv.protocol]
        held = self.monitors[a].holds(conv.conv_id, conv.state)
        if held is None:
            del self.watched[a]  # moved on (or uncertain): the hold did not work
            return
        due = conv.deadline
        if held and t > due + _TIMER_EPS:
            del self.watched[a]
            self.violation(
                case,
                a,
                f"A{a} is still in {conv.describe()} at t={t:.2f}: its {conv.timer} timer "
                f"was due at t={due:.2f}, and a timer expires at the first step whose t is "
                "at least its due time (the peer was held back)",
            )
        elif not held:
            del self.watched[a]
            self.exercise(case)
            if t < due - _TIMER_EPS:
                self.violation(
                    case,
                    a,
                    f"A{a} ended {conv.describe()} at t={t:.2f}, before its {conv.timer} "
                    f"timer was due at t={due:.2f} (the peer was held back, so nothing but "
                    "the timer could end it)",
                )

    def _check_perception_age(
        self, a: int, view: StepView, convs: Mapping[str, Conv], sent: Sequence[dict[str, Any]]
    ) -> None:
        """LX-7: an observer answers THIS_IS_LOC exactly when its latest perception of
        the demonstrator is at most perception_max_age old."""
        max_age = float(self.params["perception_max_age"])
        for it in view.inbox:
            m = it.message
            if it.kind != "valid" or m is None or m["type"] != "THIS_IS_LOC":
                continue
            conv = convs.get(str(m["conv"]))
            if (
                conv is None
                or conv.role != "observer"
                or conv.state != "FOLLOWING"
                or m["sender"] != conv.peer
                or m["in_reply_to"] != conv.last_sent
            ):
                continue
            seen = view.last_seen.get(conv.peer)
            fresh = seen is not None and view.t - seen <= max_age + _TIMER_EPS
            answered = any(s["conv"] == conv.conv_id and s["type"] in VERDICTS for s in sent)
            self.exercise("LX-7.age")
            if fresh != answered:
                age = "never" if seen is None else f"{view.t - seen:.2f} s ago"
                must = "answer it" if fresh else "end the conversation without answering"
                self.violation(
                    "LX-7.age",
                    a,
                    f"A{a} got THIS_IS_LOC from A{conv.peer} at t={view.t:.2f} and last "
                    f"perceived it {age} (perception_max_age {max_age} s): it must {must}; "
                    + ("it answered" if answered else "it sent no verdict"),
                )

    def leap(self, dt: float) -> None:
        """Advance the clock by a large step: every conversation running is disturbed."""
        self.world.advance(dt)
        self.disturb(*self.world.agent_ids)

    # -- stepping -----------------------------------------------------------------

    def tick(self, dt: float) -> None:
        """Deliver what is due, step every live agent (checking each), advance by dt."""
        self.world.deliver_due()
        for a in self.world.agent_ids:
            if self.world.alive(a):
                self.step(a)
        self.world.advance(dt)

    def step(self, a: int) -> None:
        """Step agent `a` once and run every check on the step."""
        world = self.world
        obs = world.observation(a)
        previous_request, _ = world.motion(a)
        pre = self.kb.get(a, [])
        injected = Counter(self._injected.pop(a, []))
        monitor = self.monitors[a]
        convs_before = {h.conv.conv_id: h.conv for h in monitor.hyps if h.conv is not None}
        certain = monitor.certain_conv()
        hyps_before = list(monitor.hyps)
        try:
            action = world.step(a)
        except AdapterError as exc:
            self._adapter_error(a, exc, "step")
            return
        t = float(obs["t"])
        seen = self.last_seen.setdefault(a, {})
        for p in obs["peers"]:
            seen[int(p["id"])] = (t, (float(p["x"]), float(p["y"])))
        # The knowledge base can only change when something happened in the step; an
        # idle step is listed only every `idle_listing` steps (over stdio a listing is a
        # round trip), which still catches an agent changing it on its own.
        self._idle[a] = self._idle.get(a, 0) + 1
        busy = bool(obs["messages"] or action["messages"] or action["motion"])
        if busy or self._idle[a] >= self.idle_listing or obs["motion"]["status"] == "arrived":
            self._idle[a] = 0
            post = self.refresh(a)
        else:
            post = pre
        items = []
        for raw in obs["messages"]:
            key = _canon(raw)
            was_injected = injected[key] > 0
            if was_injected:
                injected[key] -= 1
            items.append(classify_item(raw, a, was_injected))
        sent: list[dict[str, Any]] = list(action["messages"])
        pose = (float(obs["pose"]["x"]), float(obs["pose"]["y"]))
        for m in sent:
            peer = seen.get(m["receiver"]) if isinstance(m["receiver"], int) else None
            if m["type"] == "LABEL_MEETING_LOC_NAME" and peer is not None:
                # LM-6: the receiver of the acceptance grounds the midpoint as it was
                # when it sent the proposal accepted.
                mid = ((pose[0] + peer[1][0]) / 2.0, (pose[1] + peer[1][1]) / 2.0)
                self._proposal_mid[(a, str(m["conv"]), int(m["body"]["label"]))] = mid
        # The goal broadcast belongs to no conversation (GR-6): the monitor skips it.
        view = StepView(
            agent=a,
            t=t,
            pose=pose,
            status=str(obs["motion"]["status"]),
            inbox=items,
            sent=[m for m in sent if m["type"] != "GOAL"],
            motion=action["motion"],
            previous_request=previous_request,
            kb=pre,
            last_seen={peer: s[0] for peer, s in seen.items()},
            known_agents=frozenset(world.agent_ids),
        )
        self._check_messages(a, sent)
        self._count_monitor_cases(view, certain)
        self.last_sent[a] = sent
        result = monitor.step(view)
        if result.failure is not None:
            self.violation(result.failure.case, a, result.failure.detail)
        elif a in self.watched:
            self._check_watched(a, t)
        self._check_perception_age(a, view, convs_before, sent)
        for tid in result.taken:
            if tid.startswith(("LM.I05", "LM.I10", "LM.R06")):
                self.exercise("LM-8.timeout")
            if tid in ("LX.D04", "LX.D08", "LX.D13", "LX.O05"):
                self.exercise("LX-9.timeout")
            if tid in ("LM.I04", "LM.I09", "LM.R05"):
                self.exercise("LM-7.taken")
            if tid in ("LM.I02", "LX.D03"):
                self.exercise("AG-6.backoff")
        before_kb, after_kb = kb_from_listing(pre), kb_from_listing(post)
        self._check_flood(a, before_kb, after_kb)
        if result.failure is None and not result.kb_possible:
            self.exercise("KB-8.unchanged")
        if result.failure is None and not result.kb_possible and not _same_kb(before_kb, after_kb):
            kinds = {
                ("AG-8.invalid" if i.kind != "valid" else "AG-7.stray") for i in items if i.injected
            }
            case = sorted(kinds)[0] if kinds else "KB-8.unchanged"
            self.violation(
                case,
                a,
                f"A{a}'s groundings changed in a step where no transition of the machines "
                f"may change them: before {_kb_text(before_kb)}, after {_kb_text(after_kb)}",
            )
        self._check_demonstration(a, view, convs_before, before_kb, after_kb)
        self._check_meeting(a, view, convs_before, after_kb)
        self._check_goals(a, obs, sent, before_kb, after_kb)
        self.openings.step(a, obs, sent, pre, hyps_before)

    # -- the individual checks ----------------------------------------------------------

    def _check_messages(self, a: int, sent: Sequence[dict[str, Any]]) -> None:
        opened = self._opened.setdefault(a, set())
        for m in sent:
            self.exercise("MSG-1.schema")
            self.exercise("MSG-5.msg_id")
            last = self._last_msg_id.get(a)
            if last is not None and m["msg_id"] <= last:
                self.violation(
                    "MSG-5.msg_id",
                    a,
                    f"A{a} sent {m['type']} with msg_id {m['msg_id']} after msg_id {last}",
                )
            self._last_msg_id[a] = max(last or 0, int(m["msg_id"]))
            if m["type"] in INVITATIONS or m["type"] == "GOAL":
                self.exercise("MSG-4.conv")
                if m["conv"] in opened:
                    self.violation("MSG-4.conv", a, f"A{a} opened conv {m['conv']!r} a second time")
                opened.add(m["conv"])
                if m["type"] in INVITATIONS and isinstance(m["receiver"], int):
                    b = m["receiver"]
                    self._meta[m["conv"]] = (a, b, self._disturbed[a], self._disturbed[b])

    def _count_monitor_cases(self, view: StepView, certain: Conv | None) -> None:
        self.exercise("AG-10.machine")
        if certain is not None:
            self.exercise("AG-11.motion")
        hyps = self.monitors[view.agent].hyps
        keys: set[tuple[Any, Any]] = set()
        for it in view.inbox:
            if it.kind != "valid":
                self.exercise("AG-8.invalid")
                continue
            m = it.message
            assert m is not None
            if it.injected:
                self.exercise("AG-7.stray")
            key = (m["sender"], m["msg_id"])
            if key in keys or any(key in h.seen for h in hyps):
                self.exercise("AG-9.duplicate")
            keys.add(key)
            if m["type"] in INVITATIONS:
                if certain is not None:
                    if certain.peer == m["sender"] and certain.state in ("INVITING", "OFFERING"):
                        self.exercise("AG-4.crossing")
                    else:
                        self.exercise("AG-3.busy")
                elif hyps and all(view.t < h.cooldown_until for h in hyps):
                    self.exercise("AG-5.cooldown")
        for m in view.sent:
            if m["type"] == "LABEL_MEETING_LOC_NAME":
                self.exercise("LM-5.fresh")
            if m["type"] == "THIS_IS_LOC":
                self.exercise("LX-6.shown")
            if m["in_reply_to"] is not None or m["type"] in INVITATIONS:
                self.exercise("MSG-6.reply")
            if m["type"] in INVITATIONS:
                self.exercise("AG-2.open")

    def _check_flood(self, a: int, before: Mapping[int, Any], after: Mapping[int, Any]) -> None:
        radius = float(self.params["flood_radius"])
        for label, (x, y, _) in after.items():
            old = before.get(label)
            if old is not None and _dist((old[0], old[1]), (x, y)) <= 1e-9:
                continue  # not an insertion (KB-7: relabels and counts are not)
            if old is None and any(
                _dist((ox, oy), (x, y)) <= 1e-9 for ox, oy, _ in before.values()
            ):
                continue  # a relabel keeps the location
            self.exercise("KB-7.flood")
            for other, (ox, oy, oc) in after.items():
                if other != label and oc == 1 and _dist((ox, oy), (x, y)) <= radius:
                    self.violation(
                        "KB-7.flood",
                        a,
                        f"A{a} inserted label {label} at ({x:.2f}, {y:.2f}) and kept label "
                        f"{other} (count 1) {_dist((ox, oy), (x, y)):.2f} m away, within "
                        f"flood_radius {radius} m",
                    )

    def _world_kb(self, a: int, kb: Mapping[int, tuple[float, float, int]]) -> dict[int, Any]:
        return {lab: (*self.world.to_world(a, x, y), c) for lab, (x, y, c) in kb.items()}

    def _check_demonstration(
        self,
        a: int,
        view: StepView,
        convs: Mapping[str, Conv],
        before: Mapping[int, tuple[float, float, int]],
        after: Mapping[int, tuple[float, float, int]],
    ) -> None:
        for it in view.inbox:
            m = it.message
            if it.kind != "valid" or m is None:
                continue
            conv = convs.get(str(m["conv"]))
            if conv is None or m["sender"] != conv.peer or m["in_reply_to"] != conv.last_sent:
                continue
            if m["type"] == "THIS_IS_LOC" and conv.role == "observer":
                self._judge_observer(a, view, conv, m, before, after)
            if m["type"] in VERDICTS and conv.role == "demonstrator" and conv.state == "SHOWING":
                self._judge_demonstrator(a, conv, m, before, after)

    def _judge_observer(
        self,
        a: int,
        view: StepView,
        conv: Conv,
        m: dict[str, Any],
        before: Mapping[int, tuple[float, float, int]],
        after: Mapping[int, tuple[float, float, int]],
    ) -> None:
        reply = next(
            (s for s in view.sent if s["type"] in VERDICTS and s["conv"] == conv.conv_id), None
        )
        seen = self.last_seen.get(a, {}).get(conv.peer)
        if reply is None or seen is None:
            return
        label, c1 = int(m["body"]["label"]), int(m["body"]["refcount"])
        outcome = observer_outcome(dict(before), label, c1, seen[1], self.params)
        cases = [CASE_OF_TABLE_CASE[outcome.case]]
        if outcome.shadowed:
            cases.append("CR-2.nearer")
        if outcome.comparison == "tie":
            cases.append("CR-6.tie")
        for c in cases:
            self.exercise(c)
        problems = []
        got = {"type": reply["type"], **reply["body"]}
        if got != outcome.reply:
            problems.append(f"it replied {got}, the table says {outcome.reply}")
        diff = _kb_diff(after, outcome.kb, self.tolerance)
        if diff:
            problems.append(f"its groundings after: {diff}")
        if problems:
            text = (
                f"A{a} observed THIS_IS_LOC(label {label}, refcount {c1}) from A{conv.peer} "
                f"at P=({seen[1][0]:.2f}, {seen[1][1]:.2f}); {outcome.case}, c1 "
                f"{outcome.comparison}: row {outcome.row}; "
                + "; ".join(problems)
                + f"; its groundings before: {_kb_text(before)}"
            )
            for c in cases:
                self.violation(c, a, text)
        self._observed[conv.conv_id] = a

    def _judge_demonstrator(
        self,
        a: int,
        conv: Conv,
        m: dict[str, Any],
        before: Mapping[int, tuple[float, float, int]],
        after: Mapping[int, tuple[float, float, int]],
    ) -> None:
        if conv.shown is None or conv.shown_count is None:
            return
        label, c1 = conv.shown[0], conv.shown_count
        expected = demonstrator_outcome(dict(before), label, c1, m)
        if expected is None:
            return  # the observer's protocol error; the demonstrator ignores it
        self.exercise("CR-9.demonstrator")
        diff = _kb_diff(after, expected[0], self.tolerance)
        if diff:
            self.violation(
                "CR-9.demonstrator",
                a,
                f"A{a} showed label {label} (refcount {c1}) and got {m['type']} {m['body']}; "
                f"its groundings after: {diff}; before: {_kb_text(before)}",
            )
        if m["type"] == "LOC_FORGET" or not self.fault_free(conv.conv_id):
            return
        observer = self._observed.get(conv.conv_id)
        if observer is None:
            return
        shared = label if m["type"] == "LOC_LABELLED" else int(m["body"]["label"])
        self.exercise("CR-10.agree")
        mine = self._world_kb(a, after).get(shared)
        theirs = self._world_kb(observer, kb_from_listing(self.kb[observer])).get(shared)
        problem = _agreement_problem(mine, theirs, float(self.params["epsilon"]))
        if problem:
            self.violation(
                "CR-10.agree",
                a,
                f"after a fault-free demonstration of label {label} by A{a} to A{observer} "
                f"answered {m['type']} {m['body']}: label {shared} {problem} "
                f"(A{a}: {mine}, A{observer}: {theirs}, world coordinates)",
            )

    def _check_meeting(
        self,
        a: int,
        view: StepView,
        convs: Mapping[str, Conv],
        after: Mapping[int, tuple[float, float, int]],
    ) -> None:
        # (conversation, label, meeting place, whether the acceptance arrived in the step
        # in which the meeting timer expired: then AG-15 decides that it still counts)
        agreed: list[tuple[Conv, int, tuple[float, float] | None, bool]] = []
        for s in view.sent:
            conv = convs.get(str(s["conv"]))
            seen = self.last_seen.get(a, {}).get(conv.peer) if conv is not None else None
            if s["type"] == "LABEL_MEETING_ACCEPT" and conv is not None and seen is not None:
                here = ((view.pose[0] + seen[1][0]) / 2.0, (view.pose[1] + seen[1][1]) / 2.0)
                agreed.append((conv, int(s["body"]["label"]), here, False))
        for it in view.inbox:
            m = it.message
            if it.kind != "valid" or m is None or m["type"] != "LABEL_MEETING_ACCEPT":
                continue
            conv = convs.get(str(m["conv"]))
            if (
                conv is not None
                and m["sender"] == conv.peer
                and m["in_reply_to"] == conv.last_sent
                and conv.proposed
                and m["body"]["label"] == conv.proposed[-1]
            ):
                label = int(m["body"]["label"])
                late = conv.deadline is not None and view.t >= conv.deadline - 1e-9
                mid = self._proposal_mid.get((a, conv.conv_id, label))
                agreed.append((conv, label, mid, late))
        for conv, label, mid, late in agreed:
            if mid is None:
                continue  # LM-6: an agent that never perceived the peer grounds nothing
            case = "AG-15.order" if late else "LM-6.place"
            self.exercise(case)
            got = after.get(label)
            count = int(self.params["meeting_refcount"])
            if got is None or _dist((got[0], got[1]), mid) > self.tolerance or got[2] != count:
                why = (
                    " (the acceptance arrived in the step in which the meeting timer expired, "
                    "and a step's messages come before its timers)"
                    if late
                    else ""
                )
                self.violation(
                    case,
                    a,
                    f"A{a} agreed label {label} with A{conv.peer}: it must hold it at the "
                    f"midpoint ({mid[0]:.2f}, {mid[1]:.2f}) with refcount {count}; it holds "
                    f"{got}{why}",
                )
            first = self._meeting.get(conv.conv_id)
            if first is None:
                self._meeting[conv.conv_id] = (a, label)
                continue
            other, other_label = first
            if other == a or not self.fault_free(conv.conv_id):
                continue
            self.exercise("LM-6.agree")
            mine = self._world_kb(a, after).get(label)
            theirs = self._world_kb(other, kb_from_listing(self.kb[other])).get(other_label)
            problem = (
                f"A{other} agreed label {other_label}"
                if other_label != label
                else _agreement_problem(mine, theirs, float(self.params["epsilon"]))
            )
            if problem:
                self.violation(
                    "LM-6.agree",
                    a,
                    f"after a fault-free meeting of A{other} and A{a} on label {label}: "
                    f"{problem} (A{a}: {mine}, A{other}: {theirs}, world coordinates)",
                )

    def _check_goals(
        self,
        a: int,
        obs: Mapping[str, Any],
        sent: Sequence[dict[str, Any]],
        before: Mapping[int, tuple[float, float, int]],
        after: Mapping[int, tuple[float, float, int]],
    ) -> None:
        """GR-2/GR-3 against the goal marker perceived. The broadcast may come before or
        after the step's other work, so either knowledge base of the step may be its."""
        for kb in (before, after):
            problems = self._goal_problems(a, obs, sent, kb)
            if not problems:
                return
        for case, text in problems:
            self.violation(case, a, text)

    def _goal_problems(
        self,
        a: int,
        obs: Mapping[str, Any],
        sent: Sequence[dict[str, Any]],
        kb: Mapping[int, tuple[float, float, int]],
    ) -> list[tuple[str, str]]:
        out: list[tuple[str, str]] = []
        goals = [(float(mk["x"]), float(mk["y"])) for mk in obs["markers"] if mk["kind"] == "goal"]
        for m in sent:
            if m["type"] != "GOAL" or not goals:
                continue
            ref = m["body"]["ref"]
            g = goals[0]
            if ref["kind"] == "indexical":
                self.exercise("GR-2.indexical")
                if not kb:
                    continue
                nearest = min(kb, key=lambda lab: (_dist(kb[lab][:2], g), lab))
                if ref["label"] != nearest:
                    text = (
                        f"A{a} referred to the goal at ({g[0]:.2f}, {g[1]:.2f}) by label "
                        f"{ref['label']}; its grounding nearest the goal is {nearest}"
                    )
                    out.append(("GR-2.indexical", text))
                continue
            self.exercise("GR-3.symbolic")
            p1, p2 = kb.get(ref["p1"]), kb.get(ref["p2"])
            if p1 is None or p2 is None or ref["p1"] == ref["p2"]:
                text = (
                    f"A{a} sent a symbolic reference over labels {ref['p1']}, {ref['p2']} "
                    "it does not hold as two groundings"
                )
                out.append(("GR-3.symbolic", text))
                continue
            self.exercise("GR-4.pair")
            pair = _gr4_problem(kb, int(ref["p1"]), int(ref["p2"]), g, self.params)
            if pair:
                out.append(("GR-4.pair", f"A{a}'s symbolic reference {ref}: {pair}"))
            ux, uy = p2[0] - p1[0], p2[1] - p1[1]
            norm = math.hypot(ux, uy)
            ang = 2.0 * math.pi * float(ref["a"])
            c, s = math.cos(ang), math.sin(ang)
            dx, dy = (c * ux - s * uy) / norm, (s * ux + c * uy) / norm
            decoded = (p2[0] + float(ref["d"]) * norm * dx, p2[1] + float(ref["d"]) * norm * dy)
            if _dist(decoded, g) > self.tolerance:
                text = (
                    f"A{a}'s symbolic reference {ref} decodes with its own groundings to "
                    f"({decoded[0]:.2f}, {decoded[1]:.2f}), not the goal it saw at "
                    f"({g[0]:.2f}, {g[1]:.2f})"
                )
                out.append(("GR-3.symbolic", text))
        return out


# distances this close count as equal: an agent's may differ from the checker's in the
# last bits, and the tie rules then accept either choice
_TIE = 1e-9


def _gr4_problem(
    kb: Mapping[int, tuple[float, float, int]],
    p1: int,
    p2: int,
    goal: tuple[float, float],
    params: Mapping[str, float],
) -> str:
    """What is wrong with the pair (p1, p2) by GR-4 ("" when nothing): L2 the grounding
    nearest the goal (ties: the smaller label), L1 of those at least
    symbolic_min_separation from L2 the highest refcount (ties: the farther from L2,
    then the smaller label)."""
    sep = float(params["symbolic_min_separation"])
    near = min(_dist(kb[lab][:2], goal) for lab in kb)
    l2_ok = {lab for lab in kb if _dist(kb[lab][:2], goal) <= near + _TIE}
    l2_ok = {min(l2_ok), min(kb, key=lambda lab: (_dist(kb[lab][:2], goal), lab))}
    if p2 not in l2_ok:
        return (
            f"p2 must be the grounding nearest the goal, {sorted(l2_ok)} "
            f"({near:.2f} m), not {p2} ({_dist(kb[p2][:2], goal):.2f} m)"
        )
    at = kb[p2][:2]
    rivals = [
        (lab, kb[lab][2], _dist(kb[lab][:2], at))
        for lab in kb
        if lab != p2 and _dist(kb[lab][:2], at) >= sep - _TIE
    ]
    if not rivals:
        return ""  # the pair's separation is GR-3's and the decoding's concern
    top = max(c for _, c, _ in rivals)
    best = [(lab, d) for lab, c, d in rivals if c == top]
    far = max(d for _, d in best)
    ok = {min(lab for lab, d in best if d >= far - _TIE)}
    ok.add(min(best, key=lambda e: (-e[1], e[0]))[0])
    if p1 in ok:
        return ""
    mine = next(((c, d) for lab, c, d in rivals if lab == p1), None)
    where = (
        "less than symbolic_min_separation from p2"
        if mine is None
        else f"refcount {mine[0]}, {mine[1]:.2f} m from p2"
    )
    return (
        f"p1 must be {sorted(ok)} (of the groundings at least {sep:g} m from p2, the "
        f"highest refcount {top}, then the farther, then the smaller label), not {p1} "
        f"({where})"
    )


def _same_kb(a: Mapping[int, Any], b: Mapping[int, Any]) -> bool:
    return not _kb_diff(a, b, 1e-9)


def _kb_text(kb: Mapping[int, tuple[float, float, int]]) -> str:
    if not kb:
        return "{}"
    return (
        "{"
        + ", ".join(f"{k}: ({v[0]:.2f}, {v[1]:.2f}) x{v[2]}" for k, v in sorted(kb.items()))
        + "}"
    )


def _kb_diff(
    got: Mapping[int, tuple[float, float, int]],
    want: Mapping[int, tuple[float, float, int]],
    tolerance: float,
) -> str:
    """ "" when the two knowledge bases agree, else what differs."""
    problems = []
    for label in sorted(set(got) | set(want)):
        g, w = got.get(label), want.get(label)
        if g is None:
            problems.append(f"label {label} missing (expected at ({w[0]:.2f}, {w[1]:.2f}) x{w[2]})")  # type: ignore[index]
        elif w is None:
            problems.append(f"label {label} unexpected (at ({g[0]:.2f}, {g[1]:.2f}) x{g[2]})")
        elif _dist(g[:2], w[:2]) > tolerance or g[2] != w[2]:
            problems.append(
                f"label {label} at ({g[0]:.2f}, {g[1]:.2f}) x{g[2]}, expected "
                f"({w[0]:.2f}, {w[1]:.2f}) x{w[2]}"
            )
    return "; ".join(problems)


def _agreement_problem(mine: Any, theirs: Any, epsilon: float) -> str:
    if mine is None or theirs is None:
        return "is not held by both"
    if _dist(mine[:2], theirs[:2]) > epsilon:
        return f"is held {_dist(mine[:2], theirs[:2]):.2f} m apart, more than epsilon"
    if mine[2] != theirs[2]:
        return f"has refcounts {mine[2]} and {theirs[2]}"
    return ""
