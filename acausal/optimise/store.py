"""The evaluation store: every design evaluation of every study, in one SQLite file.

An evaluation is keyed by (model hash, settings hash, design codes): the model
hash names the compiled model, the settings hash the procedures and objective
settings, and the codes are the design's integer codes in variable order. The
store holds each key at most once, so a design already evaluated is never
simulated again, by this study or any other using the same model and settings.

Two tables:

``evaluations``
    ``id``, ``model_hash``, ``settings_hash``, ``codes`` (canonical JSON array
    of ints), ``design_values`` (JSON ``{variable: decoded value}``), ``results``
    (JSON ``{procedure: table}``, the raw procedure results, so objectives can
    be recomputed), ``objectives`` (JSON ``{name: value}``), ``status`` (``ok``
    or ``failed``), ``message`` (why it failed), ``seconds`` (wall-clock time
    of the evaluation on its worker), ``created`` (ISO 8601, UTC) and
    ``worker`` (``host:pid``); UNIQUE (model_hash, settings_hash, codes).
``study_evaluations``
    ``study``, ``evaluation`` (an ``evaluations.id``), ``position`` (order of
    first request within the study) and ``reused`` (1 for a design taken from
    the store, which costs the study nothing); primary key (study, evaluation).

A study's budget is the number of its links with ``reused = 0``: the designs
simulated for it, those before an interruption included.

The file is recognised by its SQLite ``application_id`` and versioned by its
``user_version``; any other file is refused with an :class:`InputDataError`.
"""

from __future__ import annotations

import csv
import io
import json
import operator
import os
import socket
import sqlite3
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, NamedTuple

from acausal.errors import InputDataError, Location
from acausal.files import write_atomically

__all__ = ["SCHEMA_VERSION", "Evaluation", "EvaluationStore", "Key", "canonical_codes"]

#: Version of the tables below; a file with another version is refused, not migrated.
SCHEMA_VERSION = 1
#: "ACAU": marks an SQLite file as an acausal evaluation store.
APPLICATION_ID = 0x41434155
#: How long a write waits for another process's transaction before giving up [s].
BUSY_TIMEOUT = 60.0
SQLITE_HEADER = b"SQLite format 3\x00"
STATUSES = ("ok", "failed")

SCHEMA = (
    """CREATE TABLE evaluations (
        id INTEGER PRIMARY KEY,
        model_hash TEXT NOT NULL,
        settings_hash TEXT NOT NULL,
        codes TEXT NOT NULL,
        design_values TEXT NOT NULL,
        results TEXT NOT NULL,
        objectives TEXT NOT NULL,
        status TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
        message TEXT,
        seconds REAL NOT NULL,
        created TEXT NOT NULL,
        worker TEXT NOT NULL,
        UNIQUE (model_hash, settings_hash, codes)
    )""",
    """CREATE TABLE study_evaluations (
        study TEXT NOT NULL,
        evaluation INTEGER NOT NULL REFERENCES evaluations (id),
        position INTEGER NOT NULL,
        reused INTEGER NOT NULL CHECK (reused IN (0, 1)),
        PRIMARY KEY (study, evaluation),
        UNIQUE (study, position)
    )""",
)
TABLES = frozenset({"evaluations", "study_evaluations"})

