"""A second discretisation of the tensile bar: explicit finite elements, no SPH.

The notched bar of docs/damage.md (erosion_verification.tensile with
notch_radius), solved by a small updated-Lagrangian finite-element code written
for this comparison, with the same material law as the SPH core and nothing
else in common:

* the mesh: quadrilaterals mapped onto the bar (in each row of the mesh the
  nodes are spread evenly across the bar's width there, so the notch's flanks
  are mesh lines), each split by its diagonals into four constant-strain
  triangles (the crossed-triangle quadrilateral, which does not lock under the
  incompressible plastic flow of plane strain: Nagtegaal, Parks & Rice,
  Comput. Methods Appl. Mech. Eng. 4 (1974) 153-177; the element of
  Tvergaard & Needleman's necking studies);
* lumped masses, central differences in time (the velocity at half steps),
  the velocity gradient of each triangle at the half step's positions;
* per triangle the core's material update: the Jaumann rate of the
  deviatoric stress, the Johnson-Cook flow stress with the previous step's
  plastic rate, the radial return, the Taylor-Quinney heating, the
  Mie-Grueneisen pressure from the density and the specific internal energy,
  and the Johnson-Cook damage at this step's pressure (no damage below the
  triaxiality -1/3; a failed triangle keeps no deviatoric stress and no
  tension); the return and the damage are the product's own compiled
  routines (fortran/material: jc_return, jc_damage_increment), called
  through erosion_verification._core, the rest a numpy transcription of
  fortran/material and fortran/solid;
* a bulk viscosity in compression only (q = rho l (Q1 l tr D^2 - Q2 c tr D),
  Q1 = 1.5, Q2 = 0.06, l = sqrt(area), the usual explicit-code values), and no
  artificial stress, density diffusion or XSPH: none is needed here.

The set-up is the SPH bar's: width W, gauge length L (the bottom edge held,
the top edge moved at (0, V), both the grips' rows of the SPH bar), two
semicircular notches of radius R centred on the free edges at mid length, the
linear velocity ramp of a uniform stretch at the start. The report is the SPH
bar's, for the section through the notch (the mesh's middle node row, a
material line): its strain 2/sqrt(3) ln(W0/W) from its end nodes, the
triaxiality, plastic rate and temperature of the two element rows beside it,
averaged over their plastic history (weights: the plastic strain increments),
eps_f there, and the ratio; at the first failed triangle, at the fracture
(the grip's force below half its peak after the first failure) and at the
separation (no chain of intact triangles, joined at their nodes, left from
grip to grip).

``python -m erosion_verification.febar NX [JSON of run_fe_bar's keywords]``: NX
elements across the bar (and so across the ligament).
"""

from __future__ import annotations

import numpy as np

from erosion.model import materials

from . import fcore

Q1, Q2 = 1.5, 0.06


def notched_mesh(width: float, length: float, radius: float, nx: int, ny: int):
    """Nodes (2, n) and triangles (nt, 3) of the bar [-W/2, W/2] x [0, L] with the two notches; the
    grid's node (i, j) is node j (nx + 1) + i, the quad centres follow. ny must be even (the middle
    node row lies in the notch's section)."""
    if ny % 2 or nx < 2:
        raise ValueError(f"nx {nx} >= 2 and an even ny ({ny}) are needed")
    y = np.linspace(0.0, length, ny + 1)
    half = 0.5 * width - np.sqrt(np.maximum(radius**2 - (y - 0.5 * length) ** 2, 0.0))
    xi = np.linspace(-1.0, 1.0, nx + 1)
    gx = xi[None, :] * half[:, None]
    gy = np.broadcast_to(y[:, None], gx.shape)
    grid = np.stack([gx.ravel(), gy.ravel()])
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    a = (j * (nx + 1) + i).ravel()
    b, c, d = a + 1, a + nx + 2, a + nx + 1
    centre = 0.25 * (grid[:, a] + grid[:, b] + grid[:, c] + grid[:, d])
    e = (nx + 1) * (ny + 1) + np.arange(nx * ny)
    tri = np.concatenate([np.stack(t, axis=1) for t in ((a, b, e), (b, c, e), (c, d, e), (d, a, e))])
    quad_row = np.tile(j.ravel(), 4)
    return np.concatenate([grid, centre], axis=1), tri, quad_row


