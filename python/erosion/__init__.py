"""erosion: SPH simulation of surface erosion by single angular particles.

The public API (docs/api.md)::

    import erosion
    case = erosion.load_case("default", target={"spacing_mm": 0.2})
    res = erosion.run(case, out="runs/coarse")     # -> erosion.Results
    res = erosion.open_results("runs/coarse")
    study = erosion.sweep("study", vary={"particle": ["B"]}, out="runs/s")
    study = erosion.open_study("runs/s")
    curve = erosion.curve("study", particles=["B"], angles=[30, 90], orientations=3, out="runs/c")

The compiled core is :mod:`erosion._core` (Fortran through f2py), used
through :mod:`erosion.core`; everything else is plain Python. Nothing heavy
is imported until it is used.
"""

__version__ = "0.4.0"

# Sharing the cores with other jobs: importing erosion changes nothing. At the first call into
# the core, before libgomp is loaded, a short spin count is set only if other jobs hold the cores
# then (a short spin count costs 25-30 % on a quiet machine; erosion/core/ompenv.py), and while a
# run goes the core's calls run with fewer threads whenever other jobs hold the cores
# (erosion/core/sharing.py, docs/performance.md). EROSION_OMP_DEFAULTS=0 switches both off,
# EROSION_ADAPT_THREADS=0 the second; OMP_WAIT_POLICY or GOMP_SPINCOUNT set by the user are kept.

_API = ("load_case", "open_results", "open_study", "Results", "Study", "Frame")
__all__ = ["load_case", "run", "open_results", "sweep", "curve", "open_study", "Results", "Study", "Frame",
           "__version__"]


def __getattr__(name):
    # erosion.run and erosion.sweep are also the modules behind `python -m erosion.run`
    # and `python -m erosion.sweep`; those modules are callable (they call api.run and
    # api.sweep), so erosion.run(...) works whichever of the two the name is bound to.
    if name in ("run", "sweep", "curve"):
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    if name in _API:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
