"""The core: the configuration and its schema, what it derives (design, quantisation, tick
tables), the build of a run, the simulation and its metrics. It imports none of the tools
(C, HDL, campaigns) and never shells out."""
