"""erosion: SPH simulation of surface erosion by single angular particles.

The compiled core is :mod:`erosion._core` (Fortran through f2py), used
through :mod:`erosion.core`; everything else is plain Python.
"""

import os as _os

__version__ = "0.1.0"

#: GOMP_SPINCOUNT set for libgomp (the OpenMP runtime of the core) when the user has set
#: neither OMP_WAIT_POLICY nor GOMP_SPINCOUNT: threads that wait at a barrier spin this
#: many times, then sleep, so that a run beside other CPU-bound jobs does not burn its
#: share spinning (docs/performance.md, benchmarks/bench_contention.py). libgomp reads it
#: once, when the core is loaded; EROSION_OMP_DEFAULTS=0 leaves libgomp's own default.
SPINCOUNT = "1000"
if (_os.environ.get("EROSION_OMP_DEFAULTS", "1") != "0" and "OMP_WAIT_POLICY" not in _os.environ
        and "GOMP_SPINCOUNT" not in _os.environ):
    _os.environ["GOMP_SPINCOUNT"] = SPINCOUNT
