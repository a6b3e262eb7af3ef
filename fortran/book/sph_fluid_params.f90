!> The fluid's parameters by name (the Liu & Liu book physics): the one table
!> of the fields of fluid_config_t that cross a boundary (Python through the
!> api, the &fluid group of an erosion-sph deck), read, set and checked by
!> sph_params. The defaults are those of the type's declaration (sph_fluid.f90).
module sph_fluid_params
  use sph_kinds, only: rk
  use sph_status, only: status_t
  use sph_fluid, only: fluid_config_t
  use sph_params, only: param_t, preal, pint, pbool, pswitch, BIG
  implicit none
  private
  public :: fluid_param

contains

  !> The table (the interface param_table of sph_params): parameter i of cfg (a fluid_config_t;
  !> absent: the defaults); found is false past the last one.
  subroutine fluid_param(i, p, st, found, cfg)
    integer, intent(in) :: i
    type(param_t), intent(inout) :: p
    type(status_t), intent(inout) :: st
    logical, intent(out) :: found
    class(*), intent(inout), optional, target :: cfg
    type(fluid_config_t), target :: defaults
    type(fluid_config_t), pointer :: c
    c => defaults
    if (present(cfg)) then
      select type (cfg)
      type is (fluid_config_t)
        c => cfg
      end select
    end if
    p%group = 'fluid'
    found = .true.
    select case (i)
    case (1); call pswitch(p, st, 'skf', c%skf, 1, 'cubic gauss quintic')
    case (2); call pint(p, st, 'pa_sph', c%pa_sph, 1, 2)        ! momentum form
    case (3); call pswitch(p, st, 'nnps', c%nnps, 1, 'direct cells')  ! neighbour search
    case (4); call pint(p, st, 'sle', c%sle, 0, 2)              ! smoothing-length update
    case (5); call pswitch(p, st, 'nsym', c%nsym, 0, 'none axial central')  ! 1D symmetry
    case (6); call pbool(p, st, 'summation_density', c%summation_density)
    case (7); call pbool(p, st, 'nor_density', c%nor_density)
    case (8); call pbool(p, st, 'average_velocity', c%average_velocity)
    case (9); call pbool(p, st, 'visc', c%visc)
    case (10); call pbool(p, st, 'visc_artificial', c%visc_artificial)
    case (11); call pbool(p, st, 'heat_artificial', c%heat_artificial)
    case (12); call pbool(p, st, 'wall_force', c%wall_force)
    case (13); call pbool(p, st, 'virtual_part', c%virtual_part)
    case (14); call pbool(p, st, 'book_sound_speed', c%book_sound_speed)
    case (15); call pbool(p, st, 'book_xsph', c%book_xsph)
    case (16); call preal(p, st, 'alpha', c%alpha, 0.0_rk, BIG, '[]')
    case (17); call preal(p, st, 'beta', c%beta, 0.0_rk, BIG, '[]')
    case (18); call preal(p, st, 'etq', c%etq, 0.0_rk, BIG, '(]')
    case (19); call preal(p, st, 'xsph_eps', c%xsph_eps, 0.0_rk, BIG, '[]')
    case (20); call preal(p, st, 'gamma', c%gamma, 1.0_rk, BIG, '(]')
    case (21); call preal(p, st, 'c_water', c%c_water, 0.0_rk, BIG, '[]')
    case (22); call preal(p, st, 'eta_gas', c%eta_gas, 0.0_rk, BIG, '[]')
    case (23); call preal(p, st, 'eta_water', c%eta_water, 0.0_rk, BIG, '[]')
    case (24); call preal(p, st, 'gravity', c%gravity, -BIG, BIG, '[]')
    case (25); call preal(p, st, 'wall_r0', c%wall_r0, -BIG, BIG, '[]')
    case (26); call preal(p, st, 'wall_d', c%wall_d, -BIG, BIG, '[]')
    case (27); call preal(p, st, 'wall_p1', c%wall_p1, -BIG, BIG, '[]')
    case (28); call preal(p, st, 'wall_p2', c%wall_p2, -BIG, BIG, '[]')
    case (29); call preal(p, st, 'heat_g1', c%heat_g1, -BIG, BIG, '[]')
    case (30); call preal(p, st, 'heat_g2', c%heat_g2, -BIG, BIG, '[]')
    case (31); call preal(p, st, 'sle_fac', c%sle_fac, -BIG, BIG, '[]')
    case (32); call preal(p, st, 'virt_rho', c%virt_rho, -BIG, BIG, '[]')
    case default
      found = .false.
    end select
  end subroutine fluid_param
end module sph_fluid_params