#: The columns of ``evaluations`` in the order of :class:`Evaluation`'s fields.
COLUMNS = (
    "model_hash",
    "settings_hash",
    "codes",
    "design_values",
    "results",
    "objectives",
    "status",
    "message",
    "seconds",
    "created",
    "worker",
    "id",
)
INSERT_EVALUATION = (
    f"INSERT INTO evaluations ({', '.join(COLUMNS[:-1])}) VALUES ({', '.join('?' * (len(COLUMNS) - 1))})"
    " ON CONFLICT (model_hash, settings_hash, codes) DO NOTHING"
)
# The position is the next free one of the study, so links keep the order of first request.
INSERT_LINK = (
    "INSERT INTO study_evaluations (study, evaluation, position, reused)"
    " SELECT :study, :evaluation, COALESCE(MAX(position) + 1, 0), :reused"
    " FROM study_evaluations WHERE study = :study"
    " ON CONFLICT (study, evaluation) DO "
)
# A design the study simulated counts even if it was first linked as reused.
LINK_SIMULATED = INSERT_LINK + "UPDATE SET reused = 0"
LINK_REUSED = INSERT_LINK + "NOTHING"
# Keys travel as one JSON parameter, so a batch is one query whatever its size.
SELECT_KEYS = (
    f"SELECT {', '.join(COLUMNS)} FROM evaluations WHERE (model_hash, settings_hash, codes) IN"
    " (SELECT json_extract(value, '$[0]'), json_extract(value, '$[1]'),"
    " json_extract(value, '$[2]') FROM json_each(?))"
)
SELECT_STUDY = (
    f"SELECT {', '.join('e.' + name for name in COLUMNS)} FROM study_evaluations l"
    " JOIN evaluations e ON e.id = l.evaluation WHERE l.study = ? ORDER BY l.position"
)


def canonical_codes(codes: Iterable[int]) -> tuple[int, ...]:
    """The design codes as a tuple of Python ints (numpy integers accepted, floats refused)."""
    return tuple(operator.index(code) for code in codes)


def _codes_text(codes: tuple[int, ...]) -> str:
    return json.dumps(list(codes), separators=(",", ":"))


def _to_json(data: Any) -> str:
    # Procedure tables often hold numpy arrays and scalars: both have ``tolist``.
    def plain(value):
        if hasattr(value, "tolist"):
            return value.tolist()
        raise TypeError(f"cannot store a {type(value).__name__} as JSON")

    return json.dumps(data, default=plain, separators=(",", ":"))


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def _this_worker() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


class Key(NamedTuple):
    """What identifies an evaluation: model hash, settings hash, design codes."""

    model_hash: str
    settings_hash: str
    codes: tuple[int, ...]


@dataclass(frozen=True)
class Evaluation:
    """One evaluated design.

    Attributes
    ----------
    model_hash, settings_hash:
        The compiled model, and the procedures and objective settings, as hashes.
    codes:
        The design's integer codes in variable order (made a tuple of ints).
    values:
        The decoded design, ``{variable: value}``.
    results:
        The raw procedure results, ``{procedure: table}``, JSON-compatible
        (numpy arrays are stored as lists).
    objectives:
        ``{name: value}``; empty or partial for a failed design.
    status:
        ``"ok"`` or ``"failed"``.
    message:
        Why the evaluation failed (required when it did).
    seconds:
        Wall-clock time the worker spent on the evaluation.
    created:
        When the evaluation finished, ISO 8601 in UTC (default: now).
    worker:
        Who ran it, ``host:pid`` (default: this process).
    id:
        The store's id of the row; ``None`` until stored.
    """

    model_hash: str
    settings_hash: str
    codes: tuple[int, ...]
    values: dict[str, Any]
    results: dict[str, Any]
    objectives: dict[str, float]
    status: str = "ok"
    message: str | None = None
    seconds: float = 0.0
    created: str = field(default_factory=_now)
    worker: str = field(default_factory=_this_worker)
    id: int | None = None

    def __post_init__(self):
        object.__setattr__(self, "codes", canonical_codes(self.codes))
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, not {self.status!r}")
        if self.status == "failed" and not self.message:
            raise ValueError("a failed evaluation needs a message saying why")

    @property
    def key(self) -> Key:
        """(model hash, settings hash, codes)."""
        return Key(self.model_hash, self.settings_hash, self.codes)


def _evaluation_from_row(row: tuple) -> Evaluation:
    model_hash, settings_hash, codes, *documents = row[:6]
    decoded = (json.loads(document) for document in documents)
    return Evaluation(model_hash, settings_hash, tuple(json.loads(codes)), *decoded, *row[6:])


