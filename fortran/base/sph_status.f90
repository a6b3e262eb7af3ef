!> Status codes and messages returned by every core routine.
!>
!> The core never stops the program: each routine that can fail takes a
!> `status_t` (or an integer code and a message at the f2py boundary) and
!> returns. Python maps the codes to exceptions (erosion.core).
module sph_status
  implicit none
  private
  public :: status_t, status_set, status_ok
  public :: SPH_OK, SPH_ERR_INPUT, SPH_ERR_SIZE, SPH_ERR_NONFINITE, SPH_ERR_RUNAWAY, &
            SPH_ERR_IO, SPH_ERR_ALLOC

  integer, parameter :: SPH_OK = 0            !< success
  integer, parameter :: SPH_ERR_INPUT = 1     !< a bad input value (named in the message)
  integer, parameter :: SPH_ERR_SIZE = 2      !< inconsistent array sizes
  integer, parameter :: SPH_ERR_NONFINITE = 3 !< a NaN or Inf appeared in the state
  integer, parameter :: SPH_ERR_RUNAWAY = 4   !< a particle left the allowed region
  integer, parameter :: SPH_ERR_IO = 5        !< a file could not be read or written
  integer, parameter :: SPH_ERR_ALLOC = 6     !< an allocation failed
  integer, parameter :: msg_len = 512

  !> A status code and its message.
  type :: status_t
    integer :: code = SPH_OK
    character(len=msg_len) :: msg = ''
  end type status_t

contains

  !> Record an error; the first error wins (later ones do not overwrite it).
  subroutine status_set(st, code, msg)
    type(status_t), intent(inout) :: st
    integer, intent(in) :: code
    character(len=*), intent(in) :: msg
    if (st%code /= SPH_OK) return
    st%code = code
    st%msg = msg
  end subroutine status_set

  !> True while no error has been recorded.
  pure logical function status_ok(st)
    type(status_t), intent(in) :: st
    status_ok = st%code == SPH_OK
  end function status_ok
end module sph_status
