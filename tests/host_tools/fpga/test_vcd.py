"""``gpcemu simulate --vcd``: the waveform read back (by a parser of its own) agrees with
the run's traces and carrier window."""

from __future__ import annotations

import bisect

import pytest

from gpcemu.core import build
from gpcemu.core.config import resolve
from gpcemu.core.simulate import simulate


def read_vcd(path) -> tuple[str, dict[str, list[tuple[int, object]]]]:
    """``(timescale, {name: [(time, value), ...]})`` of a VCD file."""
    ids, changes, timescale, t = {}, {}, "", 0
    with open(path) as fh:
        text = fh.read()
    head, body = text.split("$enddefinitions $end", 1)
    for line in head.splitlines():
        parts = line.split()
        if parts[:1] == ["$var"]:
            ids[parts[3]] = parts[4]
            changes[parts[4]] = []
        elif parts[:1] == ["$timescale"]:
            timescale = " ".join(parts[1:-1])
    for tok in body.split("\n"):
        tok = tok.strip()
        if not tok or tok.startswith("$"):
            continue
        if tok[0] == "#":
            t = int(tok[1:])
        elif tok[0] in "br":
            val, ident = tok[1:].split()
            if "x" not in val:
                changes[ids[ident]].append((t, int(val, 2) if tok[0] == "b" else float(val)))
        elif tok[0] in "01":
            changes[ids[tok[1:]]].append((t, int(tok[0])))
    return timescale, changes


def value_at(ch: list[tuple[int, object]], t: int):
    i = bisect.bisect_right([c[0] for c in ch], t) - 1
    return ch[i][1]


def test_vcd_agrees_with_the_traces(cli, tmp_path):
    f = tmp_path / "run.vcd"
    sets = ["pwm.dead_band_ticks=100", "pwm.modulation='unipolar'"]
    args = [x for s in sets for x in ("--set", s)]
    r = cli(
        "simulate", "--controller", "fixed", *args, "--vcd", str(f), "--vcd-window", "0.019:0.0215"
    )
    assert r.returncode == 0, r.stderr
    timescale, ch = read_vcd(f)
    assert timescale == "10 ns"
    cfg = resolve(
        overrides=sets,
        flags={
            "sim.controller": "fixed",
            "sim.carrier_trace_start_s": 0.019,
            "sim.carrier_trace_periods": 50,
        },
    )
    run = simulate(cfg)
    assert run.carrier is not None
    hw = build.hardware(cfg)
    p, lp = hw.pwm, hw.loop_params()
    t0, t1 = 1_900_000, 2_150_000
    rows = run.carrier[
        (run.carrier[:, 0] * p.clock_hz >= t0) & (run.carrier[:, 0] * p.clock_hz < t1)
    ]
    assert rows.shape[0] > 100
    for t_s, volts, amps, rate, duty in rows.tolist():
        t = round(t_s * p.clock_hz)
        assert value_at(ch["bridge_v"], t) == volts
        # reals go to the VCD with 16 significant digits
        assert value_at(ch["current_a"], t) == pytest.approx(amps, rel=1e-15, abs=1e-300)
        assert value_at(ch["rate_dps"], t) == pytest.approx(rate, rel=1e-15, abs=1e-300)
        tau = t % p.period_ticks
        assert value_at(ch["ctr"], t) == (tau if tau <= p.tbprd else p.period_ticks - tau)
        # the switch drives give the bridge voltage (the diode decides in dead time)
        legs = []
        for hi, lo, i_out in (("a_hi", "a_lo", amps), ("b_hi", "b_lo", -amps)):
            h, lo_on = value_at(ch[hi], t), value_at(ch[lo], t)
            legs.append(
                p.bus_v
                if h
                else 0.0
                if lo_on
                else (0.0 if i_out > 0 else p.bus_v if i_out < 0 else 0.5 * p.bus_v)
            )
        assert legs[0] - legs[1] == volts
        if tau < p.tbprd:  # on the up ramp the active compare is the period's
            assert value_at(ch["cmp_active"], t) == round(p.tbprd * (1 - duty))
    ctrl_ticks = p.periods_per_control * p.period_ticks
    for k in (19, 20, 21):
        isr, wr = (
            k * ctrl_ticks + lp.sample_ticks,
            k * ctrl_ticks + lp.sample_ticks + lp.latency_ticks,
        )
        assert (isr, 1) in ch["isr"] and (wr, 1) in ch["wr"]
        assert value_at(ch["code"], wr) == int(run.code[k]) & 0xFFFF
        assert value_at(ch["cmp_shadow"], wr) == p.cmpa(int(run.code[k]))


def test_vcd_bad_input(cli, tmp_path):
    for args, needle in (
        (["--vcd-window", "0.5:0.1"], "--vcd-window"),
        (["--vcd-window", "abc"], "--vcd-window"),
        (["--plant", "ideal"], "emulated plant"),
        (["--vcd-window", "0.1:0.2"], "1000"),
    ):
        f = tmp_path / "x.vcd"
        r = cli("simulate", "--vcd", str(f), *args)
        assert r.returncode == 2 and needle in r.stderr, (args, r.stderr)
        assert not f.exists()
