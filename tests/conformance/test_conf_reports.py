"""Reports a third party can act on: the console, the report folder, JUnit, index.json,
links, replay, and a suite whose engine is not installed."""

from __future__ import annotations

import json
import platform
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import hypothesis
import pytest

from groundconformance import CASES, clause_anchor
from groundconformance.__main__ import main
from groundconformance.cases import DOCS_URL

ROOT = Path(__file__).resolve().parents[2]
REF = "refagent.agent:make_protocol_agent"
COOLDOWN_BUG = "groundconformance.quality.agents:ignores_cooldown"
CHOSEN = ["--cases", "AG-5.cooldown,CV-1.converge,GR-3.symbolic", "--examples", "60"]
QUICK = ["--steps", "20", "--convergence-examples", "0", "--shrink-seconds", "5"]


@pytest.fixture(scope="module")
def failing_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str, str, int]:
    """One run of an agent that ignores its cooldown: a fail, an inconclusive and an n/a."""
    out = tmp_path_factory.mktemp("run") / "rep"
    command = [sys.executable, "-m", "groundconformance", "run", "--factory", COOLDOWN_BUG]
    command += [*CHOSEN, *QUICK, "--report-dir", str(out)]
    proc = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=600)
    return out, proc.stdout, proc.stderr, proc.returncode


def test_the_console_names_every_case_that_did_not_pass_and_where_the_reports_are(
    failing_run: tuple[Path, str, str, int],
) -> None:
    out, stdout, stderr, code = failing_run
    assert code == 1
    assert "FAIL         AG-5.cooldown (AG-5): " in stdout
    assert "INCONCLUSIVE CV-1.converge (CV-1): never reached in " in stdout
    assert "N/A          GR-3.symbolic (GR-3): optional behaviour" in stdout
    assert f"replay AG-5.cooldown: python -m groundconformance replay {out} AG-5.cooldown" in stdout
    assert f"reports: {out}/" in stdout
    # progress and the run's header go to standard error, never among the results
    assert "conformance run of" in stderr and "[conformance] " in stderr
    assert "[conformance]" not in stdout and "conformance run of" not in stdout


def test_the_index_names_versions_agent_time_seed_and_holds_the_trace_as_events(
    failing_run: tuple[Path, str, str, int],
) -> None:
    index = json.loads((failing_run[0] / "index.json").read_text())
    assert index["suite"] == "groundcomm conformance" and index["suite_version"]
    assert index["spec_version"] == 1 and index["port_version"] == 2
    assert index["port_versions"] == [1, 2] and index["agent_handshake"]["port_version"] == "2"
    assert Path(index["spec_files"], "protocol.md").is_file()
    assert index["spec_digest"].startswith("sha256:")
    assert index["agent_handshake"]["name"] == COOLDOWN_BUG
    assert index["invocation"]["factory"] == COOLDOWN_BUG
    assert index["started_at"].endswith("+00:00") and index["seed"] == 0
    assert index["environment"]["python"] == platform.python_version()
    assert index["environment"]["hypothesis"] == hypothesis.__version__
    failure = next(c for c in index["cases"] if c["id"] == "AG-5.cooldown")["failure"]
    assert failure["trace"] and all("kind" in e and "t" in e for e in failure["trace"])
    assert any(e["kind"] == "send" for e in failure["trace"])
    assert failure["blob"] and failure["replay_command"].endswith(" AG-5.cooldown")
    for case in index["cases"]:
        assert 0 <= case["schedules_reached"] <= index["schedules"]
        assert case["link"].startswith(DOCS_URL)
        assert case["verdict"] == "pass" or case["reason"]


def test_junit_makes_an_inconclusive_case_an_error_of_its_own_type(
    failing_run: tuple[Path, str, str, int],
) -> None:
    suite = ET.parse(failing_run[0] / "junit.xml").getroot().find("testsuite")
    assert suite is not None
    cases = {tc.get("name"): tc for tc in suite.iter("testcase")}
    inconclusive = cases["CV-1.converge"]
    assert inconclusive.find("skipped") is None
    error = inconclusive.find("error")
    assert error is not None and error.get("type") == "inconclusive"
    failure = cases["AG-5.cooldown"].find("failure")
    assert failure is not None and failure.get("type") == "violation"
    assert cases["GR-3.symbolic"].find("skipped") is not None  # n/a: truly not applicable
    assert suite.get("errors") == "1" and suite.get("failures") == "1"
    props = {p.get("name"): p.get("value") for p in suite.iter("property")}
    assert props["port_version"] == "2" and props["agent"] == COOLDOWN_BUG
    assert props["agent_port_version"] == "2"


