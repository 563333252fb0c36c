"""Helpers of the experiment-runner tests: tiny grids that run in seconds."""

from __future__ import annotations

from pathlib import Path
from typing import Any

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


def spec_data(iterations: int, seeds: int, changes: dict[str, Any]) -> dict[str, Any]:
    """An experiment as parsed TOML: one label-at-meeting cell, 2 robots, open 8x8, with
    ``changes`` over the top-level keys (these may replace iterations and seeds too)."""
    data: dict[str, Any] = {
        "iterations": iterations,
        "seeds": seeds,
        "grid": [
            {
                "strategies": ["label_at_meeting"],
                "references": ["indexical"],
                "team_sizes": [2],
                "arenas": [8],
                "layouts": ["open"],
            }
        ],
    }
    data.update(changes)
    return data


def write_tiny(directory: Path, iterations: int = 2, seeds: int = 2, give_up: float = 20.0) -> Path:
    """A tiny experiment file: label-at-meeting and control, 2 robots, open 8x8."""
    path = directory / "tiny.toml"
    path.write_text(TINY.format(iterations=iterations, seeds=seeds, give_up=give_up))
    return path


def hand_made_result(cell: str, seed: int, time: float, places: int) -> dict:
    """A hand-made trial result: 2 robots, 1 iteration, every robot ``time`` seconds,
    both robots holding ``places`` groundings 2 m apart with the same labels."""
    robots = [
        {"iteration": 0, "robot": r, "time": time, "found": True, "learnt": "found_itself",
         "told_at": None, "start_x": 1.0, "start_y": 1.0, "start_theta": 0.0}
        for r in (1, 2)
    ]  # fmt: skip
    iteration = {
        "iteration": 0, "duration": time, "goal_x": 2.0, "goal_y": 2.0,
        "groundings_held": 2 * places, "groundings_mean": float(places), "made": 2 * places,
        "meetings": 0, "meeting_invitations": 0, "demonstrations": 0,
        "demonstration_invitations": 0, "conflicts": {}, "stats": {},
    }  # fmt: skip
    groundings = [
        {"robot": r, "label": 100 + k, "x": 2.0 * k, "y": 0.5, "own_x": 0.0, "own_y": 0.0,
         "refcount": 2}
        for r in (1, 2) for k in range(places)
    ]  # fmt: skip
    return {"trial_id": f"{cell}/seed{seed}", "cell": cell, "seed": seed,
            "iterations": [iteration], "robots": robots, "groundings": groundings,
            "maps": [], "dropped_messages": 0, "invalid_actions": 0}  # fmt: skip
