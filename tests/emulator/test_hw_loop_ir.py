"""No reference counting per carrier period or per ISR in the emulated loop, read from the
compiled code: no NRT_incref/NRT_decref on any loop of ``run_emulated`` (for the fixed,
the float and the float32 controller, with faults and noise), and none at all in the functions those
loops call (the segment stepper and the firmware steps)."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from gpcemu.core import build
from gpcemu.core.config import resolve
from gpcemu.core.plan import plan
from gpcemu_emulator import hw_loop
from gpcemu_emulator.controller import OPEN_LOOP
from gpcemu_emulator.hardware import HwSession
from gpcemu_emulator.hw_loop import Faults, HwTraces
from gpcemu_testing import llvm_ir

pytestmark = pytest.mark.slow

ALLOWED_CALLS = (
    "_ZN15gpcemu_emulator11hw_segments7advance",
    "_ZN15gpcemu_emulator10controller",  # the ISR's rate words, readout and C check
    "_ZN15gpcemu_firmware8gpc_step8gpc_step",
    "_ZN15gpcemu_firmware12gpc_step_f6412gpc_step_f64",
    "_ZN15gpcemu_firmware12gpc_step_f3212gpc_step_f32",
    "_ZN15gpcemu_firmware8gpc_step11gpc_qp_step",  # the constrained steps
    "_ZN15gpcemu_firmware12gpc_step_f6415gpc_qp_step_f64",
    "_ZN15gpcemu_firmware12gpc_step_f3215gpc_qp_step_f32",
    "llvm.",
)


LOOPS = {
    "fixed": {"sim.controller": "fixed"},
    "float": {"sim.controller": "float"},
    "float32": {"sim.controller": "float32"},
    "fixed qp": {"sim.controller": "fixed", "controller.constraints": "qp"},
    "open loop": {},
}
"""The loops checked: one per arithmetic (the clamp step), the constrained step's (its
step is the only difference, called, not inlined) and the open loop."""


@pytest.fixture(scope="module")
def loop_modules() -> dict[str, str]:
    """The LLVM module of ``run_emulated`` compiled afresh (a cached dispatcher cannot be
    inspected) for each loop of :data:`LOOPS`, with noise, faults and a base rate."""
    fresh = njit(nogil=True)(hw_loop.run_emulated.py_func)
    for flags in LOOPS.values():
        cfg = resolve(flags={**flags, "scenario.duration_s": 0.02})
        ctrl = plan(cfg).controller() if flags else OPEN_LOOP
        s = HwSession(build.hardware(cfg), ctrl)
        n = build.n_samples(cfg)
        _, sp, _ = build.scenario_signals(cfg)
        faults = Faults(np.zeros(n, np.int64), np.zeros(n), np.zeros(n, np.bool_), np.full(n, 60.0))
        fresh(
            s.prm,
            s.phi,
            s.gam,
            s.tabs,
            ctrl,
            s.state,
            sp,
            np.zeros(n * 20),
            np.zeros(n),
            faults,
            HwTraces.empty(n),
            s.win,
            None,
        )
    assert len(fresh.signatures) == len(LOOPS)  # one compiled loop per controller type
    return {name: fresh.inspect_llvm(sig) for name, sig in zip(LOOPS, fresh.signatures)}


@pytest.mark.parametrize("name", LOOPS)
def test_no_refcount_on_any_loop_of_the_emulated_loop(loop_modules, name):
    (body,) = llvm_ir.own(loop_modules[name], "_ZN15gpcemu_emulator7hw_loop12run_emulated")
    assert len(llvm_ir.loop_blocks(body)) > 10  # the loops were found
    assert llvm_ir.refcounts_in_loops(body) == []


@pytest.mark.parametrize("name", LOOPS)
def test_its_loops_call_only_refcount_free_functions(loop_modules, name):
    module = loop_modules[name]
    (body,) = llvm_ir.own(module, "_ZN15gpcemu_emulator7hw_loop12run_emulated")
    called = llvm_ir.calls_in_loops(body)
    assert called and sorted(c for c in called if not c.startswith(ALLOWED_CALLS)) == []
    for fn_name in called - {c for c in called if c.startswith("llvm.")}:
        fn = llvm_ir.functions(module)[fn_name]
        assert not llvm_ir.REFCOUNT.search(fn), fn_name


def test_the_check_finds_refcounts_an_inlined_helper_brings():
    """An inlined helper that takes arrays and branches, called in a loop, leaves
    reference counts on the loop (what the emulated loop avoids): the check sees them."""

    @njit(inline="always")
    def helper(a, b, i):
        if a.size > 0 and a[i] > 0.0:
            return a[i]
        if b.size > 0:
            b[0] = 1.0
            return b[0]
        return 0.0

    @njit
    def loop(t, n):
        a, b, c = t
        s = 0.0
        for i in range(n):
            if i % 2:
                s += helper(a, b, i % 3)
            else:
                s += helper(c, a, i % 3)
        return s

    loop((np.ones(3), np.zeros(0), np.ones(3)), 10)
    (body,) = llvm_ir.own(loop.inspect_llvm(loop.signatures[0]), "loop")
    assert llvm_ir.refcounts_in_loops(body) != []
