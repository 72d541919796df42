"""The sweep store: an embedded SQLite database in WAL mode, one row per case.

A row is keyed by its case key (a hash of the full spec and the drakevia version,
``drakevia.sweep.cases.case_key``) and holds the inputs (one column per axis, named by
the field's dotted name), the outcome (success, V at impact, objective, cost, largest
violation, solve time, SIP rounds, solver status, failure reason) and the plan JSON
(zlib-compressed). Rows are written as results arrive, each batch in one transaction:
a process killed at any moment leaves every committed row and no half-written one, and
a key is written once (``INSERT OR IGNORE``), so a rerun never duplicates.
"""

from __future__ import annotations

import json
import sqlite3
import time
import zlib
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from drakevia.errors import InputError

if TYPE_CHECKING:  # pandas is imported only inside load(): drakevia.sweep stays cheap to import
    import pandas as pd

    from drakevia.planning.results import KickPlan

__all__ = ["FORMAT", "Store", "load", "load_plan"]

FORMAT = "drakevia-sweep-store 1"

_COLUMNS = (("key", "TEXT PRIMARY KEY"), ("sweep", "TEXT NOT NULL"), ("case_index", "INTEGER"),
            ("stage", "TEXT NOT NULL"), ("parent", "TEXT"), ("scale", "REAL"), ("kind", "TEXT"),
            ("inputs", "TEXT NOT NULL"), ("success", "INTEGER NOT NULL"), ("vx", "REAL"), ("vy", "REAL"),
            ("vz", "REAL"), ("objective", "REAL"), ("cost", "REAL"), ("max_violation", "REAL"),
            ("violations", "TEXT"), ("solve_time_s", "REAL"), ("sip_rounds", "INTEGER"), ("status", "TEXT"),
            ("reason", "TEXT"), ("wall_s", "REAL"), ("ended_at", "REAL"), ("worker", "TEXT"),
            ("drakevia_version", "TEXT"), ("finished_at", "REAL"), ("plan", "BLOB"),
            # added after the first stores were written (``_setup`` adds them to an older store)
            ("iterations", "INTEGER"), ("warm", "TEXT"), ("warm_from", "TEXT"), ("warm_reason", "TEXT"),
            ("warm_s", "REAL"))
_FIXED = tuple(name for name, _ in _COLUMNS)


