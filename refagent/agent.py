"""`ProtocolAgent`: the protocol core behind the agent port, with the trigger rules.

This is the reference agent at protocol level: it perceives peers and markers, opens
meetings and demonstrations by LM-1, LX-1 and AG-14, answers everything the protocols
ask, broadcasts the goal when it sees it (GR-1) and asks the host for intent-level
motion (stop, goto, follow, resume). It is what the conformance suite drives, in
process or over stdio (`python -m refagent.stdio`). The robot brain drives the same
core with its own behaviours.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .hooks import answer_hook
from .observation import check_observation
from .opening import OpeningPolicy
from .protocol import GroundingStore, ProtocolCore, ProtocolParams

__all__ = ["AgentConfigError", "ProtocolAgent", "make_protocol_agent"]

STRATEGIES = ("none", "label_at_meeting")
REFERENCES = ("indexical", "symbolic")
_CONFIG_KEYS = {"strategy", "reference", "protocol", "autonomous"}


class AgentConfigError(ValueError):
    """The agent's parameter object is wrong; the message names the key."""


class ProtocolAgent:
    """A protocol-level agent implementing the agent port (spec/port.md).

    The keys of `params`:
      strategy    "label_at_meeting" (default) opens meetings by LM-1; "none" never does
      reference   "indexical" (default) or "symbolic": how it broadcasts the goal
      protocol    overrides of spec/parameters.yaml, by name
      autonomous  True (default): open conversations by the triggers; False: only when
                  the `initiate` hook asks
    """

    name = "refagent.ProtocolAgent"
    port_version = 2  # PORT-16: it answers the goal_understood hook (PORT-15)

    def __init__(
        self, agent_id: int, rng: np.random.Generator, params: Mapping[str, Any] | None = None
    ) -> None:
        params = dict(params or {})
        unknown = set(params) - _CONFIG_KEYS
        if unknown:
            raise AgentConfigError(f"unknown agent parameter(s): {sorted(unknown)}")
        self.strategy = params.get("strategy", "label_at_meeting")
        if self.strategy not in STRATEGIES:
            raise AgentConfigError(f"strategy must be one of {STRATEGIES}, got {self.strategy!r}")
        self.reference = params.get("reference", "indexical")
        if self.reference not in REFERENCES:
            raise AgentConfigError(f"reference must be one of {REFERENCES}, got {self.reference!r}")
        self.autonomous = params.get("autonomous", True)
        if not isinstance(self.autonomous, bool):  # PORT-10: a boolean
            raise AgentConfigError(f"autonomous must be true or false, got {self.autonomous!r}")
        overrides = params.get("protocol", {})
        if not isinstance(overrides, Mapping):
            raise AgentConfigError("protocol must be an object of parameter overrides")
        try:
            protocol_params = ProtocolParams.from_mapping(overrides)
        except ValueError as exc:
            raise AgentConfigError(f"protocol: {exc}") from None
        self.agent_id = agent_id
        self.core = ProtocolCore(agent_id, rng, protocol_params)
        self.goal_broadcast = False
        self.opening = OpeningPolicy(meetings=self.strategy == "label_at_meeting")
        self.events: list[object] = []  # every core event, for traces and metrics

    @property
    def store(self) -> GroundingStore:
        return self.core.store

    # ---- the port ------------------------------------------------------------
    def step(self, obs: Mapping[str, Any]) -> dict[str, Any]:
        """One control step (PORT-2). Raises `ObservationError` for an observation it
        refuses (PORT-13), having changed nothing."""
        check_observation(obs, self.core.now)
        now = float(obs["t"])
        pose = obs["pose"]
        peers = {int(p["id"]): (float(p["x"]), float(p["y"])) for p in obs["peers"]}
        core = self.core
        core.observe(now, (pose["x"], pose["y"], pose["theta"]), peers)
        if obs["motion"]["status"] == "arrived":
            core.motion_arrived(now)
        for item in obs["messages"]:
            core.receive(item, now)
        core.handle_timers(now)
        self._see_goal(obs["markers"], now)
        self.opening.open(core, peers, now, self.autonomous)
        out = core.take_output()
        self.events.extend(out.events)
        self.opening.observe(out.events)
        return {
            "messages": [m.to_json() for m in out.messages],
            "motion": None if out.motion is None else out.motion.to_json(),
        }

    def hook(self, request: Mapping[str, Any]) -> dict[str, Any]:
        """A test hook (PORT-11, PORT-12, PORT-15). Raises ValueError for a request it
        cannot honour."""
        return answer_hook(self.core, self.opening, request, self._begin_iteration)

    def _begin_iteration(self) -> None:
        self.goal_broadcast = False

    # ---- decisions -------------------------------------------------------------
    def _see_goal(self, markers: list[Mapping[str, Any]], now: float) -> None:
        if self.goal_broadcast:
            return
        for marker in markers:
            if marker["kind"] == "goal":
                self.core.broadcast_goal((marker["x"], marker["y"]), self.reference, now)
                self.goal_broadcast = True
                return


def make_protocol_agent(
    agent_id: int, rng: np.random.Generator, params: Mapping[str, Any]
) -> ProtocolAgent:
    """The in-process factory of the agent port (PORT-10)."""
    return ProtocolAgent(agent_id, rng, params)
