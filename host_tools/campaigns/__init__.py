"""Campaigns: many runs of the emulator on Dask (``gpcemu sweep``, ``gpcemu tune``)."""
