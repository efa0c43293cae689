"""What the engineer runs on the PC: design, quantisation, reference, metrics, CLI.

The design's linear algebra is a few 2x2 to 16x16 matrices: a BLAS thread pool only
costs (two OpenBLAS threads made a design 10x slower on a loaded machine), so one BLAS
thread is asked for before numpy loads, unless the environment says otherwise. (A Dask
worker, where numpy may already be loaded, limits it with threadpoolctl:
``host_tools.campaigns.rows.limit_blas_threads``.)
"""

import os as _os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

from pathlib import Path as _Path  # noqa: E402

from firmware.kernel_cache import guard as _guard  # noqa: E402

_HERE = _Path(__file__).parent
_guard(_HERE, [_HERE.parent / "firmware", _HERE.parent / "emulator"])
