"""A campaign's rows on disk: a journal while it runs, a Parquet table when it is done.

The journal is a text file of one JSON object per line: first a header naming the
campaign (a digest of its base configuration and runs), then one line per finished row,
flushed to disk as it arrives. The file is created with the first row, so a campaign that
fails before any row (an unreachable cluster) leaves nothing that blocks its retry. An
interrupted campaign (Ctrl-C, a killed process, a lost machine) keeps every row whose line
is whole. Resuming reads the rows back and runs only the missing indices.

A journal is data with a schema: each row carries its campaign's digest and a checksum
of its own text (``sum``, the digest inside it), and on reading it is checked against the
table's schema (:func:`check_row`: the campaign, the run index inside it, every column
of its type, every number finite, the status one of the statuses) and against the run it
claims (its swept values and seed, where the campaign gives them). A row that fails
(torn, edited, of another campaign or version) is discarded, counted in one warning line
on stderr, and run again; it never reaches the table.

The journal is a command's own file: it is opened without following a link and without
blocking, and a link, a FIFO or a folder at its path is refused in one line
(:func:`gpcemu.output.folders.open_companion`); a write that fails (a full disk) is one line
naming it.

The table (``results.parquet``) has one row per run, sorted by ``run_index``, its
columns typed from the configuration keys (:data:`gpcemu.core.config.SPECS`).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import stat
import sys
from collections.abc import Callable, Iterable

import pyarrow as pa
import pyarrow.parquet as pq

from gpcemu.campaigns.rows import COUNT_METRICS, MACHINE_COLUMNS, ROW_METRICS, STATUSES
from gpcemu.core.config import SPECS
from gpcemu.output.errors import ConfigError
from gpcemu.output.folders import OutputError, open_companion

HEAD = ("run_index", "point", "repeat")


def digest(obj) -> str:
    """A stable digest of a JSON-able description of a campaign."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:16]


def row_sum(row: dict) -> str:
    """The checksum of a row: a digest of its JSON text without its own ``sum``."""
    return digest({k: v for k, v in row.items() if k != "sum"})


def check_row(
    obj,
    sch: pa.Schema,
    n_runs: int,
    index_key: str = "run_index",
    campaign: str | None = None,
    expected: Callable[[int], dict] | None = None,
) -> str | None:
    """Why ``obj`` is not a valid row of the journal of ``campaign`` of ``n_runs`` rows
    of ``sch`` (None: it is): the checksum, the campaign, the index, each column's type,
    finite numbers, and the values ``expected(index)`` says its run has."""
    if not isinstance(obj, dict):
        return "not an object"
    if obj.get("sum") != row_sum(obj):
        return "checksum"
    if campaign is not None and obj.get("campaign") != campaign:
        return "campaign"
    idx = obj.get(index_key)
    if isinstance(idx, bool) or not isinstance(idx, int) or not 0 <= idx < n_runs:
        return f"{index_key} {idx!r}"
    for k, v in (expected(idx) if expected else {}).items():
        if obj.get(k) != v or type(obj.get(k)) is not type(v):
            return f"{k} = {obj.get(k)!r}, its run has {v!r}"
    for f in sch:
        if f.name not in obj:
            return f"{f.name} missing"
        v = obj[f.name]
        if v is None:
            continue
        if pa.types.is_integer(f.type):
            ok = isinstance(v, int) and not isinstance(v, bool)
        elif pa.types.is_floating(f.type):
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        else:
            ok = isinstance(v, str)
        if not ok:
            return f"{f.name} = {v!r}"
    if "status" in sch.names and obj["status"] not in STATUSES:
        return f"status {obj['status']!r}"
    return None


