"""The public Python API: load a case, run it, read its results (docs/api.md).

    import erosion
    case = erosion.load_case("default", target={"spacing_mm": 0.2})
    res = erosion.run(case, out="runs/coarse", threads=2)
    res.summary["rebound_speed"], res.history["omega"], res.frames[-1]["eps_p"]
    res = erosion.open_results("runs/coarse")          # the same, later

    study = erosion.sweep("study", vary={"particle": ["B"], "impact.orientation_deg": [0, 30]},
                          sets={"target.spacing_mm": 0.02}, out="runs/s")
    study.table["energy_loss"], study.results(0).summary

This module only gathers the public names; each is defined beside the code it
drives, so that imports point one way (the drivers never import this module):
``load_case`` in ``case``, ``run`` in ``run`` (over ``impact``), ``sweep`` in
``sweep``, and the readers ``Results``, ``Frame``, ``Study`` in ``results``. A
notebook and ``python -m erosion.run`` give the same files and numbers. Errors in the input are
:class:`erosion.case.CaseError`; errors inside the core are
:class:`erosion.core.CoreError`.
"""

from __future__ import annotations

from .callmodule import callable_module  # noqa: F401
from .case import flatten_overrides as _flatten, load_case  # noqa: F401
from .results import Frame, Results, Study, _structured, open_results, open_study  # noqa: F401
from .run import run
from .study.curve import Curve, curve  # noqa: F401
from .study.sweep import sweep

__all__ = ["load_case", "run", "open_results", "Results", "Frame", "sweep", "open_study", "Study", "curve", "Curve"]
