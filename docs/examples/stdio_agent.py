"""A small, complete agent of the grounding protocols over stdio, standard library only.

Run it as a process and write NDJSON frames to its standard input (spec/port.md, stdio
binding); it answers each frame with one line on its standard output.

What it does, clause by clause:

- answers `init` with `ready`, `step` with `action`, hooks with `hook_result`, and any
  frame it cannot process with `error`; exits 0 on `shutdown` (stdio binding);
- validates every received message by hand and drops invalid ones (MSG-8, AG-8) and
  duplicates (AG-9);
- plays the responder of label-at-meeting (LM.R01..LM.R07): stops, proposes a fresh
  label, accepts a free label or proposes another, grounds the meeting place at the
  midpoint (LM-6), and gives up at the meeting timeout (LM-8);
- declines every demonstration offer (LX.O02: its task has priority, AG-5) and every
  invitation while it is busy or cooling down (AG-3, AG-5);
- never opens a conversation itself, so the `initiate` hook answers false, and keeps
  nothing about goals, so `begin_iteration` has nothing to forget;
- keeps its groundings for the test hooks (PORT-11) with the flooding guard (KB-7).
"""

from __future__ import annotations

import json
import math
import random
import re
import sys
from collections import deque
from typing import Any

PORT_VERSION = 1
DEFAULTS = {  # spec/parameters.yaml; an init frame may override them under "protocol"
    "label_min": 0,
    "label_max": 10000,
    "epsilon": 0.5,
    "flood_radius": 1.5,
    "meeting_refcount": 2,
    "meeting_timeout": 15.0,
    "cooldown": 30.0,
    "duplicate_window": 256,
}
ENVELOPE = {"v", "type", "sender", "receiver", "conv", "msg_id", "in_reply_to", "body"}
BODIES = {  # message type -> the fields of its body (all integers here, except GOAL)
    "LABEL_MEETING_START": set(),
    "LABEL_MEETING_DECLINE": set(),
    "LABEL_MEETING_LOC_NAME": {"label"},
    "LABEL_MEETING_ACCEPT": {"label"},
    "DEMO_LOC": set(),
    "WILL_FOLLOW": set(),
    "DEMO_DECLINE": set(),
    "THIS_IS_LOC": {"label", "refcount"},
    "LOC_LABELLED": {"label"},
    "LOC_OVERRIDE": {"label", "refcount"},
    "LOC_FORGET": {"label"},
    "GOAL": {"ref"},
}
CONV_RE = re.compile(r"^[A-Za-z0-9._:-]{1,64}$")


def is_int(value: Any, low: int, high: int) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and low <= value <= high


