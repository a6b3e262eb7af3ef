!> Strength of the target metal: Johnson-Cook flow stress (paper Eq. 4),
!> the plane-strain Jaumann rate of the deviatoric stress (paper Eq. 3),
!> von Mises radial return, the Taylor-Quinney plastic heating, and the
!> Gray-Monaghan-Swift artificial stress of a plane stress state.
!>
!> Plane strain in the XY plane: the deviator carries tau_zz, which is not
!> zero (tau_zz = -(tau_xx + tau_yy) for a traceless deviator); it enters J2
!> and the von Mises stress. Units are SI (Pa, 1/s, K, J/(kg K)).
module sph_strength
  use sph_kinds, only: rk
  implicit none
  private
  public :: johnson_cook_flow_stress, johnson_cook_floor, jaumann_rate, radial_return, von_mises
  public :: radial_return_rate, jc_return
  public :: plastic_heating, artificial_stress
  public :: JC_NCONST, JC_RATE_GIVEN, JC_RATE_OWN

  !> The Johnson-Cook constants of jc_return, in this order: A, B, n, C, m, T_ref, T_melt and the
  !> reference strain rate.
  integer, parameter :: JC_NCONST = 8
  !> The strain rate of jc_return's flow stress: the rate the caller gives (the previous step's
  !> plastic rate, or the deviatoric strain rate), or the rate of the step's own plastic increment.
  integer, parameter :: JC_RATE_GIVEN = 0, JC_RATE_OWN = 1