def _geometry(x: np.ndarray, tri: np.ndarray):
    """Twice the signed area and the edge-normal halves A * grad N of each triangle."""
    x1, x2, x3 = x[0][tri[:, 0]], x[0][tri[:, 1]], x[0][tri[:, 2]]
    y1, y2, y3 = x[1][tri[:, 0]], x[1][tri[:, 1]], x[1][tri[:, 2]]
    a2 = (x2 - x1) * (y3 - y1) - (x3 - x1) * (y2 - y1)
    bx = 0.5 * np.stack([y2 - y3, y3 - y1, y1 - y2])  # A dN/dx
    by = 0.5 * np.stack([x3 - x2, x1 - x3, x2 - x1])  # A dN/dy
    return a2, bx, by


def velocity_gradient(x: np.ndarray, v: np.ndarray, tri: np.ndarray):
    """dvx/dx, dvx/dy, dvy/dx, dvy/dy of each triangle (constant in it) at positions x."""
    a2, bx, by = _geometry(x, tri)
    vx, vy = v[0][tri.T], v[1][tri.T]
    return tuple((vv * bb).sum(axis=0) * 2.0 / a2 for vv, bb in ((vx, bx), (vx, by), (vy, bx), (vy, by)))


def nodal_forces(tri: np.ndarray, bx: np.ndarray, by: np.ndarray, sxx, syy, sxy, n: int) -> np.ndarray:
    """The internal forces (2, n) of triangles with stress (sxx, syy, sxy): -A sigma grad N per node
    (bx, by: A grad N from _geometry), summed over the triangles in a fixed order."""
    fx = -(sxx * bx + sxy * by)
    fy = -(sxy * bx + syy * by)
    return np.stack([np.bincount(tri.T.ravel(), weights=fx.ravel(), minlength=n),
                     np.bincount(tri.T.ravel(), weights=fy.ravel(), minlength=n)])


