!> Johnson-Cook (1985) ductile damage of the target metal.
!>
!> Failure strain at the stress triaxiality sigma* = -p / sigma_eq, the
!> plastic strain rate ratio eps_dot* = eps_dot_p / eps_rate_0 and the
!> homologous temperature T* = (T - T_ref)/(T_melt - T_ref):
!>   eps_f = [D1 + D2 exp(D3 sigma*)] [1 + D4 ln(eps_dot*)] [1 + D5 T*],
!> and the damage D = sum(deps_p / eps_f) (Johnson & Cook, Eng. Fract. Mech.
!> 21 (1985) 31-48, Eqs. 1-2). D >= 1: the node has failed (sph_solid,
!> sph_solid_integrator: no deviatoric stress, no tension).
!>
!> Choices where the fit is silent (docs/model.md, "Damage and failure"):
!> * sigma* < -1/3: no damage. Johnson & Cook fitted D1..D3 to torsion
!>   (sigma* = 0) and smooth and notched tension (sigma* from 1/3 to about
!>   1.2); below sigma* = -1/3 (uniaxial compression) ductile metals show no
!>   fracture (Bao & Wierzbicki, Int. J. Mech. Sci. 46 (2004) 81-98; J. Eng.
!>   Mater. Technol. 127 (2005) 384), the cut-off of most JC implementations.
!>   Between -1/3 and 0 the exponential is extrapolated.
!> * eps_dot* < 1: the rate factor is 1 (ln floored at 0), as in the flow
!>   stress (sph_strength): slow strain neither raises nor lowers ductility,
!>   and ln(0) never occurs.
!> * T* is clipped to [0, 1] as in the flow stress.
!> * eps_f is floored at EPS_F_MIN (a fit with D1 < 0, such as 6061-T6's,
!>   could give eps_f <= 0 at high triaxiality: failure at the first plastic
!>   increment instead of a negative or infinite damage rate).
module sph_damage
  use sph_kinds, only: rk
  implicit none
  private
  public :: jc_failure_strain, jc_damage_increment, TRIAX_CUTOFF, EPS_F_MIN

  real(rk), parameter :: TRIAX_CUTOFF = -1.0_rk/3.0_rk  !< below: no damage
  real(rk), parameter :: EPS_F_MIN = 1.0e-6_rk          !< floor of the failure strain

contains

  !> Johnson-Cook failure strain; huge() where sigma* < TRIAX_CUTOFF (no damage).
  pure elemental function jc_failure_strain(triax, eps_p_rate, temperature, d1, d2, d3, d4, d5, &
                                            t_ref, t_melt, eps_rate_0) result(eps_f)
    real(rk), intent(in) :: triax        !< stress triaxiality sigma* = -p / sigma_eq
    real(rk), intent(in) :: eps_p_rate   !< effective plastic strain rate (1/s)
    real(rk), intent(in) :: temperature  !< temperature (K)
    real(rk), intent(in) :: d1, d2, d3, d4, d5  !< Johnson-Cook 1985 constants
    real(rk), intent(in) :: t_ref, t_melt, eps_rate_0
    real(rk) :: eps_f
    real(rk) :: t_star
    if (.not. triax >= TRIAX_CUTOFF) then
      eps_f = huge(1.0_rk)
      return
    end if
    t_star = min(max((temperature - t_ref)/(t_melt - t_ref), 0.0_rk), 1.0_rk)
    eps_f = (d1 + d2*exp(d3*triax))*(1.0_rk + d4*log(max(eps_p_rate/eps_rate_0, 1.0_rk)))*(1.0_rk + d5*t_star)
    eps_f = max(eps_f, EPS_F_MIN)
  end function jc_failure_strain

  !> Damage increment deps_p / eps_f of one plastic increment at pressure p
  !> and von Mises stress sigma_eq (0 when deps_p <= 0 or sigma_eq <= 0).
  pure elemental function jc_damage_increment(deps_p, p, sigma_eq, eps_p_rate, temperature, d1, d2, d3, d4, d5, &
                                              t_ref, t_melt, eps_rate_0) result(dd)
    real(rk), intent(in) :: deps_p, p, sigma_eq, eps_p_rate, temperature
    real(rk), intent(in) :: d1, d2, d3, d4, d5, t_ref, t_melt, eps_rate_0
    real(rk) :: dd, triax
    dd = 0.0_rk
    if (deps_p > 0.0_rk .and. sigma_eq > 0.0_rk) then
      triax = -p/sigma_eq
      if (triax >= TRIAX_CUTOFF) dd = deps_p/jc_failure_strain(triax, eps_p_rate, temperature, d1, d2, d3, d4, d5, &
                                                               t_ref, t_melt, eps_rate_0)
    end if
  end function jc_damage_increment

end module sph_damage
