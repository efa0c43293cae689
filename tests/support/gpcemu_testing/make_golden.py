"""Regenerate the golden regression vectors: ``make golden`` (and only that).

For each preset and scenario, the fixed-point closed loop on the ideal plant is run;
its quantised inputs, the parameter array, every output code and one-step prediction,
and the final state are written to ``tests/golden/<preset>_<scenario>.npz``. The
tests then fail on any change of the arithmetic or of the quantisation. Change them
only deliberately, and say why in the commit message.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from gpcemu.core.config import resolve
from gpcemu.core.simulate import simulate
from gpcemu_firmware import layout as L
from gpcemu_firmware.gpc_step import gpc_step
from gpcemu_testing import ROOT
from gpcemu_testing.designs import q_words

GOLDEN_DIR = ROOT / "tests" / "golden"
PRESETS = ("conventional", "eps1.7", "proposed")
SCENARIOS = {"step": 0.3, "square": 4.0, "rocking": 2.0}
FIRMWARE_SECTIONS = ("plant", "model", "controller", "scenario", "firmware")
"""The configuration recorded with each vector: what decides its numbers."""


def golden_config(preset: str, scenario: str):
    return resolve(
        preset,
        flags={
            "scenario.name": scenario,
            "sim.controller": "fixed",
            "sim.plant": "ideal",
            "scenario.duration_s": SCENARIOS[scenario],
        },
    )


def vector(preset: str, scenario: str) -> dict[str, np.ndarray]:
    cfg = golden_config(preset, scenario)
    qz = q_words(cfg)
    run = simulate(cfg)
    yq, spq = qz.rate_to_q(run.rate_meas_dps), qz.rate_to_q(run.rate_ref_dps)
    st = np.zeros(L.ST_SIZE, dtype=np.int32)
    code = np.zeros(yq.size, dtype=np.int32)
    pred = np.zeros(yq.size, dtype=np.int32)
    for n in range(yq.size):
        code[n] = gpc_step(st, qz.prm, yq[n], spq[n])
        pred[n] = st[L.ST_PRED]
    assert np.array_equal(code, run.code.astype(np.int32))
    return {
        "rate_meas": yq,
        "rate_ref": spq,
        "prm": qz.prm,
        "code": code,
        "pred": pred,
        "final_state": st,
        "config": np.array(
            json.dumps({k: cfg.to_dict()[k] for k in FIRMWARE_SECTIONS}, sort_keys=True)
        ),
    }


def main() -> int:
    GOLDEN_DIR.mkdir(exist_ok=True)
    for preset in PRESETS:
        for scenario in SCENARIOS:
            path = GOLDEN_DIR / f"{preset}_{scenario}.npz"
            np.savez_compressed(path, **vector(preset, scenario))  # pyright: ignore[reportArgumentType]
            print(f"wrote {path.relative_to(GOLDEN_DIR.parent.parent)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