class Agent:
    def __init__(self, agent_id: int, seed: int, params: dict[str, Any]) -> None:
        self.id = agent_id
        self.rng = random.Random(seed)  # every random draw comes from the seed (PORT-10)
        self.p = {**DEFAULTS, **params.get("protocol", {})}
        self.groundings: dict[int, list[float]] = {}  # label -> [x, y, refcount]
        self.conversation: dict[str, Any] | None = None
        self.cooldown_until = -math.inf
        self.seen: dict[int, deque[int]] = {}  # sender -> recent msg_ids (AG-9)
        self.next_msg_id: int | None = None
        self.position = (0.0, 0.0)
        self.last_seen: dict[int, tuple[float, float]] = {}  # peer -> latest perception

    # ---- the knowledge base (KB-*) ---------------------------------------------
    def at(self, x: float, y: float) -> int | None:
        """The label of the grounding at a place (KB-5), or None."""
        near = [
            (math.dist((g[0], g[1]), (x, y)), label)
            for label, g in self.groundings.items()
            if math.dist((g[0], g[1]), (x, y)) <= self.p["epsilon"]
        ]
        return min(near)[1] if near else None

    def insert(self, label: int, x: float, y: float, count: int) -> None:
        """Insert a grounding and apply the flooding guard (KB-2, KB-7)."""
        self.groundings.pop(label, None)
        for other, g in list(self.groundings.items()):
            if g[2] == 1 and math.dist((g[0], g[1]), (x, y)) <= self.p["flood_radius"]:
                del self.groundings[other]
        self.groundings[label] = [x, y, count]

    def fresh_label(self, reserved: set[int]) -> int | None:
        """A label neither held nor reserved, drawn uniformly (KB-3); None when every
        label of the range is held or reserved."""
        low, high = self.p["label_min"], self.p["label_max"]
        taken = {label for label in set(self.groundings) | reserved if low <= label <= high}
        if len(taken) > high - low:
            return None
        while True:
            label = self.rng.randint(self.p["label_min"], self.p["label_max"])
            if label not in self.groundings and label not in reserved:
                return label

    def grounding_json(self, label: int) -> dict[str, Any]:
        x, y, count = self.groundings[label]
        return {"label": label, "x": x, "y": y, "refcount": int(count)}

    # ---- messages -----------------------------------------------------------------
    def valid(self, item: Any) -> bool:
        """A hand-written check of the message schema (MSG-1..MSG-8)."""
        if not isinstance(item, dict) or set(item) != ENVELOPE:
            return False
        body, kind = item["body"], item["type"]
        if item["v"] != 1 or kind not in BODIES or not isinstance(body, dict):
            return False
        if not is_int(item["sender"], 0, 2**31 - 1) or not is_int(item["msg_id"], 0, 2**53 - 1):
            return False
        if item["sender"] == self.id:
            return False  # AG-8: no message of ours comes back to us
        if item["receiver"] != ("*" if kind == "GOAL" else self.id):
            return False  # addressed to another agent, or a misaddressed broadcast
        if not isinstance(item["conv"], str) or not CONV_RE.match(item["conv"]):
            return False
        reply = item["in_reply_to"]
        if reply is not None and not is_int(reply, 0, 2**53 - 1):
            return False
        if set(body) != BODIES[kind]:
            return False
        if kind == "GOAL":
            return isinstance(body["ref"], dict)  # we never decode it, so shape is enough
        ok = all(is_int(body[f], 1, 2**31 - 1) for f in body if f == "refcount")
        return ok and all(is_int(body[f], 0, 10000) for f in body if f == "label")

    def reply(self, to: dict[str, Any], kind: str, body: dict[str, Any]) -> dict[str, Any]:
        assert self.next_msg_id is not None
        msg_id, self.next_msg_id = self.next_msg_id, self.next_msg_id + 1
        return {
            "v": 1,
            "type": kind,
            "sender": self.id,
            "receiver": to["sender"],
            "conv": to["conv"],
            "msg_id": msg_id,
            "in_reply_to": to["msg_id"],
            "body": body,
        }

    # ---- one step (PORT-2) --------------------------------------------------------
    def step(self, obs: dict[str, Any]) -> dict[str, Any]:
        now = float(obs["t"])
        if self.next_msg_id is None:  # msg_ids grow across restarts too (MSG-5)
            self.next_msg_id = int(now * 1000) * 1000
        self.position = (obs["pose"]["x"], obs["pose"]["y"])
        for peer in obs["peers"]:
            self.last_seen[peer["id"]] = (peer["x"], peer["y"])
        out: list[dict[str, Any]] = []
        motion: dict[str, Any] | None = None
        for item in obs["messages"]:
            if not self.valid(item):
                continue  # AG-8: no change of state, nothing sent
            seen = self.seen.setdefault(item["sender"], deque(maxlen=self.p["duplicate_window"]))
            if item["msg_id"] in seen:
                continue  # AG-9
            seen.append(item["msg_id"])
            motion = self.receive(item, now, out) or motion
        conv = self.conversation
        if conv is not None and now - conv["started"] >= self.p["meeting_timeout"]:
            motion = self.end(now)  # LM.R06: nothing grounded
        return {"messages": out, "motion": motion}

    def receive(
        self, msg: dict[str, Any], now: float, out: list[dict[str, Any]]
    ) -> dict[str, Any] | None:
        """Handle one valid message; returns a new motion request, if any."""
        kind, conv = msg["type"], self.conversation
        if kind in ("LABEL_MEETING_START", "DEMO_LOC"):
            busy = conv is not None or now < self.cooldown_until or kind == "DEMO_LOC"
            if busy:  # LM.R02, LX.O02, AG-3
                refusal = "DEMO_DECLINE" if kind == "DEMO_LOC" else "LABEL_MEETING_DECLINE"
                out.append(self.reply(msg, refusal, {}))
                return None
            label = self.fresh_label(set())  # LM.R01
            if label is None:  # no fresh label left: unavailable (KB-3, LM.R02)
                out.append(self.reply(msg, "LABEL_MEETING_DECLINE", {}))
                return None
            sent = self.reply(msg, "LABEL_MEETING_LOC_NAME", {"label": label})
            self.conversation = {
                "peer": msg["sender"],
                "conv": msg["conv"],
                "last_sent": sent["msg_id"],
                "proposal": label,
                "reserved": {label},
                "started": now,
            }
            out.append(sent)
            return {"kind": "stop"}
        routed = (  # AG-7: only the held conversation's next message counts
            conv is not None
            and msg["sender"] == conv["peer"]
            and msg["conv"] == conv["conv"]
            and msg["in_reply_to"] == conv["last_sent"]
        )
        if not routed or conv is None:
            return None  # late, stray, or a goal broadcast we do not act on
        label = msg["body"].get("label")
        if kind == "LABEL_MEETING_ACCEPT" and label == conv["proposal"]:
            self.ground_meeting_place(label)  # LM.R03
            return self.end(now)
        if kind == "LABEL_MEETING_LOC_NAME":
            if label not in self.groundings and label not in conv["reserved"]:
                out.append(self.reply(msg, "LABEL_MEETING_ACCEPT", {"label": label}))
                self.ground_meeting_place(label)  # LM.R04
                return self.end(now)
            mine = self.fresh_label(conv["reserved"] | {label})  # LM.R05
            if mine is None:  # nothing left to counter-propose: abort (KB-3, LM.R07)
                return self.end(now)
            sent = self.reply(msg, "LABEL_MEETING_LOC_NAME", {"label": mine})
            conv.update(last_sent=sent["msg_id"], proposal=mine)
            conv["reserved"].add(mine)
            out.append(sent)
        return None  # anything else is the peer's protocol error: ignored (AG-10)

    def ground_meeting_place(self, label: int) -> None:
        assert self.conversation is not None
        peer = self.last_seen.get(self.conversation["peer"])
        if peer is None:
            return  # never perceived the peer: ground nothing (LM-6)
        x = (self.position[0] + peer[0]) / 2
        y = (self.position[1] + peer[1]) / 2
        self.insert(label, x, y, self.p["meeting_refcount"])

    def end(self, now: float) -> dict[str, Any]:
        """End the conversation after the peer engaged: cool down (AG-5), resume."""
        self.conversation = None
        self.cooldown_until = now + self.p["cooldown"]
        return {"kind": "resume"}

    # ---- test hooks (PORT-11) -----------------------------------------------------
    def hook(self, frame: dict[str, Any]) -> dict[str, Any]:
        name = frame.get("hook")
        if name == "list_groundings":
            return {"groundings": [self.grounding_json(label) for label in sorted(self.groundings)]}
        if name == "create_grounding":
            x, y = float(frame["x"]), float(frame["y"])
            count = int(frame.get("refcount", 1))
            if "label" in frame:
                if frame["label"] in self.groundings:
                    raise ValueError(f"label {frame['label']} is already grounded")
                label = int(frame["label"])
                self.insert(label, x, y, count)
            else:
                existing = self.at(x, y)  # KB-6: an existing grounding stands
                made = existing if existing is not None else self.fresh_label(set())
                if made is None:
                    raise ValueError("every label is in use (KB-3)")
                label = made
                if existing is None:
                    self.insert(label, x, y, 1)
                if "refcount" in frame:
                    self.groundings[label][2] = count
            return {"grounding": self.grounding_json(label)}
        if name == "initiate":
            return {"accepted": False}  # this agent never opens a conversation
        if name == "begin_iteration":
            return {}  # a new task (PORT-12): it keeps no goal to forget
        raise ValueError(f"unknown hook {name!r}")


def main() -> int:
    agent: Agent | None = None
    for line in sys.stdin:
        if not line.strip():
            continue
        try:
            frame = json.loads(line)
            kind = frame.get("port") if isinstance(frame, dict) else None
            if kind == "shutdown":
                return 0
            if kind == "init":
                if frame["port_version"] != PORT_VERSION:
                    raise ValueError(f"port_version {frame['port_version']} is not supported")
                agent = Agent(frame["agent_id"], frame["seed"], frame["params"])
                answer = {"port": "ready", "port_version": PORT_VERSION, "name": "stdio_agent"}
            elif agent is None:
                raise ValueError("the first frame must be init")
            elif kind == "step":
                answer = {"port": "action", "action": agent.step(frame["obs"])}
            elif kind == "hook":
                answer = {"port": "hook_result", **agent.hook(frame)}
            else:
                raise ValueError(f"unknown frame {kind!r}")
        except Exception as exc:  # answer every frame, even one we cannot process
            answer = {"port": "error", "error": f"{type(exc).__name__}: {exc}"}
        print(json.dumps(answer), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
