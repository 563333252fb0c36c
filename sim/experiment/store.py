"""The results store of a run: one SQLite file (standard library ``sqlite3``).

Layout: ``meta`` (the run's grid document and its hash), ``trials`` (one row per
finished trial), ``robot_iterations`` (per robot and iteration), ``iterations`` (per
iteration), ``groundings`` (every robot's groundings at the end of a trial, in world and
own coordinates), ``maps`` (the own maps of the first robots of a trial, for the
Fig 14.2 analogue), ``failures`` (trials whose worker raised, with the error) and
``checkpoints`` (the latest checkpoint of each unfinished trial, see below) and
``recordings`` (per recorded trial and iteration, what happened in it, for replay:
``groundsim.experiment.recording``; written with the trial's results, in one transaction).

Crash safety. The database runs in WAL mode; every trial's rows are written in one
transaction together with its ``trials`` row, and only the coordinating process ever
writes. A run killed at any moment (Ctrl-C, kill -9, a crashed worker) therefore holds
each trial either whole or not at all: restarting runs exactly the trials without a
``trials`` row, and primary keys refuse any duplicate. A finished run has every trial
and recomputes nothing. A store opened with a grid that differs from the stored one is
refused with ``GridMismatchError``, naming what differs.

One writer at a time. Opening a store to run (with a spec) takes an exclusive lock on
``results.sqlite.lock`` beside it, held until the store is closed; a second run on the
same directory is refused at once with ``StoreBusyError`` (otherwise it would compute
the same trials and crash on the first duplicate). The operating system drops the lock
when its process dies, so a killed run never leaves a stale one.

Checkpoints. A trial in progress saves its state after every iteration
(``groundsim.experiment.checkpoint``); the workers send it to the coordinator, which keeps
the latest one per trial in ``checkpoints``, one row replaced in one transaction (a
checkpoint is there whole or not at all). Finishing a trial writes its rows and deletes
its checkpoint in the same transaction, so a killed run holds, for every trial, either
its results, or its latest checkpoint, or nothing. They live here rather than as files
beside the store because only the coordinator writes, and a Dask worker on another
machine may share no file system with it; and because one transaction then covers both
a trial's results and the end of its checkpoint.

Never overwritten. Before anything is written, a file that is not SQLite, is damaged
(``PRAGMA quick_check``) or holds tables of some other program is refused and left as
it is. Opening a store only to read it (no spec: the report) never writes to it, and
works in a read-only directory too.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import sqlite3
from collections.abc import Iterator
from contextlib import closing
from pathlib import Path
from typing import IO, Any

from .checkpoint import Checkpoint
from .spec import Cell, ExperimentSpec

__all__ = ["SCHEMA_VERSION", "GridMismatchError", "ResultStore", "StoreBusyError", "StoreError"]

SCHEMA_VERSION = 2
"""2 added ``trials.cpu_seconds``; a version-1 database is read as it is and upgraded in
place when a run continues in it (``_upgrade``)."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS trials (
    trial_id TEXT PRIMARY KEY, cell TEXT NOT NULL, strategy TEXT NOT NULL,
    reference TEXT NOT NULL, team_size INTEGER NOT NULL, arena INTEGER NOT NULL,
    layout TEXT NOT NULL, seed INTEGER NOT NULL, iterations INTEGER NOT NULL,
    dropped_messages INTEGER NOT NULL, invalid_actions INTEGER NOT NULL,
    wall_seconds REAL NOT NULL, cpu_seconds REAL);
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
CREATE TABLE IF NOT EXISTS checkpoints (
    trial_id TEXT PRIMARY KEY, iterations INTEGER NOT NULL, fingerprint TEXT NOT NULL,
    task TEXT NOT NULL, digest TEXT NOT NULL, state BLOB NOT NULL);
CREATE TABLE IF NOT EXISTS recordings (
    trial_id TEXT NOT NULL, iteration INTEGER NOT NULL, data BLOB NOT NULL,
    PRIMARY KEY (trial_id, iteration));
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
_TABLES = (
    "meta", "trials", "robot_iterations", "iterations", "groundings", "maps", "failures",
    "checkpoints", "recordings",
)  # fmt: skip


class StoreError(RuntimeError):
    """The results file cannot be used (not a run database, or a newer schema)."""


class GridMismatchError(StoreError):
    """The run directory holds results of a different grid than the one given."""


class StoreBusyError(StoreError):
    """Another process is running on this store (it holds the writer's lock)."""


