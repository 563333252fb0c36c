"""Command line of the conformance suite: `python -m groundconformance <command>`.

Commands:

- `smoke --agent "<command>"`: the first step for a new agent: a few frames through
  the port, each checked, in seconds (or `--factory module:callable` for a Python
  agent factory in process).
- `run --agent "<command>"` (or `--factory module:callable`): the conformance suite;
  `--cases` selects case IDs or wildcards, `--known-failing FILE` lists cases expected
  to fail (a listed case that passes fails the run). It writes the JSON index, JUnit
  XML and Markdown report into `conformance-report/<UTC time>/` (or `--report-dir
  DIR`) and names the folder on standard output. A run ends within its budget
  (`--budget`, 300 s by default) plus one answer timeout, whatever the agent does;
  shrinking a failure stops after `--shrink-seconds` (60) or `--shrink-examples` (300
  schedules), reporting the smallest failing schedule found so far.
- `replay REPORT_DIR CASE`: rerun exactly the failing schedule of CASE stored in a
  report (against the same agent, or `--agent`/`--factory`).
- `list [PATTERN ...]`: the cases, with their clauses.
- `quality`: run the suite against every agent of the quality set and say whether each
  was caught on its listed cases (`--stdio` runs each over NDJSON).

Results go to standard output; progress (cases and schedules done, an ETA) and errors
to standard error. `run`, `replay` and `quality` need hypothesis, a dependency of the
package, which the `conformance` extra also names (`pip install
"groundcomm[conformance]"`, for an environment installed without dependencies);
`smoke`, `list` and `--help` do not.

Exit codes (`groundconformance.exit_codes`): 0 all passed, 1 violation, 2 inconclusive (also
a run stopped by its budget), 3 adapter error (also an agent that cannot be started,
or a factory module that fails while it is imported), 4 bad command line (also an
agent command that does not parse, a factory that does not exist, or hypothesis not
installed). `replay` exits with 1 when the failure is still there, 0 when it is gone.
Stopped by SIGTERM, the command stops every agent it started and exits with 143 (128 +
the signal number); Ctrl-C stops it as usual, also stopping every agent.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import json
import shlex
import signal
import sys
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

from groundconformance.adapters import AgentHandle, HandleFactory, in_process, load_factory
from groundconformance.budget import DEFAULT_BUDGET, DEFAULT_SHRINK_EXAMPLES, DEFAULT_SHRINK_SECONDS
from groundconformance.cases import CASES, clause_anchor, select_cases
from groundconformance.defaults import (
    DEFAULT_BOUNDS_EXAMPLES,
    DEFAULT_CONVERGENCE_EXAMPLES,
    DEFAULT_EXAMPLES,
    DEFAULT_STEPS,
    EXTRA,
)
from groundconformance.errors import AdapterError
from groundconformance.exit_codes import EXIT_OK, EXIT_USAGE, EXIT_VIOLATION
from groundconformance.machines import agreed_protocol
from groundconformance.progress import progress_view
from groundconformance.smoke import smoke
from groundconformance.stdio import (
    DEFAULT_MAX_LINE,
    DEFAULT_TIMEOUT,
    PooledSubprocessFactory,
    subprocess_factory,
)
from groundspec.version import add_version_option, command_name

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


DEFAULT_REPORTS = "conformance-report"
"""Where `run` writes its reports by default: a folder per run, named by its UTC time."""


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=command_name("python -m groundconformance"),
        description=__doc__.splitlines()[0],
        epilog=(
            f"A run ends within its budget (--budget, {DEFAULT_BUDGET:g} s by default) plus "
            "one answer timeout, whatever the agent does. Start with `smoke`. "
            "`run`, `replay` and `quality` need hypothesis (a dependency of the package; "
            f'the "{EXTRA}" extra installs it where it is missing).'
        ),
    )
    add_version_option(parser)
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
    run = commands.add_parser(
        "run",
        help="run the conformance suite against an agent",
        description=(
            "Run the conformance suite. Results on stdout, progress and errors on stderr; "
            f"reports into {DEFAULT_REPORTS}/<UTC time>/ unless --report-dir or --no-report. "
            f"The run ends within --budget seconds ({DEFAULT_BUDGET:g}) plus one --timeout."
        ),
    )
    which = run.add_mutually_exclusive_group(required=True)
    which.add_argument("--agent", help="command that runs the agent over NDJSON on stdio")
    which.add_argument("--factory", help="in-process agent factory, as module:callable")
    _suite_options(run)
    run.add_argument("--cases", action="append", help="case IDs or wildcards (comma-separated)")
    run.add_argument("--known-failing", help="file of case IDs expected to fail")
    run.add_argument(
        "--report-dir",
        help=f"write index.json, junit.xml and report.md here (default: {DEFAULT_REPORTS}/<time>)",
    )
    run.add_argument("--no-report", action="store_true", help="write no report files")
    run.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, help="seconds per answer")
    run.add_argument("--pool", type=int, default=6, help="agent processes started ahead")
    run.add_argument(
        "--no-reset",
        action="store_true",
        help="start a process for every agent instead of reusing processes by reset (PORT-14)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress on stderr")
    rp = commands.add_parser(
        "replay", help="rerun exactly one failing schedule stored in a report"
    )
    rp.add_argument("report", help="the report folder (or its index.json)")
    rp.add_argument("case", help="the ID of a case that failed in that run")
    which = rp.add_mutually_exclusive_group()
    which.add_argument("--agent", help="another agent command (default: the report's)")
    which.add_argument("--factory", help="another in-process factory (default: the report's)")
    rp.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, help="seconds per answer")
    ls = commands.add_parser("list", help="list the conformance cases")
    ls.add_argument("patterns", nargs="*", help="case IDs or wildcards")
    ls.add_argument("--json", action="store_true", help="print JSON")
    qs = commands.add_parser("quality", help="check that the suite fails every quality agent")
    _suite_options(qs)
    qs.add_argument("--stdio", action="store_true", help="run each agent over NDJSON")
    qs.add_argument("--only", action="append", help="names of quality agents to run")
    qs.add_argument(
        "--listed-only",
        action="store_true",
        help="select only each agent's listed cases (a run then stops at the first catch)",
    )
    return parser


def _suite_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--examples", type=int, default=DEFAULT_EXAMPLES, help="schedules to try")
    p.add_argument("--steps", type=int, default=DEFAULT_STEPS, help="rules per schedule")
    p.add_argument(
        "--convergence-examples",
        type=int,
        default=DEFAULT_CONVERGENCE_EXAMPLES,
        help="populations of the convergence scenario (CV-1)",
    )
    p.add_argument(
        "--bounds-examples",
        type=int,
        default=DEFAULT_BOUNDS_EXAMPLES,
        help="scenes of the bounds scenario (openings and goal references placed on both "
        "sides of each bound)",
    )
    p.add_argument("--seed", type=int, default=0, help="hypothesis seed (runs are repeatable)")
    p.add_argument("--max-agents", type=int, default=8, help="largest population (2..8)")
    p.add_argument("--params", default="{}", help="JSON object handed to every agent")
    p.add_argument("--no-shrink", action="store_true", help="report failures unshrunk")
    p.add_argument(
        "--budget",
        type=float,
        default=DEFAULT_BUDGET,
        help=f"seconds the whole run may take (default {DEFAULT_BUDGET:g}; 0: no limit); "
        "then the cases not yet judged are inconclusive",
    )
    p.add_argument(
        "--shrink-seconds",
        type=float,
        default=DEFAULT_SHRINK_SECONDS,
        help=f"seconds spent shrinking one failure, at most (default {DEFAULT_SHRINK_SECONDS:g})",
    )
    p.add_argument(
        "--shrink-examples",
        type=int,
        default=DEFAULT_SHRINK_EXAMPLES,
        help=f"schedules tried shrinking one failure, at most (default {DEFAULT_SHRINK_EXAMPLES})",
    )


def _suite_kwargs(args: argparse.Namespace) -> dict[str, object]:
    params = json.loads(args.params)
    if not isinstance(params, dict):
        raise ValueError("--params must be a JSON object")
    agreed_protocol(params, None)  # an unknown protocol parameter is a bad option
    if not 2 <= args.max_agents <= 8:
        raise ValueError("--max-agents must be within 2..8")
    if args.budget < 0 or args.shrink_seconds < 0 or args.shrink_examples < 0:
        raise ValueError("--budget, --shrink-seconds and --shrink-examples are non-negative")
    return {
        "examples": args.examples,
        "steps": args.steps,
        "convergence_examples": args.convergence_examples,
        "bounds_examples": args.bounds_examples,
        "seed": args.seed,
        "max_agents": args.max_agents,
        "agent_params": params,
        "shrink": not args.no_shrink,
        "budget": args.budget,
        "shrink_seconds": args.shrink_seconds,
        "shrink_examples": args.shrink_examples,
    }


def _need_hypothesis() -> bool:
    """True when the suite's engine can be imported; else say which extra installs it."""
    try:
        import hypothesis  # noqa: F401
    except ImportError:
        print(
            "the conformance suite needs hypothesis, which is not installed; install the "
            f'"{EXTRA}" extra: pip install "groundcomm[{EXTRA}]" (in a checkout: '
            f"bash scripts/setup.sh {EXTRA})",
            file=sys.stderr,
        )
        return False
    return True


