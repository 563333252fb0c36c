"""Deliberately broken stdio agents, one way of breaking the port per mode.

Usage: `python conf_broken_agent.py MODE`. Standard library only. Every mode first
writes a recognisable line to standard error, so tests can check that the adapter
captured it.

Modes:
  crash_start      exits with status 3 before reading anything
  hang_start       never answers init
  not_json_ready   answers init with a line that is not JSON
  not_ready        answers init with an action frame
  wrong_version    answers init with port_version 3, which no host offers
  version_at_reset answers init with port_version 2 and reset with 1
  crash_mid        answers two steps, then raises (traceback, status 1)
  hang_step        answers one step, then sleeps instead of answering
  garbage          answers steps with a line that is not JSON
  json_array       answers steps with a JSON array
  wrong_frame      answers steps with a hook_result frame
  long_line        answers steps with a 2 MiB line
  invalid_action   answers steps with an action whose message lacks fields
  bad_motion       answers steps with an unknown motion kind
  error_frame      answers steps with {"port": "error"} and carries on
  bad_hook         answers hooks with an invalid grounding
  ignore_shutdown  behaves, but keeps running after shutdown
  exit_nonzero     behaves, but exits with status 5 on shutdown
  stderr_flood     writes 5000 lines to stderr on every step, then answers
  stderr_volume    writes 8 MiB to stderr on every step (long lines), then answers
  stdout_close     answers one step, closes stdout, and keeps running
  double_answer    answers the second step with two lines
  deep_json        answers steps with a JSON value nested 100000 deep
  huge_number      answers steps with a goto to x = 1e400 (infinite once parsed)
  fork_exit        at the second step exits 0, leaving a child that ignores SIGTERM
                   holding its pipes (its pid goes to standard error)
  signal_exit      at the second step kills itself with SIGKILL
  refuse_init      answers init with {"port": "error"} (PORT-10) and carries on
  hang_every_other answers every other frame after init, and sleeps instead of
                   answering the others

With CONF_BROKEN_PIDS set to a file name, an agent appends its pid to that file when
its init frame arrives, so that a test can look for it after the harness has gone.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time

EMPTY = {"port": "action", "action": {"messages": [], "motion": None}}


def say(obj: object) -> None:
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def raw(text: str) -> None:
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


def main(mode: str) -> int:
    print(f"broken agent ({mode}) starting", file=sys.stderr, flush=True)
    if mode == "crash_start":
        print("fatal: cannot load my brain", file=sys.stderr, flush=True)
        return 3
    steps = frames = 0
    for line in sys.stdin:
        frame = json.loads(line)
        kind = frame["port"]
        if kind == "init":
            if os.environ.get("CONF_BROKEN_PIDS"):
                with open(os.environ["CONF_BROKEN_PIDS"], "a") as pids:
                    pids.write(f"{os.getpid()}\n")
            if mode == "hang_start":
                time.sleep(60)
            elif mode == "not_json_ready":
                raw("READY!")
            elif mode == "not_ready":
                say(EMPTY)
            elif mode == "wrong_version":
                say({"port": "ready", "port_version": 3, "name": "future"})
            elif mode == "version_at_reset":
                say({"port": "ready", "port_version": 2, "name": "fickle"})
            elif mode == "refuse_init":
                say({"port": "error", "error": "I cannot honour these parameters"})
            else:
                say({"port": "ready", "port_version": 1, "name": f"broken-{mode}"})
            continue
        if kind == "reset":
            say({"port": "ready", "port_version": 1, "name": f"broken-{mode}"})
            continue
        if kind == "shutdown":
            if mode == "ignore_shutdown":
                time.sleep(60)
            return 5 if mode == "exit_nonzero" else 0
        frames += 1
        if mode == "hang_every_other" and frames % 2 == 0:
            print(f"frame {frames}: thinking very hard", file=sys.stderr, flush=True)
            time.sleep(3600)
        if kind == "hook":
            if mode == "bad_hook":
                bad = {"label": 20000, "x": 0.0, "y": 0.0, "refcount": 0}
                say({"port": "hook_result", "groundings": [bad]})
            elif frame["hook"] == "list_groundings":
                say({"port": "hook_result", "groundings": []})
            elif frame["hook"] == "create_grounding":
                say({"port": "hook_result", "grounding": None})
            else:
                say({"port": "hook_result", "accepted": False})
            continue
        steps += 1
        print(f"step {steps} at t={frame['obs']['t']}", file=sys.stderr, flush=True)
        if mode == "crash_mid" and steps == 3:
            raise RuntimeError("lost my map in step 3")
        if mode == "hang_step" and steps == 2:
            time.sleep(60)
        if mode == "fork_exit" and steps == 2:
            child = os.fork()
            if child == 0:
                signal.signal(signal.SIGTERM, signal.SIG_IGN)
                time.sleep(60)  # the child keeps stdin, stdout and stderr open
                os._exit(0)
            print(f"child {child}", file=sys.stderr, flush=True)
            os._exit(0)
        if mode == "signal_exit" and steps == 2:
            os.kill(os.getpid(), signal.SIGKILL)
        if mode == "stdout_close" and steps == 2:
            sys.stdout.close()
            os.close(1)
            time.sleep(60)
        if mode == "garbage":
            raw("hello, I am not JSON")
        elif mode == "deep_json":
            raw('{"port": "action", "action": ' + "[" * 100000 + "]" * 100000 + "}")
        elif mode == "huge_number":
            goto = '{"kind": "goto", "x": 1e400, "y": 0.0}'
            raw('{"port": "action", "action": {"messages": [], "motion": ' + goto + "}}")
        elif mode == "json_array":
            say([1, 2, 3])
        elif mode == "wrong_frame":
            say({"port": "hook_result", "groundings": []})
        elif mode == "long_line":
            raw(json.dumps({"port": "action", "pad": "x" * (2 << 20)}))
        elif mode == "invalid_action":
            msg = {"v": 1, "type": "THIS_IS_LOC", "sender": 1, "receiver": 2}
            say({"port": "action", "action": {"messages": [msg], "motion": None}})
        elif mode == "bad_motion":
            say({"port": "action", "action": {"messages": [], "motion": {"kind": "fly"}}})
        elif mode == "error_frame":
            say({"port": "error", "error": "I do not understand this step"})
        elif mode == "stderr_flood":
            for i in range(5000):
                print(f"noise {steps}.{i}", file=sys.stderr)
            sys.stderr.flush()
            say(EMPTY)
        elif mode == "stderr_volume":
            line = "x" * (1 << 20) + "\n"
            for _ in range(8):
                sys.stderr.write(line)
            sys.stderr.write(f"volume {steps}\n")
            sys.stderr.flush()
            say(EMPTY)
        elif mode == "double_answer" and steps == 2:
            # One write of two lines: both arrive together (a pipe write this small is
            # atomic), so the test does not depend on timing.
            stop = {"port": "action", "action": {"messages": [], "motion": {"kind": "stop"}}}
            raw(json.dumps(EMPTY) + "\n" + json.dumps(stop))
        else:
            say(EMPTY)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
