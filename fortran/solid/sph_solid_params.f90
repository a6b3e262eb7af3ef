!> The solid's parameters by name: the one table of the fields of
!> solid_config_t that cross a boundary (Python through the api, the deck of
!> erosion-sph), with each one's rule (sph_params reads, sets and checks it).
!> The defaults are those of the type's declaration (sph_solid.f90).
!>
!> Parameter i is one line of solid_param: its name, the field and the rule
!> its value must follow. Python reads the table back (api_param_info: names,
!> kinds, defaults, rules, the names of a switch's values), builds its
!> SolidConfig from it and hands the values over as one vector in the table's
!> order; the deck reader sets them by name. An unknown name, a value outside
!> its rule or a non-integer value of an integer switch is an input error
!> (status, never stop) that names the key.
!> A new scalar parameter: the field in solid_config_t, one line here (and the
!> physics that uses it).
module sph_solid_params
  use sph_kinds, only: rk
  use sph_status, only: status_t
  use sph_solid, only: solid_config_t, EOS_KIND_MG, STRENGTH_ELASTIC, DAMAGE_NONE, VISC_SWITCH_NONE, &
                       FLOW_RATE_PREVIOUS
  use sph_params, only: param_t, preal, pint, pbool, pswitch, BIG
  implicit none
  private
  public :: solid_param

contains

  !> The table (the interface param_table of sph_params): parameter i of cfg (a solid_config_t;
  !> absent: the defaults); found is false past the last one.
  subroutine solid_param(i, p, st, found, cfg)
    integer, intent(in) :: i
    type(param_t), intent(inout) :: p
    type(status_t), intent(inout) :: st
    logical, intent(out) :: found
    class(*), intent(inout), optional, target :: cfg
    type(solid_config_t), target :: defaults
    type(solid_config_t), pointer :: c
    c => defaults
    if (present(cfg)) then
      select type (cfg)
      type is (solid_config_t)
        c => cfg
      end select
    end if
    p%group = 'solid'
    found = .true.
    select case (i)
    case (1); call pswitch(p, st, 'skf', c%skf, 1, 'cubic gauss quintic')  ! the kernel (sph_kernels)
    case (2); call pint(p, st, 'form', c%form, 1, 2)            ! momentum sums: 1 (s_i + s_j)/(rho_i rho_j), 2 s/rho^2
    case (3); call preal(p, st, 'alpha', c%alpha, 0.0_rk, BIG, '[]')  ! Monaghan artificial viscosity
    case (4); call preal(p, st, 'beta', c%beta, 0.0_rk, BIG, '[]')
    case (5); call preal(p, st, 'etq', c%etq, 0.0_rk, BIG, '(]')
    case (6); call pbool(p, st, 'art_stress', c%art_stress)     ! Gray-Monaghan-Swift artificial stress
    case (7); call preal(p, st, 'as_eps', c%as_eps, 0.0_rk, BIG, '[]')
    case (8); call preal(p, st, 'as_n', c%as_n, 0.0_rk, BIG, '(]')
    case (9); call preal(p, st, 'as_dp', c%as_dp, 0.0_rk, BIG, '[]')
    case (10); call pbool(p, st, 'xsph', c%xsph)                ! XSPH velocity smoothing
    case (11); call preal(p, st, 'xsph_eps', c%xsph_eps, 0.0_rk, 1.0_rk, '[]')
    case (12); call pswitch(p, st, 'eos', c%eos, EOS_KIND_MG, 'mie-gruneisen linear')
    case (13); call preal(p, st, 'rho0', c%rho0, 0.0_rk, BIG, '(]')
    case (14); call preal(p, st, 'c0', c%c0, 0.0_rk, BIG, '(]')
    case (15); call preal(p, st, 's', c%s, 0.0_rk, BIG, '[]')
    case (16); call preal(p, st, 'gamma0', c%gamma0, 0.0_rk, BIG, '[]')
    case (17); call preal(p, st, 'shear_modulus', c%shear_modulus, 0.0_rk, BIG, '[]')
    case (18); call pswitch(p, st, 'strength', c%strength, STRENGTH_ELASTIC, 'elastic johnson-cook perfectly-plastic')
    case (19); call preal(p, st, 'jc_a', c%jc_a, 0.0_rk, BIG, '[]')
    case (20); call preal(p, st, 'jc_b', c%jc_b, 0.0_rk, BIG, '[]')
    case (21); call preal(p, st, 'jc_n', c%jc_n, 0.0_rk, BIG, '[]')
    case (22); call preal(p, st, 'jc_c', c%jc_c, 0.0_rk, BIG, '[]')
    case (23); call preal(p, st, 'jc_m', c%jc_m, 0.0_rk, BIG, '(]')
    case (24); call preal(p, st, 't_ref', c%t_ref, 0.0_rk, BIG, '(]')
    case (25); call preal(p, st, 't_melt', c%t_melt, 0.0_rk, BIG, '(]')
    case (26); call preal(p, st, 'eps_rate_0', c%eps_rate_0, 0.0_rk, BIG, '(]')
    case (27); call preal(p, st, 'cv', c%cv, 0.0_rk, BIG, '[]')
    case (28); call preal(p, st, 'beta_tq', c%beta_tq, 0.0_rk, 1.0_rk, '[]')  ! Taylor-Quinney factor
    case (29); call preal(p, st, 'cfl', c%cfl, 0.0_rk, 1.0_rk, '(]')
    case (30); call pswitch(p, st, 'damage', c%damage, DAMAGE_NONE, 'none johnson-cook')  ! JC 1985 failure
    case (31); call preal(p, st, 'jc_d1', c%jc_d1, -BIG, BIG, '[]')
    case (32); call preal(p, st, 'jc_d2', c%jc_d2, -BIG, BIG, '[]')
    case (33); call preal(p, st, 'jc_d3', c%jc_d3, -BIG, BIG, '[]')
    case (34); call preal(p, st, 'jc_d4', c%jc_d4, -BIG, BIG, '[]')
    case (35); call preal(p, st, 'jc_d5', c%jc_d5, -BIG, BIG, '[]')
    case (36); call pbool(p, st, 'grad_corr', c%grad_corr)      ! corrected velocity gradient (Bonet & Lok 1999)
    case (37); call preal(p, st, 'delta', c%delta, 0.0_rk, 1.0_rk, '[]')  ! delta-SPH density diffusion
    case (38); call preal(p, st, 'damage_href', c%damage_href, 0.0_rk, BIG, '[]')  ! eps_f regularised by h
    case (39); call preal(p, st, 'damage_length', c%damage_length, 0.0_rk, BIG, '[]')  ! nonlocal damage (sph_nonlocal)
    case (40); call pswitch(p, st, 'visc_switch', c%visc_switch, VISC_SWITCH_NONE, 'none balsara')  ! Balsara 1995
    case (41); call pswitch(p, st, 'flow_rate', c%flow_rate, FLOW_RATE_PREVIOUS, 'previous implicit')  ! JC rate
    case default
      found = .false.
    end select
  end subroutine solid_param
end module sph_solid_params
