"""The results store of a run: one SQLite file (standard library ``sqlite3``).

Layout: ``meta`` (the run's grid document and its hash), ``trials`` (one row per
finished trial), ``robot_iterations`` (per robot and iteration), ``iterations`` (per
iteration), ``groundings`` (every robot's groundings at the end of a trial, in world and
own coordinates), ``maps`` (the own maps of the first robots of a trial, for the
Fig 14.2 analogue) and ``failures`` (trials whose worker raised, with the error).

Crash safety. The database runs in WAL mode; every trial's rows are written in one
transaction together with its ``trials`` row, and only the coordinating process ever
writes. A run killed at any moment (Ctrl-C, kill -9, a crashed worker) therefore holds
each trial either whole or not at all: restarting runs exactly the trials without a
``trials`` row, and primary keys refuse any duplicate. A finished run has every trial
and recomputes nothing. A store opened with a grid that differs from the stored one is
refused with ``GridMismatchError``, naming what differs.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterator
from contextlib import closing
from pathlib import Path
from typing import Any

from .spec import ExperimentSpec

__all__ = ["SCHEMA_VERSION", "GridMismatchError", "ResultStore", "StoreError"]

SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS trials (
    trial_id TEXT PRIMARY KEY, cell TEXT NOT NULL, strategy TEXT NOT NULL,
    reference TEXT NOT NULL, team_size INTEGER NOT NULL, arena INTEGER NOT NULL,
    layout TEXT NOT NULL, seed INTEGER NOT NULL, iterations INTEGER NOT NULL,
    dropped_messages INTEGER NOT NULL, invalid_actions INTEGER NOT NULL,
    wall_seconds REAL NOT NULL);
CREATE TABLE IF NOT EXISTS robot_iterations (
    trial_id TEXT NOT NULL, iteration INTEGER NOT NULL, robot INTEGER NOT NULL,
    time REAL NOT NULL, found INTEGER NOT NULL, learnt TEXT NOT NULL, told_at REAL,
    start_x REAL NOT NULL, start_y REAL NOT NULL, start_theta REAL NOT NULL,
    PRIMARY KEY (trial_id, iteration, robot));
CREATE TABLE IF NOT EXISTS iterations (
    trial_id TEXT NOT NULL, iteration INTEGER NOT NULL, duration REAL NOT NULL,
    goal_x REAL NOT NULL, goal_y REAL NOT NULL, groundings_held INTEGER NOT NULL,
    groundings_mean REAL NOT NULL, made INTEGER NOT NULL, meetings INTEGER NOT NULL,
    meeting_invitations INTEGER NOT NULL, demonstrations INTEGER NOT NULL,
    demonstration_invitations INTEGER NOT NULL, conflicts TEXT NOT NULL,
    stats TEXT NOT NULL, PRIMARY KEY (trial_id, iteration));
CREATE TABLE IF NOT EXISTS groundings (
    trial_id TEXT NOT NULL, robot INTEGER NOT NULL, label INTEGER NOT NULL,
    x REAL NOT NULL, y REAL NOT NULL, own_x REAL NOT NULL, own_y REAL NOT NULL,
    refcount INTEGER NOT NULL, PRIMARY KEY (trial_id, robot, label));
CREATE TABLE IF NOT EXISTS maps (
    trial_id TEXT NOT NULL, robot INTEGER NOT NULL, shape TEXT NOT NULL,
    states BLOB NOT NULL, origin_cell TEXT NOT NULL, resolution REAL NOT NULL,
    frame TEXT NOT NULL, PRIMARY KEY (trial_id, robot));
CREATE TABLE IF NOT EXISTS failures (
    trial_id TEXT NOT NULL, attempt INTEGER NOT NULL, error TEXT NOT NULL,
    PRIMARY KEY (trial_id, attempt));
"""

_ROBOT_COLS = (
    "iteration", "robot", "time", "found", "learnt", "told_at", "start_x", "start_y",
    "start_theta",
)  # fmt: skip
_ITER_COLS = (
    "iteration", "duration", "goal_x", "goal_y", "groundings_held", "groundings_mean",
    "made", "meetings", "meeting_invitations", "demonstrations",
    "demonstration_invitations", "conflicts", "stats",
)  # fmt: skip
_GROUNDING_COLS = ("robot", "label", "x", "y", "own_x", "own_y", "refcount")


class StoreError(RuntimeError):
    """The results file cannot be used (not a run database, or a newer schema)."""


class GridMismatchError(StoreError):
    """The run directory holds results of a different grid than the one given."""


