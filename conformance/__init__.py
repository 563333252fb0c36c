"""Conformance suite: checks any agent against the grounding protocols' spec.

The suite drives agents through the agent port (spec/port.md), in process or as a
subprocess speaking NDJSON, inside an abstract harness world in virtual time, and
records a message trace of everything that happens. It reads spec/ through
`groundspec` only and never imports the reference agent.
"""

from conformance.adapters import (
    AgentFactory,
    AgentHandle,
    HandleFactory,
    InProcessHandle,
    PortAgent,
    in_process,
    load_factory,
)
from conformance.errors import (
    AdapterError,
    AgentCrashed,
    AgentErrorFrame,
    AgentGarbage,
    AgentHung,
    AgentLineTooLong,
    AgentNotJson,
    AgentSchemaInvalid,
    AgentWrongFrame,
    HandshakeError,
)
from conformance.exit_codes import (
    EXIT_ADAPTER_ERROR,
    EXIT_INCONCLUSIVE,
    EXIT_OK,
    EXIT_USAGE,
    EXIT_VIOLATION,
)
from conformance.harness import Frame, HarnessWorld, InFlight, WorldGrounding
from conformance.schemas import (
    cached_port_problems,
    frame_problems,
    hook_result_problems,
    message_problems,
    port_problems,
)
from conformance.smoke import SmokeCheck, SmokeReport, minimal_observation, smoke
from conformance.stdio import SubprocessHandle, subprocess_factory
from conformance.trace import Trace, TraceEvent, describe_message

__all__ = [
    "EXIT_ADAPTER_ERROR",
    "EXIT_INCONCLUSIVE",
    "EXIT_OK",
    "EXIT_USAGE",
    "EXIT_VIOLATION",
    "AdapterError",
    "AgentCrashed",
    "AgentErrorFrame",
    "AgentFactory",
    "AgentGarbage",
    "AgentHandle",
    "AgentHung",
    "AgentLineTooLong",
    "AgentNotJson",
    "AgentSchemaInvalid",
    "AgentWrongFrame",
    "Frame",
    "HandleFactory",
    "HandshakeError",
    "HarnessWorld",
    "InFlight",
    "InProcessHandle",
    "PortAgent",
    "SmokeCheck",
    "SmokeReport",
    "SubprocessHandle",
    "Trace",
    "TraceEvent",
    "WorldGrounding",
    "cached_port_problems",
    "describe_message",
    "frame_problems",
    "hook_result_problems",
    "in_process",
    "load_factory",
    "message_problems",
    "minimal_observation",
    "port_problems",
    "smoke",
    "subprocess_factory",
]
