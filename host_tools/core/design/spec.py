"""What a design's firmware is sized and bounded by, besides the design itself: typed
parts the design functions take (the configuration is read once, by the plan).

>>> fw = FirmwareSpec(12000.0, 12000.0, 100.0, 1000.0)
>>> fw.u_max_code, fw.error_reference, fw.correction_bound_dps("none")
(12000.0, 'corrected', 0.0)
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FirmwareSpec:
    """The firmware's limits and the rules its words are sized by."""

    u_max_code: float  # |u| at most this, code units
    du_max_code: float  # |du| at most this per period, code units
    error_limit_dps: float  # the prediction error (and its integral) clamped to +-this
    rate_fullscale_dps: float  # the gyro's full scale: every rate word holds +-this
    error_reference: str = "corrected"  # the one-step prediction with the correction, or not
    range_margin: float = 2.0  # each signal's format holds this many times its bound
    rel_tol: float = 1e-6  # a constant's largest error, of its full scale

    def correction_bound_dps(self, correction: str) -> float:
        """The largest correction ``s`` the step applies: none without a correction."""
        return 0.0 if correction == "none" else self.error_limit_dps


@dataclass(frozen=True)
class QpSpec:
    """The constrained step's problem besides the design: the bounds it holds and the
    range its words are sized for."""

    range_dps: float  # |set-point path - free response| up to this
    envelope: bool  # the step's envelope bound on the predicted rates
    envelope_pct: float  # the envelope's overshoot allowance, percent
    rate_limit_dps: float  # the predicted rates' bound, 0: none
    penalty: float  # the soft rows' penalty rho