def _report_dir(args: argparse.Namespace) -> Path | None:
    """Where this run's reports go: --report-dir, or a new folder under DEFAULT_REPORTS."""
    if args.no_report:
        return None
    if args.report_dir:
        return Path(args.report_dir)
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y%m%dT%H%M%SZ")
    base = Path(DEFAULT_REPORTS) / stamp
    out, n = base, 1
    while out.exists():  # two runs in one second
        n += 1
        out = base.with_name(f"{stamp}-{n}")
    return out


def _in_process(spec: str, timeout: float | None) -> HandleFactory | None:
    """The in-process factory named ``module:function``, or None (reported) when no
    such factory exists. A module that fails while it is imported gives a factory that
    fails the same way, so that the run reports the broken agent like any other."""
    try:
        return in_process(load_factory(spec), name=spec, timeout=timeout)
    except (ImportError, ValueError) as exc:
        print(f"cannot load the factory: {exc}", file=sys.stderr)
        return None
    except AdapterError as exc:
        return _failing(exc)


def _failing(error: AdapterError) -> HandleFactory:
    """A factory whose every agent fails to start with `error`."""

    def make(agent_id: int, seed: int, params: Mapping[str, Any]) -> AgentHandle:
        raise error

    return make


def _agent_command(command: str) -> str | None:
    """None when the agent command splits into a program and its arguments, else why not."""
    try:
        argv = shlex.split(command)
    except ValueError as exc:  # an unbalanced quote, say
        return f"the agent command {command!r} does not parse: {exc}"
    return None if argv else "the agent command is empty"


