"""The bounds of the commands' own arguments that the core's checks take (not
configuration keys: those are the schema's), stated once for the command line and the
API; constants alone, so that reading them loads nothing."""

CHECK_STEPS_MAX = 10_000_000
"""The most steps a firmware-against-reference check runs (``quantize --check-steps``,
``api.firmware_against_reference``): seconds to a minute of stepping."""
