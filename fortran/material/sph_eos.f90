!> Equations of state: pressure p and sound speed c of a particle from its
!> density and specific internal energy. Every law is a pure elemental
!> subroutine, so it applies to scalars or to whole particle arrays alike.
!>
!> Laws:
!> * `eos_ideal_gas`            ideal gas, correct sound speed (default).
!> * `eos_ideal_gas_book`       ideal gas with the Liu & Liu (2003) code's
!>                              sound speed defect, for book compatibility.
!> * `eos_art_water_book`       the book's artificial-compressibility water.
!> * `eos_weakly_compressible`  Tait form of Monaghan (1994).
!> * `eos_mie_gruneisen`        Mie-Grueneisen with the Hugoniot polynomial
!>                              (paper Eq. 2 in its standard form).
!>
!> Units are SI throughout (kg/m^3, J/kg, Pa, m/s). Preconditions (not
!> checked, the routines are elemental and flag-free): rho > 0, rho0 > 0,
!> gamma > 1 for the gas and Tait laws.
module sph_eos
  use sph_kinds, only: rk
  implicit none
  private
  public :: eos_ideal_gas, eos_ideal_gas_book, eos_art_water_book
  public :: eos_weakly_compressible, eos_mie_gruneisen
  public :: mg_c2_floor_fraction

  !> Floor of the Mie-Grueneisen c^2 as a fraction of C0^2: c >= 0.1 C0.
  !> It only bites in deep tension of hot material, where the energy term
  !> (p/rho^2) dp/de can drive the formal c^2 negative; the sound speed is
  !> then used only for the time step and the artificial viscosity, which
  !> need a real, positive number.
  real(rk), parameter :: mg_c2_floor_fraction = 1.0e-2_rk

