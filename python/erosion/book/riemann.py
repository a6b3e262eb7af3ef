"""Exact Riemann solver for the one-dimensional Euler equations of an ideal gas.

The solver follows the classical derivation in

    E. F. Toro, *Riemann Solvers and Numerical Methods for Fluid Dynamics:
    A Practical Introduction*, 3rd ed., Springer (2009), chapter 4.

The initial data are two constant states ``W_L = (rho_l, u_l, p_l)`` for
``x < x0`` and ``W_R = (rho_r, u_r, p_r)`` for ``x > x0`` of a gas with equation
of state ``p = (gamma - 1) rho e``.  The solution is self-similar in
``s = (x - x0) / t`` and consists of a left wave (shock or rarefaction), a
contact discontinuity moving with ``u*`` and a right wave (shock or
rarefaction).  The star pressure ``p*`` is the root of

    f(p) = f_L(p; W_L) + f_R(p; W_R) + (u_r - u_l) = 0,

where for each side ``K``

* shock (``p > p_K``, Rankine-Hugoniot conditions)::

      f_K = (p - p_K) * sqrt(A_K / (p + B_K)),
      A_K = 2 / ((gamma + 1) rho_K),  B_K = (gamma - 1) / (gamma + 1) p_K

* rarefaction (``p <= p_K``, isentropic relations and Riemann invariant)::

      f_K = 2 a_K / (gamma - 1) * ((p / p_K)**((gamma - 1) / (2 gamma)) - 1)

with ``a_K = sqrt(gamma p_K / rho_K)``.  ``f`` is monotone and concave, so a
Newton iteration started from a positive guess converges.  Then
``u* = (u_l + u_r) / 2 + (f_R(p*) - f_L(p*)) / 2``.

No vacuum is formed only if the pressure positivity condition

    2 (a_l + a_r) / (gamma - 1) > u_r - u_l

holds; otherwise a :class:`ValueError` is raised (the vacuum case is not
supported).

Public functions
----------------
star_state(rho_l, u_l, p_l, rho_r, u_r, p_r, gamma=1.4) -> dict
    star region state and wave speeds.
sample(x, t, rho_l, u_l, p_l, rho_r, u_r, p_r, gamma=1.4, x0=0.0)
    density, velocity, pressure and specific internal energy at ``x``, ``t``.

Only numpy is required.
"""

import math

import numpy as np

__all__ = ["star_state", "sample"]

_TOL = 1.0e-14
_MAX_ITER = 100


def _check_positive_finite(name, value):
    """Raise ValueError unless ``value`` is a finite number > 0."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be finite and positive, got {value!r}")
    return v


def _check_finite(name, value):
    """Raise ValueError unless ``value`` is a finite real number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _validate(rho_l, u_l, p_l, rho_r, u_r, p_r, gamma):
    """Check the input states and return them as floats."""
    rho_l = _check_positive_finite("rho_l (left density)", rho_l)
    p_l = _check_positive_finite("p_l (left pressure)", p_l)
    rho_r = _check_positive_finite("rho_r (right density)", rho_r)
    p_r = _check_positive_finite("p_r (right pressure)", p_r)
    u_l = _check_finite("u_l (left velocity)", u_l)
    u_r = _check_finite("u_r (right velocity)", u_r)
    gamma = _check_finite("gamma", gamma)
    if gamma <= 1.0:
        raise ValueError(f"gamma must be > 1 for an ideal gas, got {gamma!r}")
    return rho_l, u_l, p_l, rho_r, u_r, p_r, gamma


def _pressure_function(p, rho_k, p_k, a_k, gamma):
    """Return ``(f_K(p), f_K'(p))`` for one side (Toro eqs. 4.6-4.7, 4.37)."""
    if p > p_k:
        # shock branch (Rankine-Hugoniot)
        a_coef = 2.0 / ((gamma + 1.0) * rho_k)
        b_coef = (gamma - 1.0) / (gamma + 1.0) * p_k
        q = math.sqrt(a_coef / (p + b_coef))
        f = (p - p_k) * q
        df = q * (1.0 - 0.5 * (p - p_k) / (b_coef + p))
    else:
        # rarefaction branch (isentropic)
        ratio = p / p_k
        expo = (gamma - 1.0) / (2.0 * gamma)
        f = 2.0 * a_k / (gamma - 1.0) * (ratio ** expo - 1.0)
        df = ratio ** (-(gamma + 1.0) / (2.0 * gamma)) / (rho_k * a_k)
    return f, df


