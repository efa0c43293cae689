"""A campaign's rows on disk: a journal while it runs, a Parquet table when it is done.

The journal is a text file of one JSON object per line: first a header naming the
campaign (a digest of its base configuration and runs), then one line per finished row,
flushed to disk as it arrives. An interrupted campaign (Ctrl-C, a killed process, a lost
machine) keeps every row whose line is whole; a torn last line is ignored. Resuming reads
the rows back and runs only the missing indices.

The table (``results.parquet``) has one row per run, sorted by ``run_index``, its
columns typed from the configuration keys (:data:`host_tools.config.SPECS`).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterable

import pyarrow as pa
import pyarrow.parquet as pq

from host_tools.campaigns.rows import COUNT_METRICS, MACHINE_COLUMNS, ROW_METRICS
from host_tools.config import SPECS, ConfigError

HEAD = ("run_index", "point", "repeat")


def digest(obj) -> str:
    """A stable digest of a JSON-able description of a campaign."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:16]


class Journal:
    """Append-only rows of one campaign at ``path``; see the module text."""

    def __init__(self, path: str, campaign: str, n_runs: int, resume: bool):
        self.path = path
        self.rows: dict[int, dict] = {}
        if os.path.exists(path):
            head, rows = _read(path)
            if not resume:
                raise ConfigError(
                    f"an interrupted campaign's {len(rows)} rows are in '{path}' "
                    f"(allowed: --resume to finish it, --fresh to discard them)"
                )
            if head.get("campaign") != campaign:
                raise ConfigError(
                    f"--resume: '{path}' is the journal of another campaign "
                    f"(allowed: the same command as the interrupted one, or --fresh)"
                )
            self.rows = {r["run_index"]: r for r in rows if r["run_index"] < n_runs}
            self._fh = open(path, "a")  # noqa: SIM115 (held open while rows arrive)
        else:
            self._fh = open(path, "w")  # noqa: SIM115
            self._write({"campaign": campaign, "runs": n_runs})

    def _write(self, obj: dict) -> None:
        self._fh.write(json.dumps(obj) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def add(self, rows: Iterable[dict]) -> int:
        """Record the rows not yet recorded; return how many were new."""
        new = [r for r in rows if r["run_index"] not in self.rows]
        for r in new:
            self.rows[r["run_index"]] = r
        if new:
            self._fh.write("".join(json.dumps(r) + "\n" for r in new))
            self._fh.flush()
            os.fsync(self._fh.fileno())
        return len(new)

    def close(self) -> None:
        self._fh.close()

    def remove(self) -> None:
        self.close()
        os.remove(self.path)


def _read(path: str) -> tuple[dict, list[dict]]:
    with open(path) as fh:
        lines = fh.read().split("\n")
    objs = []
    for line in lines:
        try:
            objs.append(json.loads(line))
        except json.JSONDecodeError:
            continue  # a torn line (the process died while writing it) or the end
    if not objs or "campaign" not in objs[0]:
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
