"""The timed sample of an estimate, saved to a JSON file and read back.

Timing a preset's sample takes a while (about 17 minutes for ``paper``), and the same
sample serves several questions: the whole preset on other core counts, or a check
against a finished run (``estimate_check``). ``estimate PRESET --save-samples FILE``
writes it; ``--load-samples FILE`` uses it instead of timing again. A file is refused,
with what differs, when it was timed for another preset or grid, another number of
iterations or another version of the simulator and robot sources: its CPU times would
not be this code's.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from .checkpoint import code_fingerprint
from .estimate import Sample
from .spec import Cell, ExperimentSpec, TrialKey

__all__ = ["SampleFileError", "load_samples", "save_samples"]

_FORMAT = 1


class SampleFileError(ValueError):
    """A samples file that cannot be used for this preset, with the reason."""


def save_samples(path: str | Path, spec: ExperimentSpec, iterations: int,
                 samples: list[Sample]) -> None:  # fmt: skip
    """Write ``samples`` (timed with ``iterations`` iterations each) to ``path``,
    atomically: a crash leaves the previous file, never half of one."""
    document = {
        "format": _FORMAT,
        "preset": spec.name,
        "grid_hash": spec.grid_hash(),
        "iterations": iterations,
        "sources": code_fingerprint(),
        "machine_cores": os.cpu_count(),
        "load_average": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "samples": [_row(s) for s in samples],
    }
    path = Path(path)
    part = path.with_name(path.name + ".part")
    part.write_text(json.dumps(document, indent=1) + "\n")
    os.replace(part, path)


def load_samples(path: str | Path, spec: ExperimentSpec, iterations: int,
                 keys: list[TrialKey]) -> tuple[list[Sample], float | None]:  # fmt: skip
    """The samples saved in ``path``, checked against the preset, the iterations asked
    for and the sample ``keys`` it would time, and the machine's load average when they
    were saved (None if unknown); SampleFileError says what differs."""
    path = Path(path)
    try:
        document = json.loads(path.read_text())
    except OSError as exc:
        raise SampleFileError(f"{path}: cannot read the samples file: {exc.strerror}") from None
    except ValueError as exc:
        raise SampleFileError(f"{path}: not a samples file (not JSON: {exc})") from None
    if not isinstance(document, dict) or document.get("format") != _FORMAT:
        raise SampleFileError(f"{path}: not a samples file of this estimator")
    expected = {"preset": spec.name, "grid_hash": spec.grid_hash(), "iterations": iterations,
                "sources": code_fingerprint()}  # fmt: skip
    differs = [f"{k} {document.get(k)!r} (here {v!r})" for k, v in expected.items()
               if document.get(k) != v]  # fmt: skip
    if differs:
        raise SampleFileError(f"{path}: timed for another setting: {'; '.join(differs)}; "
                              "time the sample again (without --load-samples)")  # fmt: skip
    try:
        samples = [_sample(row) for row in document["samples"]]
    except (KeyError, TypeError, ValueError) as exc:
        raise SampleFileError(f"{path}: a damaged sample entry ({exc!r})") from None
    if [s.key for s in samples] != keys:
        raise SampleFileError(f"{path}: its sampled trials are not this preset's sample")
    load = document.get("load_average")
    return samples, float(load) if isinstance(load, int | float) else None


def _row(s: Sample) -> dict[str, Any]:
    return {"cell": s.key.cell.key, "seed": s.key.seed, "setup": s.setup, "cpu": list(s.cpu),
            "robot_seconds": list(s.robot_seconds), "wall": s.wall}  # fmt: skip


def _sample(row: dict[str, Any]) -> Sample:
    cpu = tuple(float(v) for v in row["cpu"])
    robot_seconds = tuple(float(v) for v in row["robot_seconds"])
    if not cpu or len(cpu) != len(robot_seconds):
        raise ValueError("cpu and robot_seconds must be equally long and not empty")
    key = TrialKey(Cell.from_key(row["cell"]), int(row["seed"]))
    return Sample(key, float(row["setup"]), cpu, robot_seconds, float(row["wall"]))
