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
CREATE TABLE IF NOT EXISTS masks (case_index INTEGER PRIMARY KEY, origin TEXT, pre BLOB, post BLOB);
"""


class Study:
    """An open study file (``open_study``)."""

    def __init__(self, con: sqlite3.Connection, path: Path) -> None:
        self.con, self.path = con, path

    def done(self) -> dict[int, dict]:
        """The trials already in the file, by case index."""
        return {int(k): json.loads(r) for k, r in self.con.execute("SELECT case_index, row FROM trials")}

    def add(self, row: dict, masks: dict | None = None) -> None:
        """Write one trial's row (``case`` is its key) and its masks (``origin`` [px], the
        ``pre`` and ``post`` crops as PNG bytes), and commit."""
        if masks is not None:
            self.con.execute("INSERT OR REPLACE INTO masks VALUES (?, ?, ?, ?)",
                             (int(row["case"]), json.dumps(masks["origin"]), masks["pre"], masks["post"]))
        self.con.execute(
            "INSERT OR REPLACE INTO trials VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (int(row["case"]), row.get("object"), row.get("category"), row.get("method"), row.get("strategy"),
             row.get("scene_seed"), int(bool(row["pass"])), row.get("os"), row.get("oe"), row.get("reason"),
             row.get("wall_s"), json.dumps(row, default=_plain)))
        self.con.commit()

    def masks(self, case: int):
        """The trial's pre- and post-grasp mask crops (bool arrays) and their origin, or None."""
        r = self.con.execute("SELECT origin, pre, post FROM masks WHERE case_index = ?", (int(case),)).fetchone()
        if r is None:
            return None
        import imageio.v3 as iio

        return json.loads(r[0]), iio.imread(r[1]) > 127, iio.imread(r[2]) > 127

    def meta(self) -> dict:
        """The study's keys and values."""
        return {k: json.loads(v) for k, v in self.con.execute("SELECT key, value FROM study")}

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


def open_existing(path: str | Path) -> Study:
    """An existing study file, to read (``autograsp report``)."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: no such study file (write one with `autograsp bench protocol --db FILE`)")
    try:
        con = sqlite3.connect(f"file:{p}?mode=ro", uri=True)
        con.execute("SELECT COUNT(*) FROM trials").fetchone()
    except sqlite3.Error as err:
        raise ConfigError(f"{p}: not a study file ({err})") from None
    return Study(con, p)


def encode_masks(pre, post, margin: int = 8) -> dict:
    """The two masks cropped to what either covers (``margin`` px round it), as PNG bytes."""
    import imageio.v3 as iio
    import numpy as np

    both = np.asarray(pre, bool) | np.asarray(post, bool)
    if not both.any():
        both[both.shape[0] // 2, both.shape[1] // 2] = True
    v, u = np.nonzero(both)
    v0, v1 = max(0, v.min() - margin), min(both.shape[0], v.max() + margin + 1)
    u0, u1 = max(0, u.min() - margin), min(both.shape[1], u.max() + margin + 1)

    def png(m):
        return iio.imwrite("<bytes>", (np.asarray(m, bool)[v0:v1, u0:u1] * 255).astype(np.uint8), extension=".png")

    return {"origin": [int(u0), int(v0)], "pre": png(pre), "post": png(post)}
