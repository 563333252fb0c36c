"""Helpers of the experiment-runner tests: tiny grids that run in seconds."""

from __future__ import annotations

from pathlib import Path

TINY = """
name = "tiny"
iterations = {iterations}
seeds = {seeds}
[robot]
give_up_time = {give_up}
[[grid]]
strategies = ["label_at_meeting"]
references = ["indexical"]
team_sizes = [2]
arenas = [8]
layouts = ["open"]
"""


def write_tiny(directory: Path, iterations: int = 2, seeds: int = 2, give_up: float = 20.0) -> Path:
    """A tiny experiment file: label-at-meeting and control, 2 robots, open 8x8."""
    path = directory / "tiny.toml"
    path.write_text(TINY.format(iterations=iterations, seeds=seeds, give_up=give_up))
    return path
