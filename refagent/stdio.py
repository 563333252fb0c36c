"""Run the reference protocol agent over NDJSON on stdin/stdout (spec/port.md, stdio
binding): `python -m refagent.stdio` (or the console script `groundcomm-stdio-agent`).

One JSON object per line in, exactly one per line out. Diagnostics go to stderr. The
command takes no arguments but `--help` and `--version`, which print and exit without
reading stdin. The agent speaks port version 2 (PORT-16), or version 1 to a host that
offers only that. `reset` (PORT-14) replaces the agent by a new one, so that a host can
reuse the process.
"""

from __future__ import annotations

import argparse
import json
import sys
import traceback
from collections.abc import Mapping, Sequence
from typing import IO, Any

import numpy as np

from groundspec.version import add_version_option, command_name, version

from .agent import ProtocolAgent

__all__ = ["main", "serve"]

PORT_VERSIONS = (1, 2)
"""The port versions this agent speaks (PORT-16); version 2 adds goal_understood."""


def choose_port_version(frame: Mapping[str, Any]) -> int:
    """The version to answer an `init` with (PORT-16): the highest of the host's
    `port_versions` that this agent speaks (`port_version` alone when the frame has no
    `port_versions`). ValueError when it speaks none of them."""
    offered = frame.get("port_versions", [frame.get("port_version")])
    if not isinstance(offered, list):
        raise ValueError(f"port_versions must be a list, got {offered!r}")
    usable = [v for v in offered if v in PORT_VERSIONS and not isinstance(v, bool)]
    if not usable:
        raise ValueError(f"none of the port versions {offered!r} is supported")
    return int(max(usable))


def _answer(out: IO[str], frame: Mapping[str, Any]) -> None:
    out.write(json.dumps(frame, separators=(",", ":")) + "\n")
    out.flush()


def _no_constant(name: str) -> Any:
    """Python's json module reads NaN and Infinity, which JSON does not have (PORT-13)."""
    raise ValueError(f"{name} is not a JSON number")


def serve(inp: IO[str], out: IO[str], err: IO[str]) -> int:
    """Serve one agent session; returns the process exit status."""
    agent: ProtocolAgent | None = None
    port_version = PORT_VERSIONS[0]
    for line in inp:
        if not line.strip():
            continue
        try:
            frame = json.loads(line, parse_constant=_no_constant)
            if not isinstance(frame, dict):
                raise ValueError("a frame must be a JSON object")
            kind = frame.get("port")
            if kind == "shutdown":
                return 0
            if kind in ("init", "reset"):
                # reset (PORT-14) starts a new agent in this process: exactly what a new
                # process given init would be, since the agent holds all its state.
                if kind == "init":
                    port_version = choose_port_version(frame)
                if kind == "reset" and agent is None:
                    raise ValueError("reset before init")
                agent = ProtocolAgent(
                    int(frame["agent_id"]),
                    np.random.default_rng(int(frame["seed"])),
                    frame.get("params", {}),
                )
                _answer(
                    out,
                    {
                        "port": "ready",
                        "port_version": port_version,  # a reset keeps init's
                        "name": agent.name,
                        "version": version(),
                    },
                )
            elif agent is None:
                raise ValueError("the first frame must be init")
            elif kind == "step":
                _answer(out, {"port": "action", "action": agent.step(frame["obs"])})
            elif kind == "hook":
                request = {k: v for k, v in frame.items() if k != "port"}
                if request.get("hook") == "goal_understood" and port_version < 2:
                    raise ValueError("goal_understood is a hook of port version 2")
                _answer(out, {"port": "hook_result", **agent.hook(request)})
            else:
                raise ValueError(f"unknown frame {kind!r}")
        except Exception as exc:  # an agent answers every frame, even one it cannot process
            traceback.print_exc(file=err)
            _answer(out, {"port": "error", "error": f"{type(exc).__name__}: {exc}"})
    return 0


def main(argv: Sequence[str] | None = None) -> None:
    """Parse the command line (only `--help` and `--version`), then serve stdin."""
    parser = argparse.ArgumentParser(
        prog=command_name("python -m refagent.stdio"),
        description="Serve the reference protocol agent (refagent.ProtocolAgent) over "
        "NDJSON on stdin and stdout, one frame per line (spec/port.md, stdio binding). "
        "Diagnostics go to stderr.",
    )
    add_version_option(parser)
    parser.parse_args(argv)
    sys.exit(serve(sys.stdin, sys.stdout, sys.stderr))


if __name__ == "__main__":
    main()
