"""Every code block of the docs marked `<!-- runnable -->` runs and succeeds.

A marked block is executed as written: a python block with the project's .venv python,
a sh/bash block with bash (`set -euo pipefail`, .venv/bin first on PATH); both with the
repository root as working directory. When the block is followed by a block marked
`<!-- output -->`, the printed output must match it line by line (trailing spaces
aside), so a guide never shows output its code no longer prints.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
PYTHON = ROOT / ".venv" / "bin" / "python"

_FENCE_RE = re.compile(r"^```([\w-]*)\s*$")


@dataclass(frozen=True)
class _Fence:
    line: int  # 1-based line of the opening fence
    lang: str
    code: str
    marker: str  # the HTML comment on the last non-blank line before it, if any


def _fences(text: str) -> list[_Fence]:
    """The top-level fenced blocks of a page, with the marker comment before each."""
    lines = text.splitlines()
    fences: list[_Fence] = []
    i = 0
    while i < len(lines):
        m = _FENCE_RE.match(lines[i])
        if not m:
            i += 1
            continue
        j = i + 1
        while j < len(lines) and lines[j].strip() != "```":
            j += 1
        k = i - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        before = lines[k].strip() if k >= 0 else ""
        marker = before if before.startswith("<!--") and before.endswith("-->") else ""
        fences.append(_Fence(i + 1, m.group(1), "\n".join(lines[i + 1 : j]), marker))
        i = j + 1
    return fences


@dataclass(frozen=True)
class Block:
    page: str
    line: int
    lang: str
    code: str
    output: str | None

    @property
    def name(self) -> str:
        return f"{self.page}:{self.line}"


def runnable_blocks(docs: Path = DOCS) -> list[Block]:
    """Every marked block of every page under docs/ (generated reference pages included).

    The block marked `<!-- output -->` that comes next, before any other fenced block,
    is the output the runnable block must print.
    """
    blocks = []
    for path in sorted(docs.rglob("*.md")):
        fences = _fences(path.read_text(encoding="utf-8"))
        for n, fence in enumerate(fences):
            if fence.marker != "<!-- runnable -->":
                continue
            after = fences[n + 1] if n + 1 < len(fences) else None
            output = after.code if after is not None and after.marker == "<!-- output -->" else None
            page = str(path.relative_to(ROOT))
            blocks.append(Block(page, fence.line, fence.lang, fence.code, output))
    return blocks


def _command(block: Block, tmp_path: Path) -> list[str]:
    if block.lang in ("python", "py"):
        script = tmp_path / "block.py"
        script.write_text(block.code + "\n", encoding="utf-8")
        return [str(PYTHON if PYTHON.exists() else sys.executable), str(script)]
    if block.lang in ("sh", "bash", "shell", "console"):
        script = tmp_path / "block.sh"
        script.write_text("set -euo pipefail\n" + block.code + "\n", encoding="utf-8")
        return ["bash", str(script)]
    raise AssertionError(f"{block.name}: a runnable block must be python or sh, not {block.lang}")


BLOCKS = runnable_blocks()


def test_the_guides_have_runnable_blocks() -> None:
    pages = {b.page for b in BLOCKS}
    assert "docs/guides/implement.md" in pages
    assert "docs/guides/embed.md" in pages
    assert len(BLOCKS) >= 5


def test_markers_are_all_picked_up() -> None:
    """A marker the pattern misses (say, a blank line too many) would go untested."""
    for path in DOCS.rglob("*.md"):
        text = path.read_text(encoding="utf-8")
        found = sum(1 for b in BLOCKS if b.page == str(path.relative_to(ROOT)))
        markers = re.findall(r"^\s*<!-- runnable -->\s*$", text, flags=re.M)
        assert len(markers) == found, path


@pytest.mark.parametrize("block", BLOCKS, ids=[b.name for b in BLOCKS])
def test_runnable_block(block: Block, tmp_path: Path) -> None:
    env = dict(os.environ)
    env["PATH"] = f"{ROOT / '.venv' / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env.pop("PYTHONPATH", None)
    result = subprocess.run(
        _command(block, tmp_path),
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=240,  # a guard against a hang, not a speed test: CI machines are often busy
        check=False,
    )
    assert result.returncode == 0, (
        f"{block.name} failed with status {result.returncode}\n"
        f"stdout:\n{result.stdout}\nstderr:\n{result.stderr}"
    )
    if block.output is not None:
        printed = [line.rstrip() for line in result.stdout.rstrip("\n").splitlines()]
        shown = [line.rstrip() for line in block.output.splitlines()]
        assert printed == shown, (
            f"{block.name}: the output shown in the page is not what the block prints; "
            f"it prints:\n{result.stdout}"
        )