class ResultStore:
    """One run's SQLite database. Open with a spec to run, or without one to read."""

    def __init__(self, path: str | Path, spec: ExperimentSpec | None = None) -> None:
        self.path = Path(path)
        if spec is None and not self.path.exists():
            raise StoreError(f"{self.path}: no results database here")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self.db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
            self.db.executescript(_SCHEMA)
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: not a usable results database: {exc}") from None
        meta = self.meta()
        version = int(meta.get("schema_version", SCHEMA_VERSION))
        if version != SCHEMA_VERSION:
            raise StoreError(f"{self.path}: schema version {version}, expected {SCHEMA_VERSION}")
        if spec is not None:
            self._bind(spec, meta)
        elif "grid" not in meta:
            raise StoreError(f"{self.path}: this database holds no run")

    def _bind(self, spec: ExperimentSpec, meta: dict[str, str]) -> None:
        grid = spec.grid_document()
        if "grid" in meta:
            stored = json.loads(meta["grid"])
            if stored != json.loads(json.dumps(grid)):
                differs = sorted(k for k in set(stored) | set(grid) if stored.get(k) != grid.get(k))
                raise GridMismatchError(
                    f"{self.path} holds a run of a different grid (differs in {differs}); "
                    "use another --out directory, or delete this one to start again"
                )
            return
        with self.transaction():
            rows = {
                "schema_version": str(SCHEMA_VERSION),
                "name": spec.name,
                "description": spec.description,
                "grid": json.dumps(grid, sort_keys=True),
                "grid_hash": spec.grid_hash(),
                "spec_source": spec.source,
            }
            self.db.executemany("INSERT INTO meta VALUES (?, ?)", list(rows.items()))

    def close(self) -> None:
        self.db.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ writing

    class _Tx:
        def __init__(self, db: sqlite3.Connection) -> None:
            self.db = db

        def __enter__(self) -> sqlite3.Connection:
            self.db.execute("BEGIN IMMEDIATE")
            return self.db

        def __exit__(self, kind: object, *rest: object) -> None:
            self.db.execute("ROLLBACK" if kind is not None else "COMMIT")

    def transaction(self) -> ResultStore._Tx:
        """``with store.transaction():`` commits on success, rolls back on error."""
        return ResultStore._Tx(self.db)

    def write_trial(self, result: dict[str, Any]) -> None:
        """Write one finished trial (a ``run_trial`` result) atomically."""
        trial_id = result["trial_id"]
        strategy, reference, team, arena, layout = result["cell"].split("/")
        with self.transaction() as db:
            db.execute(
                "INSERT INTO trials VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    trial_id, result["cell"], strategy, reference, int(team), int(arena),
                    layout, int(result["seed"]), len(result["iterations"]),
                    int(result["dropped_messages"]), int(result["invalid_actions"]),
                    float(result.get("wall_seconds", 0.0)),
                ),
            )  # fmt: skip
            db.executemany(
                f"INSERT INTO robot_iterations VALUES (?, {', '.join('?' * len(_ROBOT_COLS))})",
                [(trial_id, *(_cell(r[c]) for c in _ROBOT_COLS)) for r in result["robots"]],
            )
            db.executemany(
                f"INSERT INTO iterations VALUES (?, {', '.join('?' * len(_ITER_COLS))})",
                [(trial_id, *(_cell(r[c]) for c in _ITER_COLS)) for r in result["iterations"]],
            )
            db.executemany(
                f"INSERT INTO groundings VALUES (?, {', '.join('?' * len(_GROUNDING_COLS))})",
                [(trial_id, *(g[c] for c in _GROUNDING_COLS)) for g in result["groundings"]],
            )
            db.executemany(
                "INSERT INTO maps VALUES (?, ?, ?, ?, ?, ?, ?)",
                [
                    (
                        trial_id, m["robot"], json.dumps(m["shape"]), m["states"],
                        json.dumps(m["origin_cell"]), m["resolution"], json.dumps(m["frame"]),
                    )
                    for m in result["maps"]
                ],
            )  # fmt: skip

    def note_code(self, fingerprint: str) -> bool:
        """Record the sources' fingerprint for this session of the run; True if an
        earlier session of the run ran on different sources."""
        meta = self.meta()
        earlier = {v for k, v in meta.items() if k.startswith("code:")}
        with self.transaction() as db:
            db.execute("INSERT OR IGNORE INTO meta VALUES (?, ?)", (f"code:{fingerprint}",
                                                                    fingerprint))  # fmt: skip
        return bool(earlier) and earlier != {fingerprint}

    def write_failure(self, trial_id: str, error: str) -> None:
        """Record that a trial's worker failed (the trial stays pending)."""
        with self.transaction() as db:
            (attempt,) = db.execute(
                "SELECT COUNT(*) FROM failures WHERE trial_id = ?", (trial_id,)
            ).fetchone()
            db.execute("INSERT INTO failures VALUES (?, ?, ?)", (trial_id, attempt, error))

    # ------------------------------------------------------------------ reading

    def meta(self) -> dict[str, str]:
        return dict(self.db.execute("SELECT key, value FROM meta").fetchall())

    def done_ids(self) -> set[str]:
        """Ids of the trials stored whole."""
        return {r[0] for r in self.db.execute("SELECT trial_id FROM trials")}

    def failures(self) -> list[tuple[str, int, str]]:
        return list(self.db.execute("SELECT * FROM failures ORDER BY trial_id, attempt"))

    def rows(self, table: str, where: str = "", args: tuple[Any, ...] = ()) -> list[dict[str, Any]]:
        """Every row of a table as dicts, in primary-key order (``where`` is SQL)."""
        if table not in ("trials", "robot_iterations", "iterations", "groundings", "maps"):
            raise StoreError(f"no table {table!r}")
        with closing(self.db.execute(f"SELECT * FROM {table} {where}", args)) as cur:
            names = [d[0] for d in cur.description]
            return [dict(zip(names, row, strict=True)) for row in cur]

    def iter_dump(self, skip_columns: tuple[str, ...] = ("wall_seconds",)) -> Iterator[str]:
        """Every stored result as text lines in a fixed order (to compare two runs)."""
        for table in ("trials", "robot_iterations", "iterations", "groundings", "maps"):
            for row in sorted(self.rows(table), key=lambda r: json.dumps(_key(r))):
                yield table + " " + json.dumps(
                    {k: _text(v) for k, v in row.items() if k not in skip_columns},
                    sort_keys=True,
                )


def _cell(value: Any) -> Any:
    if isinstance(value, dict):
        return json.dumps(value, sort_keys=True)
    if isinstance(value, bool):
        return int(value)
    return value


def _text(value: Any) -> Any:
    return value.hex() if isinstance(value, bytes) else value


def _key(row: dict[str, Any]) -> list[Any]:
    return [row.get(k) for k in ("trial_id", "iteration", "robot", "label")]