def discard(path: str) -> None:
    """Remove the journal at ``path`` (``--fresh``, or a campaign that finished); a link,
    a FIFO or a folder there is not a journal and is refused in one line."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise OutputError(f"the journal '{path}': {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise OutputError(
            f"the journal '{path}': is not a regular file (a link, a FIFO or a folder; "
            f"allowed: a journal gpcemu wrote, or nothing there)"
        )
    try:
        os.remove(path)
    except OSError as exc:
        raise OutputError(f"the journal '{path}': {exc.strerror}") from None


class Journal:
    """Append-only rows of one campaign at ``path``; see the module text. ``sch``: the
    rows' schema (checked on reading); ``index_key``: the column that numbers them;
    ``expected(index)``: the values the run of that index has (its swept values and
    seed), which a journalled row must carry."""

    def __init__(
        self,
        path: str,
        campaign: str,
        n_runs: int,
        resume: bool,
        sch: pa.Schema,
        index_key: str = "run_index",
        expected: Callable[[int], dict] | None = None,
    ):
        self.path = path
        self.campaign, self.n_runs, self.index_key = campaign, n_runs, index_key
        self.rows: dict[int, dict] = {}
        self.discarded = 0
        self._fh = None
        if os.path.lexists(path):
            head, objs = _read(path)
            if not resume:
                raise ConfigError(
                    f"an interrupted campaign's {len(objs)} rows are in '{path}' "
                    f"(allowed: --resume to finish it, --fresh to discard them)"
                )
            if head.get("campaign") != campaign:
                raise ConfigError(
                    f"--resume: '{path}' is the journal of another campaign "
                    f"(allowed: the same command as the interrupted one, or --fresh)"
                )
            for obj in objs:
                if check_row(obj, sch, n_runs, index_key, campaign, expected) is None:
                    self.rows.setdefault(obj[index_key], obj)
                else:
                    self.discarded += 1
            if self.discarded:
                print(
                    f"gpcemu: warning: {self.discarded} row(s) of the journal '{path}' failed "
                    f"their check (checksum, campaign, schema, index or the run's values) "
                    f"and are run again",
                    file=sys.stderr,
                )
            self._fh = open_companion(path, "the journal", os.O_WRONLY | os.O_APPEND, "a")

    def _append(self, objs: list[dict]) -> None:
        try:
            if self._fh is None:  # the first row creates the journal
                flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL
                self._fh = open_companion(self.path, "the journal", flags, "w")
                objs = [{"campaign": self.campaign, "runs": self.n_runs}, *objs]
            self._fh.write("".join(json.dumps(o, allow_nan=False) + "\n" for o in objs))
            self._fh.flush()
            os.fsync(self._fh.fileno())
        except OSError as exc:
            raise OutputError(
                f"the journal '{self.path}': {exc.strerror or exc} (the rows before are kept)"
            ) from None

    def add(self, rows: Iterable[dict]) -> int:
        """Record the rows not yet recorded; return how many were new."""
        new = [r for r in rows if r[self.index_key] not in self.rows]
        for r in new:
            r["campaign"] = self.campaign
            r["sum"] = row_sum(r)
            self.rows[r[self.index_key]] = r
        if new:
            self._append(new)
        return len(new)

    def close(self) -> None:
        if self._fh is not None:
            with contextlib.suppress(OSError):
                self._fh.close()

    def remove(self) -> None:
        self.close()
        discard(self.path)


def _read(path: str) -> tuple[dict, list]:
    with open_companion(path, "the journal", os.O_RDONLY, "r") as fh:
        try:
            lines = fh.read().split("\n")
        except (OSError, UnicodeDecodeError):
            lines = []
    objs = []
    for line in lines:
        try:
            objs.append(json.loads(line, parse_constant=lambda c: c))  # NaN: a string
        except json.JSONDecodeError:
            if line:  # a torn line (or garbage): counted as discarded
                objs.append(None)
    if not objs or not isinstance(objs[0], dict) or "campaign" not in objs[0]:
        raise ConfigError(f"'{path}' is not a campaign journal (allowed: --fresh to discard it)")
    return objs[0], objs[1:]


def _type(key: str) -> pa.DataType:
    if key in HEAD or key in COUNT_METRICS or key == "gyro.seed":
        return pa.int64()
    if key in ROW_METRICS or key == "wall_s":
        return pa.float64()
    spec = SPECS.get(key)
    if spec is not None and spec.kind is int:
        return pa.int64()
    if spec is not None and spec.kind is float:
        return pa.float64()
    return pa.string()


def schema(swept: list[str], extra: tuple[str, ...] = ()) -> pa.Schema:
    """The table's columns: index, swept keys, seed, metrics, status, machine columns."""
    names = [*HEAD, *swept, "gyro.seed", *extra, *ROW_METRICS, "status", "message"]
    names += list(MACHINE_COLUMNS)
    return pa.schema([(n, _type(n)) for n in dict.fromkeys(names)])


def to_table(rows: Iterable[dict], sch: pa.Schema) -> pa.Table:
    """The rows as a table of ``sch``, sorted by run index."""
    ordered = sorted(rows, key=lambda r: r["run_index"])
    cols = {f.name: [r.get(f.name) for r in ordered] for f in sch}
    return pa.Table.from_pydict(cols, schema=sch)


def write_table(table: pa.Table, path: str) -> None:
    pq.write_table(table, path)


def read_table(path: str) -> pa.Table:
    return pq.read_table(path)