def test_the_markdown_report_links_to_the_published_reference(
    failing_run: tuple[Path, str, str, int],
) -> None:
    md = (failing_run[0] / "report.md").read_text()
    assert f"]({DOCS_URL}reference/protocol/#AG-5)" in md
    assert "](docs/" not in md  # never a path relative to wherever the report lies
    assert "python -m groundconformance replay" in md


def test_replay_reruns_the_stored_schedule_and_tells_whether_it_still_fails(
    failing_run: tuple[Path, str, str, int], capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(failing_run[0])
    assert main(["replay", out, "AG-5.cooldown"]) == 1  # the same agent: still failing
    printed = capsys.readouterr().out
    assert "AG-5.cooldown still fails on the recorded schedule" in printed
    assert "cooling down" in printed and "state.start(" in printed
    assert main(["replay", out, "AG-5.cooldown", "--factory", REF]) == 0  # a fixed agent
    assert "passes on the recorded schedule now" in capsys.readouterr().out
    assert main(["replay", out, "CV-1.converge"]) == 4  # nothing to replay
    assert "did not fail" in capsys.readouterr().err


def test_a_run_writes_its_reports_into_a_new_folder_by_default_and_names_it(
    _reports_in_tmp: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["run", "--factory", REF, "--cases", "KB-2.unique", "--examples", "2", *QUICK]
    assert main(args) == 0
    assert main(args) == 0  # a second run in the same second gets a folder of its own
    folders = sorted(_reports_in_tmp.iterdir())
    assert len(folders) == 2
    out = capsys.readouterr().out
    for folder in folders:
        assert (folder / "index.json").is_file() and (folder / "junit.xml").is_file()
        assert f"reports: {folder}/" in out


def test_every_clause_link_names_an_anchor_of_the_generated_reference() -> None:
    for case in CASES.values():
        url = clause_anchor(case.clause)
        page = url.removeprefix(DOCS_URL).split("/#")[0]  # reference/protocol
        text = (ROOT / "docs" / f"{page}.md").read_text(encoding="utf-8")
        assert f'<a id="{case.clause}"></a>' in text, url


_WITHOUT_HYPOTHESIS = """
import sys

class Missing:
    def find_spec(self, name, path=None, target=None):
        if name == "hypothesis" or name.startswith("hypothesis."):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)

sys.meta_path.insert(0, Missing())
from groundconformance.__main__ import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("command", [["--help"], ["run", "--help"], ["list", "KB-*"]])
def test_help_and_list_work_without_hypothesis(command: list[str]) -> None:
    proc = subprocess.run(
        [sys.executable, "-c", _WITHOUT_HYPOTHESIS, *command],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout


def test_a_run_without_hypothesis_says_which_extra_to_install() -> None:
    proc = subprocess.run(
        [sys.executable, "-c", _WITHOUT_HYPOTHESIS, "run", "--factory", REF],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 4
    assert 'pip install "groundcomm[conformance]"' in proc.stderr
    assert proc.stdout == ""  # errors go to standard error


def _progress(schedules: int, phase: str, eta: float | None) -> object:
    from groundconformance.runner import Progress

    return Progress(schedules, 104, 39, 30, 1, phase, 52.0, eta, 300.0)


def test_plain_progress_lines_are_throttled_but_show_every_change_of_phase() -> None:
    import io

    from groundconformance.progress import PlainProgress, describe

    stream = io.StringIO()
    view = PlainProgress(stream, every=3600.0)
    view(_progress(1, "searching", 60.0))
    view(_progress(2, "searching", 59.0))  # too soon: held back
    view(_progress(3, "shrinking AG-5.cooldown", None))  # a new phase: shown
    view(_progress(4, "shrinking AG-5.cooldown", None))
    view.close()  # the last state is shown at the end
    lines = stream.getvalue().splitlines()
    assert len(lines) == 3 and all(line.startswith("[conformance] ") for line in lines)
    assert "1/104 schedules, 30/39 cases reached (1 failed), searching" in lines[0]
    assert "ETA 1 min 00 s (budget 300 s)" in lines[0]
    assert lines[1].startswith("[conformance] 3 schedules,") and "ETA" not in lines[1]
    assert describe(_progress(4, "shrinking AG-5.cooldown", None)) in lines[2]