class EvaluationStore:
    """The evaluation store in the SQLite file ``path``, created if absent.

    Parameters
    ----------
    path:
        The store's file. Its folder is created if needed.

    Raises
    ------
    InputDataError
        If the file is not SQLite, is damaged, belongs to something else, has
        another schema version, or cannot be opened.

    Notes
    -----
    The journal is write-ahead (WAL), so readers never block the writer and a
    killed process leaves the file consistent. ``synchronous = FULL`` makes
    every commit durable across a power cut too, not only a process crash
    (which NORMAL with WAL already survives): its cost, one fsync per batch, is
    nothing beside the seconds of simulation a batch holds, and a committed
    evaluation that vanished would be simulated again and counted twice.

    The store pickles as its path and reopens on unpickling, so an object that
    holds it can be sent to another process (a pickle only ever travels between
    this run's own processes; nothing is unpickled from a file).
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path).expanduser().resolve()
        self._connection: sqlite3.Connection | None = None
        self._refuse_non_sqlite()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self._translated_errors():
            # Autocommit mode: transactions are opened explicitly in ``_transaction``.
            self._connection = sqlite3.connect(
                self.path, timeout=BUSY_TIMEOUT, isolation_level=None
            )
            try:
                self._open()
            except BaseException:
                self.close()
                raise

    def _refuse_non_sqlite(self) -> None:
        """Refuse a file that is not SQLite at all, before SQLite touches it."""
        try:
            with self.path.open("rb") as stream:
                header = stream.read(len(SQLITE_HEADER))
        except FileNotFoundError:
            return
        except OSError as error:
            raise self._error(
                f"cannot be read ({error.strerror})", "give another file for the store (--db PATH)"
            ) from None
        # An empty file is a new database to SQLite.
        if header and header != SQLITE_HEADER:
            raise self._error(
                "is not an SQLite file",
                "give another file for the store (--db PATH), or move this one away",
            )

    def _open(self) -> None:
        connection = self._connection
        # Validate before anything is written, so a foreign file is left untouched.
        if not self._is_empty():
            self._check_schema()
            problems = [row[0] for row in connection.execute("PRAGMA quick_check")]
            if problems != ["ok"]:
                lines = [
                    line
                    for row in problems
                    for line in row.splitlines()
                    if not line.startswith("***")  # "*** in database main ***"
                ]
                raise sqlite3.DatabaseError("; ".join(lines[:3]))
        connection.execute("PRAGMA journal_mode = WAL")
        connection.execute("PRAGMA synchronous = FULL")
        connection.execute("PRAGMA foreign_keys = ON")
        with self._transaction():
            # Checked again under the write lock: another process may have created it.
            if self._is_empty():
                for statement in SCHEMA:
                    connection.execute(statement)
                connection.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                connection.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            else:
                self._check_schema()

    def _is_empty(self) -> bool:
        connection = self._connection
        tables = connection.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
        identity = connection.execute("PRAGMA application_id").fetchone()[0]
        return tables == 0 and identity == 0

    def _check_schema(self) -> None:
        connection = self._connection
        identity = connection.execute("PRAGMA application_id").fetchone()[0]
        version = connection.execute("PRAGMA user_version").fetchone()[0]
        tables = {
            row[0]
            for row in connection.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
        }
        if identity != APPLICATION_ID:
            raise self._error(
                "is an SQLite file but not an acausal evaluation store",
                "give another file for the store (--db PATH)",
            )
        if version != SCHEMA_VERSION:
            newer = "a newer" if version > SCHEMA_VERSION else "an older"
            raise self._error(
                f"was written by {newer} acausal (store schema {version}; this version reads "
                f"{SCHEMA_VERSION})",
                "use the acausal version that wrote it, or give another file (--db PATH)",
            )
        if not tables >= TABLES:
            missing = ", ".join(sorted(TABLES - tables))
            raise self._error(f"is damaged: table(s) {missing} missing", _DAMAGED_HINT)

    def _error(self, message: str, hint: str) -> InputDataError:
        return InputDataError(
            f"the evaluation store {message}", Location(file=str(self.path)), hint=hint
        )

    @contextmanager
    def _translated_errors(self) -> Iterator[None]:
        """Turn SQLite's errors about the file into an :class:`InputDataError` naming it."""
        try:
            yield
        except sqlite3.IntegrityError:
            raise  # a broken invariant of this module, not the user's file
        except sqlite3.OperationalError as error:
            text = str(error)
            if "locked" in text or "busy" in text:
                raise self._error(
                    f"is locked by another process ({text})",
                    "wait for the other run to finish, or give another file (--db PATH)",
                ) from None
            if "full" in text:
                raise self._error(
                    f"cannot grow: the disk is full ({text})", "free some space and resume"
                ) from None
            if "unable to open" in text or "readonly" in text:
                raise self._error(
                    f"cannot be opened for writing ({text})",
                    "check the path and its permissions, or give another file (--db PATH)",
                ) from None
            raise self._error(f"is damaged ({text})", _DAMAGED_HINT) from None
        except sqlite3.DatabaseError as error:
            raise self._error(f"is damaged ({error})", _DAMAGED_HINT) from None

    @contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        connection = self._connection
        # IMMEDIATE takes the write lock first: no deadlock upgrading a read lock.
        connection.execute("BEGIN IMMEDIATE")
        try:
            yield connection
        except BaseException:
            connection.execute("ROLLBACK")
            raise
        connection.execute("COMMIT")

    def _select(self, keys: Iterable[Key]) -> dict[Key, Evaluation]:
        parameter = json.dumps([[m, s, _codes_text(codes)] for m, s, codes in keys])
        rows = self._connection.execute(SELECT_KEYS, (parameter,)).fetchall()
        return {evaluation.key: evaluation for evaluation in map(_evaluation_from_row, rows)}

    def lookup(
        self, model_hash: str, settings_hash: str, codes_batch: Iterable[Iterable[int]]
    ) -> dict[tuple[int, ...], Evaluation]:
        """The stored evaluations among a batch of designs, in one query.

        Parameters
        ----------
        model_hash, settings_hash:
            The model and the procedure and objective settings of the study.
        codes_batch:
            Designs as codes in variable order.

        Returns
        -------
        dict
            ``{codes: Evaluation}`` for the designs in the store; the others are absent.
        """
        keys = {Key(model_hash, settings_hash, canonical_codes(codes)) for codes in codes_batch}
        if not keys:
            return {}
        with self._translated_errors():
            found = self._select(keys)
        return {key.codes: evaluation for key, evaluation in found.items()}

    def record(self, study: str, evaluations: Iterable[Evaluation]) -> list[Evaluation]:
        """Store a batch of evaluations simulated for ``study``, atomically.

        Each design is linked to the study as simulated (it counts towards the
        budget). A key already in the store is not written again.

        Parameters
        ----------
        study:
            The study's name.
        evaluations:
            The evaluations; their ``id`` is ignored.

        Returns
        -------
        list of Evaluation
            The stored rows, in the order given, with their ids: for a key that
            was already stored, the existing row.
        """
        evaluations = list(evaluations)
        if not evaluations:
            return []
        rows = [
            (
                e.model_hash,
                e.settings_hash,
                _codes_text(e.codes),
                _to_json(e.values),
                _to_json(e.results),
                _to_json(e.objectives),
                e.status,
                e.message,
                float(e.seconds),
                e.created,
                e.worker,
            )
            for e in evaluations
        ]
        with self._translated_errors(), self._transaction() as connection:
            connection.executemany(INSERT_EVALUATION, rows)
            stored = self._select(e.key for e in evaluations)
            _link(connection, study, [stored[e.key] for e in evaluations], reused=False)
        return [stored[e.key] for e in evaluations]

    def link(self, study: str, keys: Iterable[Key | tuple]) -> list[Evaluation]:
        """Link designs already in the store to ``study`` as reused (not counted).

        Parameters
        ----------
        study:
            The study's name.
        keys:
            ``(model_hash, settings_hash, codes)`` of stored evaluations, e.g.
            ``evaluation.key`` of the results of :meth:`lookup`.

        Returns
        -------
        list of Evaluation
            The linked evaluations, in the order given.

        Raises
        ------
        KeyError
            If a key is not in the store (nothing is linked then).
        """
        keys = [Key(m, s, canonical_codes(codes)) for m, s, codes in keys]
        if not keys:
            return []
        with self._translated_errors(), self._transaction() as connection:
            stored = self._select(keys)
            missing = [key for key in keys if key not in stored]
            if missing:
                raise KeyError(f"{len(missing)} design(s) not in the store, e.g. {missing[0]}")
            _link(connection, study, [stored[key] for key in keys], reused=True)
        return [stored[key] for key in keys]

    def simulated_count(self, study: str) -> int:
        """How many unique designs were simulated for ``study`` (its budget used)."""
        return self._count(study, reused=0)

    def reused_count(self, study: str) -> int:
        """How many designs ``study`` took from the store without simulating them."""
        return self._count(study, reused=1)

    def _count(self, study: str, reused: int) -> int:
        with self._translated_errors():
            return self._connection.execute(
                "SELECT count(*) FROM study_evaluations WHERE study = ? AND reused = ?",
                (study, reused),
            ).fetchone()[0]

    def evaluations(self, study: str) -> list[Evaluation]:
        """Every evaluation of ``study``, simulated or reused, in order of first request."""
        with self._translated_errors():
            rows = self._connection.execute(SELECT_STUDY, (study,)).fetchall()
        return [_evaluation_from_row(row) for row in rows]

    def export_csv(
        self,
        study: str,
        path: str | os.PathLike,
        variables: Sequence[str],
        objective_names: Sequence[str],
    ) -> None:
        """Write ``evaluations.csv`` of ``study`` atomically.

        Columns: one per design variable with its 1-based code (named as the
        variable), ``value_<variable>`` with its decoded value, one per
        objective, ``status`` and ``seconds`` (wall-clock). A value or
        objective a design lacks (e.g. a failed one) is left empty.

        Parameters
        ----------
        study:
            The study's name.
        path:
            The CSV file to write.
        variables:
            The design variables' names, in the order of the codes.
        objective_names:
            The objectives to write, in column order.
        """
        text = io.StringIO()
        writer = csv.writer(text, lineterminator="\n")
        writer.writerow(
            [*variables, *(f"value_{name}" for name in variables), *objective_names]
            + ["status", "seconds"]
        )
        for evaluation in self.evaluations(study):
            if len(evaluation.codes) != len(variables):
                raise ValueError(
                    f"evaluation {evaluation.id} has {len(evaluation.codes)} codes, "
                    f"but {len(variables)} variables were given"
                )
            writer.writerow(
                [
                    *evaluation.codes,
                    *(evaluation.values.get(name, "") for name in variables),
                    *(evaluation.objectives.get(name, "") for name in objective_names),
                    evaluation.status,
                    evaluation.seconds,
                ]
            )
        write_atomically(Path(path), text.getvalue())

    def close(self) -> None:
        """Close the file (a second call does nothing)."""
        if self._connection is not None:
            self._connection.close()
            self._connection = None

    def __enter__(self) -> EvaluationStore:
        return self

    def __exit__(self, *exception) -> None:
        self.close()

    # A connection cannot cross processes: pickle the path, reopen on arrival.
    def __getstate__(self) -> dict:
        return {"path": str(self.path)}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["path"])

    def __repr__(self) -> str:
        return f"EvaluationStore({str(self.path)!r})"


def _link(
    connection: sqlite3.Connection, study: str, evaluations: list[Evaluation], reused: bool
) -> None:
    connection.executemany(
        LINK_REUSED if reused else LINK_SIMULATED,
        [{"study": study, "evaluation": e.id, "reused": int(reused)} for e in evaluations],
    )


_DAMAGED_HINT = (
    "move the file away to start a new store; `sqlite3 FILE .recover` may save its evaluations"
)
