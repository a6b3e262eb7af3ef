"""A progress line for long runs: simulated time, steps per second, time left."""

from __future__ import annotations

import sys
import time


def _hms(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h:d}:{m:02d}:{s:02d}" if h else f"{m:d}:{s:02d}"


class Progress:
    """Prints ``[####....] 45% step 1200/2700 t=1.2e-05 s 850 steps/s left 0:02``.

    On a terminal the line is redrawn in place; otherwise a line is printed at
    most every ``interval`` seconds. ``quiet`` silences it.
    """

    def __init__(self, total_steps: int, label: str = "", stream=None, quiet: bool = False,
                 interval: float = 5.0, width: int = 24, left_is_bound: bool = False):
        self.total = max(int(total_steps), 1)
        self.label = label
        self.stream = stream or sys.stderr
        self.quiet = quiet
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.interval = 0.2 if self.tty else interval
        self.width = width
        self.t0 = time.perf_counter()
        self.last = -1e9
        self.steps0 = None
        self.left_is_bound = left_is_bound  # the run may end early: the time left is an upper bound

    def update(self, step: int, sim_time: float, force: bool = False, fraction: float | None = None) -> None:
        if self.quiet:
            return
        now = time.perf_counter()
        if self.steps0 is None:
            self.steps0 = step
            self.t0 = now
        if not force and now - self.last < self.interval:
            return
        self.last = now
        frac = min(max(step / self.total if fraction is None else fraction, 0.0), 1.0)
        elapsed = now - self.t0
        rate = (step - self.steps0) / elapsed if elapsed > 0 else 0.0
        left = (elapsed / frac - elapsed) if frac > 0 and step > self.steps0 else float("nan")
        nfill = int(round(frac * self.width))
        bar = "#" * nfill + "." * (self.width - nfill)
        left_s = _hms(left) if left == left else "?"
        if self.left_is_bound:
            left_s = "<= " + left_s
        text = (f"{self.label} [{bar}] {100 * frac:5.1f}% step {step} t={sim_time:.4e} s "
                f"{rate:,.0f} steps/s left {left_s}")
        if self.tty:
            self.stream.write("\r" + text + " " * 4)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self, step: int, sim_time: float) -> None:
        if self.quiet:
            return
        self.update(step, sim_time, force=True, fraction=1.0 if step >= self.total else None)
        if self.tty:
            self.stream.write("\n")
        self.stream.flush()
