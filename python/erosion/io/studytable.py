"""The study table's schema and its reader: the columns of sweep.csv / sweep.h5
(name, unit, where the value comes from) and the rows read back as dicts.

Below the study driver (``sweep``), its figures (``sweep_plots``) and the
results reader (``results.Study``), which all use it.
"""

from __future__ import annotations

import csv

#: the table's columns: (name, unit, where it comes from)
COLUMNS = [
    ("case_id", "", "index of the case in the study"),
    ("realisation", "", "realisation of the case (--realisations; 0 with one)"),
    ("label", "", "folder name under cases/"),
    ("status", "", "done | failed"),
    ("model", "", "sph | rigid-plastic (--model; docs/rigid-plastic.md)"),
    ("particle", "", "shape of the particle"),
    ("material", "", "particle material"),
    ("orientation_deg", "deg", "initial orientation theta_i"),
    ("angle_deg", "deg", "impact angle alpha_i"),
    ("speed", "m/s", "impact speed V_i"),
    ("spacing_mm", "mm", "target node spacing"),
    ("rake_angle_deg", "deg", "rake angle at first contact"),
    ("angularity_deg", "deg", "interior angle of the impacting vertex"),
    ("offset_angle_deg", "deg", "offset angle gamma"),
    ("impacting_vertex", "", "vertex that strikes first (0-based, CCW)"),
    ("rebound_speed", "m/s", "centroid speed at the end"),
    ("rebound_angle_deg", "deg", "rebound angle from the direction of travel"),
    ("rebound_omega", "rad/s", "angular velocity at the end, > 0 backward"),
    ("energy_loss", "", "1 - E_rebound / E_impact (translation + rotation)"),
    ("crater_depth", "m", "deepest point of the crater (its exposed floor, under a lip too)"),
    ("crater_depth_stylus", "m", "depth of the crater read from above, as a stylus would"),
    ("crater_length", "m", "length of the crater"),
    ("crater_area", "m^2", "crater area per unit thickness"),
    ("lip_front", "m", "lip height ahead of the crater"),
    ("lip_back", "m", "lip height behind the crater"),
    ("removed_mass", "kg", "mass of the chips cut off from the target through failed material"),
    ("chip_mass", "kg", "removed mass that the particle touched (a chip it formed)"),
    ("numerical_separation_mass", "kg", "mass of the chips that parted from the target without failed "
     "material between (not removed: the scheme separated intact nodes)"),
    ("separated_chip_mass", "kg", "numerical_separation_mass that the particle touched"),
    ("erosion_ratio", "", "displaced target mass per unit mass of erodent: rho_t crater_area / particle mass "
     "per unit thickness"),
    ("erosion_ratio_removed", "", "removed target mass per unit mass of erodent (runs with a failure model)"),
    ("contact_episodes", "", "number of impacts (by striking corner)"),
    ("craters", "", "separate dips of the final profile"),
    ("mechanism", "", "cutting-I | cutting-II | ploughing | prying-off (docs/mechanisms.md)"),
    ("n_particles", "", "target nodes"),
    ("n_steps", "", "time steps"),
    ("wall_time_s", "s", "wall time of the case"),
    ("threads", "", "OpenMP threads of the case"),
    ("flow_pressure", "Pa", "flow pressure P of the rigid-plastic model"),
    ("error", "", "the failure, for a failed case"),
]


def read_table(path) -> list:
    """Rows of a sweep.csv as dicts (numbers converted)."""
    out = []
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            d = {}
            for k, v in r.items():
                try:
                    d[k] = int(v)
                except ValueError:
                    try:
                        d[k] = float(v)
                    except ValueError:
                        d[k] = v
            out.append(d)
    return out
