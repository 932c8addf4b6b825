"""Trial records and the SQLite run database every protocol writes and every report reads.

One row per grasp attempt, keyed by (run, scene, attempt) so a resumed run can never count a trial
twice. SQLite (stdlib) because a benchmark run is a single append-mostly file that must survive a
killed process and be readable while the run goes on; WAL gives both.

Concurrency: the parent process is the only writer. Workers return `TrialRecord`s (they pickle and
round-trip through JSON) and the parent calls `TrialStore.add`; that keeps commit order, resume
bookkeeping and error handling in one place. The busy timeout still lets a report read the file
while the run writes, and makes an accidental second writer wait instead of failing.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, NamedTuple

from harness.errors import GraspbenchError
from harness.execution.outcome import GraspOutcome
from policies.grasp import GRASPNET_ARRAY_SIZE, Grasp

RECORD_VERSION = 1
"""Bumped when TrialRecord's JSON changes incompatibly; from_json refuses other versions."""
SCHEMA_VERSION = 1
"""SQLite `user_version` of the run database; a file with another version is refused, not migrated."""
BUSY_TIMEOUT_S = 30.0
"""How long a connection waits for another's write lock; a trial commit takes milliseconds."""
# In WAL mode both FULL and NORMAL keep every commit through a killed process; only FULL (an fsync of
# the WAL per commit) also keeps it through power loss or an OS crash. Measured on the 2-core dev
# machine (ext4): 0.34 ms per add with FULL, 0.05 ms with NORMAL, against seconds of simulation per
# trial, so the stronger guarantee is free.
SYNCHRONOUS = "FULL"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    run_id TEXT PRIMARY KEY,
    config TEXT NOT NULL,
    created TEXT NOT NULL,
    code_version TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS trials (
    id INTEGER PRIMARY KEY,
    run_id TEXT NOT NULL REFERENCES runs(run_id),
    scene_id TEXT NOT NULL,
    attempt INTEGER NOT NULL,
    scene_index INTEGER NOT NULL,
    policy TEXT NOT NULL,
    protocol TEXT NOT NULL,
    cause TEXT NOT NULL,
    record TEXT NOT NULL,
    UNIQUE (run_id, scene_id, attempt)
);
"""


class StoreError(GraspbenchError):
    """The run database cannot do what was asked; the message says why and what to do."""


class RunConfigMismatch(StoreError):
    """A run id exists with another configuration (or code version) than the one resuming it."""


class DuplicateTrialError(StoreError):
    """A different record was added for a (run, scene, attempt) that is already stored."""


class UnknownRunError(StoreError):
    """A record names a run that was never created in this database."""


class TrialKey(NamedTuple):
    """What identifies a trial within a run; `done_keys` returns these for resuming."""

    scene_id: str
    attempt: int


EXECUTED_RANK = "executed_rank"
"""Record `extra` key: the executed grasp's place in the policy's ranking when the harness skipped
better-ranked grasps the cell cannot execute (`harness.runner.scene_job.executable`); absent when it
ran the policy's first grasp."""
TARGET_HULL_INFLATION = "target_hull_inflation"
"""Record `extra` key: the target's collision hulls exceed the asset pipeline's inflation bound by
this factor (union volume / mesh volume); reports flag the object."""


