"""Running the fluid (Liu & Liu book) cases: files, frames, figures, summary, decks."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from .. import __version__, core
from ..io import files as io
from ..case import CaseError  # one error type for every bad case, key or value
from .cases import CASES, BookCase
from .fluid import FluidConfig, advance
from ..io.progress import Progress
from ..sets import parse_value  # noqa: F401  (erosion.fluidrun.parse_value)




def apply_overrides(cfg: FluidConfig, overrides: dict) -> FluidConfig:
    """Apply --set KEY=VALUE pairs to a FluidConfig; unknown keys are errors."""
    fields = {f.name: f for f in dataclasses.fields(cfg)}
    for key, value in overrides.items():
        if key not in fields or key == "dim":
            allowed = ", ".join(sorted(k for k in fields if k != "dim"))
            raise CaseError(f"unknown key {key!r} for a fluid case; allowed keys: {allowed}")
        current = getattr(cfg, key)
        if isinstance(current, bool):
            if not isinstance(value, bool):
                raise CaseError(f"{key} = {value!r}: must be true or false")
        elif isinstance(current, int):
            if isinstance(value, bool) or not isinstance(value, int):
                raise CaseError(f"{key} = {value!r}: must be an integer")
        else:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise CaseError(f"{key} = {value!r}: must be a number")
            value = float(value)
        setattr(cfg, key, value)
    try:
        cfg.validate()
    except ValueError as exc:
        raise CaseError(str(exc)) from None
    return cfg


def make_case(name: str, overrides: dict | None = None) -> BookCase:
    if name not in CASES:
        raise CaseError(f"unknown case {name!r}; built-in fluid cases: {', '.join(CASES)}")
    case = CASES[name]()
    overrides = dict(overrides or {})
    dt = overrides.pop("dt", None)
    if dt is not None:
        if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not dt > 0:
            raise CaseError(f"dt = {dt!r}: must be a positive number")
        case.dt = float(dt)
    apply_overrides(case.config, overrides)
    return case


def _fields(st, sel=slice(None)):
    return {"x": st.x[:, sel], "v": st.v[:, sel], "rho": st.rho[sel], "p": st.p[sel], "u": st.u[sel],
            "mass": st.mass[sel], "h": st.h[sel], "itype": st.itype[sel]}


def shock_tube_errors(x, rho, v, p, t: float, window=(-0.4, 0.4), gamma: float = 1.4) -> dict:
    """Mean absolute errors of rho, v, p against the exact Riemann solution (the book's states)."""
    from . import riemann

    m = (x >= window[0]) & (x <= window[1])
    er, ev, ep, _ = riemann.sample(x[m], t, 1.0, 0.0, 1.0, 0.25, 0.0, 0.1795, gamma=gamma)
    return {"rho": float(np.mean(np.abs(rho[m] - er))), "v": float(np.mean(np.abs(v[m] - ev))),
            "p": float(np.mean(np.abs(p[m] - ep)))}


def _steps(case: BookCase, max_steps) -> int:
    nsteps = case.default_steps if max_steps is None else int(max_steps)
    if nsteps < 0:
        raise CaseError(f"--max-steps {nsteps}: must be >= 0")
    return nsteps


def write_initial(case: BookCase, outdir: Path) -> None:
    """The real particles' ini_xv.dat, ini_state.dat, ini_other.dat (the book's I5 format)."""
    outdir.mkdir(parents=True, exist_ok=True)
    st, nr = case.state, case.n_real
    io.write_book_files(outdir, "ini_", st.x[:, :nr], st.v[:, :nr], st.mass[:nr], st.rho[:nr], st.p[:nr],
                        st.u[:nr], st.itype[:nr], st.h[:nr], int_width=5)


def run_case(name: str, out: str | Path, max_steps: int | None = None, overrides: dict | None = None,
             threads: int | None = None, quiet: bool = False, figures: bool = True) -> dict:
    """Run a built-in fluid case into ``out``; returns the summary."""
    case = make_case(name, overrides)
    if threads is not None:
        core.set_threads(threads)
    nsteps = _steps(case, max_steps)
    out = Path(out)
    write_initial(case, out)
    st, nr = case.state, case.n_real
    resolved = {"case": case.name, "dt": case.dt, "n_steps": nsteps, "fluid": case.config.as_dict()}
    writer = io.ResultsWriter(out / "results.h5", case.name, resolved)
    try:
        writer.add_frame(0, 0.0, _fields(st))
        prog = Progress(nsteps, label=case.name, quiet=quiet)
        chunk = max(1, min(nsteps, 100)) if nsteps else 1
        t0 = time.perf_counter()
        done = 0
        nframes = 10
        every = max(1, nsteps // nframes)
        while done < nsteps:
            k = min(chunk, nsteps - done, every - (done % every))
            advance(case.config, st, case.dt, k)
            done += k
            if done % every == 0 and 0 < done < nsteps:
                writer.add_frame(st.step, st.time, _fields(st))
            prog.update(done, st.time)
        wall = time.perf_counter() - t0
        prog.close(done, st.time)
        if nsteps > 0:
            writer.add_frame(st.step, st.time, _fields(st))
        writer.close()
    except BaseException:
        writer.abort()
        raise
    io.write_book_files(out, "f_", st.x[:, :nr], st.v[:, :nr], st.mass[:nr], st.rho[:nr], st.p[:nr],
                        st.u[:nr], st.itype[:nr], st.h[:nr])
    if case.vp_save_step and nsteps > 0 and nsteps % case.vp_save_step == 0:
        vs = slice(nr, st.n)
        rho_vp = np.full(st.n - nr, case.config.virt_rho) if case.config.virt_rho > 0 else st.rho[vs]
        io.write_book_files(out, "_vp", st.x[:, vs], st.v[:, vs], st.mass[vs], rho_vp, np.zeros(st.n - nr),
                            st.u[vs], st.itype[vs], st.h[vs], index0=nr + 1, count_line=True)
    summary = {
        "case": case.name, "erosion_version": __version__, "n_particles": int(nr),
        "n_virtual": int(st.n - nr), "n_steps": int(nsteps), "dt": case.dt, "t_end": st.time,
        "wall_time_s": wall, "threads": core.threads(),
        "particle_steps_per_s": (st.n * nsteps / wall) if wall > 0 else None,
    }
    if name.startswith("shocktube") and nsteps > 0:
        summary["mean_abs_error_vs_exact"] = shock_tube_errors(st.x[0], st.rho, st.v[0], st.p, st.time,
                                                               gamma=case.config.gamma)
        summary["book_mean_abs_error_vs_exact"] = {"rho": 0.016, "v": 0.022, "p": 0.019}
    io.write_json(out / "summary.json", summary)
    if figures:
        from . import plots

        if name.startswith("shocktube"):
            plots.shock_tube(out / "shocktube.png", st, case.name)
        else:
            plots.cavity(out / "cavity.png", st, nr, case.name)
    return summary


# ---------------------------------------------------------------- decks
def _nml_value(v) -> str:
    if isinstance(v, bool):
        return ".true." if v else ".false."
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    return "'" + str(v).replace("'", "''") + "'"


def write_deck(name: str, deck_dir: str | Path, max_steps: int | None = None,
               overrides: dict | None = None) -> Path:
    """Write a namelist deck and the initial particle files that erosion-sph runs."""
    case = make_case(name, overrides)
    nsteps = _steps(case, max_steps)
    d = Path(deck_dir)
    write_initial(case, d)
    st, nr = case.state, case.n_real
    if st.n > nr:
        vs = slice(nr, st.n)
        io.write_book_files(d, "_vp", st.x[:, vs], st.v[:, vs], st.mass[vs], st.rho[vs], st.p[vs],
                            st.u[vs], st.itype[vs], st.h[vs], index0=nr + 1, count_line=True)
    run = {"mode": "fluid", "dim": case.config.dim, "nsteps": nsteps, "dt": case.dt, "input_dir": ".",
           "output_dir": ".", "print_step": 100, "vp_save_step": case.vp_save_step}
    fl = {k: v for k, v in case.config.as_dict().items() if k != "dim"}
    lines = [f"! erosion-sph deck for case {case.name} (written by erosion {__version__})", "&run"]
    lines += [f"  {k} = {_nml_value(v)}" for k, v in run.items()] + ["/", "&fluid"]
    lines += [f"  {k} = {_nml_value(v)}" for k, v in fl.items()] + ["/"]
    path = d / "deck.nml"
    io.write_text(path, "\n".join(lines) + "\n")
    return path