def _initial_guess(rho_l, u_l, p_l, a_l, rho_r, u_r, p_r, a_r, gamma):
    """Adaptive starting pressure for Newton's method (Toro section 4.3.2 / 9.5)."""
    p_min = min(p_l, p_r)
    p_max = max(p_l, p_r)
    # primitive-variable (linearised) estimate
    p_pv = 0.5 * (p_l + p_r) - 0.125 * (u_r - u_l) * (rho_l + rho_r) * (a_l + a_r)
    p_pv = max(_TOL, p_pv)
    if p_max / p_min <= 2.0 and p_min <= p_pv <= p_max:
        return p_pv
    if p_pv < p_min:
        # two-rarefaction estimate (exact if both waves are rarefactions)
        z = (gamma - 1.0) / (2.0 * gamma)
        num = a_l + a_r - 0.5 * (gamma - 1.0) * (u_r - u_l)
        den = a_l / p_l ** z + a_r / p_r ** z
        return max(_TOL, (num / den) ** (1.0 / z))
    # two-shock estimate
    g_l = math.sqrt((2.0 / ((gamma + 1.0) * rho_l))
                    / ((gamma - 1.0) / (gamma + 1.0) * p_l + p_pv))
    g_r = math.sqrt((2.0 / ((gamma + 1.0) * rho_r))
                    / ((gamma - 1.0) / (gamma + 1.0) * p_r + p_pv))
    p_ts = (g_l * p_l + g_r * p_r - (u_r - u_l)) / (g_l + g_r)
    return max(_TOL, p_ts)


def star_state(rho_l, u_l, p_l, rho_r, u_r, p_r, gamma=1.4):
    """Solve the Riemann problem for the star region and the wave speeds.

    Parameters
    ----------
    rho_l, u_l, p_l : float
        Density, velocity and pressure of the left state.
    rho_r, u_r, p_r : float
        Density, velocity and pressure of the right state.
    gamma : float, optional
        Ratio of specific heats (> 1).  Default 1.4.

    Returns
    -------
    dict
        ``"p"``, ``"u"``: star pressure and velocity;
        ``"rho_l"``, ``"rho_r"``: star densities left/right of the contact;
        ``"a_l"``, ``"a_r"``: star sound speeds left/right of the contact;
        ``"contact"``: contact speed (equal to ``u``);
        ``"left_wave"``, ``"right_wave"``: ``"shock"`` or ``"rarefaction"``.
        For a shock on side ``K`` (``l`` or ``r``) the speed is ``"s_K"``
        (also available as ``"shock_K"``); for a rarefaction the fan head
        and tail speeds are ``"head_K"`` and ``"tail_K"``.

    Raises
    ------
    ValueError
        For non-positive densities or pressures, ``gamma <= 1``, non-finite
        input, or data that generate a vacuum.
    """
    rho_l, u_l, p_l, rho_r, u_r, p_r, gamma = _validate(
        rho_l, u_l, p_l, rho_r, u_r, p_r, gamma)

    a_l = math.sqrt(gamma * p_l / rho_l)
    a_r = math.sqrt(gamma * p_r / rho_r)
    du = u_r - u_l

    # pressure positivity condition (Toro eq. 4.40)
    du_crit = 2.0 * (a_l + a_r) / (gamma - 1.0)
    if du_crit <= du:
        raise ValueError(
            "the initial data generate a vacuum: pressure positivity condition "
            f"2(a_l + a_r)/(gamma - 1) = {du_crit:.6g} > u_r - u_l = {du:.6g} "
            "is violated; the vacuum Riemann problem is not supported")

    # Newton-Raphson iteration for p* (Toro section 4.3.2)
    p = _initial_guess(rho_l, u_l, p_l, a_l, rho_r, u_r, p_r, a_r, gamma)
    converged = False
    for _ in range(_MAX_ITER):
        f_l, df_l = _pressure_function(p, rho_l, p_l, a_l, gamma)
        f_r, df_r = _pressure_function(p, rho_r, p_r, a_r, gamma)
        p_new = p - (f_l + f_r + du) / (df_l + df_r)
        if p_new <= 0.0:
            # f is monotone increasing and concave; keep the iterate positive
            p_new = 0.5 * p
        change = 2.0 * abs(p_new - p) / (p_new + p)
        p = p_new
        if change < _TOL:
            converged = True
            break
    if not converged:  # pragma: no cover - Newton converges for valid data
        raise RuntimeError("exact Riemann solver: Newton iteration for p* did not converge")

    f_l, _ = _pressure_function(p, rho_l, p_l, a_l, gamma)
    f_r, _ = _pressure_function(p, rho_r, p_r, a_r, gamma)
    u = 0.5 * (u_l + u_r) + 0.5 * (f_r - f_l)

    g6 = (gamma - 1.0) / (gamma + 1.0)
    shock_coef_1 = (gamma + 1.0) / (2.0 * gamma)
    shock_coef_2 = (gamma - 1.0) / (2.0 * gamma)
    out = {"p": p, "u": u, "contact": u}

    # left wave
    ratio = p / p_l
    if p > p_l:
        rho_sl = rho_l * (ratio + g6) / (g6 * ratio + 1.0)
        s_l = u_l - a_l * math.sqrt(shock_coef_1 * ratio + shock_coef_2)
        out.update(left_wave="shock", s_l=s_l, shock_l=s_l)
    else:
        rho_sl = rho_l * ratio ** (1.0 / gamma)
        a_sl = a_l * ratio ** shock_coef_2
        out.update(left_wave="rarefaction", head_l=u_l - a_l, tail_l=u - a_sl)
    out["rho_l"] = rho_sl
    out["a_l"] = math.sqrt(gamma * p / rho_sl)

    # right wave
    ratio = p / p_r
    if p > p_r:
        rho_sr = rho_r * (ratio + g6) / (g6 * ratio + 1.0)
        s_r = u_r + a_r * math.sqrt(shock_coef_1 * ratio + shock_coef_2)
        out.update(right_wave="shock", s_r=s_r, shock_r=s_r)
    else:
        rho_sr = rho_r * ratio ** (1.0 / gamma)
        a_sr = a_r * ratio ** shock_coef_2
        out.update(right_wave="rarefaction", head_r=u_r + a_r, tail_r=u + a_sr)
    out["rho_r"] = rho_sr
    out["a_r"] = math.sqrt(gamma * p / rho_sr)
    return out


