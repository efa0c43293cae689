"""Advancing the motor and gyro across a carrier period, and the per-compare tables that
make a whole period cheap.

Inside a carrier period the bridge voltage is constant between the instants where a leg
switches (the counter crosses a compare value, or a dead band ends); across each such
segment the state advances by one exact affine map from the tick tables
(:mod:`gpcemu_emulator.hw_plant`): ``x <- Phi(m) x + Gamma(m) [V, T_load, base]``, ``m`` the
segment's length in ticks. :func:`advance` does that for any span of a period, deriving
the segments from the compare values.

A whole period whose up and down ramps compare with the same value ``c`` (the usual
case: no write lands inside it) has a segment structure that depends on ``c`` alone, so
:func:`period_tables` tabulates it once per hardware, for every ``c``:

* ``seg_n[c]``, ``seg_m[c, s]``, ``seg_legs[c, s]``: the segments' lengths and leg
  states. A period stepped with them is the same arithmetic as :func:`advance` (the
  voltage is still taken per segment from the current's sign, where a dead band lets
  the freewheeling diode decide), without re-deriving the edges.
* ``vtab[c]`` (without a dead band, where the voltage does not depend on the current):
  the voltage part of the whole period's map, so that a period is one affine map
  ``x <- Phi(P) x + vtab[c] + Gamma(P)[:, 2] base`` (the fast path).

The state is four scalars ``(i A, w rad/s, g deg/s, g' deg/s^2)``, passed and returned
as values so that the compiled loop keeps it in registers.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gpcemu_emulator.names import BIPOLAR
from gpcemu_emulator.pwm import LEG_HIGH, LEG_LOW, legs
from gpcemu_firmware.jit import inline, kernel

R2D = 57.29577951308232  # 180 / pi, as the loops have always used it
MAX_SEGMENTS = 10  # the period's ends and at most eight edges (unipolar, dead band)


class PeriodTables(NamedTuple):
    """Per compare value ``c = 0..TBPRD``: a whole period's segments, and (no dead
    band) its voltage vector; see the module text."""

    seg_n: np.ndarray  # int64[TBPRD + 1]
    seg_m: np.ndarray  # int64[TBPRD + 1, MAX_SEGMENTS]: lengths in ticks
    seg_legs: np.ndarray  # int64[TBPRD + 1, MAX_SEGMENTS, 2]: leg A and B states
    vtab: np.ndarray  # float64[TBPRD + 1, 4] (empty with a dead band)


@inline()
def leg_volts(state, i_out, vbus):
    """A leg's output voltage: driven high or low, or (both switches off, in a dead band)
    set by the freewheeling diode from the sign of the current out of the leg."""
    if state == LEG_HIGH:
        return vbus
    if state == LEG_LOW:
        return 0.0
    if i_out > 0.0:
        return 0.0
    if i_out < 0.0:
        return vbus
    return 0.5 * vbus


@inline()
def bridge_volts(sa, sb, i, vbus):
    """The bridge voltage of leg states ``sa``, ``sb`` at armature current ``i``."""
    return leg_volts(sa, i, vbus) - leg_volts(sb, -i, vbus)


@inline()
def affine(x0, x1, x2, x3, phi, gam, m, volts, tl, base):
    """``Phi(m) x + Gamma(m) [volts, tl, base]``, each row summed left to right."""
    y0 = (
        phi[m, 0, 0] * x0
        + phi[m, 0, 1] * x1
        + phi[m, 0, 2] * x2
        + phi[m, 0, 3] * x3
        + gam[m, 0, 0] * volts
        + gam[m, 0, 1] * tl
        + gam[m, 0, 2] * base
    )
    y1 = (
        phi[m, 1, 0] * x0
        + phi[m, 1, 1] * x1
        + phi[m, 1, 2] * x2
        + phi[m, 1, 3] * x3
        + gam[m, 1, 0] * volts
        + gam[m, 1, 1] * tl
        + gam[m, 1, 2] * base
    )
    y2 = (
        phi[m, 2, 0] * x0
        + phi[m, 2, 1] * x1
        + phi[m, 2, 2] * x2
        + phi[m, 2, 3] * x3
        + gam[m, 2, 0] * volts
        + gam[m, 2, 1] * tl
        + gam[m, 2, 2] * base
    )
    y3 = (
        phi[m, 3, 0] * x0
        + phi[m, 3, 1] * x1
        + phi[m, 3, 2] * x2
        + phi[m, 3, 3] * x3
        + gam[m, 3, 0] * volts
        + gam[m, 3, 1] * tl
        + gam[m, 3, 2] * base
    )
    return y0, y1, y2, y3


@inline()
def load_torque(md, tc, w):
    """``M_d + T_c sign(w)``."""
    return md + (tc if w > 0.0 else -tc if w < 0.0 else 0.0)


@inline()
def segment_marks(a, b, cu, cd, tb, db, modulation, marks):
    """The instants ``a``, ``b`` and every leg edge strictly between them, sorted into
    ``marks``; returns how many."""
    n = 0
    marks[n] = a
    n += 1
    marks[n] = b
    n += 1
    n_edges = 8 if modulation != BIPOLAR else 4
    for q in range(n_edges):  # leg A (and B if bipolar): cu, 2 TBPRD - cd; B, unipolar:
        h = q // 2  # TBPRD - cu, TBPRD + cd; each + db where a dead band ends
        e = cu if h == 0 else 2 * tb - cd if h == 1 else tb - cu if h == 2 else tb + cd
        e += (q % 2) * db
        if a < e < b and (db > 0 or q % 2 == 0):
            marks[n] = e
            n += 1
    for i in range(1, n):  # insertion sort
        v = marks[i]
        j = i - 1
        while j >= 0 and marks[j] > v:
            marks[j + 1] = marks[j]
            j -= 1
        marks[j + 1] = v
    return n


@kernel(error_model="numpy")
def advance(
    x0, x1, x2, x3, a, b, cu, cd, prm, phi, gam, tc, md, base, marks, win, nrec, t0, rec, vbus
):
    """Advance the state over ticks ``[a, b)`` of a carrier period, segment by segment;
    with Coulomb friction (``tc``) the load's sign is re-read every
    ``friction_substep_ticks``. With ``rec`` the state at every segment start is recorded
    into ``win`` (columns ``hw_loop.WINDOW_COLUMNS``) from row ``nrec``. Returns the state
    and the new row count."""
    tb = prm.tbprd
    n = segment_marks(a, b, cu, cd, tb, prm.dead_band_ticks, prm.modulation, marks)
    sub = prm.friction_substep_ticks if tc != 0.0 else 2 * tb
    for s in range(n - 1):
        s0, s1 = marks[s], marks[s + 1]
        if s1 <= s0:
            continue
        sa, sb = legs(s0, cu, cd, tb, prm.dead_band_ticks, prm.modulation)
        volts = bridge_volts(sa, sb, x0, vbus)
        if rec and nrec < win.shape[0]:  # never past the window's rows
            win[nrec, 0] = (t0 + s0) * prm.tick_s
            win[nrec, 1] = volts
            win[nrec, 2] = x0
            win[nrec, 3] = x1 * R2D
            win[nrec, 4] = (tb - cu) / tb
            nrec += 1
        t = s0
        while t < s1:
            m = min(sub, s1 - t)
            tl = load_torque(md, tc, x1)
            x0, x1, x2, x3 = affine(x0, x1, x2, x3, phi, gam, m, volts, tl, base)
            t += m
    return x0, x1, x2, x3, nrec


@kernel()
def _fill(prm, phi, gam, seg_n, seg_m, seg_legs, vtab):
    tb = prm.tbprd
    per = 2 * tb
    db = prm.dead_band_ticks
    marks = np.zeros(16, dtype=np.int64)
    win = np.zeros((1, 5))
    for c in range(tb + 1):
        n = segment_marks(0, per, c, c, tb, db, prm.modulation, marks)
        k = 0
        for s in range(n - 1):
            s0, s1 = marks[s], marks[s + 1]
            if s1 <= s0:
                continue
            sa, sb = legs(s0, c, c, tb, db, prm.modulation)
            seg_m[c, k] = s1 - s0
            seg_legs[c, k, 0] = sa
            seg_legs[c, k, 1] = sb
            k += 1
        seg_n[c] = k
        if vtab.shape[0] > 0:  # the voltage vector: the period from a zero state
            v0, v1, v2, v3, _ = advance(
                0.0,
                0.0,
                0.0,
                0.0,
                0,
                per,
                c,
                c,
                prm,
                phi,
                gam,
                0.0,
                0.0,
                0.0,
                marks,
                win,
                0,
                0,
                False,
                prm.bus_v,
            )
            vtab[c, 0] = v0 + gam[per, 0, 1] * prm.disturbance_nm
            vtab[c, 1] = v1 + gam[per, 1, 1] * prm.disturbance_nm
            vtab[c, 2] = v2 + gam[per, 2, 1] * prm.disturbance_nm
            vtab[c, 3] = v3 + gam[per, 3, 1] * prm.disturbance_nm


def period_tables(prm, phi: np.ndarray, gam: np.ndarray) -> PeriodTables:
    """The :class:`PeriodTables` of loop parameters ``prm`` (a ``hw_loop.LoopParams``)
    and tick tables ``phi``, ``gam``."""
    rows = prm.tbprd + 1
    fast = prm.dead_band_ticks == 0 and prm.coulomb_nm == 0.0
    t = PeriodTables(
        np.zeros(rows, np.int64),
        np.zeros((rows, MAX_SEGMENTS), np.int64),
        np.zeros((rows, MAX_SEGMENTS, 2), np.int64),
        np.zeros((rows if fast else 0, 4)),
    )
    _fill(prm, phi, gam, *t)
    return t