contains

  !> Ideal gas (Liu & Liu 2003, the book code's `p_gas`):
  !>   p = (gamma - 1) rho u,   c = sqrt(gamma (gamma - 1) u),
  !> the adiabatic sound speed c^2 = gamma p / rho. A negative u gives c = 0
  !> rather than NaN.
  pure elemental subroutine eos_ideal_gas(rho, u, gamma, p, c)
    real(rk), intent(in) :: rho    !< density
    real(rk), intent(in) :: u      !< specific internal energy
    real(rk), intent(in) :: gamma  !< ratio of specific heats
    real(rk), intent(out) :: p     !< pressure
    real(rk), intent(out) :: c     !< sound speed
    p = (gamma - 1.0_rk)*rho*u
    c = sqrt(gamma*(gamma - 1.0_rk)*max(u, 0.0_rk))
  end subroutine eos_ideal_gas

  !> Deliberate book-compatibility mode: the Liu & Liu (2003) code's `p_gas`
  !> computes c = sqrt((gamma - 1) u), without gamma under the root, so its c
  !> is low by sqrt(gamma) (a defect; it enters the artificial viscosity).
  !> Use it only to reproduce the book's reference output; the pressure is
  !> the correct p = (gamma - 1) rho u.
  pure elemental subroutine eos_ideal_gas_book(rho, u, gamma, p, c)
    real(rk), intent(in) :: rho    !< density
    real(rk), intent(in) :: u      !< specific internal energy
    real(rk), intent(in) :: gamma  !< ratio of specific heats
    real(rk), intent(out) :: p     !< pressure
    real(rk), intent(out) :: c     !< the book's (defective) sound speed
    p = (gamma - 1.0_rk)*rho*u
    c = sqrt((gamma - 1.0_rk)*max(u, 0.0_rk))
  end subroutine eos_ideal_gas_book

  !> Artificial equation of state for water as in the Liu & Liu (2003) code
  !> (`p_art_water`, after Morris, Fox & Zhu 1997): p = c0^2 rho, c = c0.
  pure elemental subroutine eos_art_water_book(rho, c0, p, c)
    real(rk), intent(in) :: rho  !< density
    real(rk), intent(in) :: c0   !< prescribed (artificial) sound speed
    real(rk), intent(out) :: p   !< pressure
    real(rk), intent(out) :: c   !< sound speed (= c0)
    p = c0*c0*rho
    c = c0
  end subroutine eos_art_water_book

  !> Weakly compressible Tait equation (Monaghan 1994, J. Comput. Phys. 110, 399):
  !>   p = B ((rho/rho0)^gamma - 1),   B = rho0 c0^2 / gamma,
  !>   c^2 = dp/drho = c0^2 (rho/rho0)^(gamma - 1).
  pure elemental subroutine eos_weakly_compressible(rho, rho0, c0, gamma, p, c)
    real(rk), intent(in) :: rho    !< density
    real(rk), intent(in) :: rho0   !< reference density
    real(rk), intent(in) :: c0     !< sound speed at rho0
    real(rk), intent(in) :: gamma  !< Tait exponent (7 for water)
    real(rk), intent(out) :: p     !< pressure
    real(rk), intent(out) :: c     !< sound speed
    real(rk) :: ratio, b
    ratio = rho/rho0
    b = rho0*c0*c0/gamma
    p = b*(ratio**gamma - 1.0_rk)
    c = c0*ratio**(0.5_rk*(gamma - 1.0_rk))
  end subroutine eos_weakly_compressible

  !> Mie-Grueneisen EOS, paper Eq. 2 in the standard Hugoniot-polynomial form
  !> (Liu & Liu 2003, ch. 8; Randles & Libersky 1996), eta = rho/rho0 - 1:
  !>   a0 = rho0 C0^2,  b0 = a0 (1 + 2(S-1)),  c0h = a0 (2(S-1) + 3(S-1)^2)
  !>   eta >= 0:  p_H = a0 eta + b0 eta^2 + c0h eta^3
  !>              p   = (1 - Gamma0 eta/2) p_H + Gamma0 rho0 e
  !>   eta <  0:  p   = a0 eta + Gamma0 rho0 e
  !> (The paper prints the denominator (1 - (S-1) eta) without the square;
  !> this polynomial is the expansion of the squared, standard form.)
  !>
  !> Sound speed, c^2 = dp/drho|_e + (p/rho^2) dp/de|_rho, with
  !> deta/drho = 1/rho0 and dp/de|_rho = Gamma0 rho0 in both branches:
  !>   eta >= 0:  dp/drho|_e = [(1 - Gamma0 eta/2)(a0 + 2 b0 eta + 3 c0h eta^2)
  !>                            - (Gamma0/2) p_H] / rho0
  !>   eta <  0:  dp/drho|_e = a0 / rho0 = C0^2
  !>   c^2 = dp/drho|_e + Gamma0 rho0 p / rho^2,
  !> floored at mg_c2_floor_fraction * C0^2 so that c is always real.
  !> At eta = 0 both branches give p = Gamma0 rho0 e and dp/deta = a0.
  pure elemental subroutine eos_mie_gruneisen(rho, e, rho0, c0, s, gamma0, p, c)
    real(rk), intent(in) :: rho     !< density
    real(rk), intent(in) :: e       !< specific internal energy (J/kg)
    real(rk), intent(in) :: rho0    !< reference density
    real(rk), intent(in) :: c0      !< bulk sound speed C0 (Us = C0 + S up)
    real(rk), intent(in) :: s       !< Hugoniot slope S
    real(rk), intent(in) :: gamma0  !< Grueneisen coefficient Gamma0
    real(rk), intent(out) :: p      !< pressure
    real(rk), intent(out) :: c      !< sound speed
    real(rk) :: eta, a0, b0, c0h, p_h, dp_deta, c2, sm1
    eta = rho/rho0 - 1.0_rk
    a0 = rho0*c0*c0
    if (eta >= 0.0_rk) then
      sm1 = s - 1.0_rk
      b0 = a0*(1.0_rk + 2.0_rk*sm1)
      c0h = a0*(2.0_rk*sm1 + 3.0_rk*sm1*sm1)
      p_h = eta*(a0 + eta*(b0 + eta*c0h))
      p = (1.0_rk - 0.5_rk*gamma0*eta)*p_h + gamma0*rho0*e
      dp_deta = (1.0_rk - 0.5_rk*gamma0*eta)*(a0 + eta*(2.0_rk*b0 + 3.0_rk*eta*c0h)) &
                - 0.5_rk*gamma0*p_h
    else
      p = a0*eta + gamma0*rho0*e
      dp_deta = a0
    end if
    c2 = dp_deta/rho0 + gamma0*rho0*p/(rho*rho)
    c = sqrt(max(c2, mg_c2_floor_fraction*c0*c0))
  end subroutine eos_mie_gruneisen

end module sph_eos
