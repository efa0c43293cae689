"""The HDL bundle's bounds, stated once for the command line and the API (constants
alone: reading them loads nothing)."""

PERIODS_MIN, PERIODS_MAX = 100, 10_000_000
"""The carrier periods a bundle's co-simulation may run (``--periods``, ``api.hdl``)."""
