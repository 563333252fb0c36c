"""The world file: an IR-SIM YAML file with the markers in its ``custom`` block.

IR-SIM reads a world's ``world``, ``robot`` and ``obstacle`` blocks and hands its
``custom`` block back untouched. It has no fiducial markers, so the host reads them
from ``custom.groundcomm``::

    custom:
      groundcomm:
        markers:               # feature markers (PORT-4, kind "feature")
          - {id: 1, at: [1.7, 3.0]}
        goal: {id: 0, at: [8.2, 1.0]}   # the goal marker (kind "goal"), optional

Positions are IR-SIM world metres. A marker is read the way the robots are: by range
and line of sight (``irsimhost.sight``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["WORLDS_DIR", "Marker", "WorldFileError", "read_markers", "world_path"]

WORLDS_DIR = Path(__file__).resolve().parent / "worlds"
"""The world files that come with the package (``office``)."""


class WorldFileError(ValueError):
    """A world file, or its ``custom.groundcomm`` block, is not usable; names the entry."""


@dataclass(frozen=True)
class Marker:
    """A fiducial marker: its number, kind (``feature`` or ``goal``) and world position."""

    id: int
    kind: str
    x: float
    y: float


def world_path(world: str | Path) -> Path:
    """The file of a built-in world (by name, e.g. ``"office"``) or the path given."""
    if isinstance(world, str) and "/" not in world and not world.endswith((".yaml", ".yml")):
        path = WORLDS_DIR / f"{world}.yaml"
        if not path.is_file():
            known = sorted(p.stem for p in WORLDS_DIR.glob("*.yaml"))
            raise WorldFileError(f"no built-in world {world!r}; built in: {known}")
        return path
    path = Path(world)
    if not path.is_file():
        raise WorldFileError(f"world file {str(path)!r} does not exist")
    return path


def read_markers(custom: Any) -> tuple[tuple[Marker, ...], Marker | None]:
    """The feature markers and the goal marker of a world's ``custom`` block."""
    if custom is None:
        return (), None
    if not isinstance(custom, Mapping):
        raise WorldFileError("custom must be a mapping")
    block = custom.get("groundcomm", {}) or {}
    if not isinstance(block, Mapping):
        raise WorldFileError("custom.groundcomm must be a mapping")
    unknown = sorted(set(block) - {"markers", "goal"})
    if unknown:
        raise WorldFileError(f"custom.groundcomm: unknown key(s) {unknown}; allowed: goal, markers")
    entries = block.get("markers", []) or []
    if not isinstance(entries, list):
        raise WorldFileError("custom.groundcomm.markers must be a list")
    features = tuple(
        _marker(entry, "feature", f"custom.groundcomm.markers[{i}]")
        for i, entry in enumerate(entries)
    )
    ids = [m.id for m in features]
    repeated = sorted({i for i in ids if ids.count(i) > 1})
    if repeated:
        raise WorldFileError(f"custom.groundcomm.markers: repeated marker id(s) {repeated}")
    goal = block.get("goal")
    return features, (None if goal is None else _marker(goal, "goal", "custom.groundcomm.goal"))


def _marker(entry: Any, kind: str, where: str) -> Marker:
    if not isinstance(entry, Mapping) or set(entry) != {"id", "at"}:
        raise WorldFileError(f"{where} must be a mapping with exactly the keys id and at")
    marker_id, at = entry["id"], entry["at"]
    if isinstance(marker_id, bool) or not isinstance(marker_id, int) or marker_id < 0:
        raise WorldFileError(f"{where}.id must be an integer >= 0, got {marker_id!r}")
    if (
        not isinstance(at, list | tuple)
        or len(at) != 2
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in at
        )
    ):
        raise WorldFileError(f"{where}.at must be two finite numbers [x, y], got {at!r}")
    return Marker(marker_id, kind, float(at[0]), float(at[1]))