def sample(x, t, rho_l, u_l, p_l, rho_r, u_r, p_r, gamma=1.4, x0=0.0):
    """Sample the exact solution at positions ``x`` and time ``t``.

    Parameters
    ----------
    x : array_like
        Positions at which to evaluate the solution.
    t : float
        Time, must be > 0.
    rho_l, u_l, p_l, rho_r, u_r, p_r : float
        Left and right initial states (density, velocity, pressure).
    gamma : float, optional
        Ratio of specific heats (> 1).  Default 1.4.
    x0 : float, optional
        Initial position of the diaphragm.  Default 0.

    Returns
    -------
    rho, u, p, e : numpy.ndarray
        Density, velocity, pressure and specific internal energy
        ``e = p / ((gamma - 1) rho)``, each with the shape of ``x``.
        A point exactly on the contact gets the left star state.

    Raises
    ------
    ValueError
        For ``t <= 0`` and for every case rejected by :func:`star_state`.
    """
    t = _check_finite("t (time)", t)
    if t <= 0.0:
        raise ValueError(f"t must be > 0 to sample the solution, got {t!r}")
    x0 = _check_finite("x0 (diaphragm position)", x0)
    star = star_state(rho_l, u_l, p_l, rho_r, u_r, p_r, gamma)
    rho_l, u_l, p_l, rho_r, u_r, p_r, gamma = _validate(
        rho_l, u_l, p_l, rho_r, u_r, p_r, gamma)

    x = np.asarray(x, dtype=float)
    s = (x - x0) / t
    a_l = math.sqrt(gamma * p_l / rho_l)
    a_r = math.sqrt(gamma * p_r / rho_r)
    p_s, u_s = star["p"], star["u"]

    rho = np.empty_like(s)
    u = np.empty_like(s)
    p = np.empty_like(s)

    g1 = 2.0 / (gamma + 1.0)
    g2 = (gamma - 1.0) / (gamma + 1.0)
    e_rho = 2.0 / (gamma - 1.0)
    e_p = 2.0 * gamma / (gamma - 1.0)

    left = s <= u_s
    right = ~left

    # ---- left of the contact
    if star["left_wave"] == "shock":
        undisturbed = left & (s <= star["s_l"])
        starred = left & ~undisturbed
        fan = np.zeros_like(left)
    else:
        undisturbed = left & (s <= star["head_l"])
        starred = left & (s >= star["tail_l"])
        fan = left & ~undisturbed & ~starred
    rho[undisturbed], u[undisturbed], p[undisturbed] = rho_l, u_l, p_l
    rho[starred], u[starred], p[starred] = star["rho_l"], u_s, p_s
    if np.any(fan):
        c = g1 + g2 / a_l * (u_l - s[fan])
        rho[fan] = rho_l * c ** e_rho
        u[fan] = g1 * (a_l + 0.5 * (gamma - 1.0) * u_l + s[fan])
        p[fan] = p_l * c ** e_p

    # ---- right of the contact
    if star["right_wave"] == "shock":
        undisturbed = right & (s >= star["s_r"])
        starred = right & ~undisturbed
        fan = np.zeros_like(right)
    else:
        undisturbed = right & (s >= star["head_r"])
        starred = right & (s <= star["tail_r"])
        fan = right & ~undisturbed & ~starred
    rho[undisturbed], u[undisturbed], p[undisturbed] = rho_r, u_r, p_r
    rho[starred], u[starred], p[starred] = star["rho_r"], u_s, p_s
    if np.any(fan):
        c = g1 - g2 / a_r * (u_r - s[fan])
        rho[fan] = rho_r * c ** e_rho
        u[fan] = g1 * (-a_r + 0.5 * (gamma - 1.0) * u_r + s[fan])
        p[fan] = p_r * c ** e_p

    e = np.asarray(p / ((gamma - 1.0) * rho))
    return rho, u, p, e
