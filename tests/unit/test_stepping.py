"""The one driver loop (erosion.model.stepping): chunk sizes, the step limit, the end time, the hook's stop."""

import numpy as np
import pytest

from erosion.model import stepping


class Clock:
    """A stand-in state: each step adds dt to the time."""

    def __init__(self, dt=1.0, step=0):
        self.dt, self.step, self.time, self.calls = dt, step, step * dt, []

    def advance(self, k):
        self.calls.append(k)
        self.step += k
        self.time += k * self.dt
        return np.zeros((k, 1))


def test_end_time_in_whole_chunks():
    c = Clock()
    assert stepping.advance_in_chunks(c, c.advance, t_end=120.0, chunk=50) == stepping.END_TIME
    assert c.calls == [50, 50, 50] and c.step == 150  # the last chunk runs whole, past t_end


def test_step_limit_is_a_step_number():
    c = Clock(step=30)
    assert stepping.advance_in_chunks(c, c.advance, t_end=1e9, max_steps=140, chunk=50) == stepping.STEP_LIMIT
    assert c.calls == [50, 50, 10] and c.step == 140


def test_the_hook_stops_and_sees_each_chunk():
    c = Clock()
    seen = []

    def after(h):
        seen.append(len(h))
        return c.step >= 20

    assert stepping.advance_in_chunks(c, c.advance, t_end=1e9, chunk=10, after=after) == stepping.STOPPED
    assert seen == [10, 10] and c.step == 20


def test_nothing_to_do():
    c = Clock(step=5)
    assert stepping.advance_in_chunks(c, c.advance, t_end=3.0) == stepping.END_TIME
    assert stepping.advance_in_chunks(c, c.advance, t_end=1e9, max_steps=5) == stepping.STEP_LIMIT
    assert c.calls == []
    with pytest.raises(ValueError, match="chunk = 0"):
        stepping.advance_in_chunks(c, c.advance, t_end=1e9, chunk=0)
