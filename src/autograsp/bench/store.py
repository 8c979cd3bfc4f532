"""A study's results in one SQLite file: what the study is (method, strategy, seed, hand,
objects, sensors: the ``study`` table, one row per key) and one row per trial (``trials``:
the case index as the key, the columns a person filters on, and the whole row as JSON).

A trial is written, and committed, as soon as it ends, so an interrupted study loses at
most the trial it was in; ``open_study(..., resume=True)`` hands back the trials already
done, and the study runs only the others. A file from another study (a different method,
seed, ...) is refused rather than mixed in.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

from autograsp.errors import ConfigError

SCHEMA = """
CREATE TABLE IF NOT EXISTS study (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS trials (
    case_index INTEGER PRIMARY KEY,
    object TEXT, category TEXT, method TEXT, strategy TEXT, scene_seed INTEGER,
    pass INTEGER NOT NULL, os REAL, oe REAL, reason TEXT, wall_s REAL,
    row TEXT NOT NULL
);
"""


class Study:
    """An open study file (``open_study``)."""

    def __init__(self, con: sqlite3.Connection, path: Path) -> None:
        self.con, self.path = con, path

    def done(self) -> dict[int, dict]:
        """The trials already in the file, by case index."""
        return {int(k): json.loads(r) for k, r in self.con.execute("SELECT case_index, row FROM trials")}

    def add(self, row: dict) -> None:
        """Write one trial's row (``case`` is its key) and commit."""
        self.con.execute(
            "INSERT OR REPLACE INTO trials VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (int(row["case"]), row.get("object"), row.get("category"), row.get("method"), row.get("strategy"),
             row.get("scene_seed"), int(bool(row["pass"])), row.get("os"), row.get("oe"), row.get("reason"),
             row.get("wall_s"), json.dumps(row, default=_plain)))
        self.con.commit()

    def close(self) -> None:
        self.con.close()


def _plain(x):
    import numpy as np

    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON: {type(x).__name__}")


def open_study(path: str | Path, study: dict, resume: bool = False) -> Study:
    """Open (create) the study file ``path`` for ``study`` (key -> value). An existing file
    with trials needs ``resume``; one from a different study is refused."""
    p = Path(path)
    if p.exists() and p.is_dir():
        raise ConfigError(f"--db {p}: is a folder; expected a file to write the study to")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        con = sqlite3.connect(p)
        con.executescript(SCHEMA)
    except (OSError, sqlite3.Error) as err:
        raise ConfigError(f"--db {p}: cannot be written ({err})") from None
    have = dict(con.execute("SELECT key, value FROM study"))
    want = {k: json.dumps(v) for k, v in study.items()}
    if have:
        diff = sorted(k for k in set(have) | set(want) if have.get(k) != want.get(k))
        if diff:
            con.close()
            shown = ", ".join(f"{k} {have.get(k, 'unset')} here, {want.get(k, 'unset')} asked" for k in diff)
            raise ConfigError(f"--db {p}: holds another study ({shown}); use another file")
        n = con.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
        if n and not resume:
            con.close()
            raise ConfigError(f"--db {p}: holds {n} trials of this study already; --resume to go on with it, "
                              "or use another file")
    else:
        con.executemany("INSERT INTO study VALUES (?, ?)", sorted(want.items()))
        con.commit()
    return Study(con, p)
