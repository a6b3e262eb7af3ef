"""The Johnson-Cook flow stress of the default case at a steady strain rate: a material
point in steady plane-strain extension at an equivalent rate of 1e4 /s yields at every
step, at the flow stress of its own rate (the rate factor carried at every step)."""

import numpy as np
import pytest

from erosion import case
from erosion.impact import driver as impact
from erosion.model import solid

RATE = 1.0e4  # equivalent (von Mises) strain rate [1/s]
D = 0.1e-3


def _block(cfg, nx=14, ny=14):
    x = solid.lattice(0.0, nx * D, 0.0, ny * D, D)
    n = x.shape[1]
    return solid.SolidState(x=x, v=np.zeros((2, n)), mass=np.full(n, cfg.rho0 * D * D), rho=np.full(n, cfg.rho0),
                            h=np.full(n, 1.2 * D), itype=np.ones(n, dtype=int), t_ref=cfg.t_ref)


def _stretch(cfg, steps=1500, dt=1.0e-9):
    """Plane-strain isochoric extension (d_xx = -d_yy = e, equivalent rate sqrt(4/3) e = RATE),
    the velocity prescribed at every step; the nodes 3 h from every surface read."""
    st = _block(cfg)
    e = RATE / np.sqrt(4.0 / 3.0)
    c = st.x.mean(axis=1, keepdims=True)
    lo, hi = st.x.min(axis=1, keepdims=True) + 3.6 * D, st.x.max(axis=1, keepdims=True) - 3.6 * D
    inner = np.all((st.x >= lo) & (st.x <= hi), axis=0)
    rates, vm, y = [], [], []
    for _ in range(steps):
        st.v[0] = e * (st.x[0] - c[0, 0])
        st.v[1] = -e * (st.x[1] - c[1, 0])
        solid.advance(cfg, st, 1, dt_fixed=dt)
        t_star = (st.temp[inner] - cfg.t_ref) / (cfg.t_melt - cfg.t_ref)
        rates.append(st.eps_rate[inner].copy())
        vm.append(st.von_mises()[inner])
        y.append((cfg.jc_a + cfg.jc_b * st.eps_p[inner] ** cfg.jc_n)
                 * (1 + cfg.jc_c * np.log(np.maximum(st.eps_rate[inner] / cfg.eps_rate_0, 1.0)))
                 * (1 - t_star ** cfg.jc_m))
    return np.array(rates), np.array(vm), np.array(y), st.eps_p[inner]


def _default_cfg():
    c = case.apply_set(case.load("default"), "target.spacing_mm", 0.4)
    return impact.setup(c).cfg


def test_the_default_flow_stress_carries_the_rate_factor_at_every_step():
    cfg = _default_cfg()
    assert cfg.flow_rate == solid.FLOW_RATE["implicit"]
    rates, vm, y, eps_p = _stretch(cfg)
    assert eps_p.min() > 2e-3  # the whole inner block yields
    yielding = np.flatnonzero((rates > 0).all(axis=1))
    first = int(yielding[0])
    after = slice(1000, None)  # strain 1e-2: the plastic rate within 4 % of the applied rate
    # once yielding, every node yields at every step: its plastic rate never drops to 0
    assert (rates[first:] > 0).all()
    # at the flow stress of its own rate and the step's end temperature (measured within 2.8e-7
    # from step 100 on, the first yielding step being 66; docs/model.md, The flow-stress rate): 3x that
    np.testing.assert_allclose(vm[100:], y[100:], rtol=8.5e-7)
    # and the plastic rate settles near the applied one (short of it by the elastic part of the
    # hardening, about 3 % at a strain of 1e-2), so that the rate factor is that of 1e4 /s:
    # measured within 8e-4 (docs/verification.md, the flow stress's row); the bound 2.5x that
    assert first < 150
    factor = 1 + cfg.jc_c * np.log(rates[after] / cfg.eps_rate_0)
    np.testing.assert_allclose(factor, 1 + cfg.jc_c * np.log(RATE / cfg.eps_rate_0), rtol=2e-3)


def test_the_previous_steps_rate_alternates_with_zero_under_the_same_stretch():
    """The rule of versions before 0.2 (numerics.flow_stress_rate = "previous"), kept as an
    option: a node that yields at one step is elastic at the next."""
    cfg = _default_cfg()
    cfg.flow_rate = solid.FLOW_RATE["previous"]
    rates, vm, y, eps_p = _stretch(cfg)
    assert eps_p.min() > 2e-3
    late = rates[len(rates) // 2:]
    zero_share = float(np.mean(late == 0.0))
    assert zero_share > 0.4, zero_share  # measured: 0.5, every other step
    # so the stress carries less of the rate hardening: measured 167 MPa against 204 MPa
    rates_i, vm_i, *_ = _stretch(_default_cfg())
    assert np.median(vm[-50:]) < 0.9 * np.median(vm_i[-50:])
