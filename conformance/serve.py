"""Serve a Python agent over the stdio binding: `python -m groundconformance.serve module:callable`.

This is the agent side of the NDJSON binding (spec/port.md), for any in-process agent
factory `factory(agent_id, rng, params)`: it answers `init` (and `reset`, PORT-14,
which makes a new agent in the same process) with `ready`, naming the port version
the agent object declares (its `port_version` attribute, PORT-16) or the highest one
offered below it, `step` with `action`,
`hook` with `hook_result`, and exits with 0 on `shutdown` or at the end of its input.
A frame that does not validate against `$defs/host_frame` is answered with `{"port":
"error"}` and the session carries on. An exception raised by the agent is not caught:
the process dies with its traceback on standard error, as any crashing agent would, so
the host sees a crash.

The factory is named by the user; this module imports no agent of its own. While the
agent runs, `sys.stdout` points at standard error, so that a stray `print` in the
agent cannot corrupt the frame stream (the port allows diagnostics on stderr only).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import IO, Any

import numpy as np

from groundconformance.adapters import AgentFactory, PortAgent, load_factory
from groundconformance.exit_codes import EXIT_USAGE
from groundconformance.schemas import frame_problems
from groundspec.version import add_version_option

__all__ = ["main", "serve"]


def serve(
    factory: AgentFactory,
    stdin: IO[str],
    stdout: IO[str],
    *,
    name: str = "",
    version: str = "",
) -> int:
    """Run one stdio session of the agent made by `factory`; returns the exit status."""

    def answer(frame: dict[str, Any]) -> None:
        stdout.write(json.dumps(frame, allow_nan=False) + "\n")
        stdout.flush()

    def error(text: str) -> None:
        answer({"port": "error", "error": text})

    agent: PortAgent | None = None
    chosen = 1
    for line in stdin:
        try:
            frame = json.loads(line)
        except ValueError as exc:
            error(f"not JSON: {exc}")
            continue
        problems = frame_problems("host_frame", frame)
        if problems:
            error("invalid frame: " + "; ".join(problems))
            continue
        port = frame["port"]
        if port == "shutdown":
            return 0
        if port == "reset" and agent is None:
            error("reset before init")
            continue
        if port in ("init", "reset"):
            # reset (PORT-14): a new agent in this process, as a new process would make
            if port == "init" and agent is not None:
                error("init received twice")
                continue
            rng = np.random.default_rng(frame["seed"])
            agent = factory(frame["agent_id"], rng, dict(frame["params"]))
            if port == "init":
                chosen = _choose_version(frame, getattr(agent, "port_version", 1))
                if chosen == 0:
                    error(f"this agent speaks none of the port versions {_offered(frame)}")
                    agent = None
                    continue
            ready = {"port": "ready", "port_version": chosen}
            ready["name"] = name or getattr(factory, "__name__", "agent")
            if version:
                ready["version"] = version
            answer(ready)
        elif agent is None:
            error(f"{port!r} before init")
        elif port == "step":
            answer({"port": "action", "action": agent.step(frame["obs"])})
        else:
            request = {k: v for k, v in frame.items() if k != "port"}
            answer({"port": "hook_result", **agent.hook(request)})
    return 0


def _offered(frame: dict[str, Any]) -> list[int]:
    """The port versions an init frame offers (PORT-16): `port_versions`, or
    `port_version` alone in a frame without them."""
    return list(frame.get("port_versions", [frame["port_version"]]))


def _choose_version(frame: dict[str, Any], speaks: int) -> int:
    """The highest version offered that an agent of version `speaks` speaks (each
    version includes the ones before it), or 0 for none."""
    usable = [v for v in _offered(frame) if v <= speaks]
    return max(usable, default=0)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: serve the factory named `module:callable` on stdin/stdout."""
    parser = argparse.ArgumentParser(prog="python -m groundconformance.serve", description=__doc__)
    add_version_option(parser)
    parser.add_argument("factory", help="the agent factory, as module:callable")
    parser.add_argument("--name", default="", help="the name sent in the ready frame")
    args = parser.parse_args(argv)
    try:
        factory = load_factory(args.factory)
    except (ImportError, ValueError) as exc:
        print(f"cannot load the factory: {exc}", file=sys.stderr)
        return EXIT_USAGE
    frames_out = sys.stdout
    sys.stdout = sys.stderr  # the agent's own prints must not reach the frame stream
    try:
        return serve(factory, sys.stdin, frames_out, name=args.name or args.factory)
    finally:
        sys.stdout = frames_out


if __name__ == "__main__":
    sys.exit(main())
