"""The quantiser: formats, stored integers, range analysis and its errors."""

from __future__ import annotations

import json
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpcemu.core.config import resolve
from gpcemu.core.design.quantize import INT32_MAX, QuantizeError, error_bound, frac_for
from gpcemu.core.model import design, firmware_spec, limits
from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_step import gpc_step
from gpcemu_testing.designs import q_words

CONFIGS = [
    ("proposed", []),
    ("conventional", []),
    ("eps1.7", []),
    ("proposed", ["controller.p=16"]),
    ("proposed", ["controller.p=1"]),
    ("proposed", ["controller.correction='current'"]),
    ("proposed", ["controller.alpha=0.3", "controller.lam=0.0"]),
]


def nearest(x: float, frac: int) -> int:
    """The integer nearest ``x 2^frac``, computed exactly (ties to even, as numpy)."""
    return round(Fraction(x) * 2**frac)


@pytest.mark.parametrize("preset,sets", CONFIGS)
def test_formats_and_stored_values(preset, sets):
    cfg = resolve(preset, overrides=sets)
    qz = q_words(cfg)
    d = design(cfg)
    # every parameter word against the design, exactly (Python ints and Fractions): a
    # value that wrapped when the array was cast to int32 differs here
    words = qz.prm.tolist()
    fr = qz.constants["F"].frac
    for j in range(d.p):
        assert words[L.PRM_K + j] == nearest(d.k[j], qz.constants["k"].frac)
        for i in range(d.na1):
            assert words[L.PRM_F + j * L.NA1_MAX + i] == nearest(d.F[j, i], fr)
    u_max, du_max = limits(cfg)
    assert words[L.PRM_U_MAX] == nearest(u_max, qz.qu)
    assert words[L.PRM_DU_MAX] == nearest(du_max, qz.qu)
    assert words[L.PRM_RATE_MAX] == nearest(cfg.firmware.rate_fullscale_dps, qz.qy)
    assert all(0 <= s <= 62 for s in qz.shifts.values())
    assert all(v < 0.5 for v in qz.accumulators.values())  # below 2^62 of 2^63
    a = qz.constants["alpha"]
    assert a.stored[0] + a.stored[1] == 2**a.frac  # alpha + (1 - alpha) = 1
    for c in qz.constants.values():
        assert np.all(np.abs(c.stored) <= INT32_MAX)
        assert c.max_rel_err() <= cfg.firmware.rel_tol
    # the rate format is the largest that holds every rate signal with the margin
    widest = cfg.firmware.range_margin * max(
        qz.signals[k] for k in ("rate_meas", "free1", "pred", "e_raw", "E_raw")
    )
    assert widest * 2.0**qz.qy <= INT32_MAX < widest * 2.0 ** (qz.qy + 1)
    assert qz.qe <= qz.qy


def test_frac_for_is_the_largest_that_fits():
    for x in (0.73, 1.0, 241.76926, 6.5e-6, 2**31 - 1.0, 0.49999):
        n = frac_for(x)
        assert round(x * 2.0**n) <= INT32_MAX < round(x * 2.0 ** (n + 1))


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(range(len(CONFIGS))),
    st.lists(
        st.tuples(st.integers(-(2**31), 2**31 - 1), st.integers(-(2**31), 2**31 - 1)),
        min_size=1,
        max_size=200,
    ),
)
def test_range_analysis_is_sound_no_32_bit_store_ever_saturates(i, seq):
    """The bounds are worst cases: no input sequence whatever makes a store saturate."""
    preset, sets = CONFIGS[i]
    prm = q_words(resolve(preset, overrides=sets)).prm
    s = np.zeros(L.ST_SIZE, dtype=np.int32)
    for y, sp in seq:
        gpc_step(s, prm, y, sp)
    assert s[L.ST_OVF] == 0


def test_alternating_full_scale_history_does_not_saturate():
    """The free response's worst case itself: history of alternating sign at full scale."""
    for preset, sets in CONFIGS:
        prm = q_words(resolve(preset, overrides=sets)).prm
        s = np.zeros(L.ST_SIZE, dtype=np.int32)
        for n in range(400):
            gpc_step(s, prm, (2**31 - 1) * (1 if n % 2 else -1), 0)
        assert s[L.ST_OVF] == 0 and s[L.ST_SAT] > 0


def test_a_constant_that_cannot_be_represented_is_named():
    with pytest.raises(QuantizeError, match=r"constant \w+.*firmware.rel_tol"):
        q_words(resolve(overrides=["firmware.rel_tol=1e-10"]))


def test_a_signal_that_does_not_fit_is_named():
    with pytest.raises(QuantizeError, match=r"signal err range.*firmware\.range_margin"):
        q_words(
            resolve(overrides=["firmware.rate_fullscale_dps=1e5", "firmware.range_margin=1000"])
        )


def test_cli_quantize_table_and_json(cli):
    r = cli("quantize", "--preset", "proposed")
    assert r.returncode == 0, r.stderr
    for name in ("F", "H", "alpha", "k", "kc", "c1", "g1", "rate_meas", "E", "err", "u"):
        assert any(line.split()[:1] == [name] for line in r.stdout.splitlines()), name
    r = cli("quantize", "--preset", "proposed", "--json")
    obj = json.loads(r.stdout)
    tab = obj["quantization"]
    qz = q_words(resolve("proposed"))
    assert tab["rate_format"] == f"Q{qz.qy}" and tab["code_format"] == f"Q{qz.qu}"
    assert tab["error_bound"] == error_bound(
        qz, design(resolve("proposed")), firmware_spec(resolve("proposed"))
    )
    assert {c["name"] for c in tab["constants"]} == {"F", "H", "alpha", "k", "kc", "c1", "g1"}


def test_cli_quantize_bad_design_is_exit_2(cli):
    r = cli("quantize", "--set", "firmware.rel_tol=1e-10")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "rel_tol" in r.stderr and "Traceback" not in r.stderr


def test_cli_simulate_fixed_reports_counts(cli):
    r = cli("simulate", "--controller", "fixed", "--scenario", "rocking", "--json")
    m = json.loads(r.stdout)["metrics"]
    assert m["overflows"] == 0 and m["saturations"] > 0  # the rocking start clamps
    r = cli("simulate", "--json")
    assert json.loads(r.stdout)["metrics"]["overflows"] is None


def test_cli_quantize_check_steps(cli):
    r = cli("quantize", "--preset", "conventional", "--check-steps", "2000", "--json")
    tab = json.loads(r.stdout)["quantization"]
    assert tab["observed_error"]["steps"] == 2000
    assert tab["observed_error"]["u_code"] <= tab["error_bound"]["u_code"]
    assert tab["observed_error"]["code"] <= tab["error_bound"]["code"]
