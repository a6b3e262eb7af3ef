!> The parameter tables by name: 'solid' (sph_solid_params) and 'fluid' (sph_fluid_params).
module sph_tables
  use sph_params, only: param_table
  use sph_solid_params, only: solid_param
  use sph_fluid_params, only: fluid_param
  implicit none
  private
  public :: table_named

contains

  !> The table called which; ok false for another name.
  subroutine table_named(which, tab, ok)
    character(len=*), intent(in) :: which
    procedure(param_table), pointer, intent(out) :: tab
    logical, intent(out) :: ok
    ok = .true.
    select case (which)
    case ('solid')
      tab => solid_param
    case ('fluid')
      tab => fluid_param
    case default
      tab => null()
      ok = .false.
    end select
  end subroutine table_named
end module sph_tables
