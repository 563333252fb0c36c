"""The smoke check: can this agent be driven through the port at all?

`smoke(handle_factory)` starts one agent and walks it through every part of the port
once: the handshake, a few steps with minimal valid observations (one with a peer in
view, one carrying a malformed and an invalid message, which the agent must survive,
PORT-6), each test hook (PORT-11; `goal_understood`, PORT-15, for an agent of port
version 2), and shutdown. It checks the port, not the protocols: an agent that passes
can be handed to the conformance run.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from groundconformance.adapters import AgentHandle, HandleFactory
from groundconformance.errors import AdapterError
from groundconformance.exit_codes import EXIT_ADAPTER_ERROR, EXIT_OK

__all__ = ["SmokeCheck", "SmokeReport", "minimal_observation", "smoke"]


def minimal_observation(
    t: float,
    *,
    peers: list[dict[str, Any]] | None = None,
    messages: list[Any] | None = None,
    status: str = "idle",
) -> dict[str, Any]:
    """A valid observation at time `t`: the agent at its origin, nothing else in view."""
    return {
        "t": t,
        "pose": {"x": 0.0, "y": 0.0, "theta": 0.0},
        "peers": list(peers or []),
        "markers": [],
        "sonar": None,
        "messages": list(messages or []),
        "motion": {"status": status},
    }


@dataclass
class SmokeCheck:
    """One check of the smoke run: `status` is `ok`, `fail` or `skip`."""

    name: str
    status: str
    detail: str = ""

    def line(self) -> str:
        """The check as one report line."""
        return f"  {self.status.upper():5} {self.name:28} {self.detail}".rstrip()


@dataclass
class SmokeReport:
    """All checks of one smoke run, and the adapter error that ended it, if any."""

    checks: list[SmokeCheck] = field(default_factory=list)
    error: AdapterError | None = None

    @property
    def ok(self) -> bool:
        """True when every check passed."""
        return all(c.status == "ok" for c in self.checks) and self.error is None

    @property
    def exit_code(self) -> int:
        """0 when every check passed, 3 (adapter error) otherwise."""
        return EXIT_OK if self.ok else EXIT_ADAPTER_ERROR

    def render(self) -> str:
        """The report as text: one line per check, the error's details, the verdict."""
        return "\n".join([*(c.line() for c in self.checks), self.summary()])

    def summary(self) -> str:
        """What follows the check lines: the adapter error's details and the verdict."""
        lines = []
        if self.error is not None:
            lines.append("")
            lines.extend("  " + line for line in self.error.report().splitlines())
        verdict = "ok" if self.ok else "adapter error"
        lines.append(f"verdict: {verdict} (exit {self.exit_code})")
        return "\n".join(lines)


_PEER = 4242  # an id for the peer the smoke observation shows; not the agent's own


def smoke(
    handle_factory: HandleFactory,
    *,
    agent_id: int = 1,
    seed: int = 0,
    params: Mapping[str, Any] | None = None,
    steps: int = 3,
    emit: Callable[[str], None] | None = None,
) -> SmokeReport:
    """Run the smoke check against a fresh agent from `handle_factory`.

    `emit`, when given, receives each report line as soon as its check is done. The
    agent is always closed at the end.
    """
    report = SmokeReport()
    handle: AgentHandle | None = None

    def record(name: str, status: str, detail: str = "") -> None:
        check = SmokeCheck(name, status, detail)
        report.checks.append(check)
        if emit is not None:
            emit(check.line())

    def attempt(name: str, call: Callable[[AgentHandle], str]) -> None:
        if handle is None or handle.closed or report.error is not None:
            record(name, "skip", "the agent is no longer running")
            return
        try:
            record(name, "ok", call(handle))
        except AdapterError as exc:
            record(name, "fail", f"{exc.kind}: {exc.detail}")
            if handle.closed:
                report.error = exc

    try:
        handle = handle_factory(agent_id, seed, dict(params or {}))
        record("handshake", "ok", f"agent {handle.name!r}, port version {handle.port_version}")
    except AdapterError as exc:
        record("handshake", "fail", f"{exc.kind}: {exc.detail}")
        report.error = exc

    try:
        observations = [minimal_observation(0.0)]
        observations.append(minimal_observation(0.1, peers=[{"id": _PEER, "x": 2.0, "y": 0.5}]))
        observations.append(
            minimal_observation(0.2, messages=["{not json", {"v": 1, "type": "NO_SUCH_TYPE"}])
        )
        for i in range(max(steps, 0)):
            obs = (
                observations[i] if i < len(observations) else minimal_observation(round(0.1 * i, 6))
            )

            def do_step(h: AgentHandle, obs: dict[str, Any] = obs) -> str:
                action = h.step(obs)
                what = "plain"
                if obs["peers"]:
                    what = "peer in view"
                elif obs["messages"]:
                    what = "malformed inbox"
                motion = action["motion"]
                kind = "null" if motion is None else motion["kind"]
                return f"{what}: {len(action['messages'])} message(s), motion {kind}"

            attempt(f"step {i + 1}", do_step)

        def list_groundings(h: AgentHandle) -> str:
            return f"{len(h.hook({'hook': 'list_groundings'})['groundings'])} grounding(s)"

        made: dict[str, Any] = {}

        def create_grounding(h: AgentHandle) -> str:
            g = h.hook({"hook": "create_grounding", "x": 1.0, "y": 2.0})["grounding"]
            if g is None:
                return "made none"
            made.update(g)
            return f"label {g['label']} count {g['refcount']} at ({g['x']:.2f}, {g['y']:.2f})"

        def listed_after(h: AgentHandle) -> str:
            groundings = h.hook({"hook": "list_groundings"})["groundings"]
            if made and not any(g["label"] == made["label"] for g in groundings):
                raise AdapterError(f"the grounding made (label {made['label']}) is not listed")
            return f"{len(groundings)} grounding(s)"

        def initiate(h: AgentHandle) -> str:
            request = {"hook": "initiate", "protocol": "label_at_meeting", "peer": _PEER}
            result = h.hook(request)
            return "accepted" if result["accepted"] else "declined"

        attempt("hook list_groundings", list_groundings)
        attempt("hook create_grounding", create_grounding)
        attempt("hook list_groundings again", listed_after)
        def goal_understood(h: AgentHandle) -> str:
            result = h.hook({"hook": "goal_understood"})
            return f"understood a {result['kind']} reference" if result["understood"] else "none"

        attempt("hook initiate", initiate)
        if handle is not None and handle.port_version >= 2:
            attempt("hook goal_understood", goal_understood)

        if handle is None or report.error is not None:
            record("shutdown", "skip", "the agent is no longer running")
        else:
            handle.close()
            code = getattr(handle, "exit_code", None)
            if code is None or code == 0:
                record("shutdown", "ok", "exit status 0" if code == 0 else "closed")
            else:
                record("shutdown", "fail", f"exit status {code} after shutdown (expected 0)")
    finally:
        # Also when interrupted (Ctrl-C, SIGTERM): a subprocess agent runs in a
        # session of its own and would outlive the check.
        if handle is not None:
            handle.close()
    return report
