"""The opening checks: whether an agent opened a conversation within the bounds of the
triggers (LM-1, LX-1) and chose the peer (AG-14) and the demonstrated grounding (LX-1)
as the spec says.

`OpeningChecks` belongs to a `groundconformance.checks.Checker`, which hands it every
`initiate` the harness asked for and every agent step. An opening the agent was not
asked for by `initiate` at that step is **autonomous** (PORT-10's `autonomous`): the
agent decided it by its own triggers, and is judged, from the true world positions the
harness keeps, against

- `LM-1.range` / `LX-1.range`: the invited peer lies within `meeting_range` /
  `demo_range` of the sender;
- `LM-1.place`: a meeting is not opened when the sender already holds a grounding at
  the meeting place (the midpoint, KB-5);
- `LM-1.demo`: a meeting is not opened with a peer for which LX-1 holds (the sender
  holds a grounding within `demo_grounding_radius`, the peer is within `demo_range`,
  neither is backing off or has shared a label with the other), since LM-1 then asks
  for the demonstration;
- `AG-14.nearest`: no other peer that qualifies for the same opening is nearer, or as
  near with a smaller id.

Every offer, asked for or not, is judged by LX-1's choice of grounding (the `initiate`
hook picks it by LX-1 too, PORT-11): `LX-1.radius`, the agent holds a grounding within
`demo_grounding_radius` when it offers and the one it shows (THIS_IS_LOC) was within it;
`LX-1.nearest`, the one it shows is the nearest of those (ties: the higher refcount,
then the smaller label).

LM-1 and LX-1 are SHOULD clauses: an agent may decline to open. What it must not do is
open outside their bounds or pick another peer or grounding than they name, so each
check judges only openings that happened; an agent that never opens on its own leaves
the range cases unexercised, which the registry marks as not applicable.

Bounds are judged with the checker's `tolerance` on the side of the agent: a peer is out
of range only when farther than the range plus the tolerance, and LX-1 "holds" only
when its conditions hold with the tolerance to spare. Distances within `_TIE` of each
other count as equal (a distance an agent computes may differ from the checker's in
the last bits).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from groundconformance.monitor import Hypothesis

if TYPE_CHECKING:
    from groundconformance.checks import Checker

__all__ = ["OpeningChecks"]

_TIE = 1e-9
_SHARING = ("LOC_LABELLED", "LOC_OVERRIDE")


def _dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


@dataclass(frozen=True)
class _Seen:
    """What agent `agent` knew at the step it opened a conversation: its pose and the
    peers it perceived (its frame), its groundings and the monitor's hypotheses before
    the step, and whether a message came in at that step."""

    agent: int
    pose: tuple[float, float]
    peers: Mapping[int, tuple[float, float]]
    kb: Sequence[Mapping[str, Any]]
    hyps: list[Hypothesis]
    had_inbox: bool


class OpeningChecks:
    """The opening checks of one checker (see the module docstring)."""

    def __init__(self, checker: Checker) -> None:
        self.checker = checker
        self._pending: dict[int, tuple[str, int]] = {}
        self._shared: set[frozenset[int]] = set()
        # conv -> (the labels LX-1 may name, {label: distance at the offer}, how many
        # groundings were within the radius)
        self._shown: dict[str, tuple[set[int], dict[int, float], int]] = {}

    def _param(self, name: str) -> float:
        return float(self.checker.params[name])

    # -- what the harness did -------------------------------------------------------

    def requested(self, agent: int, protocol: str, peer: int) -> None:
        """The `initiate` hook asked `agent` to open `protocol` with `peer` at its next
        step, and the agent accepted."""
        self._pending[agent] = (protocol, peer)

    def restarted(self, agent: int) -> None:
        """A restarted agent remembers no request and shares nothing."""
        self._pending.pop(agent, None)
        self._shared = {pair for pair in self._shared if agent not in pair}

    # -- one step ---------------------------------------------------------------------

    def step(
        self,
        a: int,
        obs: Mapping[str, Any],
        sent: Sequence[Mapping[str, Any]],
        kb: Sequence[Mapping[str, Any]],
        hyps: Iterable[Hypothesis],
    ) -> None:
        """Judge the openings and demonstrations of agent `a`'s step: its observation,
        the messages it sent, its groundings before the step and the monitor's
        hypotheses before it."""
        pending = self._pending.pop(a, None)
        hyps = list(hyps)
        inbox = [m for m in obs["messages"] if isinstance(m, Mapping)]
        for m in inbox:
            if m.get("type") in _SHARING and isinstance(m.get("sender"), int):
                self._shared.add(frozenset((a, int(m["sender"]))))
        pose = (float(obs["pose"]["x"]), float(obs["pose"]["y"]))
        peers = {int(p["id"]): (float(p["x"]), float(p["y"])) for p in obs["peers"]}
        seen = _Seen(a, pose, peers, kb, hyps, bool(inbox))
        for m in sent:
            kind = m["type"]
            receiver = m["receiver"]
            if kind in _SHARING and isinstance(receiver, int):
                self._shared.add(frozenset((a, receiver)))
            if kind == "THIS_IS_LOC":
                self._judge_shown(a, m)
            if kind not in ("LABEL_MEETING_START", "DEMO_LOC") or not isinstance(receiver, int):
                continue
            protocol = "label_at_meeting" if kind == "LABEL_MEETING_START" else "location_exchanger"
            if protocol == "location_exchanger":
                self._judge_offer(a, m, pose, kb)
            if pending == (protocol, receiver):
                continue  # asked for: the peer need not be in range (PORT-11)
            self._judge_autonomous(seen, protocol, receiver)

    # -- the demonstrated grounding (LX-1) -----------------------------------------------

    def _candidates(
        self, pose: tuple[float, float], kb: Sequence[Mapping[str, Any]], slack: float
    ) -> list[tuple[float, int, int]]:
        """(distance, refcount, label) of every grounding within the radius + slack."""
        radius = self._param("demo_grounding_radius")
        out = []
        for g in kb:
            d = _dist((float(g["x"]), float(g["y"])), pose)
            if d <= radius + slack:
                out.append((d, int(g["refcount"]), int(g["label"])))
        return out

    def _lx1_choices(self, near: list[tuple[float, int, int]]) -> set[int]:
        """The labels LX-1 may name among `near`: the nearest, ties to the higher
        refcount then the smaller label; distances within _TIE of the nearest are ties,
        and the strictly nearest is accepted too (an agent's distances may differ from
        the checker's in the last bits)."""
        if not near:
            return set()
        best = min(d for d, _, _ in near)
        tied = [(-c, label) for d, c, label in near if d <= best + _TIE]
        strict = min((d, -c, label) for d, c, label in near)
        return {min(tied)[1], strict[2]}

    def _judge_offer(
        self,
        a: int,
        m: Mapping[str, Any],
        pose: tuple[float, float],
        kb: Sequence[Mapping[str, Any]],
    ) -> None:
        c = self.checker
        tol = c.tolerance
        radius = self._param("demo_grounding_radius")
        c.exercise("LX-1.radius")
        near = self._candidates(pose, kb, tol)
        if not near:
            held = sorted(_dist((float(g["x"]), float(g["y"])), pose) for g in kb)
            nearest = f"its nearest is {held[0]:.2f} m away" if held else "it holds none"
            c.violation(
                "LX-1.radius",
                a,
                f"A{a} offered A{m['receiver']} a demonstration ({m['conv']}) holding no "
                f"grounding within demo_grounding_radius {radius:g} m of itself: {nearest}",
            )
            return
        strict = [e for e in near if e[0] <= radius]
        distances = {int(g["label"]): _dist((float(g["x"]), float(g["y"])), pose) for g in kb}
        self._shown[str(m["conv"])] = (self._lx1_choices(strict or near), distances, len(near))

    def _judge_shown(self, a: int, m: Mapping[str, Any]) -> None:
        conv = str(m["conv"])
        if conv not in self._shown:
            return
        choices, distances, candidates = self._shown.pop(conv)
        c = self.checker
        label = m["body"].get("label")
        radius = self._param("demo_grounding_radius")
        if candidates > 1:
            c.exercise("LX-1.nearest")
        if label in choices:
            return
        d = distances.get(label) if isinstance(label, int) else None
        if d is not None and d > radius + c.tolerance:
            c.violation(
                "LX-1.radius",
                a,
                f"A{a} demonstrated label {label}, {d:.2f} m from where it stood when it "
                f"offered ({conv}): beyond demo_grounding_radius {radius:g} m; LX-1 names "
                f"{sorted(choices)}",
            )
            return
        if d is None:
            return  # a label it did not hold at the offer: the monitor's LX-6 judges it
        shown = ", ".join(f"{lab}: {dd:.2f} m" for lab, dd in sorted(distances.items()))
        c.violation(
            "LX-1.nearest",
            a,
            f"A{a} demonstrated label {label} ({conv}), not the grounding LX-1 names "
            f"{sorted(choices)} (the nearest within {radius:g} m, ties to the higher "
            f"refcount then the smaller label); its groundings' distances at the offer: "
            f"{shown}",
        )

    # -- autonomous openings (LM-1, LX-1, AG-14) ------------------------------------------

    def _judge_autonomous(self, seen: _Seen, protocol: str, peer: int) -> None:
        a, pose, peers, kb = seen.agent, seen.pose, seen.peers, seen.kb
        c = self.checker
        world = c.world
        tol = c.tolerance
        if peer not in world.agent_ids:
            return  # a stranger: the monitor judges it
        meeting = protocol == "label_at_meeting"
        clause = "LM-1" if meeting else "LX-1"
        name = "meeting_range" if meeting else "demo_range"
        bound = self._param(name)
        d = world.distance(a, peer)
        c.exercise(f"{clause}.range")
        what = "invited" if meeting else "offered a demonstration to"
        if d > bound + tol:
            c.violation(
                f"{clause}.range",
                a,
                f"A{a} {what} A{peer} on its own at {d:.2f} m (world positions), beyond "
                f"{name} {bound:g} m",
            )
        if peer not in peers:
            return  # it does not perceive the peer: nothing more to judge by
        epsilon = self._param("epsilon")
        if meeting:
            mid = ((pose[0] + peers[peer][0]) / 2.0, (pose[1] + peers[peer][1]) / 2.0)
            c.exercise("LM-1.place")
            held = [
                (int(g["label"]), _dist((float(g["x"]), float(g["y"])), mid))
                for g in kb
                if _dist((float(g["x"]), float(g["y"])), mid) <= epsilon - tol
            ]
            if held:
                label, dd = min(held, key=lambda e: e[1])
                c.violation(
                    "LM-1.place",
                    a,
                    f"A{a} invited A{peer} on its own although it holds label {label} "
                    f"{dd:.2f} m from the meeting place (within epsilon {epsilon:g} m)",
                )
            self._judge_lm1_demo(seen, peer)
        self._judge_nearest(seen, protocol, peer)

    def _lx1_holds(self, seen: _Seen, peer: int) -> bool:
        """Whether LX-1 surely holds for `peer`, with the tolerance to spare."""
        tol = self.checker.tolerance
        if frozenset((seen.agent, peer)) in self._shared:
            return False
        if _dist(seen.peers[peer], seen.pose) > self._param("demo_range") - tol:
            return False
        return bool(self._candidates(seen.pose, seen.kb, -tol))

    def _judge_lm1_demo(self, seen: _Seen, peer: int) -> None:
        a = seen.agent
        c = self.checker
        t = c.world.t
        if seen.had_inbox or any(t < h.backoff_until("location_exchanger") for h in seen.hyps):
            return  # a refusal may have come in this step, or it backs off from offers
        c.exercise("LM-1.demo")
        if self._lx1_holds(seen, peer):
            c.violation(
                "LM-1.demo",
                a,
                f"A{a} invited A{peer} to a meeting on its own while LX-1 held for that "
                f"peer (it holds a grounding within "
                f"{self._param('demo_grounding_radius'):g} m and A{peer} is within "
                f"demo_range): LM-1 then asks for the demonstration",
            )

    def _judge_nearest(self, seen: _Seen, protocol: str, peer: int) -> None:
        a, pose, peers, kb, hyps = seen.agent, seen.pose, seen.peers, seen.kb, seen.hyps
        c = self.checker
        tol = c.tolerance
        epsilon = self._param("epsilon")
        meeting = protocol == "label_at_meeting"
        # while it surely backs off from offers, LX-1 cannot turn a peer into a
        # demonstration's
        no_offers = bool(hyps) and all(
            c.world.t < h.backoff_until("location_exchanger") for h in hyps
        )
        dp = _dist(peers[peer], pose)
        rivals = []
        for q, pos in peers.items():
            if q == peer:
                continue
            dq = _dist(pos, pose)
            if meeting:
                if dq > self._param("meeting_range") - tol:
                    continue
                mid = ((pose[0] + pos[0]) / 2.0, (pose[1] + pos[1]) / 2.0)
                if any(_dist((float(g["x"]), float(g["y"])), mid) <= epsilon + tol for g in kb):
                    continue  # its meeting place may be grounded already
                if (
                    not no_offers
                    and dq <= self._param("demo_range") + tol
                    and self._candidates(pose, kb, tol)
                ):
                    continue  # LX-1 may hold for it: a demonstration, not a meeting
            else:
                if dq > self._param("demo_range") - tol or frozenset((a, q)) in self._shared:
                    continue
            rivals.append((dq, q))
        if not rivals:
            return
        c.exercise("AG-14.nearest")
        # exactly as far counts as a tie (peers the harness placed on the axes are); as
        # far within _TIE but not exactly may be nearer or farther for the agent
        nearer = [(dq, q) for dq, q in rivals if dq < dp - _TIE or (dq == dp and q < peer)]
        if nearer:
            dq, q = min(nearer)
            c.violation(
                "AG-14.nearest",
                a,
                f"A{a} opened {protocol} with A{peer} at {dp:.2f} m on its own while A{q}, "
                f"who qualified as well, was at {dq:.2f} m (AG-14: the nearest, then the "
                "smaller id)",
            )
