"""A campaign's journal is data with a schema: rows checked on reading (checksum, campaign,
index, types, finite numbers, status, the swept values and seed of the run they claim), a
failing row discarded with a count in one warning line
and run again, never reaching the table; the journal created only once the cluster is
reached, so a failure to connect never blocks the retry."""

from __future__ import annotations

import json
import math
import os
import socket
import time
from pathlib import Path

import pytest

from gpcemu.campaigns.axes import SweepSpec, grid_axis
from gpcemu.campaigns.rows import run_row
from gpcemu.campaigns.sweep import campaign_of, journal_path, prepare
from gpcemu.campaigns.table import Journal, check_row, row_sum, schema
from gpcemu.core.config import resolve
from gpcemu_testing import run_cli
from gpcemu_testing.cases import rows_of, same

GRID = "controller.alpha=0.6,0.65,0.7,0.75,0.8,0.85"
ARGS = ["sweep", "--grid", GRID, "--workers", "0", "--duration", "0.1", "--no-progress"]


def _journal(out: str) -> tuple[Path, list[dict]]:
    """A journal of the sweep ``ARGS`` as an interrupted run leaves it: its first four
    rows, real rows of real runs."""
    base = resolve(flags={"scenario.duration_s": 0.1})
    spec = SweepSpec(grid=[grid_axis(GRID)])
    runs = prepare(base, spec)
    sch = schema(["controller.alpha"])
    j = Journal(journal_path(out), campaign_of(base, runs), len(runs), False, sch)
    j.add([run_row(base, r) for r in runs[:4]])
    j.close()
    lines = Path(j.path).read_text().splitlines()
    return Path(j.path), [json.loads(x) for x in lines]


def _resign(row: dict) -> str:
    row["sum"] = row_sum(row)
    return json.dumps(row)


@pytest.mark.parametrize(
    "tamper, why",
    [
        (lambda r: _resign({**r, "itse": math.nan}), "NaN"),
        (lambda r: json.dumps({**r, "itse": r["itse"] * 0.5}), "hand-edited value"),
        (lambda r: _resign({**r, "itse": "0.001"}), "a string for a float"),
        (lambda r: _resign({**r, "saturations": 1.5}), "a float for a count"),
        (lambda r: _resign({**r, "run_index": 99}), "index outside the campaign"),
        (lambda r: _resign({**r, "status": "great"}), "unknown status"),
        (lambda r: _resign({k: v for k, v in r.items() if k != "iae"}), "missing column"),
        (lambda r: json.dumps(r)[:-7], "torn line"),
        (lambda r: _resign({**r, "campaign": "0123456789abcdef"}), "another campaign's row"),
        (lambda r: _resign({k: v for k, v in r.items() if k != "campaign"}), "no campaign"),
        (lambda r: _resign({**r, "controller.alpha": 0.85}), "another run's swept value"),
        (lambda r: _resign({**r, "gyro.seed": r["gyro.seed"] + 1}), "another seed"),
        (lambda r: _resign({**r, "point": 5}), "another run's point"),
    ],
)
def test_a_row_that_fails_its_check_is_run_again_never_tabled(tmp_path, tamper, why):
    out = str(tmp_path / "s")
    path, (head, *rows) = _journal(out)
    lines = [json.dumps(head)] + [json.dumps(r) for r in rows]
    lines[2] = tamper(dict(rows[1]))
    path.write_text("\n".join(lines) + "\n")
    res = run_cli(*ARGS, "--out", out, "--resume", "--json")
    assert res.returncode == 0, (why, res.stderr)
    assert res.stderr.strip().splitlines() == [
        f"gpcemu: warning: 1 row(s) of the journal '{path}' failed their check "
        "(checksum, campaign, schema, index or the run's values) and are run again"
    ], why
    assert json.loads(res.stdout)["timing"]["resumed_rows"] == 3
    assert run_cli(*ARGS, "--out", str(tmp_path / "whole")).returncode == 0
    assert same(rows_of(out), rows_of(tmp_path / "whole")), why
    assert all(math.isfinite(r["itse"]) for r in rows_of(out))


def test_check_row_names_what_is_wrong():
    sch = schema(["controller.alpha"])
    base = resolve(flags={"scenario.duration_s": 0.05})
    row = run_row(base, prepare(base, SweepSpec(grid=[grid_axis(GRID)]))[0])
    row["sum"] = row_sum(row)
    assert check_row(row, sch, 6) is None
    assert check_row({**row, "iae": 1.0}, sch, 6) == "checksum"
    assert check_row(row, sch, 0) == "run_index 0"
    bad = {**row, "iae": math.inf}
    bad["sum"] = row_sum(bad)
    assert check_row(bad, sch, 6) == "iae = inf"


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_an_unreachable_scheduler_fails_fast_and_never_blocks_the_retry(tmp_path):
    out = tmp_path / "s"
    sched = f"tcp://127.0.0.1:{_closed_port()}"
    args = ["sweep", "--grid", "controller.p=4,5", "--scheduler", sched, "--out", str(out)]
    t0 = time.perf_counter()
    first = run_cli(*args)
    took = time.perf_counter() - t0
    assert first.returncode == 1 and "cannot connect" in first.stderr, first.stderr
    assert len(first.stderr.strip().splitlines()) == 1
    assert took < 8.0, took
    assert not os.path.exists(journal_path(str(out)))
    again = run_cli(*args)  # the identical retry: the same failure, not "--resume"
    assert again.returncode == 1 and "--resume" not in again.stderr
    print(f"unreachable scheduler: failed in {took:.2f} s")
