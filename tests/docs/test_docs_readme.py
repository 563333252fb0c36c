"""The README's excerpts of program output are what the programs print."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from refagent import demo

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_demo_excerpt_is_the_demo_output(capsys: pytest.CaptureFixture[str]) -> None:
    text = README.read_text(encoding="utf-8")
    intro = text.index("`python -m refagent.demo` prints")
    match = re.search(r"```text\n(.*?)```", text[intro:], re.S)
    assert match is not None, "the README shows no demo output after its mention"
    excerpt = [line.rstrip() for line in match.group(1).splitlines()]
    demo.main([])
    printed = [line.rstrip() for line in capsys.readouterr().out.splitlines()]
    start = printed.index(excerpt[0])  # the excerpt is one stretch of the output
    assert printed[start : start + len(excerpt)] == excerpt