contains

  !> Johnson-Cook flow stress (paper Eq. 4; Johnson & Cook 1983):
  !>   sigma_y = [A + B eps_p^n] [1 + C ln(max(rate/rate0, 1))] [1 - T*^m],
  !>   T* = clip((T - T_ref)/(T_melt - T_ref), 0, 1).
  !> The rate ratio is floored at 1 so that rates below rate0 never soften
  !> the metal (ln < 0); T* <= 0 gives a thermal factor 1 (0^m is not
  !> evaluated), T* = 1 (melt) gives zero strength; eps_p <= 0 gives
  !> B eps_p^n = 0 (0^n is not evaluated).
  pure elemental function johnson_cook_flow_stress(eps_p, eps_p_rate, temperature, a, b, n, c, m, &
                                                   t_ref, t_melt, eps_rate_0) result(sigma_y)
    real(rk), intent(in) :: eps_p        !< effective plastic strain
    real(rk), intent(in) :: eps_p_rate   !< effective plastic strain rate (1/s)
    real(rk), intent(in) :: temperature  !< temperature (K)
    real(rk), intent(in) :: a            !< yield stress A (Pa)
    real(rk), intent(in) :: b            !< hardening modulus B (Pa)
    real(rk), intent(in) :: n            !< hardening exponent n
    real(rk), intent(in) :: c            !< strain-rate coefficient C
    real(rk), intent(in) :: m            !< thermal-softening exponent m
    real(rk), intent(in) :: t_ref        !< reference (room) temperature (K)
    real(rk), intent(in) :: t_melt       !< melting temperature (K)
    real(rk), intent(in) :: eps_rate_0   !< reference strain rate (1/s)
    real(rk) :: sigma_y                  !< flow stress (Pa)
    real(rk) :: hardening, rate_factor, thermal_factor, t_star
    if (eps_p > 0.0_rk) then
      hardening = a + b*eps_p**n
    else
      hardening = a
    end if
    rate_factor = 1.0_rk + c*log(max(eps_p_rate/eps_rate_0, 1.0_rk))
    t_star = min(max((temperature - t_ref)/(t_melt - t_ref), 0.0_rk), 1.0_rk)
    if (t_star <= 0.0_rk) then
      thermal_factor = 1.0_rk
    else if (t_star >= 1.0_rk) then
      thermal_factor = 0.0_rk
    else
      thermal_factor = 1.0_rk - t_star**m
    end if
    sigma_y = hardening*rate_factor*thermal_factor
  end function johnson_cook_flow_stress

  !> A lower bound of johnson_cook_flow_stress at this temperature over every plastic strain
  !> and strain rate, without its pow and log, for the test of a surely elastic node: with
  !> B >= 0, C >= 0 (so B eps_p^n >= 0 and the rate factor >= 1) and m >= 1 (so T*^m <= T*),
  !>   sigma_y >= A (1 - T*),
  !> returned times (1 - 1e-9), a margin far above the rounding of either side, for
  !> T* <= 1/2 (where 1 - T* >= 1/2 keeps the rounding relative to it small).
  !> -1 where no bound is given (other constants, T* > 1/2, NaN).
  pure elemental function johnson_cook_floor(temperature, a, b, c, m, t_ref, t_melt) result(y)
    real(rk), intent(in) :: temperature, a, b, c, m, t_ref, t_melt
    real(rk) :: y      !< the bound (Pa), or -1
    real(rk) :: t_star
    y = -1.0_rk
    if (.not. (a >= 0.0_rk .and. b >= 0.0_rk .and. c >= 0.0_rk .and. m >= 1.0_rk)) return
    if (temperature <= t_ref) then
      y = a*(1.0_rk - 1.0e-9_rk)
    else
      t_star = max((temperature - t_ref)/(t_melt - t_ref), 0.0_rk)
      if (t_star <= 0.5_rk) y = a*(1.0_rk - t_star)*(1.0_rk - 1.0e-9_rk)
    end if
  end function johnson_cook_floor

  !> Jaumann rate of the deviatoric stress in plane strain (paper Eq. 3;
  !> Liu & Liu 2003, ch. 8; Libersky & Petschek 1991):
  !>   dtau^ab/dt = 2G (eps^ab - delta^ab eps^cc/3) + tau^ac w^bc + tau^cb w^ac
  !> with L_ab = dvdx(a,b) = dv_a/dx_b, strain rate eps = (L + L^T)/2 and the
  !> paper's rotation rate w^ab = (dv_a/dx_b - dv_b/dx_a)/2, i.e. W = (L - L^T)/2.
  !> In matrix form tau^ac w^bc = (tau W^T)_ab = -(tau W)_ab and
  !> tau^cb w^ac = (W tau)_ab, so
  !>   dtau/dt = 2G (eps - tr(eps)/3 I) + W tau - tau W,
  !> the standard Jaumann form: for a rigid spin (L = [[0,-w],[w,0]], W = L)
  !> it equals d/dt (R tau R^T) with dR/dt = W R, i.e. the stress turns with
  !> the body and its invariants stay fixed. The paper's Eq. 3 with its own
  !> definition of the rotation rate therefore has the correct sign; no
  !> discrepancy. Component form (w_xy = W_xy = (dvx/dy - dvy/dx)/2):
  !>   dtau_xx = 2G (eps_xx - tr/3) + 2 w_xy tau_xy
  !>   dtau_yy = 2G (eps_yy - tr/3) - 2 w_xy tau_xy
  !>   dtau_xy = 2G eps_xy          + w_xy (tau_yy - tau_xx)
  !>   dtau_zz = 2G (0      - tr/3)
  !> (eps_zz = 0 and W has no z row or column in plane strain, so tau_zz
  !> does not enter the rates.) Evaluated below in this component form.
  pure subroutine jaumann_rate(tau_xx, tau_yy, tau_xy, dvdx, g, dtau_xx, dtau_yy, dtau_xy, dtau_zz)
    real(rk), intent(in) :: tau_xx, tau_yy, tau_xy           !< in-plane deviatoric stress (Pa)
    real(rk), intent(in) :: dvdx(2, 2)                      !< dvdx(a,b) = d v_a / d x_b (1/s)
    real(rk), intent(in) :: g                               !< shear modulus G (Pa)
    real(rk), intent(out) :: dtau_xx, dtau_yy, dtau_xy, dtau_zz  !< d tau / dt (Pa/s)
    real(rk) :: d11, d22, d12, w12, tr3, g2
    ! D = (L + L^T)/2, W = (L - L^T)/2 (in plane; the zz rates vanish in plane strain);
    ! dtau/dt = 2 G (D - tr D / 3 I) + W tau - tau W, written out for the 2D deviator
    d11 = dvdx(1, 1)
    d22 = dvdx(2, 2)
    d12 = 0.5_rk*(dvdx(1, 2) + dvdx(2, 1))
    w12 = 0.5_rk*(dvdx(1, 2) - dvdx(2, 1))
    tr3 = (d11 + d22)/3.0_rk
    g2 = 2.0_rk*g
    dtau_xx = g2*(d11 - tr3) + 2.0_rk*w12*tau_xy
    dtau_yy = g2*(d22 - tr3) - 2.0_rk*w12*tau_xy
    dtau_xy = g2*d12 + w12*(tau_yy - tau_xx)
    dtau_zz = -g2*tr3
  end subroutine jaumann_rate

  !> von Mises equivalent stress sqrt(3 J2), J2 = tau:tau/2 with the
  !> plane-strain deviator: J2 = (tau_xx^2 + tau_yy^2 + tau_zz^2)/2 + tau_xy^2.
  pure elemental function von_mises(tau_xx, tau_yy, tau_xy, tau_zz) result(sigma_vm)
    real(rk), intent(in) :: tau_xx, tau_yy, tau_xy, tau_zz  !< deviatoric stress (Pa)
    real(rk) :: sigma_vm                                    !< sqrt(3 J2) (Pa)
    sigma_vm = sqrt(1.5_rk*(tau_xx*tau_xx + tau_yy*tau_yy + tau_zz*tau_zz) + 3.0_rk*tau_xy*tau_xy)
  end function von_mises

  !> Radial return to the von Mises surface (Wilkins 1964; paper section 2):
  !> if sqrt(3 J2) > sigma_y all four components are scaled by
  !> sigma_y / sqrt(3 J2) and the effective plastic strain increment is
  !> deps_p = (sqrt(3 J2) - sigma_y) / (3 G); otherwise deps_p = 0.
  !> sigma_y <= 0 (molten) sends the deviator to zero.
  pure elemental subroutine radial_return(tau_xx, tau_yy, tau_xy, tau_zz, sigma_y, g, deps_p)
    real(rk), intent(inout) :: tau_xx, tau_yy, tau_xy, tau_zz  !< trial deviator in, returned out (Pa)
    real(rk), intent(in) :: sigma_y   !< current flow stress (Pa)
    real(rk), intent(in) :: g         !< shear modulus G (Pa)
    real(rk), intent(out) :: deps_p   !< effective plastic strain increment
    real(rk) :: sigma_vm, y, factor
    y = max(sigma_y, 0.0_rk)
    sigma_vm = von_mises(tau_xx, tau_yy, tau_xy, tau_zz)
    if (sigma_vm > y) then
      factor = y/sigma_vm
      tau_xx = factor*tau_xx
      tau_yy = factor*tau_yy
      tau_xy = factor*tau_xy
      tau_zz = factor*tau_zz
      deps_p = (sigma_vm - y)/(3.0_rk*g)
    else
      deps_p = 0.0_rk
    end if
  end subroutine radial_return

  !> Radial return to the Johnson-Cook surface at the rate of its own increment: the plastic
  !> strain increment deps solves
  !>   sqrt(3 J2_trial) - 3 G deps = sigma_y(eps_p + deps, deps / dt, T),
  !> so the flow stress's rate factor is that of the step's own plastic strain, not the
  !> previous step's (with the previous step's rate a yielding node is elastic at the next step,
  !> its flow stress raised by that rate, and its plastic rate alternates with 0; docs/model.md).
  !> The left side falls and the right side rises with deps, so the root is unique; it lies in
  !> (0, (sqrt(3 J2_trial) - sigma_y(eps_p, 0, T)) / (3 G)] and is found by Newton steps kept in
  !> that bracket (a bisection where a step leaves it), until a step moves it by less than 1e-13
  !> of the bracket or the bracket is 1e-12 of its top (at most 100 steps). The first step is
  !> taken from guess where it lies inside the bracket (the previous step's increment at this
  !> step's dt, from a node's last plastic rate: the rate changes little from step to step, and
  !> Newton then needs about 4 steps, against about 13 from the top of the bracket), else from
  !> the top. Elastic
  !> (deps = 0) when sqrt(3 J2_trial) <= sigma_y(eps_p, 0, T). sy: the flow stress at the
  !> solution (0 and the deviator sent to zero when molten).
  pure subroutine radial_return_rate(tau_xx, tau_yy, tau_xy, tau_zz, eps_p, temperature, dt, a, b, n, c, m, &
                                     t_ref, t_melt, eps_rate_0, g, deps_p, sy, guess)
    real(rk), intent(inout) :: tau_xx, tau_yy, tau_xy, tau_zz  !< trial deviator in, returned out (Pa)
    real(rk), intent(in) :: eps_p, temperature, dt             !< plastic strain, T (K), the step (s)
    real(rk), intent(in) :: a, b, n, c, m, t_ref, t_melt, eps_rate_0  !< Johnson-Cook constants
    real(rk), intent(in) :: g                                   !< shear modulus (Pa)
    real(rk), intent(out) :: deps_p, sy
    real(rk), intent(in), optional :: guess                     !< a first estimate of deps_p
    real(rk) :: vm, y0, lo, hi, x, f, df, xn, t_star, thermal, hard, dhard, rate_f, drate_f, ep, epn
    integer :: it
    deps_p = 0.0_rk
    vm = von_mises(tau_xx, tau_yy, tau_xy, tau_zz)
    y0 = johnson_cook_flow_stress(eps_p, 0.0_rk, temperature, a, b, n, c, m, t_ref, t_melt, eps_rate_0)
    sy = y0
    if (vm <= y0) return
    if (y0 <= 0.0_rk) then  ! molten
      tau_xx = 0.0_rk
      tau_yy = 0.0_rk
      tau_xy = 0.0_rk
      tau_zz = 0.0_rk
      deps_p = vm/(3.0_rk*g)
      sy = 0.0_rk
      return
    end if
    t_star = min(max((temperature - t_ref)/(t_melt - t_ref), 0.0_rk), 1.0_rk)
    thermal = 1.0_rk
    if (t_star > 0.0_rk) thermal = 1.0_rk - t_star**m
    lo = 0.0_rk
    hi = (vm - y0)/(3.0_rk*g)
    x = hi
    if (present(guess)) then
      if (guess > lo .and. guess < hi) x = guess
    end if
    do it = 1, 100
      ep = eps_p + x
      epn = ep**n
      hard = a + b*epn
      dhard = b*n*epn/ep
      if (x/dt > eps_rate_0) then
        rate_f = 1.0_rk + c*log(x/(dt*eps_rate_0))
        drate_f = c/x
      else
        rate_f = 1.0_rk
        drate_f = 0.0_rk
      end if
      f = vm - 3.0_rk*g*x - hard*rate_f*thermal
      df = -3.0_rk*g - (dhard*rate_f + hard*drate_f)*thermal
      if (f == 0.0_rk) exit
      lo = merge(x, lo, f > 0.0_rk)  ! the root lies above x where f > 0, below it else
      hi = merge(hi, x, f > 0.0_rk)
      if (hi - lo <= 1.0e-12_rk*hi) exit
      xn = x - f/df
      if (.not. (xn > lo .and. xn < hi)) xn = 0.5_rk*(lo + hi)
      if (abs(xn - x) <= 1.0e-13_rk*hi) then
        x = xn
        exit
      end if
      x = xn
    end do
    deps_p = x
    sy = vm - 3.0_rk*g*x
    tau_xx = tau_xx*sy/vm
    tau_yy = tau_yy*sy/vm
    tau_xy = tau_xy*sy/vm
    tau_zz = tau_zz*sy/vm
  end subroutine radial_return_rate

  !> The Johnson-Cook material point: the trial deviator (xx, yy, xy, zz) returned to the
  !> Johnson-Cook surface at the plastic strain eps_p and the temperature, with the flow stress's
  !> strain-rate factor by the rule `law`: JC_RATE_GIVEN, at the strain rate `rate` (the flow stress
  !> johnson_cook_flow_stress, floored at 0, and the radial return, radial_return); JC_RATE_OWN, at
  !> the rate of the step's own increment over dt (radial_return_rate, its Newton iteration started
  !> from the increment rate x dt: pass the point's last plastic rate). jc: the
  !> JC_NCONST constants; g: the shear modulus. deps: the plastic strain increment; sy: the flow
  !> stress returned to (>= 0; the plastic heating's). Every solver of the project returns its
  !> Johnson-Cook points here: the SPH solid (predictor and corrector), the total-Lagrangian bar of
  !> the checks and, through erosion_verification._core, their finite-element bar.
  pure subroutine jc_return(tau_xx, tau_yy, tau_xy, tau_zz, eps_p, rate, temperature, dt, g, jc, law, deps, sy)
    real(rk), intent(inout) :: tau_xx, tau_yy, tau_xy, tau_zz  !< trial deviator in, returned out (Pa)
    real(rk), intent(in) :: eps_p, rate, temperature, dt       !< plastic strain, its rate (1/s), T (K), the step (s)
    real(rk), intent(in) :: g, jc(JC_NCONST)                    !< shear modulus (Pa), the Johnson-Cook constants
    integer, intent(in) :: law                                  !< JC_RATE_GIVEN or JC_RATE_OWN
    real(rk), intent(out) :: deps, sy
    if (law == JC_RATE_OWN) then
      ! the Newton iteration starts from the increment at the given (the last) plastic rate
      call radial_return_rate(tau_xx, tau_yy, tau_xy, tau_zz, eps_p, temperature, dt, jc(1), jc(2), jc(3), jc(4), &
                              jc(5), jc(6), jc(7), jc(8), g, deps, sy, rate*dt)
    else
      sy = max(johnson_cook_flow_stress(eps_p, rate, temperature, jc(1), jc(2), jc(3), jc(4), jc(5), jc(6), jc(7), &
                                        jc(8)), 0.0_rk)
      call radial_return(tau_xx, tau_yy, tau_xy, tau_zz, sy, g, deps)
    end if
  end subroutine jc_return

  !> Temperature rise from plastic work (Taylor-Quinney; paper section 2):
  !>   dT = beta_tq sigma_y deps_p / (rho c_v),  beta_tq ~ 0.9 for metals.
  pure elemental function plastic_heating(sigma_y, deps_p, rho, cv, beta_tq) result(dtemp)
    real(rk), intent(in) :: sigma_y  !< flow stress at which the strain occurred (Pa)
    real(rk), intent(in) :: deps_p   !< effective plastic strain increment
    real(rk), intent(in) :: rho      !< density (kg/m^3)
    real(rk), intent(in) :: cv       !< specific heat (J/(kg K))
    real(rk), intent(in) :: beta_tq  !< Taylor-Quinney coefficient
    real(rk) :: dtemp                !< temperature increment (K)
    dtemp = beta_tq*sigma_y*deps_p/(rho*cv)
  end function plastic_heating

  !> Gray, Monaghan & Swift (2001) artificial stress of one particle from its
  !> in-plane stress sig = (xx, yy, xy): each principal stress s_k > 0
  !> (tension) gives R_k = -eps s_k/rho^2 (0 otherwise), and
  !> R = R_1 n_1 n_1 + R_2 n_2 n_2 on the principal axes n_k. Without angles:
  !> s_1,2 = m +- r with m = (xx + yy)/2, r = sqrt(d^2 + xy^2), d = (xx - yy)/2,
  !> and n_1 n_1 = (I + M/r)/2, n_2 n_2 = (I - M/r)/2 with M = [[d, xy], [xy, -d]],
  !> so R = (R_1 + R_2)/2 I + (R_1 - R_2)/(2 r) M (R = R_1 I when r = 0).
  pure subroutine artificial_stress(sig, rho, eps, r)
    real(rk), intent(in) :: sig(3), rho, eps
    real(rk), intent(out) :: r(3)
    real(rk) :: m, d, rad, s1, s2, r1, r2, f, k
    m = 0.5_rk*(sig(1) + sig(2))
    d = 0.5_rk*(sig(1) - sig(2))
    rad = sqrt(d*d + sig(3)*sig(3))
    s1 = m + rad
    s2 = m - rad
    k = -eps/(rho*rho)
    r1 = 0.0_rk
    r2 = 0.0_rk
    if (s1 > 0.0_rk) r1 = k*s1
    if (s2 > 0.0_rk) r2 = k*s2
    f = 0.0_rk
    if (rad > 0.0_rk) f = 0.5_rk*(r1 - r2)/rad
    r(1) = 0.5_rk*(r1 + r2) + f*d
    r(2) = 0.5_rk*(r1 + r2) - f*d
    r(3) = f*sig(3)
  end subroutine artificial_stress

end module sph_strength
