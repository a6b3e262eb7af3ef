"""A plane elastic pulse running down through a level jump of the graded lattice.

A cos^2 pulse of particle velocity (length ``pulse`` fine spacings d, peak
``amp``) starts in the fine zone as a wave running down (uniaxial strain,
sigma_yy = rho0 c_L v_y) in linear elastic copper, its front 5 d above the
jump to the 2d cells. The same pulse runs on three lattices of the same block:

* ``graded``: d above y = -jump d, 2d below (erosion.model.lattice.graded_block,
  with its pair correction; the fine zone spans the block's whole length);
* ``fine``: the uniform lattice of spacing d;
* ``coarse``: the uniform lattice of spacing 2d (its rows are the graded
  block's coarse rows).

Every row of the central column (|x| < 6 d) is a probe: ``peak_profile``
gives the peak of the row-mean v_y as the pulse passes each row, so that
what the jump does can be told from what each lattice does to the pulse
anyway along the same path (``transmission``). The block is sized so that
the release from the free sides and the reflection from the free bottom
reach no probe before the pulse has passed it. Used by
tests/verification/test_graded.py; the measured numbers are in docs/model.md
(Graded target).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from erosion.model import lattice, solid

HALF_COLUMN = 6.0  # the probes' column: |x| < 6 d
WINDOW = 0.3  # each row's peak is read within +-WINDOW pulse lengths of its arrival at c_L


@dataclass
class Geometry:
    """A block for a pulse of ``pulse`` d, probed down to ``below`` coarse spacings under the jump (in d)."""

    pulse: int
    below: int = 20

    @property
    def jump(self) -> int:  # depth of the fine zone, d (even: the coarse rows then sit on the 2d lattice)
        return 2 * ((self.pulse + 10 + 1) // 2)

    @property
    def centre(self) -> float:  # the pulse's centre at t = 0, y / d
        return -(self.jump - 5 - self.pulse / 2)

    @property
    def deepest(self) -> float:  # the deepest probe, y / d
        return -(self.jump + 2 * self.below)

    @property
    def t_end(self) -> float:  # c_L t / d: the pulse has passed the deepest probe
        return self.centre - self.deepest + (WINDOW + 0.1) * self.pulse

    @property
    def ny(self) -> int:  # the bottom's reflection comes after the pulse has passed every probe
        return 2 * int(np.ceil((-self.deepest + (0.5 + WINDOW) / 2 * self.pulse + 10) / 2))

    @property
    def nx(self) -> int:  # so does the release from the free sides
        return 2 * int(np.ceil(self.t_end + HALF_COLUMN + 6))


def _uniform(cfg, nx, ny, d, s):
    x = solid.lattice(-nx * d / 2, nx * d / 2, -ny * d, 0.0, s)
    n = x.shape[1]
    return solid.SolidState(x=x, v=np.zeros((2, n)), mass=np.full(n, cfg.rho0 * s * s), rho=np.full(n, cfg.rho0),
                            h=np.full(n, 1.2 * s), itype=np.ones(n), t_ref=cfg.t_ref)


def block(cfg: solid.SolidConfig, kind: str, geo: Geometry, d: float) -> solid.SolidState:
    """The free block (no fixed nodes) for ``kind`` = graded, fine or coarse."""
    nx, ny = geo.nx, geo.ny
    if kind == "graded":
        length = nx * d
        st, _ = lattice.graded_block(cfg, length, ny * d, d, (-length / 2, length / 2), geo.jump * d, levels=2,
                                     band=6, fixed_layers=0, fixed_sides=False)
        return st
    if kind in ("fine", "coarse"):
        return _uniform(cfg, nx, ny, d, d if kind == "fine" else 2 * d)
    raise ValueError(f"kind = {kind!r}: must be graded, fine or coarse")


def launch(cfg: solid.SolidConfig, st: solid.SolidState, geo: Geometry, d: float, amp: float = 0.1):
    """The pulse running down: v_y, and the density and stress of uniaxial strain e = v_y / c_L."""
    g, cl = cfg.shear_modulus, cfg.longitudinal_speed
    s = (st.x[1] - geo.centre * d) / (geo.pulse * d)
    vy = -amp * np.where(np.abs(s) < 0.5, np.cos(np.pi * s) ** 2, 0.0)
    e = vy / cl
    st.v[1] = vy
    st.rho[:] = cfg.rho0 / (1.0 + e)
    st.tau[0], st.tau[1], st.tau[3] = -2 / 3 * g * e, 4 / 3 * g * e, -2 / 3 * g * e


@dataclass
class Record:
    """What ``run`` recorded."""

    t: np.ndarray      # (nt,) times, s
    y: np.ndarray      # (nr,) the probe rows, m (top first)
    v: np.ndarray      # (nt, nr) row-mean v_y of the central column


def run(cfg: solid.SolidConfig, kind: str, geo: Geometry, d: float = 10e-6, every: int = 2,
        amp: float = 0.1) -> Record:
    """The pulse on one lattice, recorded every ``every`` steps until c_L t = geo.t_end d."""
    st = block(cfg, kind, geo, d)
    launch(cfg, st, geo, d, amp)
    central = np.abs(st.x[0]) < HALF_COLUMN * d
    y = np.unique(np.round(st.x[1][central] / d, 6))[::-1]
    row = np.searchsorted(-y, -np.round(st.x[1][central] / d, 6))
    count = np.bincount(row, minlength=y.size)
    t, rec = [0.0], [np.bincount(row, st.v[1][central], minlength=y.size) / count]
    while st.time < geo.t_end * d / cfg.longitudinal_speed:
        solid.advance(cfg, st, every)
        t.append(st.time)
        rec.append(np.bincount(row, st.v[1][central], minlength=y.size) / count)
    return Record(np.array(t), y * d, np.array(rec))


def peak_profile(rec: Record, geo: Geometry, d: float, cl: float) -> tuple[np.ndarray, np.ndarray]:
    """(y, peak |v_y|) of the rows below the pulse's start whose window the run covers: the peak is read
    within +-WINDOW pulse lengths of the arrival at c_L and refined by a parabola through the largest
    sample and its neighbours."""
    ys, peaks = [], []
    for k, yk in enumerate(rec.y):
        t_pk = (geo.centre * d - yk) / cl
        if yk > geo.centre * d or t_pk + WINDOW * geo.pulse * d / cl > rec.t[-1]:
            continue
        win = np.flatnonzero(np.abs(rec.t - t_pk) <= WINDOW * geo.pulse * d / cl)
        a = np.abs(rec.v[win, k])
        i = int(np.argmax(a))
        p = a[i]
        if 0 < i < a.size - 1:
            den = a[i - 1] - 2 * a[i] + a[i + 1]
            if den < 0:
                p = a[i] - 0.125 * (a[i + 1] - a[i - 1]) ** 2 / den
        ys.append(yk)
        peaks.append(p)
    return np.array(ys), np.array(peaks)


def at(profile: tuple[np.ndarray, np.ndarray], y: float) -> float:
    """The peak profile at y (linear between rows); y outside the profile's rows is an error."""
    ys, pk = profile
    if not ys[-1] - 1e-12 <= y <= ys[0] + 1e-12:
        raise ValueError(f"y = {y} m lies outside the probed rows ({ys[-1]} to {ys[0]} m)")
    return float(np.interp(-y, -ys, pk))


