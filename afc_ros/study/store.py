"""The results table of a study: one SQLite file, ``DIR/results.sqlite``, one row per run.

Why SQLite rather than Parquet: the rows arrive a batch at a time for minutes or hours, and
each batch must be safe on disk the moment it is written (Ctrl-C, a killed worker, a machine
that stops).  SQLite commits a batch atomically (write-ahead log; a crash loses at most the
batch being written, never a finished one, and never leaves half a row); running the study
again asks the table which runs it has.  A Parquet file is written whole: appending means a
file per batch and a compaction.  SQLite is in Python's standard library, and pandas
(``read_sql``), DuckDB and the ``sqlite3`` shell read it as they are.

Tables: ``runs`` (run_id primary key, law, grid, draw, seed, ``factor:<name>`` columns, the
metrics of afc_ros.study.runs.metric_columns, error), ``study`` (key/value: the study file,
the scenario's text, their fingerprint, the laws, grid and map for the report).
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Set, Tuple

from ..errors import StudyError
from .spec import Study

RESULTS = "results.sqlite"


def _quote(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


class ResultStore:
    """The study's table in ``out_dir`` (created on first use); one writer: the client."""

    def __init__(self, out_dir: Path, study: Study, columns: Sequence[Tuple[str, str]]) -> None:
        self.path = out_dir / RESULTS
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
            self._db = sqlite3.connect(self.path)
        except (OSError, sqlite3.Error) as exc:
            raise StudyError(f"--out {out_dir}: cannot hold the results: {exc}") from None
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")  # WAL: a commit survives a crash of the process
        self._db.execute("CREATE TABLE IF NOT EXISTS study (key TEXT PRIMARY KEY, value TEXT)")
        known = dict(self._db.execute("SELECT key, value FROM study").fetchall())
        if known and known.get("fingerprint") != study.fingerprint:
            raise StudyError(f"{self.path} holds the results of another study ({known.get('path')}, or this one "
                             "before its factors, laws, seed or scenario changed): use another --out")
        factor_columns = [(f"factor:{f.name}", "") for f in (*study.grid, *study.draws)]
        self.columns = [("run_id", "TEXT PRIMARY KEY"), ("law", "TEXT"), ("grid", "INTEGER"), ("draw", "INTEGER"),
                        ("seed", "INTEGER"), *factor_columns, *columns, ("error", "TEXT")]
        self._db.execute(f"CREATE TABLE IF NOT EXISTS runs ({', '.join(f'{_quote(c)} {t}' for c, t in self.columns)})")
        with self._db:
            self._db.executemany("INSERT OR REPLACE INTO study VALUES (?, ?)", [
                ("fingerprint", study.fingerprint), ("path", study.path), ("name", study.name),
                ("study_file", study.text), ("scenario", study.scenario), ("scenario_file", study.scenario_text),
                ("laws", json.dumps(study.laws)), ("map", json.dumps(study.map)),
                ("grid", json.dumps([{"name": f.name, "labels": f.labels} for f in study.grid])),
                ("tracking_bound", repr(study.tracking_bound)), ("updated", time.strftime("%Y-%m-%dT%H:%M:%S%z"))])
        self._names = [c for c, _ in self.columns]
        self._insert = (f"INSERT OR REPLACE INTO runs ({', '.join(_quote(c) for c in self._names)}) "
                        f"VALUES ({', '.join('?' for _ in self._names)})")

    def done(self) -> Set[str]:
        """The run ids the table holds."""
        return {r for (r,) in self._db.execute("SELECT run_id FROM runs")}

    def write(self, rows: Iterable[Mapping[str, Any]]) -> None:
        """Store ``rows`` in one transaction: on disk when this returns."""
        with self._db:
            self._db.executemany(self._insert, [tuple(row.get(c) for c in self._names) for row in rows])

    def close(self) -> None:
        """Close, leaving one file: the write-ahead log folded back (readers need no -wal/-shm)."""
        self._db.execute("PRAGMA journal_mode=DELETE")
        self._db.close()


def read_rows(out_dir: Path) -> Tuple[Dict[str, str], List[Dict[str, Any]]]:
    """(the study's facts, every row as a mapping) of the table in ``out_dir``."""
    path = out_dir / RESULTS
    if not path.is_file():
        raise StudyError(f"{path}: no results yet (run the study first)")
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            db.row_factory = sqlite3.Row
            facts = {r["key"]: r["value"] for r in db.execute("SELECT key, value FROM study")}
            rows = [dict(r) for r in db.execute("SELECT * FROM runs ORDER BY law, grid, draw")]
        finally:
            db.close()
    except sqlite3.Error as exc:
        raise StudyError(f"{path}: not a study's results table: {exc}") from None
    return facts, rows


def lookup(out_dir: Path, run_id: str, study: Study) -> Optional[Dict[str, Any]]:
    """The stored row of ``run_id``, or None; StudyError if the table is another study's."""
    db = sqlite3.connect(f"file:{out_dir / RESULTS}?mode=ro", uri=True)
    try:
        db.row_factory = sqlite3.Row
        known = {r["key"]: r["value"] for r in db.execute("SELECT key, value FROM study")}
        if known.get("fingerprint") != study.fingerprint:
            raise StudyError(f"{out_dir / RESULTS} holds the results of another study ({known.get('path')}): its "
                             "figures are not this run's")
        row = db.execute("SELECT * FROM runs WHERE run_id = ?", (run_id,)).fetchone()
    finally:
        db.close()
    return dict(row) if row is not None else None
