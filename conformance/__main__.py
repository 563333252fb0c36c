"""Command line of the conformance suite: `python -m conformance <command>`.

Commands:

- `smoke --agent "<command>"`: the smoke check of an agent run as a subprocess over
  NDJSON (or `--factory module:callable` for a Python agent factory in process).

Exit codes (`conformance.exit_codes`): 0 all passed, 1 violation, 2 inconclusive,
3 adapter error, 4 bad command line.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import NoReturn

from conformance.adapters import HandleFactory, in_process, load_factory
from conformance.exit_codes import EXIT_USAGE
from conformance.smoke import smoke
from conformance.stdio import DEFAULT_MAX_LINE, DEFAULT_TIMEOUT, subprocess_factory

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m conformance", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sm = commands.add_parser("smoke", help="check that an agent can be driven through the port")
    which = sm.add_mutually_exclusive_group(required=True)
    which.add_argument("--agent", help="command that runs the agent over NDJSON on stdio")
    which.add_argument("--factory", help="in-process agent factory, as module:callable")
    sm.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, help="seconds per answer")
    sm.add_argument(
        "--startup-timeout", type=float, default=None, help="seconds for the ready frame"
    )
    sm.add_argument(
        "--max-line", type=int, default=DEFAULT_MAX_LINE, help="longest answer line, bytes"
    )
    sm.add_argument("--steps", type=int, default=3, help="how many steps to take")
    sm.add_argument("--seed", type=int, default=0, help="the agent's seed")
    sm.add_argument("--agent-id", type=int, default=1, help="the agent's id")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    args = _parser().parse_args(argv)
    factory: HandleFactory
    if args.factory:
        try:
            factory = in_process(load_factory(args.factory), name=args.factory)
        except (ImportError, ValueError) as exc:
            print(f"cannot load the factory: {exc}", file=sys.stderr)
            return EXIT_USAGE
        who = args.factory
    else:
        factory = subprocess_factory(
            args.agent,
            timeout=args.timeout,
            startup_timeout=args.startup_timeout,
            max_line=args.max_line,
        )
        who = args.agent
    print(f"smoke check of {who}")
    report = smoke(factory, agent_id=args.agent_id, seed=args.seed, steps=args.steps, emit=print)
    print(report.summary())
    return report.exit_code


if __name__ == "__main__":
    sys.exit(main())
