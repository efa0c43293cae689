"""The campaigns' bounds, stated once for the command line, the API and the engine (a
module of constants alone: reading them loads no numpy, no Dask)."""

SAMPLERS = ("lhs", "random", "sobol")
"""The samplers of a sweep's ``samples`` table."""
MAX_RUNS = 10_000_000
"""The most runs a campaign can span at all (grid points x samples x seeds)."""
RUNS_DEFAULT_MAX = 20_000
"""The most runs a sweep spans unless ``--max-runs`` lifts it: every run is validated
before anything runs (about half a millisecond each), and its row is kept in memory."""
SEEDS_MAX = 10_000
"""The most gyro-noise seeds per point (0: the base configuration's seed alone)."""
WORKERS_MAX = 1024
"""The most local Dask workers a campaign starts (0: it runs in the calling process)."""
SAMPLES_MAX = 1_000_000
"""The most sampled points."""
AXIS_POINTS_MAX = 1_000_000
"""The most points of one evenly spaced grid axis (checked before it is built)."""
