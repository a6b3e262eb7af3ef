"""libgomp's spin count, chosen from the machine's load before the core is loaded.

libgomp (the OpenMP runtime of the core) lets a thread that waits at a barrier
spin for a while (GOMP_SPINCOUNT, 300,000 spins by default) before it sleeps. On
a quiet machine that saves a wake-up at each of a step's barriers; beside other
CPU-bound jobs a spinning thread burns the core that the thread it waits for
needs, and a run can slow down by up to 10x. A short spin (1000) shares well but
costs 25-30 % on a quiet machine. libgomp reads the variable once, when it is
loaded with the compiled core, so the choice is made just before that: at the
first call into the core (see :func:`erosion.core.extension`): a run, or the
first read of the core's tables (a case checked against them, or the import of
erosion.model.solid, which builds SolidConfig from them). Importing erosion,
erosion.core or the public modules (erosion.api, run, sweep, curve) neither
measures the machine nor changes os.environ (docs/performance.md):

* the user set OMP_WAIT_POLICY or GOMP_SPINCOUNT, or EROSION_OMP_DEFAULTS=0:
  nothing is changed;
* one thread (OMP_NUM_THREADS=1): nothing to wait for, nothing is changed;
* otherwise the load of the other processes is measured for PROBE_S (the
  machine's busy time in /proc/stat while this process sleeps). If it leaves
  fewer free cores than the threads the run will use, GOMP_SPINCOUNT is set to
  SHORT_SPIN; if not, libgomp's default stays, and erosion.core.sharing runs the
  core's calls with fewer threads should other jobs start later.

The variables the user set win, since they are never overwritten. This module
imports nothing of erosion: erosion.core calls :func:`choose` once, before it
loads the compiled core; a process that loaded erosion._core itself before any
call into erosion.core keeps libgomp's settings (``choice`` stays None).
"""

from __future__ import annotations

import math
import os
import time

#: GOMP_SPINCOUNT set when the machine is busy at start.
SHORT_SPIN = "1000"
#: How long the load of the other processes is measured at start [s].
PROBE_S = 0.05
#: A core counts as free when the others leave at least this much of it.
FREE_FRACTION = 0.5
USER_VARS = ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")

_STAT = "/proc/stat"
try:
    _TICK = float(os.sysconf("SC_CLK_TCK"))
except (AttributeError, ValueError, OSError):
    _TICK = 100.0

#: What choose() decided: None (not run), "user" (a variable was set, or EROSION_OMP_DEFAULTS=0),
#: "one-thread", "unknown" (no /proc/stat), "long" (libgomp's default kept) or "short".
choice: str | None = None
#: The other processes' load measured at start [cores], or None.
others_at_start: float | None = None


def defaults_on() -> bool:
    return os.environ.get("EROSION_OMP_DEFAULTS", "1") != "0"


def cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def machine_busy_s() -> float | None:
    """CPU time all processes of the machine have used since boot [s], or None where unknown."""
    try:
        with open(_STAT, "rb") as f:
            line = f.readline().split()
        if line[0] != b"cpu":
            return None
        vals = [int(v) for v in line[1:9]]  # user nice system idle iowait irq softirq steal
    except (OSError, ValueError, IndexError):
        return None
    return (vals[0] + vals[1] + vals[2] + vals[5] + vals[6] + vals[7]) / _TICK


def team_size(asked: int, ncores: int, others: float) -> int:
    """Threads that have a core each: the cores the other processes leave free (a core counts
    when at least FREE_FRACTION of it is free), at least 1 and at most `asked`."""
    free = ncores - max(others, 0.0)
    return max(1, min(int(asked), int(math.floor(free + FREE_FRACTION))))


def others_load(seconds: float, busy=machine_busy_s, clock=time.perf_counter, cpu=time.process_time,
                sleep=time.sleep) -> float | None:
    """The load of the other processes over `seconds` of sleeping [cores], or None where unknown."""
    b0, t0, c0 = busy(), clock(), cpu()
    if b0 is None:
        return None
    sleep(seconds)
    b1, t1, c1 = busy(), clock(), cpu()
    if b1 is None or not t1 > t0:
        return None
    return max(0.0, (b1 - b0 - (c1 - c0)) / (t1 - t0))


def asked_threads() -> int:
    """The threads the core will start with: OMP_NUM_THREADS's first value, else the cores."""
    v = os.environ.get("OMP_NUM_THREADS", "").split(",")[0].strip()
    try:
        n = int(v)
        if n >= 1:
            return n
    except ValueError:
        pass
    return cores()


def choose(environ=os.environ, probe=others_load) -> str:
    """Set GOMP_SPINCOUNT in `environ` from the machine's load, as the module says; returns the choice."""
    global choice, others_at_start
    if not defaults_on() or any(v in environ for v in USER_VARS):
        choice = "user"
    elif asked_threads() <= 1:
        choice = "one-thread"
    else:
        others_at_start = probe(PROBE_S)
        if others_at_start is None:
            choice = "unknown"
        elif team_size(asked_threads(), cores(), others_at_start) < asked_threads():
            environ["GOMP_SPINCOUNT"] = SHORT_SPIN
            choice = "short"
        else:
            choice = "long"
    return choice