def transmission(graded, fine, coarse, geo: Geometry, d: float, below: int, above: int) -> float:
    """The jump's own transmission: the graded run's peak ``below`` coarse spacings under the jump over
    its peak ``above`` fine spacings over it, divided by what the uniform lattices do to the pulse
    over those two legs of the path (the fine run from ``above`` to the jump, the coarse run from the
    jump to ``below``). 1: the jump itself changes nothing."""
    yj = -geo.jump * d
    yb, ya = yj - 2 * below * d, yj + above * d
    legs = (at(fine, yj) / at(fine, ya)) * (at(coarse, yb) / at(coarse, yj))
    return at(graded, yb) / at(graded, ya) / legs



def crossing(pulse: int, below: int = 20, alpha: float = 1.0, beta: float = 1.0, d: float = 10e-6,
             fine_below: int = 0) -> dict:
    """The three runs of one pulse (linear elastic copper, the given viscosity): kind -> peak profile.
    The uniform fine run is probed down to fine_below coarse spacings under the jump (its block is then
    smaller; ``transmission`` needs it down to the jump only)."""
    cfg = solid.SolidConfig.from_material("ofhc-copper", eos=2, strength=0, alpha=alpha, beta=beta)
    out = {}
    for kind in ("graded", "fine", "coarse"):
        geo = Geometry(pulse, fine_below if kind == "fine" else below)
        out[kind] = peak_profile(run(cfg, kind, geo, d), geo, d, cfg.longitudinal_speed)
    return out


def main(argv=None) -> int:
    """python -m erosion_verification.planewave [--pulses 40,80,120] [--viscosity 1,0]: one line per
    pulse and viscosity (alpha = beta): the graded run's peak over the uniform fine run's 5, 10 and 15
    coarse spacings under the jump, the uniform coarse run's over the fine run's at 15, and the jump's
    own transmission (``transmission``, from 10 d over the jump) at 5, 10 and 20 coarse spacings under it."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m erosion_verification.planewave", description=main.__doc__)
    ap.add_argument("--pulses", default="40,80,120", help="pulse lengths, fine spacings d (comma-separated)")
    ap.add_argument("--viscosity", default="1,0", help="alpha = beta of the artificial viscosity (comma-separated)")
    a = ap.parse_args(argv)
    d, raw, unders = 10e-6, (5, 10, 15), (5, 10, 20)
    print("pulse_d  alpha=beta  " + "  ".join(f"g/f@{k}" for k in raw) + f"  c/f@{raw[-1]}  "
          + "  ".join(f"T@{k}" for k in unders))
    for pulse in (int(p) for p in a.pulses.split(",")):
        for visc in (float(v) for v in a.viscosity.split(",")):
            geo = Geometry(pulse, max(unders))
            pr = crossing(pulse, max(unders), visc, visc, d, fine_below=max(raw))
            ys = [(-geo.jump - 2 * k) * d for k in raw]
            ratio = [at(pr["graded"], y) / at(pr["fine"], y) for y in ys]
            ratio.append(at(pr["coarse"], ys[-1]) / at(pr["fine"], ys[-1]))
            ts = [transmission(pr["graded"], pr["fine"], pr["coarse"], geo, d, k, 10) for k in unders]
            print(f"{pulse:7d}  {visc:10.2f}  " + "  ".join(f"{r:.4f}" for r in ratio + ts), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