def _run(args: argparse.Namespace) -> int:
    try:
        kwargs = _suite_kwargs(args)
        patterns = [p for arg in args.cases or [] for p in arg.split(",")]
        cases = select_cases(patterns)
        wrong = _agent_command(args.agent) if args.agent is not None else None
        if wrong:
            raise ValueError(wrong)
    except (ValueError, OSError) as exc:
        print(f"bad option: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if not _need_hypothesis():
        return EXIT_USAGE
    from groundconformance.report import replay_command, write_reports
    from groundconformance.runner import read_known_failing, run_suite

    try:
        known = read_known_failing(args.known_failing) if args.known_failing else []
    except (ValueError, OSError) as exc:
        print(f"bad option: {exc}", file=sys.stderr)
        return EXIT_USAGE
    pooled: PooledSubprocessFactory | None = None
    factory: HandleFactory
    invocation: dict[str, Any]
    if args.factory:
        loaded = _in_process(args.factory, args.timeout)
        if loaded is None:
            return EXIT_USAGE
        factory, who = loaded, args.factory
        invocation = {"factory": args.factory, "timeout": args.timeout}
    else:
        who = args.agent
        invocation = {"agent": args.agent, "timeout": args.timeout}
        try:
            pooled = PooledSubprocessFactory(
                args.agent, args.pool, reuse=not args.no_reset, timeout=args.timeout
            )
            factory = pooled
        except OSError as exc:
            # Not executable, not there: the run still ends with a verdict and reports.
            factory = _failing(AdapterError(f"cannot start {who!r}: {exc}", agent=who))
    out_dir = _report_dir(args)
    budget = f"budget {args.budget:g} s" if args.budget else "no budget"
    print(
        f"conformance run of {who}: {len(cases)} cases, seed {args.seed}, {budget}",
        file=sys.stderr,
        flush=True,
    )
    view = progress_view(quiet=args.quiet)
    try:
        result = run_suite(
            factory,
            name=who,
            cases=cases,
            known_failing=known,
            progress=view,
            **kwargs,  # type: ignore[arg-type]
        )
    finally:
        view.close()
        if pooled is not None:
            pooled.close()
    if pooled is not None and pooled.reset_refusal:
        print(
            "note: the agent does not support reset (PORT-14), so every agent got a "
            f"process of its own; it answered: {pooled.reset_refusal}",
            file=sys.stderr,
        )
    print(result.summary())
    if out_dir is not None:
        try:
            write_reports(result, out_dir, invocation=invocation)
        except OSError as exc:
            print(f"cannot write the reports into {out_dir}: {exc}", file=sys.stderr)
            return max(result.exit_code, EXIT_USAGE)
        for c in result.cases:
            if c.failure is not None and c.failure.blob:
                print(f"replay {c.id}: {replay_command(out_dir, c.id)}")
        print(f"reports: {out_dir}/ (index.json, junit.xml, report.md)")
    return result.exit_code


def _replay(args: argparse.Namespace) -> int:
    if not _need_hypothesis():
        return EXIT_USAGE
    from groundconformance.replay import read_index, replay_case

    try:
        index = read_index(args.report)
    except ValueError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_USAGE
    stored = index.get("invocation") or {}
    agent = args.agent or (None if args.factory else stored.get("agent"))
    spec = args.factory or (None if args.agent else stored.get("factory"))
    factory: HandleFactory
    pooled: PooledSubprocessFactory | None = None
    if spec:
        loaded = _in_process(spec, args.timeout)
        if loaded is None:
            return EXIT_USAGE
        factory, who = loaded, spec
    elif agent:
        wrong = _agent_command(agent)
        if wrong:
            print(f"bad option: {wrong}", file=sys.stderr)
            return EXIT_USAGE
        pooled = PooledSubprocessFactory(agent, 0, timeout=args.timeout)
        factory, who = pooled, agent
    else:
        print("the report names no agent: give --agent or --factory", file=sys.stderr)
        return EXIT_USAGE
    print(f"replaying {args.case} of {args.report} against {who}", file=sys.stderr)
    try:
        outcome = replay_case(factory, index, args.case)
    finally:
        if pooled is not None:
            pooled.close()
    stream = sys.stderr if outcome.exit_code == EXIT_USAGE else sys.stdout
    print(outcome.text, file=stream)
    return outcome.exit_code


def _list(args: argparse.Namespace) -> int:
    try:
        ids = select_cases(args.patterns)
    except ValueError as exc:
        print(str(exc), file=sys.stderr)
        return EXIT_USAGE
    if args.json:
        rows = [
            {
                "id": i,
                "clause": CASES[i].clause,
                "title": CASES[i].title,
                "optional": CASES[i].optional,
                "link": clause_anchor(CASES[i].clause),
            }
            for i in ids
        ]
        print(json.dumps(rows, indent=2))
        return EXIT_OK
    for i in ids:
        c = CASES[i]
        print(f"{i:20s} {c.title}  <{clause_anchor(c.clause)}>")
    return EXIT_OK


def _quality(args: argparse.Namespace) -> int:
    try:
        kwargs = _suite_kwargs(args)
    except ValueError as exc:
        print(f"bad option: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if not _need_hypothesis():
        return EXIT_USAGE
    from groundconformance.quality import load_manifest
    from groundconformance.runner import run_suite

    missed = []
    for q in load_manifest():
        if args.only and q.name not in args.only:
            continue
        t0 = time.perf_counter()
        pooled: PooledSubprocessFactory | None = None
        factory: HandleFactory
        if args.stdio:
            command = f"{shlex.quote(sys.executable)} -m groundconformance.serve {q.factory}"
            pooled = factory = PooledSubprocessFactory(command, 4)
        else:
            factory = in_process(load_factory(q.factory), name=q.name)
        try:
            cases = list(q.catches) if args.listed_only else None
            result = run_suite(factory, name=q.name, cases=cases, **kwargs)  # type: ignore[arg-type]
        finally:
            if pooled is not None:
                pooled.close()
        caught = all(result.by_id(c).verdict == "fail" for c in q.catches)
        if not caught:
            missed.append(q.name)
        print(
            f"{'caught' if caught else 'MISSED'} {q.name}: expected {list(q.catches)}, "
            f"failed {result.failed} ({time.perf_counter() - t0:.1f} s)",
            flush=True,
        )
    print(f"{len(missed)} quality agent(s) missed" + (f": {missed}" if missed else ""))
    return EXIT_VIOLATION if missed else EXIT_OK


class _Terminated(BaseException):
    """SIGTERM, raised where the command is, so that its cleanup runs. A BaseException,
    as KeyboardInterrupt is: no agent's handler and no hypothesis example catches it."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(f"terminated by signal {signum}")


@contextlib.contextmanager
def _stop_cleanly_on_sigterm() -> Iterator[None]:
    """Turn SIGTERM (a CI job's timeout, say) into `_Terminated` while the command runs.

    Agents run in sessions of their own, so that closing one reaches what it started;
    the same makes them outlive a killed harness, out of reach of the kill of its
    process group. Unwinding instead closes every handle, which kills every agent.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if signal.getsignal(signal.SIGTERM) != signal.SIG_DFL:
        yield  # somebody else handles it
        return

    def stop(signum: int, frame: object) -> None:
        raise _Terminated(signum)

    signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    args = _parser().parse_args(argv)
    try:
        with _stop_cleanly_on_sigterm():
            return _command(args)
    except _Terminated as exc:
        print(f"stopped by signal {exc.signum}; every agent was stopped", file=sys.stderr)
        return 128 + exc.signum


def _command(args: argparse.Namespace) -> int:
    if args.command == "run":
        return _run(args)
    if args.command == "list":
        return _list(args)
    if args.command == "quality":
        return _quality(args)
    if args.command == "replay":
        return _replay(args)
    return _smoke(args)


def _smoke(args: argparse.Namespace) -> int:
    factory: HandleFactory
    if args.factory:
        loaded = _in_process(args.factory, args.timeout)
        if loaded is None:
            return EXIT_USAGE
        factory, who = loaded, args.factory
    else:
        wrong = _agent_command(args.agent)
        if wrong:
            print(f"bad option: {wrong}", file=sys.stderr)
            return EXIT_USAGE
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
