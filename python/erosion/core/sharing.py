"""Sharing the cores with other jobs: the team of threads follows the machine's load.

erosion.core.ompenv chooses libgomp's spin count when the core is loaded: a short
spin where the machine is busy then, libgomp's long default where it is quiet
(a short spin costs 15-35 % on a quiet machine). Beside another CPU-bound job
a 2-thread run on 2 cores still loses much of its share even with the short
spin: at each of a step's 13 barriers the thread that shares its core with the
other job is late, and the other waits (docs/performance.md, measured 2.2x the
fair share beside one job). One thread, which waits for nothing, does better.

So :class:`Governor` starts from the load measured when the core was loaded
(ompenv), and then watches, over windows of about half a second of running,
the CPU time the *other* processes take (the machine's busy time from
/proc/stat less this process's own CPU time). While they leave fewer free
cores than the threads asked for, the core's calls run with as many threads as
have a core (at least one); when the others stop, the team grows back. A run
gives the same result to the last bit on any number of threads, so this
changes the speed and nothing else.

Switched off (the team is what was asked) by EROSION_OMP_DEFAULTS=0,
EROSION_ADAPT_THREADS=0, and where /proc/stat cannot be read.
"""

from __future__ import annotations

import os
import threading
import time
from contextlib import contextmanager

from .. import core
from . import ompenv

#: Wall time over which the load is averaged before the team is chosen again [s].
WINDOW_S = 0.5


def enabled() -> bool:
    return (ompenv.defaults_on() and os.environ.get("EROSION_ADAPT_THREADS", "1") != "0"
            and ompenv.machine_busy_s() is not None)


class Governor:
    """Chooses the team of the core's calls from the load of the machine (one per Python
    thread that calls the core; see :func:`governor`)."""

    def __init__(self, ncores: int | None = None, window_s: float = WINDOW_S, busy=ompenv.machine_busy_s,
                 clock=time.perf_counter, cpu=time.process_time, others: float | None = None):
        self.ncores = ncores or ompenv.cores()
        self.window_s = window_s
        self._busy, self._clock, self._cpu = busy, clock, cpu
        self.others = others               # the other processes' load [cores]: at start, then per window
        #: None: as asked (nothing measured yet); else the most threads that have a core each
        self.team = None if others is None else ompenv.team_size(1 << 30, self.ncores, others)
        self.changes = 0                   # how often the team changed
        self._w_wall = self._w_busy = self._w_cpu = 0.0

    @contextmanager
    def call(self, asked: int):
        """Around one call of the core that would use `asked` threads: yields the team to use,
        and measures the load while the call runs."""
        if asked <= 1:
            yield asked
            return
        team = asked if self.team is None else min(self.team, asked)
        b0, t0, c0 = self._busy(), self._clock(), self._cpu()
        try:
            yield team
        finally:
            b1, t1, c1 = self._busy(), self._clock(), self._cpu()
            if b0 is not None and b1 is not None:
                self._w_busy += b1 - b0
                self._w_wall += t1 - t0
                self._w_cpu += c1 - c0
            if self._w_wall >= self.window_s:
                self.others = max(0.0, (self._w_busy - self._w_cpu) / self._w_wall)
                new = ompenv.team_size(asked, self.ncores, self.others)
                if new != team:
                    self.changes += 1
                self.team = new
                self._w_wall = self._w_busy = self._w_cpu = 0.0


_local = threading.local()


def governor() -> Governor | None:
    """The governor of the calling thread, or None where adaptation is off or unavailable."""
    if not enabled():
        return None
    g = getattr(_local, "g", None)
    if g is None:
        g = _local.g = Governor(others=ompenv.others_at_start)
    return g


@contextmanager
def shared_cores():
    """Run a core call with the team the machine's load allows, and put the asked thread
    count back afterwards (core.threads() keeps returning what the user set)."""
    g = governor()
    asked = core.threads()
    if g is None or asked <= 1:
        yield asked
        return
    with g.call(asked) as team:
        if team != asked:
            core.set_threads(team)
        try:
            yield team
        finally:
            if team != asked:
                core.set_threads(asked)
