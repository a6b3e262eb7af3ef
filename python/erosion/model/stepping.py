"""The one driver loop of the solid runs: steps in chunks to an end time or a step limit.

``ImpactRun.run`` (impact/driver.py), ``SolidRun.run`` (solidrun.py) and the tensile
bar's ``run_bar`` (erosion_verification.tensile, outside this package) all step with :func:`advance_in_chunks`;
what they do between chunks (frames, progress, checkpoints, signals, the plastic
history, their own stop tests) is the ``after`` hook.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

END_TIME, STEP_LIMIT, STOPPED = "end time", "step limit", "stopped"


def advance_in_chunks(state, advance: Callable[[int], np.ndarray], t_end: float, max_steps: int | None = None,
                      chunk: int = 50, after: Callable[[np.ndarray], bool] | None = None) -> str:
    """Call ``advance(k)`` (k steps, returning their history rows) in chunks of at most ``chunk``
    steps while ``state.time < t_end`` (to a relative 1e-12) and, with ``max_steps``, until
    ``state.step`` reaches ``max_steps`` (a step number, not a count from here). After each
    chunk ``after(h)`` (h: the chunk's history rows) may return True to stop. Returns why the
    loop ended: END_TIME, STEP_LIMIT or STOPPED (by ``after``). Exceptions of ``advance`` and
    ``after`` pass through.
    """
    if chunk < 1:
        raise ValueError(f"chunk = {chunk}: must be >= 1")
    while state.time < t_end * (1 - 1e-12):
        k = chunk
        if max_steps is not None:
            k = min(k, max_steps - state.step)
            if k <= 0:
                return STEP_LIMIT
        h = advance(k)
        if after is not None and after(h):
            return STOPPED
    return END_TIME
