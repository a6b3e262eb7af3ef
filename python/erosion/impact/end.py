"""When an impact run will end: the estimate the progress line counts toward."""

from __future__ import annotations


class ImpactEnd:
    """An estimate of the simulated time at which an impact run ends, from what the
    driver knows, for the progress line (the run's t_end is only a bound: the
    default case stops itself at about an eighth of it).

    * Before the first contact: the time for the lowest vertex to close the gap,
      plus a contact time guessed as the time to travel one particle size.
    * In contact, while the particle still moves into the target: the normal
      speed runs out at t + (-vy) / ay (ay the body's mean normal deceleration
      since the first contact);
      unloading is taken to last as long as loading.
    * In contact after the turn: loading and unloading as measured so far.
    * After the contact: the last contact plus the quiet time that the
      free-flight stop waits for.
    Each is followed by the quiet time; once the particle moves up, the run also
    lasts until no corner of the spinning particle can, in free flight, come back
    within the contact range (what the free-flight stop checks). The
    estimate is kept within [t, t_end]. Secondary impacts push it back when they come; it is an
    estimate, not a bound.
    """

    def __init__(self, t_end: float, quiet_time: float, y_contact: float, vertices_body, mass: float):
        import numpy as np

        self.t_end, self.quiet, self.y_contact, self.mass = t_end, quiet_time, y_contact, mass
        self.rel = np.asarray(vertices_body, dtype=float)
        self.size = float(2 * np.hypot(self.rel[:, 0], self.rel[:, 1]).max())
        self.t_first = self.t_last = self.t_turn = self.vy_first = None

    def update(self, t: float, body_state, in_contact: bool, surface: float | None = None) -> float:
        """The estimated end time; surface: the top of the target's connected body plus
        the contact range, once the driver knows it (else the undeformed surface's)."""
        import math

        from ..model.solid import BODY

        yc, vx, vy, theta, omega, fy = (float(body_state[getattr(BODY, k)])
                                        for k in ("yc", "vx", "vy", "theta", "omega", "fy"))
        speed = max(math.hypot(vx, vy), 1e-30)
        if in_contact:
            if self.t_first is None:
                self.t_first, self.vy_first = t, vy
            self.t_last = t
            if self.t_turn is None and vy >= 0.0:
                self.t_turn = t
        if self.t_first is None:
            c, s = math.cos(theta), math.sin(theta)
            lowest = yc + min(s * x + c * y for x, y in self.rel)
            est = t + max(lowest - self.y_contact, 0.0) / max(-vy, 1e-30) + self.size / speed + self.quiet
        elif in_contact and self.t_turn is None:
            # the mean deceleration since the first contact (the contact force itself is spiky)
            ay = (vy - self.vy_first) / (t - self.t_first) if t > self.t_first else fy / self.mass
            turn = t + (-vy) / ay if ay > 0 else t + max(t - self.t_first, self.size / speed)
            est = self.t_first + 2.0 * (turn - self.t_first) + self.quiet
        elif in_contact:
            est = max(self.t_first + 2.0 * (self.t_turn - self.t_first), t) + self.quiet
        else:
            est = self.t_last + self.quiet
        if self.t_first is not None and not in_contact and vy > 0.0:
            level = self.y_contact if surface is None else surface
            est = max(est, self._clear(t, yc, vy, theta, omega, level))
        return min(max(est, t), self.t_end)

    def _clear(self, t, yc, vy, theta, omega, level) -> float:
        """The free-flight stop also waits until no corner of the spinning particle can
        come back within the contact range: the last time, in free flight from now
        (straight line, constant spin), that a vertex is below the range."""
        import numpy as np

        horizon = max(level + 0.5 * self.size - yc, 0.0) / vy
        tt = np.linspace(0.0, horizon, 400)
        ang = theta + omega * tt
        y = yc + vy * tt[:, None] + np.sin(ang)[:, None] * self.rel[None, :, 0] + np.cos(ang)[:, None] * self.rel[None, :, 1]
        below = np.nonzero(y.min(axis=1) <= level)[0]
        return t + (float(tt[below[-1]]) if below.size else 0.0)