@dataclass(frozen=True)
class TrialRecord:
    """One grasp attempt, everything a report needs and nothing simulator-specific.

    Attributes:
        run_id: the run this trial belongs to (a row of `runs`).
        protocol: the protocol's name, e.g. "isolated", "pile", "packed", "vgn_pile".
        policy: the policy's name as it should appear in tables.
        object_set: the object set the scene was drawn from.
        scene_id: stable scene identity; two policies that saw the same scene share it (pairing).
        scene_index: position of the scene in the protocol's list (the stable sort order).
        attempt: 0-based attempt within the scene.
        seed: the seed that generated the scene.
        target: instance name the grasp was aimed at (None when the policy proposed nothing).
        grasp: the executed grasp as GraspNet's 17 numbers (`Grasp.to_graspnet_array`), or None.
        outcome: how the attempt ended.
        objects_presented: objects in the scene when it started, the same on every attempt of a
            scene (the denominator of SCR; 1 for isolated scenes).
        started_at_s: Unix time at the start of the attempt.
        wall_times_s: wall-clock seconds per stage: "policy" (planning), the env's stages of this
            attempt ("execute", "observe" with "observe/render" and "observe/cloud", ...), with
            attempt 0 also the scene's setup ("reset/..."), and "total" (planning to record).
        extra: free-form JSON-serialisable details (refinement steps, candidate counts, ...).
    """

    run_id: str
    protocol: str
    policy: str
    object_set: str
    scene_id: str
    scene_index: int
    attempt: int
    seed: int
    target: str | None
    grasp: tuple[float, ...] | None
    outcome: GraspOutcome
    objects_presented: int
    started_at_s: float = 0.0
    wall_times_s: dict[str, float] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("scene_index", "attempt", "seed", "objects_presented"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError(f"TrialRecord.{name} must be an int, got {value!r}")
        if self.scene_index < 0 or self.attempt < 0:
            raise ValueError(f"scene_index and attempt must be >= 0, got {self.scene_index}, {self.attempt}")
        if self.objects_presented < 1:
            raise ValueError(f"objects_presented must be >= 1, got {self.objects_presented}")
        if self.grasp is not None:
            grasp = tuple(float(v) for v in self.grasp)
            if len(grasp) != GRASPNET_ARRAY_SIZE or not all(math.isfinite(v) for v in grasp):
                raise ValueError(f"grasp must be {GRASPNET_ARRAY_SIZE} finite numbers, got {len(grasp)}")
            object.__setattr__(self, "grasp", grasp)
        try:
            json.dumps(self.extra)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"TrialRecord.extra must be JSON-serialisable: {exc}") from exc

    @property
    def key(self) -> TrialKey:
        return TrialKey(self.scene_id, self.attempt)

    @property
    def success(self) -> bool:
        return self.outcome.success

    @staticmethod
    def grasp_array(grasp: Grasp | None) -> tuple[float, ...] | None:
        """The `grasp` field for a Grasp (None stays None)."""
        return None if grasp is None else tuple(float(v) for v in grasp.to_graspnet_array())

    def executed_grasp(self) -> Grasp | None:
        """The executed grasp as a `Grasp` again (None if nothing was executed)."""
        return None if self.grasp is None else Grasp.from_graspnet_array(self.grasp)

    def to_json(self) -> dict[str, Any]:
        return {
            "version": RECORD_VERSION,
            "run_id": self.run_id,
            "protocol": self.protocol,
            "policy": self.policy,
            "object_set": self.object_set,
            "scene_id": self.scene_id,
            "scene_index": self.scene_index,
            "attempt": self.attempt,
            "seed": self.seed,
            "target": self.target,
            "grasp": None if self.grasp is None else list(self.grasp),
            "outcome": self.outcome.to_json(),
            "objects_presented": self.objects_presented,
            "started_at_s": self.started_at_s,
            "wall_times_s": dict(self.wall_times_s),
            "extra": json.loads(json.dumps(self.extra)),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> TrialRecord:
        version = data.get("version")
        if version != RECORD_VERSION:
            raise ValueError(f"TrialRecord JSON version {version!r} is not {RECORD_VERSION}")
        grasp = data.get("grasp")
        return cls(
            run_id=str(data["run_id"]),
            protocol=str(data["protocol"]),
            policy=str(data["policy"]),
            object_set=str(data["object_set"]),
            scene_id=str(data["scene_id"]),
            scene_index=int(data["scene_index"]),
            attempt=int(data["attempt"]),
            seed=int(data["seed"]),
            target=data.get("target"),
            grasp=None if grasp is None else tuple(float(v) for v in grasp),
            outcome=GraspOutcome.from_json(data["outcome"]),
            objects_presented=int(data["objects_presented"]),
            started_at_s=float(data.get("started_at_s", 0.0)),
            wall_times_s={k: float(v) for k, v in data.get("wall_times_s", {}).items()},
            extra=dict(data.get("extra", {})),
        )


@dataclass(frozen=True)
class RunInfo:
    """A row of the `runs` table."""

    run_id: str
    config: dict[str, Any]
    created: str
    code_version: str


def canonical_json(value: Any) -> str:
    """Key-sorted, compact JSON: equal configurations give equal strings (tuples become lists)."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


MAX_DIFFS_SHOWN = 6
"""Differences a config-mismatch message lists before it counts the rest."""
MAX_VALUE_CHARS = 60


def _at(value: Any, path: str) -> Any:
    """The value at a dotted path of `_differences` ("<missing>" where a key is absent)."""
    if path == "<root>":
        return value
    for key in path.split("."):
        if not isinstance(value, dict) or key not in value:
            return "<missing>"
        value = value[key]
    return value


def _short(value: Any) -> str:
    text = canonical_json(value)
    return text if len(text) <= MAX_VALUE_CHARS else text[: MAX_VALUE_CHARS - 3] + "..."


def _differences(old: Any, new: Any, prefix: str = "") -> list[str]:
    """Dotted paths where two JSON values differ, for an error message a person can act on."""
    if isinstance(old, dict) and isinstance(new, dict):
        out: list[str] = []
        for key in sorted(set(old) | set(new), key=str):
            path = f"{prefix}.{key}" if prefix else str(key)
            if key not in old or key not in new:
                out.append(path)
            else:
                out.extend(_differences(old[key], new[key], path))
        return out
    return [] if canonical_json(old) == canonical_json(new) else [prefix or "<root>"]


class TrialStore:
    """A run database: `create_run`, then `add` each record as it finishes; `done_keys` to resume.

    Opening a path creates the file and its tables if needed. Not shareable across processes: a
    forked child must open its own (and, by design, should not write at all; see the module doc).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._pid = os.getpid()
        # isolation_level=None: autocommit, so every statement outside an explicit BEGIN commits at
        # once and nothing is left pending in a half-open implicit transaction.
        self._db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute(f"PRAGMA synchronous={SYNCHRONOUS}")
        self._db.execute("PRAGMA foreign_keys=ON")
        self._db.execute("BEGIN IMMEDIATE")
        try:
            version = int(self._db.execute("PRAGMA user_version").fetchone()[0])
            if version not in (0, SCHEMA_VERSION):
                raise StoreError(
                    f"{self.path}: schema version {version}, this code reads {SCHEMA_VERSION}. "
                    "Fix: use a new database file or the graspbench version that wrote it"
                )
            for statement in filter(str.strip, _SCHEMA.split(";")):
                self._db.execute(statement)
            self._db.execute(f"PRAGMA user_version={SCHEMA_VERSION}")
            self._db.execute("COMMIT")
        except BaseException:
            self._db.execute("ROLLBACK")
            self._db.close()
            raise

    def _conn(self) -> sqlite3.Connection:
        if os.getpid() != self._pid:
            raise StoreError(
                f"{self.path}: this TrialStore was opened in process {self._pid}, not {os.getpid()}. "
                "Fix: return records to the parent and let it add them"
            )
        return self._db

    def _rows(self, sql: str, *params: Any) -> list[Any]:
        return self._conn().execute(sql, params).fetchall()

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> TrialStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # Runs -----------------------------------------------------------------------------------------

    def has_run(self, run_id: str) -> bool:
        return bool(self._rows("SELECT 1 FROM runs WHERE run_id = ?", run_id))

    def run_info(self, run_id: str) -> RunInfo:
        rows = self._rows("SELECT config, created, code_version FROM runs WHERE run_id = ?", run_id)
        if not rows:
            raise UnknownRunError(f"{self.path}: no run {run_id!r}. Fix: create_run it first")
        config, created, code_version = rows[0]
        return RunInfo(run_id, json.loads(config), created, code_version)

    def run_ids(self) -> tuple[str, ...]:
        return tuple(r[0] for r in self._rows("SELECT run_id FROM runs ORDER BY created, run_id"))

    def create_run(
        self,
        run_id: str,
        config: Mapping[str, Any],
        code_version: str,
        *,
        allow_code_change: bool = False,
    ) -> bool:
        """Create the run, or check that resuming it is safe. Returns True when it already existed.

        Resuming with another config raises RunConfigMismatch naming both configs and the keys that
        differ. A different code version also raises unless `allow_code_change`: mixing trials from
        two versions of the harness silently changes what the numbers mean.
        """
        wanted = canonical_json(dict(config))
        db = self._conn()
        db.execute("BEGIN IMMEDIATE")
        try:
            row = db.execute("SELECT config, code_version FROM runs WHERE run_id = ?", (run_id,)).fetchone()
            if row is None:
                created = datetime.now(timezone.utc).isoformat(timespec="microseconds")
                db.execute(
                    "INSERT INTO runs (run_id, config, created, code_version) VALUES (?, ?, ?, ?)",
                    (run_id, wanted, created, code_version),
                )
            db.execute("COMMIT")
        except BaseException:
            db.execute("ROLLBACK")
            raise
        if row is None:
            return False
        stored, stored_code = row
        if stored != wanted:
            old, new = json.loads(stored), json.loads(wanted)
            paths = _differences(old, new)
            shown = "; ".join(
                f"{p}: {_short(_at(old, p))} -> {_short(_at(new, p))}" for p in paths[:MAX_DIFFS_SHOWN]
            )
            more = f" (+{len(paths) - MAX_DIFFS_SHOWN} more)" if len(paths) > MAX_DIFFS_SHOWN else ""
            raise RunConfigMismatch(
                f"{self.path}: run {run_id!r} was made with another configuration; it differs at "
                f"{shown}{more}. Fix: resume with the stored settings and installed versions "
                "(constraints.txt), or start a new run with another --out"
            )
        if stored_code != code_version and not allow_code_change:
            raise RunConfigMismatch(
                f"{self.path}: run {run_id!r} was started by code {stored_code!r}, resuming with "
                f"{code_version!r}. Fix: use a new run id, or pass allow_code_change=True"
            )
        return True

    # Trials ---------------------------------------------------------------------------------------

    def add(self, record: TrialRecord) -> bool:
        """Store one record and commit it before returning. Returns False if it was already stored.

        Adding the identical record again is a no-op (a parent re-delivering what it already
        committed before a crash); a *different* record for a stored key raises
        DuplicateTrialError, because that means a done trial was run again.
        """
        text = json.dumps(record.to_json(), sort_keys=True)
        db = self._conn()
        try:
            self._insert(record, text)
        except sqlite3.IntegrityError:
            if not self.has_run(record.run_id):
                raise UnknownRunError(
                    f"{self.path}: record for run {record.run_id!r}, which does not exist. "
                    "Fix: create_run before adding its trials"
                ) from None
            row = db.execute(
                "SELECT record FROM trials WHERE run_id = ? AND scene_id = ? AND attempt = ?",
                (record.run_id, record.scene_id, record.attempt),
            ).fetchone()
            if row is not None and row[0] == text:
                return False
            raise DuplicateTrialError(
                f"{self.path}: run {record.run_id!r} already has a different record for scene "
                f"{record.scene_id!r} attempt {record.attempt}. Fix: skip keys in done_keys() when resuming"
            ) from None
        return True

    def replace_scene(self, run_id: str, scene_id: str, records: Sequence[TrialRecord]) -> None:
        """Make `records` the scene's records, in one transaction: what an earlier, interrupted or
        retried run of the scene left is dropped, so a scene is never half old and half new."""
        for record in records:
            if (record.run_id, record.scene_id) != (run_id, scene_id):
                raise StoreError(
                    f"{self.path}: replace_scene({run_id!r}, {scene_id!r}) got a record of "
                    f"({record.run_id!r}, {record.scene_id!r}). Fix: pass only that scene's records"
                )
        if not self.has_run(run_id):
            raise UnknownRunError(
                f"{self.path}: records for run {run_id!r}, which does not exist. "
                "Fix: create_run before adding its trials"
            )
        db = self._conn()
        db.execute("BEGIN IMMEDIATE")
        try:
            db.execute("DELETE FROM trials WHERE run_id = ? AND scene_id = ?", (run_id, scene_id))
            for record in records:
                self._insert(record)
            db.execute("COMMIT")
        except BaseException:
            db.execute("ROLLBACK")
            raise

    def _insert(self, record: TrialRecord, text: str | None = None) -> None:
        self._conn().execute(
            "INSERT INTO trials (run_id, scene_id, attempt, scene_index, policy, protocol, cause, record)"
            " VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
            (
                record.run_id,
                record.scene_id,
                record.attempt,
                record.scene_index,
                record.policy,
                record.protocol,
                record.outcome.cause.value,
                text if text is not None else json.dumps(record.to_json(), sort_keys=True),
            ),
        )

    def done_keys(self, run_id: str) -> frozenset[TrialKey]:
        rows = self._rows("SELECT scene_id, attempt FROM trials WHERE run_id = ?", run_id)
        return frozenset(TrialKey(s, int(a)) for s, a in rows)

    def records(self, run_id: str) -> tuple[TrialRecord, ...]:
        """The run's records by scene index, scene id and attempt: the same order however they ran."""
        order = "ORDER BY scene_index, scene_id, attempt"
        rows = self._rows(f"SELECT record FROM trials WHERE run_id = ? {order}", run_id)
        return tuple(TrialRecord.from_json(json.loads(r[0])) for r in rows)

    def count(self, run_id: str) -> int:
        return int(self._rows("SELECT COUNT(*) FROM trials WHERE run_id = ?", run_id)[0][0])