def _quote(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


def _cell(value: Any) -> Any:
    """An input value as an SQLite cell: numbers and text as they are, anything else as JSON."""
    if value is None or isinstance(value, (int, float, str)):
        return int(value) if isinstance(value, bool) else value
    return json.dumps(value)


def _read_meta(path: Path) -> dict[str, str]:
    """The meta table of an existing store, read without changing the file (read-only, no WAL switch)."""
    try:
        con = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
        try:
            meta = dict(con.execute("SELECT key, value FROM meta").fetchall())
            meta["sweeps"] = json.dumps([r[0] for r in con.execute("SELECT id FROM sweeps")])
        finally:
            con.close()
    except sqlite3.DatabaseError:
        meta = {}
    if meta.get("format") != FORMAT:
        raise InputError("--store", path,
                         f"a drakevia sweep store ({FORMAT}), or a path that does not exist yet")
    return meta


class Store:
    """An open sweep store. Use ``Store.open`` (it checks the store belongs to the sweep)."""

    def __init__(self, path: Path, con: sqlite3.Connection) -> None:
        self.path = path
        self._con = con

    @classmethod
    def open(cls, path: str | Path, sweep: str, definition: dict[str, Any], columns: list[str],
             append: bool = False) -> Store:
        """Open (or create) the store of sweep ``sweep``.

        Raises:
            InputError: the file is not a sweep store, or it holds another sweep and
                ``append`` is False. The file is then left exactly as it was.
        """
        path = Path(path)
        if path.exists():
            cls.check(path, sweep, append)
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
        con = sqlite3.connect(path, timeout=60.0, isolation_level=None)
        con.execute("PRAGMA journal_mode=WAL")
        con.execute("PRAGMA synchronous=FULL")
        store = cls(path, con)
        store._setup(sweep, definition, columns)
        return store

    @staticmethod
    def check(path: str | Path, sweep: str, append: bool = False) -> set[str]:
        """Check, read-only, that an existing ``path`` may take sweep ``sweep``; returns its row keys.

        Raises:
            InputError: not a sweep store, or another sweep's store and ``append`` is False.
        """
        path = Path(path)
        known = json.loads(_read_meta(path)["sweeps"])
        if sweep not in known and not append:
            raise InputError("--store", path,
                             f"a store of this sweep (it holds sweep {', '.join(known)}, "
                             f"this file is sweep {sweep}); pass --append to add this sweep's cases to it")
        con = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
        try:
            return {r[0] for r in con.execute("SELECT key FROM results")}
        finally:
            con.close()

    def _setup(self, sweep: str, definition: dict[str, Any], columns: list[str]) -> None:
        con = self._con
        con.execute("BEGIN IMMEDIATE")
        try:
            con.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
            con.execute("CREATE TABLE IF NOT EXISTS sweeps (id TEXT PRIMARY KEY, definition TEXT NOT NULL, "
                        "added_at REAL NOT NULL)")
            con.execute(f"CREATE TABLE IF NOT EXISTS results ({', '.join(f'{n} {t}' for n, t in _COLUMNS)})")
            present = {r[1] for r in con.execute("PRAGMA table_info(results)")}
            for name, kind in _COLUMNS:
                if name not in present:  # a store written by an earlier drakevia
                    con.execute(f"ALTER TABLE results ADD COLUMN {name} {kind}")
            con.execute("INSERT OR IGNORE INTO meta VALUES ('format', ?)", (FORMAT,))
            con.execute("INSERT OR IGNORE INTO meta VALUES ('columns', '[]')")
            have = json.loads(con.execute("SELECT value FROM meta WHERE key = 'columns'").fetchone()[0])
            for name in columns:
                if name not in have:
                    con.execute(f"ALTER TABLE results ADD COLUMN {_quote(name)}")
                    have.append(name)
            con.execute("UPDATE meta SET value = ? WHERE key = 'columns'", (json.dumps(have),))
            con.execute("INSERT OR IGNORE INTO sweeps VALUES (?, ?, ?)",
                        (sweep, json.dumps(definition), time.time()))
            con.execute("COMMIT")
        except BaseException:
            con.execute("ROLLBACK")
            raise
        self.columns = have

    def keys(self) -> set[str]:
        """The keys of every stored row."""
        return {r[0] for r in self._con.execute("SELECT key FROM results")}

    def plan_blob(self, key: str) -> bytes | None:
        """The stored plan of ``key`` (zlib-compressed KickPlan JSON), or None if no such row."""
        row = self._con.execute("SELECT plan FROM results WHERE key = ?", (key,)).fetchone()
        return None if row is None else row[0]

    def succeeded(self) -> set[str]:
        """The keys of the stored plans (not re-plans) that succeeded."""
        return {r[0] for r in self._con.execute("SELECT key FROM results WHERE stage = 'plan' AND success")}

    def add(self, rows: Iterable[dict[str, Any]], sweep: str) -> int:
        """Write rows in one transaction; a key already stored is left as it is. Returns rows written."""
        import drakevia

        names = [*_FIXED, *self.columns]
        sql = (f"INSERT OR IGNORE INTO results ({', '.join(_quote(n) for n in names)}) "
               f"VALUES ({', '.join('?' for _ in names)})")
        con, written = self._con, 0
        con.execute("BEGIN IMMEDIATE")
        try:
            for row in rows:
                values = {**row, "sweep": sweep, "drakevia_version": drakevia.__version__,
                          "finished_at": time.time(), "inputs": json.dumps(row["inputs"]),
                          "violations": json.dumps(row["violations"]) if row.get("violations") else None,
                          "success": int(bool(row["success"]))}
                cells = [values.get(n) for n in _FIXED] + [_cell(row["inputs"].get(c)) for c in self.columns]
                written += con.execute(sql, cells).rowcount
            con.execute("COMMIT")
        except BaseException:
            con.execute("ROLLBACK")
            raise
        return written

    def close(self) -> None:
        """Close the connection to the store."""
        self._con.close()


def load(store: str | Path, plans: bool = False) -> pd.DataFrame:
    """The rows of a sweep store as a pandas DataFrame, one row per case.

    ``wall_s`` is the case's time on its worker (plan or re-plan, model loading included),
    ``ended_at`` the worker's clock when it finished, ``finished_at`` the client's when
    the row was stored (epoch seconds).

    Columns: the inputs (one per axis, by dotted name), then key, stage, parent, scale,
    kind, success, vx, vy, vz, objective, cost, max_violation, solve_time_s, sip_rounds,
    status, reason, ..., iterations, and the warm start: ``warm`` (None: a cold start;
    "used": warm-started from the plan ``warm_from``; "failed": that warm start failed, after
    ``warm_s`` s, for ``warm_reason``, and the row is the cold re-run). With ``plans=True`` also
    ``plan``: the plan JSON as a dict.
    """
    import pandas as pd

    path = Path(store)
    if not path.exists():
        raise InputError("store", path, "an existing drakevia sweep store")
    meta = _read_meta(path)
    columns = json.loads(meta["columns"])
    con = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    try:
        present = {r[1] for r in con.execute("PRAGMA table_info(results)")}  # older stores lack some
        wanted = [*columns, *(n for n in _FIXED if (plans or n != "plan") and n in present)]
        frame = pd.read_sql_query(f"SELECT {', '.join(_quote(n) for n in wanted)} FROM results "
                                  "ORDER BY sweep, case_index, stage, scale", con)
    finally:
        con.close()
    frame["success"] = frame["success"].astype(bool)
    if plans:
        frame["plan"] = [None if b is None else json.loads(zlib.decompress(b)) for b in frame["plan"]]
    return frame


def load_plan(store: str | Path, key: str) -> KickPlan:
    """The KickPlan stored under ``key`` (a row's ``key`` column)."""
    from drakevia.planning.results import KickPlan

    path = Path(store)
    _read_meta(path)
    con = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    try:
        row = con.execute("SELECT plan FROM results WHERE key = ?", (key,)).fetchone()
    finally:
        con.close()
    if row is None or row[0] is None:
        raise InputError("key", key, f"the key of a row with a plan in {path}")
    data = json.loads(zlib.decompress(row[0]))
    if not data.get("samples"):
        raise InputError("key", key, "a row stored with its samples (this sweep had keep_samples: false; "
                         "plan the row's spec again for the whole plan)")
    return KickPlan.from_dict(data)