class ResultStore:
    """One run's SQLite database. Open with a spec to run, or without one to read."""

    def __init__(self, path: str | Path, spec: ExperimentSpec | None = None) -> None:
        self.path = Path(path)
        self._lock: IO[str] | None = None
        self.db = self._open_to_write() if spec is not None else self._open_to_read()
        try:
            meta = self.meta()
            try:
                version = int(meta.get("schema_version", SCHEMA_VERSION))
            except ValueError:
                raise StoreError(f"{self.path}: not a usable results database: schema "
                                 f"version {meta['schema_version']!r}") from None  # fmt: skip
            if version not in (1, SCHEMA_VERSION):
                raise StoreError(
                    f"{self.path}: schema version {version}, expected {SCHEMA_VERSION} "
                    "(or 1); it was made by a newer version of this runner"
                )
            if spec is not None:
                if version == 1:
                    self._upgrade()
                self._bind(spec, meta)
            elif "grid" not in meta:
                raise StoreError(f"{self.path}: this database holds no run")
        except BaseException:
            self.close()
            raise

    def _open_to_read(self) -> sqlite3.Connection:
        """Open without ever writing: a report must not change the file it reads, nor
        create tables in a database that turns out not to be a run's.

        Read-write mode first (nothing is written; it lets the last connection tidy
        up the "-wal" and "-shm" files as a run's own connections do), then read-only
        (a read-only file), then immutable: a WAL database needs its "-shm" index file
        even to read and cannot create one in a read-only directory, but with no
        "-wal" file beside it every result is in the main file, which cannot change."""
        if not self.path.is_file():
            raise StoreError(f"{self.path}: no results database here")
        uri = self.path.resolve().as_uri()  # percent-encodes spaces, '?' and '#'
        wal = self.path.with_name(self.path.name + "-wal")
        modes = ["mode=rw", "mode=ro"]
        if not (wal.exists() and wal.stat().st_size > 0):
            modes.append("mode=ro&immutable=1")
        failure: sqlite3.OperationalError | None = None
        for mode in modes:
            db = None
            try:
                db = sqlite3.connect(f"{uri}?{mode}", uri=True, timeout=30.0,
                                     isolation_level=None)  # fmt: skip
                names = self._check(db)
                if "meta" not in names:  # an empty file, or a run killed as it began
                    raise StoreError(f"{self.path}: this database holds no run")
                return db
            except StoreError:
                if db is not None:
                    db.close()
                raise
            except sqlite3.OperationalError as exc:  # cannot open, or not read-only
                if db is not None:
                    db.close()
                failure = exc
            except sqlite3.DatabaseError as exc:
                if db is not None:
                    db.close()
                raise StoreError(
                    f"{self.path}: not a usable results database: {exc}"
                ) from None
        hint = f" (its directory may be read-only while {wal.name} still holds results)"
        raise StoreError(f"{self.path}: cannot read the results database: {failure}"
                         f"{hint if len(modes) == 2 else ''}")  # fmt: skip

    def _open_to_write(self) -> sqlite3.Connection:
        run_dir = self.path.parent
        if run_dir.exists() and not run_dir.is_dir():
            raise StoreError(f"{run_dir}: cannot be the run directory: it is a file")
        try:
            run_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"{run_dir}: cannot create the run directory: "
                             f"{exc.strerror or exc}") from None  # fmt: skip
        lock_path = self.path.with_name(self.path.name + ".lock")
        new_lock = not lock_path.exists()
        self._lock = _take_lock(self.path)
        db = None
        try:
            db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self._check(db)
            db.execute("PRAGMA journal_mode=WAL")
            db.execute("PRAGMA synchronous=NORMAL")
            db.executescript(_SCHEMA)
        except (StoreError, sqlite3.DatabaseError) as exc:
            if db is not None:
                db.close()
            if new_lock:  # leave a refused directory as it was found
                with contextlib.suppress(OSError):
                    lock_path.unlink()
            self._release()
            if isinstance(exc, StoreError):
                raise
            if isinstance(exc, sqlite3.OperationalError):
                raise StoreError(f"{self.path}: cannot write the results database: {exc}; "
                                 "is the run directory writable?") from None  # fmt: skip
            raise StoreError(f"{self.path}: not a usable results database: {exc}") from None
        return db

    def _check(self, db: sqlite3.Connection) -> set[str]:
        """Refuse a damaged file or another program's database before using it.

        ``quick_check`` reads every page, so damage shows now rather than as a crash
        halfway through a report; it takes about a second per 100 MB."""
        names = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        foreign = sorted(n for n in names - set(_TABLES) if not n.startswith("sqlite_"))
        if foreign:
            raise StoreError(
                f"{self.path}: not a results database of this runner (it holds the "
                f"tables {foreign}); it was left unchanged: use another --out directory"
            )
        problems = [r[0] for r in db.execute("PRAGMA quick_check")]
        if problems != ["ok"]:
            raise StoreError(f"{self.path}: not a usable results database: damaged "
                             f"({'; '.join(problems[:3])})")  # fmt: skip
        return names

    def _upgrade(self) -> None:
        """Version 1 to 2, in one transaction: the trials table gains ``cpu_seconds``,
        NULL for the trials stored before (their CPU time was never measured)."""
        with self.transaction() as db:
            db.execute("ALTER TABLE trials ADD COLUMN cpu_seconds REAL")
            db.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'",
                       (str(SCHEMA_VERSION),))  # fmt: skip

    def _bind(self, spec: ExperimentSpec, meta: dict[str, str]) -> None:
        grid = spec.grid_document()
        if "grid" in meta:
            try:
                stored = json.loads(meta["grid"])
            except ValueError:
                raise StoreError(f"{self.path}: not a usable results database: its "
                                 "stored grid is not JSON") from None  # fmt: skip
            if not isinstance(stored, dict) or stored != json.loads(json.dumps(grid)):
                old = stored if isinstance(stored, dict) else {}
                differs = sorted(k for k in set(old) | set(grid) if old.get(k) != grid.get(k))
                made_from = meta.get("spec_source") or meta.get("name") or "unknown"
                raise GridMismatchError(
                    f"{self.path} holds a run of a different grid (differs in {differs}), "
                    f"made from {made_from}; use another --out directory, or delete this "
                    "one to start again"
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
        with contextlib.suppress(AttributeError):  # a failed open has no connection
            self.db.close()
        self._release()

    def _release(self) -> None:
        if self._lock is not None:
            self._lock.close()  # closing the file drops the lock
            self._lock = None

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
        with self._errors("cannot store a trial"):
            self._write_trial(result)

    def _write_trial(self, result: dict[str, Any]) -> None:
        trial_id = result["trial_id"]
        cell = Cell.from_key(result["cell"])  # the variant, if any, is in the key only
        with self.transaction() as db:
            db.execute("DELETE FROM checkpoints WHERE trial_id = ?", (trial_id,))
            db.execute(
                "INSERT INTO trials VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    trial_id, result["cell"], cell.strategy, cell.reference, cell.team_size,
                    cell.arena, cell.layout, int(result["seed"]), len(result["iterations"]),
                    int(result["dropped_messages"]), int(result["invalid_actions"]),
                    float(result.get("wall_seconds", 0.0)),
                    _optional_float(result.get("cpu_seconds")),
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
            db.executemany(
                "INSERT INTO recordings VALUES (?, ?, ?)",
                [(trial_id, int(i), blob) for i, blob in result.get("recordings", {}).items()],
            )

    def write_checkpoint(self, checkpoint: Checkpoint) -> bool:
        """Keep ``checkpoint`` as its trial's latest, unless the store holds a later
        one or the trial is finished; True if it was kept. Atomic: the trial's
        checkpoint row is replaced in one transaction."""
        c = checkpoint
        with self._errors("cannot store a checkpoint"), self.transaction() as db:
            if db.execute("SELECT 1 FROM trials WHERE trial_id = ?", (c.trial_id,)).fetchone():
                return False
            cur = db.execute(
                "INSERT INTO checkpoints VALUES (?, ?, ?, ?, ?, ?) ON CONFLICT (trial_id) "
                "DO UPDATE SET iterations = excluded.iterations, fingerprint = "
                "excluded.fingerprint, task = excluded.task, digest = excluded.digest, "
                "state = excluded.state WHERE excluded.iterations > checkpoints.iterations",
                (c.trial_id, c.iterations, c.fingerprint, c.task, c.digest, c.state),
            )
            return cur.rowcount > 0

    def checkpoints(self) -> dict[str, Checkpoint]:
        """The latest checkpoint of every unfinished trial that has one."""
        with self._errors("cannot read"):
            rows = self.db.execute(
                "SELECT trial_id, iterations, fingerprint, task, digest, state FROM checkpoints"
            ).fetchall()
        return {r[0]: Checkpoint(r[0], int(r[1]), r[2], r[3], r[4], bytes(r[5])) for r in rows}

    def drop_checkpoint(self, trial_id: str) -> None:
        """Delete a trial's checkpoint (one that was refused)."""
        with self._errors("cannot write"), self.transaction() as db:
            db.execute("DELETE FROM checkpoints WHERE trial_id = ?", (trial_id,))

    def note_code(self, fingerprint: str, commit: str | None = None) -> bool:
        """Record the sources' fingerprint (and the checkout's commit, when known) for
        this session of the run; True if an earlier session ran on different sources."""
        meta = self.meta()
        earlier = {v for k, v in meta.items() if k.startswith("code:")}
        with self._errors("cannot write"), self.transaction() as db:
            db.execute("INSERT OR IGNORE INTO meta VALUES (?, ?)", (f"code:{fingerprint}",
                                                                    fingerprint))  # fmt: skip
            if commit:
                db.execute("INSERT OR IGNORE INTO meta VALUES (?, ?)", (f"commit:{commit}",
                                                                        commit))  # fmt: skip
        return bool(earlier) and earlier != {fingerprint}

    def write_failure(self, trial_id: str, error: str) -> None:
        """Record that a trial's worker failed (the trial stays pending)."""
        with self._errors("cannot write"), self.transaction() as db:
            (attempt,) = db.execute(
                "SELECT COUNT(*) FROM failures WHERE trial_id = ?", (trial_id,)
            ).fetchone()
            db.execute("INSERT INTO failures VALUES (?, ?, ?)", (trial_id, attempt, error))

    # ------------------------------------------------------------------ reading

    @contextlib.contextmanager
    def _errors(self, doing: str) -> Iterator[None]:
        """SQLite's errors (a full disk, damage quick_check could not see, a table
        missing from a half-made file) as a StoreError naming the file."""
        try:
            yield
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: {doing}: {exc}") from None

    def meta(self) -> dict[str, str]:
        with self._errors("cannot read"):
            return dict(self.db.execute("SELECT key, value FROM meta").fetchall())

    def done_ids(self) -> set[str]:
        """Ids of the trials stored whole."""
        with self._errors("cannot read"):
            return {r[0] for r in self.db.execute("SELECT trial_id FROM trials")}

    def failures(self) -> list[tuple[str, int, str]]:
        with self._errors("cannot read"):
            return list(self.db.execute("SELECT * FROM failures ORDER BY trial_id, attempt"))

    def recorded_trials(self) -> list[str]:
        """Ids of the stored trials that have a recording, in order."""
        if not self._has_recordings():
            return []
        with self._errors("cannot read"):
            rows = self.db.execute("SELECT DISTINCT trial_id FROM recordings ORDER BY trial_id")
            return [r[0] for r in rows]

    def recordings(self, trial_id: str) -> dict[int, bytes]:
        """A trial's recordings (encoded, see ``groundsim.experiment.recording``) by iteration."""
        if not self._has_recordings():
            return {}
        with self._errors("cannot read"):
            rows = self.db.execute("SELECT iteration, data FROM recordings WHERE trial_id = ? "
                                   "ORDER BY iteration", (trial_id,)).fetchall()  # fmt: skip
        return {int(i): bytes(data) for i, data in rows}

    def _has_recordings(self) -> bool:
        # a store written before recordings existed, opened only to read, has no table
        with self._errors("cannot read"):
            return self.db.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND "
                                   "name = 'recordings'").fetchone() is not None  # fmt: skip

    def rows(self, table: str, where: str = "", args: tuple[Any, ...] = ()) -> list[dict[str, Any]]:
        """Every row of a table as dicts, in primary-key order (``where`` is SQL)."""
        if table not in ("trials", "robot_iterations", "iterations", "groundings", "maps"):
            raise StoreError(f"no table {table!r}")
        with self._errors("cannot read"), closing(
            self.db.execute(f"SELECT * FROM {table} {where}", args)
        ) as cur:
            names = [d[0] for d in cur.description]
            return [dict(zip(names, row, strict=True)) for row in cur]

    def iter_dump(
        self, skip_columns: tuple[str, ...] = ("wall_seconds", "cpu_seconds")
    ) -> Iterator[str]:
        """Every stored result as text lines in a fixed order (to compare two runs)."""
        for table in ("trials", "robot_iterations", "iterations", "groundings", "maps"):
            for row in sorted(self.rows(table), key=lambda r: json.dumps(_key(r))):
                yield table + " " + json.dumps(
                    {k: _text(v) for k, v in row.items() if k not in skip_columns},
                    sort_keys=True,
                )


def _optional_float(value: Any) -> float | None:
    return None if value is None else float(value)


def _take_lock(path: Path) -> IO[str]:
    """The writer's lock on ``<path>.lock``, taken without waiting; the file names the
    holder so that a refused run can say who holds it."""
    lock_path = path.with_name(path.name + ".lock")
    try:
        handle = open(lock_path, "a+", encoding="utf-8")  # noqa: SIM115 (held open)
    except OSError as exc:
        raise StoreError(f"{path.parent}: cannot write in the run directory: "
                         f"{exc.strerror or exc}") from None  # fmt: skip
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock (one run at a time is then up to the user)
        return handle
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.seek(0)
        holder = handle.read().strip() or "another process"
        handle.close()
        raise StoreBusyError(
            f"{path}: another run is writing to this store ({holder}); wait for it to "
            "end, or use another --out directory"
        ) from None
    handle.seek(0)
    handle.truncate()
    handle.write(f"pid {os.getpid()} on {socket.gethostname()}\n")
    handle.flush()
    return handle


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
