"""The cases of a study: the swept values (START:STOP:STEP, a comma list, one value) and
their cartesian product, each combination a :class:`StudyCase` with its label and digest
(and, with realisations, its perturbed copies; erosion.study.ensemble)."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass

from .. import case as casemod

PARTICLES = {"A": ("particle_A", "quartz"), "B": ("particle_B", "sic"), "C": ("particle_C", "alumina")}
ALIASES = {"orientation": "impact.orientation_deg", "angle": "impact.angle_deg", "speed": "impact.speed",
           "particle": "particle"}

class SweepError(ValueError):
    """A bad sweep argument (reported without a traceback)."""


MAX_VALUES = 100_000   # values of one swept key
MAX_CASES = 10_000     # cases of a study unless --max-cases says more (docs/limits.md)


# ---------------------------------------------------------------- values
def parse_values(key: str, spec: str) -> list:
    """START:STOP:STEP (STOP excluded), a comma list, or one value."""
    spec = str(spec).strip()
    if key == "particle":
        return [p.strip() for p in spec.split(",") if p.strip()]
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise SweepError(f"{key} = {spec!r}: a range is START:STOP:STEP")
        try:
            a, b, s = (float(p) for p in parts)
        except ValueError:
            raise SweepError(f"{key} = {spec!r}: START, STOP and STEP must be numbers") from None
        if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(s)) or s == 0 or (b - a) / s <= 0:
            raise SweepError(f"{key} = {spec!r}: STEP must be non-zero and lead from START towards STOP")
        n = int(math.ceil((b - a) / s - 1e-9))
        if n > MAX_VALUES:
            raise SweepError(f"{key} = {spec!r}: a range of {n:,} values; at most {MAX_VALUES:,} per key")
        return [_clean(a + k * s) for k in range(n)]
    out = []
    for p in spec.split(","):
        p = p.strip()
        if not p:
            continue
        try:
            out.append(_clean(float(p)))
        except ValueError:
            out.append(p)
    if not out:
        raise SweepError(f"{key}: no values in {spec!r}")
    return out


def _clean(v: float):
    r = round(v, 9)
    return int(r) if r == int(r) and abs(r) < 1e15 else r


def _particle_sets(value: str) -> dict:
    if value.upper() in PARTICLES:
        shape, material = PARTICLES[value.upper()]
        return {"particle.shape": shape, "particle.material": material}
    return {"particle.shape": value}


def _label_value(v) -> str:
    s = str(v)
    return s.replace("-", "m").replace(".", "p").replace("/", "_")


@dataclass
class StudyCase:
    case_id: int
    label: str
    values: dict           # swept key -> value
    case: dict             # the resolved case
    digest: str = ""
    realisation: int = 0   # the realisation of the case (--realisations; 0 with one)
    nominal: dict | None = None  # a realisation's impact values before the perturbation

    def __post_init__(self):
        # the SPH's digest leaves out what only the rigid-plastic model reads (a study made before
        # that table existed resumes; --set rigid_plastic.* does not redo the SPH cases), the
        # ensemble's amplitudes (a realisation's case holds the values drawn with them), and
        # numerics.flow_stress_rate = "previous", what every version before the key ran (so a
        # study made before it resumes)
        sph = {k: v for k, v in self.case.items() if k not in ("rigid_plastic", "ensemble")}
        if sph.get("numerics", {}).get("flow_stress_rate") == "previous":
            sph["numerics"] = {k: v for k, v in sph["numerics"].items() if k != "flow_stress_rate"}
        self.digest = hashlib.sha256(json.dumps(sph, sort_keys=True).encode()).hexdigest()[:16]
        rp = {k: v for k, v in self.case.items() if k != "ensemble"}
        self.digest_rp = hashlib.sha256(json.dumps(rp, sort_keys=True).encode()).hexdigest()[:16] + "-rp"

    @property
    def key(self) -> tuple:
        return (self.case_id, self.realisation)


def build_cases(base: dict, vary: dict, sets: dict | None = None, realisations: int = 1, seed: int = 0) -> list:
    """The cartesian product of the swept values (the first key varies slowest); with
    realisations N > 1, N realisations of each (erosion.study.ensemble), labelled _rK."""
    import itertools

    from . import ensemble

    keys = list(vary)
    combos = list(itertools.product(*(vary[k] for k in keys))) if keys else [()]
    out = []
    for i, combo in enumerate(combos):
        c = casemod.apply_sets(base, sets or {})
        parts, swept = [], {}
        for k, v in zip(keys, combo):
            if k == "particle":
                swept.update(_particle_sets(str(v)))
                parts.append(str(v))
            else:
                swept[k] = v
                parts.append(f"{k.split('.')[-1].replace('_deg', '')}{_label_value(v)}")
        try:
            c = casemod.apply_sets(c, swept)  # together: a shape and its keys may be swept at once
        except casemod.CaseError as exc:
            what = ", ".join(f"--particle {v}" if k == "particle" else f"{k} = {v!r}" for k, v in zip(keys, combo))
            hint = " (or A, B, C)" if "particle" in keys else ""
            raise SweepError(f"{what}: {exc}{hint}") from None
        c["name"] = f"{base['name']}_{i:03d}"
        label = f"{i:03d}_" + "_".join(parts) if parts else f"{i:03d}"
        values = dict(zip(keys, combo))
        if realisations <= 1:
            ensemble.check_unused(c, "a sweep with one realisation")
            out.append(StudyCase(i, label, values, c))
            continue
        key = ensemble.key_of(values)
        for k in range(realisations):
            ck, nominal = ensemble.realisation(c, seed, key, k)
            out.append(StudyCase(i, f"{label}_r{k:03d}", values, ck, realisation=k, nominal=nominal))
    return out

