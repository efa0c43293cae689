"""The design's vocabulary: its sizes, the names a configuration chooses among
(correction, discretisation, error reference) and the row weights' rule, with nothing
numeric behind them (no numpy, no scipy), so that the schema reads them cheaply.

>>> weight_list(3, 0.1, 0), weight_list(3, 3.4, 1)
([1.1, 1.2, 1.3], [1.0, 4.4, 7.8])
"""

from typing import Literal, get_args

from gpcemu_firmware.layout import P_MAX

__all__ = [
    "CORRECTIONS",
    "DISCRETIZATIONS",
    "ERROR_REFERENCES",
    "ORDER_MAX",
    "P_MAX",
    "Correction",
    "Discretization",
    "ErrorReference",
    "weight_list",
]

ORDER_MAX = 3
"""Largest order of the model's A and B polynomials."""

Correction = Literal["none", "current", "weighted", "integral"]
"""Correction modes: none; ref. [28] (current error on every row); ref. [29]
(current error, one weight per row); the paper's weighted integral eps_j E(t)."""
CORRECTIONS: tuple[str, ...] = get_args(Correction)

Discretization = Literal["bilinear", "zoh"]
"""Discretisation of the plant: Tustin (the paper's eq. (24)) or zero-order hold."""
DISCRETIZATIONS: tuple[str, ...] = get_args(Discretization)

ErrorReference = Literal["corrected", "model"]
"""What the prediction error is measured against: the corrected one-step prediction
(the project's reading) or the model's alone (docs/paper-notes.md, reading 3)."""
ERROR_REFERENCES: tuple[str, ...] = get_args(ErrorReference)


def weight_list(p: int, slope: float, index_origin: int, base: float = 1.0) -> list[float]:
    """Weights ``base + slope * (j - index_origin)`` for rows ``j = 1..p`` (each computed
    as numpy computes it on float64: the same operations in the same order)."""
    return [base + slope * (float(j) - index_origin) for j in range(1, p + 1)]