def components(n: int, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """The connected components of the graph of n items and the links (i, j): each item's label, the
    smallest item of its component (erosion.analysis.components.graph_components)."""
    from erosion.analysis.components import graph_components

    return graph_components(n, i, j)


def separated(n: int, i: np.ndarray, j: np.ndarray, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether no chain of the links (i, j) joins an item of a to an item of b."""
    lab = components(n, i, j)
    return not np.intersect1d(lab[a], lab[b]).size


def failure_strain(m: dict, eta, rate, temp) -> np.ndarray:
    """The product's Johnson-Cook failure strain (sph_damage's jc_failure_strain, through
    erosion_verification._core) at the triaxialities eta, plastic rates and temperatures; nan where
    eta is nan (a history average before any plastic strain)."""
    eta = np.atleast_1d(np.asarray(eta, dtype=float))
    z = np.zeros_like(eta)
    _, eps_f = fcore.jc_damage(fcore.jc_damage_constants(m), z, z, z, np.broadcast_to(rate, eta.shape),
                               np.broadcast_to(temp, eta.shape), triax=np.where(np.isnan(eta), 0.0, eta))
    return np.where(np.isnan(eta), np.nan, eps_f)


def _pressure(m: dict, rho, e):
    """Mie-Grueneisen (the core's Hugoniot polynomial form) and the bulk sound speed squared."""
    a0 = m["rho0"] * m["c0"] ** 2
    g0, sm1 = m["gamma0"], m["s"] - 1.0
    eta = rho / m["rho0"] - 1.0
    b0 = a0 * (1.0 + 2.0 * sm1)
    c0h = a0 * (2.0 * sm1 + 3.0 * sm1 * sm1)
    etap = np.maximum(eta, 0.0)
    p_h = etap * (a0 + etap * (b0 + etap * c0h))
    p = np.where(eta >= 0, (1.0 - 0.5 * g0 * eta) * p_h, a0 * eta) + g0 * m["rho0"] * e
    dpde = np.where(eta >= 0, (1.0 - 0.5 * g0 * eta) * (a0 + etap * (2.0 * b0 + 3.0 * etap * c0h)) - 0.5 * g0 * p_h, a0)
    c2 = np.maximum(dpde / m["rho0"] + g0 * m["rho0"] * p / rho**2, 0.01 * m["c0"] ** 2)
    return p, c2


class MaterialPoints:
    """The core's material law at n points (the triangles here, the particles of
    erosion_verification.tlsph): the deviatoric stress tau (xx, yy, xy, zz), pressure p, bulk
    viscosity q, specific internal energy e, plastic strain eps_p and its rate, temperature, damage
    and the failed flags, and the plastic-history weights of the triaxiality, rate and temperature
    (w_eta, w_rate, w_temp: sums of each times the plastic increments). One step is stress_step
    (the Jaumann rate and the return, at the velocity gradient of the half step), then the caller's
    geometry (the density at the step's end), then state_step."""

    def __init__(self, m: dict, n: int, rate_law: str = "plastic", damage: bool = True):
        if rate_law not in ("plastic", "implicit", "total"):
            raise ValueError(f"rate_law {rate_law!r}: 'plastic', 'implicit' or 'total'")
        self.m, self.rate_law, self.damage = m, rate_law, damage
        self.jc, self.dc = fcore.jc_constants(m), fcore.jc_damage_constants(m)
        self.tau = np.zeros((4, n))
        self.p, self.q, self.e = np.zeros(n), np.zeros(n), np.zeros(n)
        self.eps_p, self.rate = np.zeros(n), np.zeros(n)
        self.temp = np.full(n, m["t_ref"])
        self.dmg = np.zeros(n)
        self.failed = np.zeros(n, dtype=bool)
        self.w_eta, self.w_rate, self.w_temp = np.zeros(n), np.zeros(n), np.zeros(n)

    def von_mises(self) -> np.ndarray:
        tau = self.tau
        return np.sqrt(1.5 * (tau[0] ** 2 + tau[1] ** 2 + tau[3] ** 2) + 3.0 * tau[2] ** 2)

    def stress_step(self, grad, dt: float):
        """The deviator to the step's end at the velocity gradient grad = (dvx/dx, dvx/dy, dvy/dx,
        dvy/dy), the radial return and the plastic strain. Returns the plastic increments and the
        flow stress returned to."""
        m, tau = self.m, self.tau
        g2 = 2.0 * m["shear_modulus"]
        l11, l12, l21, l22 = grad
        d12, w12 = 0.5 * (l12 + l21), 0.5 * (l12 - l21)
        tr = l11 + l22
        tr3 = tr / 3.0
        dxx = g2 * (l11 - tr3) + 2.0 * w12 * tau[2]
        dyy = g2 * (l22 - tr3) - 2.0 * w12 * tau[2]
        dxy = g2 * d12 + w12 * (tau[1] - tau[0])
        tau[0] += dt * dxx
        tau[1] += dt * dyy
        tau[2] += dt * dxy
        tau[3] += dt * (-g2 * tr3)
        if self.rate_law == "total":
            flow_rate = np.sqrt(2.0 / 3.0 * ((l11 - tr3) ** 2 + (l22 - tr3) ** 2 + tr3**2 + 2.0 * d12**2))
        else:
            flow_rate = self.rate
        # the return of the product's Johnson-Cook material point (sph_strength's jc_return)
        law = fcore.JC_RATE_OWN if self.rate_law == "implicit" else fcore.JC_RATE_GIVEN
        tau[...], deps, sy = fcore.jc_return(law, self.jc, m["shear_modulus"], dt, self.eps_p, flow_rate, self.temp,
                                             tau)
        deps[self.failed] = 0.0
        tau[:, self.failed] = 0.0
        self.eps_p += deps
        self.rate = deps / dt
        return deps, sy

    def state_step(self, grad, rho, dt: float, lchar, deps, sy):
        """The energy, pressure, damage, heating and bulk viscosity at the step's end density rho
        (lchar: each point's length for the viscosity). Returns the bulk sound speed squared."""
        m, tau = self.m, self.tau
        l11, l12, l21, l22 = grad
        d12 = 0.5 * (l12 + l21)
        tr = l11 + l22
        self.e += dt / rho * (tau[0] * l11 + tau[1] * l22 + 2.0 * tau[2] * d12 - (self.p + self.q) * tr)
        p, c2 = _pressure(m, rho, self.e)
        vm_r = self.von_mises()
        eta = np.where(vm_r > 0, -p / np.where(vm_r > 0, vm_r, 1.0), 0.0)
        if self.damage:
            dd, _ = fcore.jc_damage(self.dc, deps, p, vm_r, self.rate, self.temp)  # the product's sph_damage
            self.dmg += dd
            new = ~self.failed & (self.dmg >= 1.0)
            if np.any(new):
                self.dmg[new] = 1.0
                tau[:, new] = 0.0
                self.failed |= new
        self.p = np.where(self.failed, np.maximum(p, 0.0), p)
        self.temp += m["taylor_quinney"] * sy * deps / (rho * m["cv"])
        self.q = np.where(tr < 0, rho * lchar * (Q1 * lchar * tr**2 - Q2 * np.sqrt(c2) * tr), 0.0)
        self.w_eta += eta * deps
        self.w_rate += self.rate * deps
        self.w_temp += self.temp * deps
        return c2


def run_fe_bar(nx: int = 16, ny: int | None = None, width: float = 1.0e-3, length: float = 3.0e-3,
               notch_radius: float = 2.5e-4, speed: float = 20.0, material: str = "ofhc-copper",
               max_time: float = 6.0e-5, cfl: float = 0.5, until: str = "fracture", fracture_load: float = 0.5,
               probe_times: tuple = (1.0e-5, 1.3e-5), damage: bool = True, record_every: int = 0,
               fields: bool = False, rate_law: str = "plastic", warm_k: float = 0.0,
               warm_width: float | None = None) -> dict:
    """The notched bar to its first failed triangle (until = "first"), to its fracture (the grip's
    force below fracture_load times its peak after the first failure), to its separation (no chain
    of intact triangles, joined at their nodes, from grip to grip: "separation"; "fracture" also
    reports it if it comes first), or max_time. ny: element rows
    (default: the rows that make the ligament's elements square, rounded to even). Returns the
    report of the module's docstring; "energy": the grip's work against the kinetic and internal
    energy at the end; "probes": at each of probe_times the middle section's strain and the largest
    plastic strain within 0.5 mm of mid length; at the first failure, "failed_section": the same
    report for the node row nearest the failed triangle (where a bar without notches fails off mid
    length); record_every > 0: "history" of (time, grip force,
    elongation, middle section strain) every that many steps; fields: "fields", the final nodes,
    triangles and the triangles' eps_p, plastic rate, temperature, damage, deviator and pressure.
    rate_law: the strain rate of the flow stress's rate factor: "plastic", the core's default (the
    previous step's plastic strain rate), "implicit" (the rate of the step's own plastic increment,
    solved with it: the core's numerics.flow_stress_rate = "implicit"), or "total" (this step's
    equivalent deviatoric strain rate sqrt(2/3 D':D'), the rate LS-DYNA's Johnson-Cook uses by
    default). warm_k: the triangles whose centres lie in a band warm_width (default 0.2 mm) wide at
    mid length start that many kelvin warmer (the SPH bar's seed of a neck, for the bar without
    notches); warm_width without warm_k is an error."""
    if rate_law not in ("plastic", "implicit", "total"):
        raise ValueError(f"rate_law {rate_law!r}: 'plastic', 'implicit' or 'total'")
    if warm_width is not None and warm_k == 0:
        raise ValueError("warm_width without warm_k: the band would not be warmed (give warm_k > 0)")
    warm_width = 0.2e-3 if warm_width is None else warm_width
    if warm_k < 0 or warm_width < 0:
        raise ValueError(f"warm_k {warm_k} and warm_width {warm_width} must be >= 0")
    if until not in ("first", "fracture", "separation"):
        raise ValueError(f"until {until!r}: 'first', 'fracture' or 'separation'")
    m = {k: float(v) for k, v in materials.target(material).items() if isinstance(v, (int, float))}
    lig = width - 2.0 * notch_radius
    if ny is None:
        ny = 2 * max(1, int(round(length / (lig / nx) / 2)))
    x, tri, qrow = notched_mesh(width, length, notch_radius, nx, ny)
    n, nt = x.shape[1], tri.shape[0]
    a2, _, _ = _geometry(x, tri)
    if np.any(a2 <= 0):
        raise ValueError("the mesh has an inverted triangle")
    area0 = 0.5 * a2
    mass_e = m["rho0"] * area0
    mass = np.bincount(tri.ravel(), weights=np.repeat(mass_e / 3.0, 3), minlength=n)
    bottom = np.flatnonzero(np.abs(x[1]) < 1e-12 * length)
    top = np.flatnonzero(np.abs(x[1] - length) < 1e-12 * length)
    v = np.zeros((2, n))
    v[1] = x[1] / length * speed
    mp = MaterialPoints(m, nt, rate_law, damage)
    mid = ny // 2
    row_nodes = mid * (nx + 1) + np.arange(nx + 1)
    w0 = float(x[0][row_nodes[-1]] - x[0][row_nodes[0]])
    sec = (qrow == mid - 1) | (qrow == mid)  # the two element rows beside the notch's section
    yc0 = x[1][tri].mean(axis=1)
    mid_zone = np.abs(yc0 - 0.5 * length) < 0.5e-3
    mp.temp[np.abs(yc0 - 0.5 * length) < 0.5 * warm_width] += warm_k
    t, step, work, peak, n_failed = 0.0, 0, 0.0, 0.0, 0
    kinetic0 = 0.5 * float((mass * (v**2).sum(axis=0)).sum())
    res = {"nx": nx, "ny": ny, "n_nodes": n, "n_triangles": nt, "failed": False, "probes": [], "history": []}
    probes = sorted(probe_times)

    def section_strain(xx):
        return float(2.0 / np.sqrt(3.0) * np.log(w0 / (xx[0][row_nodes[-1]] - xx[0][row_nodes[0]])))

    x_ref = x.copy()

    def node_row_report(xx, k: int) -> dict:
        """The section through node row k (a material line): its strain from its end nodes, and the
        history averages of the two element rows beside it (nan before any plastic strain there), eps_f
        there and the ratio."""
        ends = k * (nx + 1), k * (nx + 1) + nx
        wk0 = x_ref[0][ends[1]] - x_ref[0][ends[0]]
        strain = float(2.0 / np.sqrt(3.0) * np.log(wk0 / (xx[0][ends[1]] - xx[0][ends[0]])))
        beside = (qrow == k - 1) | (qrow == k)
        wsum = mp.eps_p[beside].sum()
        eta_k, rate_k, temp_k = (float(w[beside].sum() / wsum) if wsum > 0 else float("nan")
                                 for w in (mp.w_eta, mp.w_rate, mp.w_temp))
        eps_f = float(failure_strain(m, eta_k, rate_k, temp_k)[0])
        return dict(y0=float(x_ref[1][ends[0]] - 0.5 * length), section_strain=strain,
                    section_eps_p_mean=float(mp.eps_p[beside].mean()), triaxiality=eta_k,
                    plastic_rate=rate_k, temperature=temp_k, eps_f=eps_f, ratio=strain / eps_f)

    def report(xx, first=None) -> dict:
        out = dict(time=t, steps=step, **node_row_report(xx, mid))  # the notch's section
        del out["y0"]
        out.update(failed_triangles=int(mp.failed.sum()), section_failed=int(mp.failed[sec].sum()),
                   section_triangles=int(sec.sum()))
        if first is not None:
            xc = xx[0][tri[first]].mean()
            lo, hi = xx[0][row_nodes[0]], xx[0][row_nodes[-1]]
            out.update(failed_eps_p=float(mp.eps_p[first]), failed_in_section=bool(sec[first]),
                       failed_y0=float(yc0[first] - 0.5 * length),
                       failed_x_fraction=float((xc - 0.5 * (lo + hi)) / (0.5 * (hi - lo))))
            k = int(np.clip(np.rint(yc0[first] / (length / ny)), 1, ny - 1))  # the nearest node row
            out["failed_section"] = node_row_report(xx, k)
        return out

    a2, bx, by = _geometry(x, tri)
    rho = mass_e / (0.5 * a2)
    _, c2 = _pressure(m, rho, mp.e)
    while t < max_time:
        cl = np.sqrt(c2 + 4.0 * m["shear_modulus"] / (3.0 * rho))  # c2, rho: the last step's end
        xt = x[0][tri], x[1][tri]
        edge = np.sqrt(np.max([(xt[0][:, k] - xt[0][:, (k + 1) % 3]) ** 2 + (xt[1][:, k] - xt[1][:, (k + 1) % 3]) ** 2
                               for k in range(3)], axis=0))
        dt = cfl * float(np.min(a2 / edge / cl))
        # internal forces at t_n
        f = nodal_forces(tri, bx, by, mp.tau[0] - mp.p - mp.q, mp.tau[1] - mp.p - mp.q, mp.tau[2], n)
        grip = -float(f[1][top].sum())  # the force the top grip pulls with
        peak = max(peak, grip)
        v += dt * f / mass
        v[:, bottom] = 0.0
        v[0, top] = 0.0
        v[1, top] = speed
        x_half = x + 0.5 * dt * v
        x = x + dt * v
        work += grip * speed * dt
        t += dt
        step += 1
        # the velocity gradient at the half step, the material update to t_{n+1}
        grad = velocity_gradient(x_half, v, tri)
        deps, sy = mp.stress_step(grad, dt)
        a2, bx, by = _geometry(x, tri)
        if np.any(a2[~mp.failed] <= 0):
            res["inverted"] = True
            break
        rho = mass_e / (0.5 * np.abs(a2))  # a failed triangle may turn over
        c2 = mp.state_step(grad, rho, dt, np.sqrt(0.5 * np.abs(a2)), deps, sy)
        if record_every and step % record_every == 0:
            res["history"].append((t, grip, float(x[1][top].mean() - length), section_strain(x)))
        while probes and t >= probes[0] and not res["failed"]:
            probes.pop(0)
            res["probes"].append({"time": t, "section_strain": section_strain(x),
                                  "max_eps_p_mid": float(mp.eps_p[mid_zone].max())})
        if np.any(mp.failed) and not res["failed"]:
            first = int(np.flatnonzero(mp.failed)[np.argmax(mp.eps_p[mp.failed])])
            res.update(report(x, first), failed=True, time_first_failure=t, steps_first_failure=step)
            if until == "first":
                break
        if res["failed"] and "fracture" not in res and grip < fracture_load * peak:
            res["fracture"] = dict(report(x), force_fraction=grip / peak)
            if until == "fracture":
                break
        nfail = int(mp.failed.sum())
        if nfail > n_failed and "separation" not in res:  # the graph is looked at only when it changed
            n_failed = nfail
            ok = tri[~mp.failed]
            if separated(n, ok[:, [0, 1, 2]].ravel(), ok[:, [1, 2, 0]].ravel(), bottom, top):
                res["separation"] = dict(report(x), force_fraction=grip / peak)
                if until in ("fracture", "separation"):
                    break
    kinetic = 0.5 * float((mass * (v**2).sum(axis=0)).sum())
    internal = float((mass_e * mp.e).sum())
    res.update(end_time=t, end_steps=step, peak_force=peak,
               energy={"work": work, "kinetic": kinetic, "internal": internal,
                       "kinetic0": kinetic0})
    if not res["failed"]:
        res.update(report(x))
    if fields:
        res["fields"] = dict(x=x, tri=tri, eps_p=mp.eps_p, rate=mp.rate, temp=mp.temp, damage=mp.dmg, tau=mp.tau,
                             p=mp.p, section=sec)
    return res


if __name__ == "__main__":  # python -m erosion_verification.febar [NX [JSON of run_fe_bar's keywords]]
    import json
    import sys

    nx = int(sys.argv[1]) if len(sys.argv) > 1 else 16
    kw = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
    out = run_fe_bar(nx, **kw)
    if not out["history"]:
        del out["history"]
    out.pop("fields", None)  # arrays: for the Python API only
    print(json.dumps(out, indent=1))
