"""Ensembles: realisations of a case, and the statistics of a group of runs.

An impact that sheds a chip or turns over is sensitive to its initial conditions: one run
is one sample of its outcome. A realisation of a case is the case with its initial
conditions perturbed within the tolerances of any real impact, with amplitudes set by the
case keys of ``[ensemble]`` (uniform, each a half width):

* ``ensemble.orientation_deg`` (0.5 deg): impact.orientation_deg;
* ``ensemble.x_spacings`` (0.5): impact.x_mm, in target node spacings (where the particle
  strikes the lattice);
* ``ensemble.speed_relative`` (1e-4): impact.speed, relative.

The draws come from numpy's PCG64 generator seeded with ``SeedSequence(seed, spawn_key)``,
where the spawn key is a digest of the case's own swept values and the realisation's
number: the same seed gives the same realisations on any machine, thread count or
worker, in any order and on resume, and adding cases to a study does not change the
realisations of the others.
"""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np

from . import stats

#: the numeric results summarised over an ensemble (summary keys)
QUANTITIES = ("erosion_ratio", "erosion_ratio_removed", "crater_area", "crater_depth", "crater_length",
              "rebound_speed", "rebound_angle_deg", "rebound_omega", "energy_loss", "removed_mass",
              "numerical_separation_mass")
#: the mechanisms whose probabilities are given (docs/mechanisms.md)
MECHANISMS = ("cutting-I", "cutting-II", "ploughing", "prying-off")


def key_of(*parts) -> tuple:
    """A spawn key (two 32-bit words) from any JSON-able parts (a case's swept values, a
    particle and an angle): stable across runs, machines and Python versions."""
    h = hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).digest()
    return (int.from_bytes(h[:4], "little"), int.from_bytes(h[4:8], "little"))


def generator(seed: int, key: tuple, realisation: int = 0) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed), spawn_key=(*key, int(realisation)))))


def perturbations(case: dict, rng: np.random.Generator, orientation: bool = True) -> dict:
    """The --set values of one realisation of a resolved case (impact.orientation_deg,
    impact.x_mm, impact.speed), drawn from rng: three uniform draws in [-1, 1), always in
    that order (orientation=False leaves the orientation as it is, drawing it all the same)."""
    e, im = case["ensemble"], case["impact"]
    u = rng.uniform(-1.0, 1.0, size=3)
    out = {"impact.x_mm": im["x_mm"] + e["x_spacings"] * case["target"]["spacing_mm"] * float(u[1]),
           "impact.speed": im["speed"] * (1.0 + e["speed_relative"] * float(u[2]))}
    if orientation:
        out["impact.orientation_deg"] = im["orientation_deg"] + e["orientation_deg"] * float(u[0])
    return out


def realisation(case: dict, seed: int, key: tuple, k: int) -> tuple:
    """Realisation k of a resolved case: (the perturbed case, named NAME_rKKK; the nominal
    impact values it was drawn about). What the sweep's and the refinement's realisations are."""
    from ..case import apply_sets

    out = apply_sets(case, perturbations(case, generator(seed, key, k)))
    out["name"] = f"{case['name']}_r{k:03d}"
    return out, {n: case["impact"][n] for n in ("orientation_deg", "angle_deg", "speed")}


def check_unused(case: dict, where: str) -> None:
    """[ensemble] keys away from their defaults where no realisations are drawn are an error."""
    from ..case import SCHEMA, CaseError

    for k, spec in SCHEMA["ensemble"].items():
        if case["ensemble"][k] != spec[1]:
            raise CaseError(f"ensemble.{k} = {case['ensemble'][k]!r} is read only where realisations are drawn "
                            f"({where}): use --realisations N (N > 1) of python -m erosion.sweep or "
                            "python -m erosion.converge, or python -m erosion.curve, or remove the key")


# ---------------------------------------------------------------- derived results of one run
def erosion_ratios(summary: dict, case: dict) -> dict:
    """The erosion ratios of one impact (target mass per unit mass of erodent; in plane
    strain both per unit thickness): ``erosion_ratio`` by the displaced material (the
    crater below the original surface, rho_t A_crater / m_p) and, where the run has a
    failure model, ``erosion_ratio_removed`` by the removed material (mass no longer
    connected to the target over the particle's mass); nan where not defined."""
    from ..model import materials

    m_p = float(summary.get("particle_mass", math.nan))
    rho_t = float(materials.target(case["target"]["material"])["rho0"])
    out = {"erosion_ratio": math.nan, "erosion_ratio_removed": math.nan}
    if not (m_p > 0):
        return out
    area = summary.get("crater_area", math.nan)
    thick = summary.get("thickness", case["particle"]["thickness_mm"] * 1e-3)
    out["erosion_ratio"] = float(rho_t * area * thick / m_p)
    failure = summary.get("model", "sph") == "sph" and case["target"].get("damage", "none") != "none"
    if failure:
        out["erosion_ratio_removed"] = float(summary.get("removed_mass", math.nan) / m_p)
    return out


# ---------------------------------------------------------------- the statistics of a group
def summarise(rows: list, quantities=QUANTITIES) -> dict:
    """The statistics of a group of runs (rows of a study table, the failed ones left out):
    for each quantity QTY, QTY_mean, QTY_sd, QTY_ci_low, QTY_ci_high (Student's t, 95 %);
    for each mechanism and for the backward sense of rotation (rebound_omega > 0), a chip cut off
    by failure (chip_mass, else removed_mass, > 0) and a numerical separation
    (numerical_separation_mass > 0), p_NAME with its Wilson interval p_NAME_ci_low,
    p_NAME_ci_high; n (runs done) and n_failed."""
    done = [r for r in rows if r.get("status", "done") == "done"]
    out = {"n": len(done), "n_failed": len(rows) - len(done)}
    for q in quantities:
        s = stats.mean_ci([_num(r.get(q)) for r in done])
        out.update({f"{q}_mean": s["mean"], f"{q}_sd": s["sd"], f"{q}_ci_low": s["ci_low"],
                    f"{q}_ci_high": s["ci_high"]})
    flags = {f"p_{m}": [r.get("mechanism") == m for r in done] for m in MECHANISMS}
    flags["p_backward"] = [_num(r.get("rebound_omega")) > 0 for r in done]
    flags["p_chip"] = [_num(r.get("chip_mass", r.get("removed_mass"))) > 0 for r in done]
    flags["p_separation"] = [_num(r.get("numerical_separation_mass", 0.0)) > 0 for r in done]
    for name, f in flags.items():
        w = stats.wilson(sum(f), len(f))
        out.update({name: w["p"], f"{name}_ci_low": w["ci_low"], f"{name}_ci_high": w["ci_high"]})
    return out


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan
