!> The named records that cross the boundary, defined once: the columns of the
!> per-step history, the slots of the rigid body's state vector and the per-node
!> fields of a frame written by erosion-sph. Each has an index constant (used by
!> the core and the app) and a name (read by Python through api_names, which
!> never counts positions). A new column is one constant, one name and the
!> line that fills it; tests/unit/test_records.py fails when Python and the core
!> disagree.
module sph_records
  use sph_kinds, only: rk
  use sph_contact, only: body_t, contact_law_names
  implicit none
  private
  public :: body_to_state, body_from_state, records_names

  integer, parameter, public :: NAME_LEN = 16

  !> History columns (hist(:, s) of step s, sph_solid_integrator).
  integer, parameter, public :: H_TIME = 1, H_DT = 2, H_XC = 3, H_YC = 4, H_VX = 5, H_VY = 6, H_THETA = 7, &
                                H_OMEGA = 8, H_FX = 9, H_FY = 10, H_TORQUE = 11, H_CONTACTS = 12, &
                                H_TARGET_KINETIC = 13, H_TARGET_INTERNAL = 14, H_REACTION_X = 15, &
                                H_REACTION_Y = 16, H_MAX_PENETRATION = 17, H_CORNERS = 18, NHIST = 18
  character(len=NAME_LEN), parameter, public :: HIST_NAMES(NHIST) = [character(len=NAME_LEN) :: &
    'time', 'dt', 'xc', 'yc', 'vx', 'vy', 'theta', 'omega', 'fx', 'fy', 'torque', 'contacts', &
    'target_kinetic', 'target_internal', 'reaction_x', 'reaction_y', 'max_penetration', 'corners']

  !> Slots of the rigid body's state vector (bstate of api_solid_advance, frames.dat of erosion-sph).
  integer, parameter, public :: B_XC = 1, B_YC = 2, B_VX = 3, B_VY = 4, B_THETA = 5, B_OMEGA = 6, B_FX = 7, &
                                B_FY = 8, B_TORQUE = 9, B_CONTACTS = 10, NBSTATE = 10
  character(len=NAME_LEN), parameter, public :: BODY_NAMES(NBSTATE) = [character(len=NAME_LEN) :: &
    'xc', 'yc', 'vx', 'vy', 'theta', 'omega', 'fx', 'fy', 'torque', 'contacts']

  !> Per-node columns of a frame file of erosion-sph (frame_NNNNNN.dat).
  integer, parameter, public :: F_X = 1, F_Y = 2, F_VX = 3, F_VY = 4, F_RHO = 5, F_P = 6, F_E = 7, F_TAU_XX = 8, &
                                F_TAU_YY = 9, F_TAU_XY = 10, F_TAU_ZZ = 11, F_EPS_P = 12, F_EPS_RATE = 13, &
                                F_TEMP = 14, NFRAME = 14
  character(len=NAME_LEN), parameter, public :: FRAME_NAMES(NFRAME) = [character(len=NAME_LEN) :: &
    'x', 'y', 'vx', 'vy', 'rho', 'p', 'e', 'tau_xx', 'tau_yy', 'tau_xy', 'tau_zz', 'eps_p', 'eps_rate', 'temp']

contains

  !> The body's state vector.
  pure subroutine body_to_state(b, s)
    type(body_t), intent(in) :: b
    real(rk), intent(out) :: s(NBSTATE)
    s(B_XC) = b%xc(1)
    s(B_YC) = b%xc(2)
    s(B_VX) = b%vc(1)
    s(B_VY) = b%vc(2)
    s(B_THETA) = b%theta
    s(B_OMEGA) = b%omega
    s(B_FX) = b%force(1)
    s(B_FY) = b%force(2)
    s(B_TORQUE) = b%torque
    s(B_CONTACTS) = real(b%ncontact, rk)
  end subroutine body_to_state

  !> Pose, velocity and the last force of the body from its state vector (the contact count is an output).
  pure subroutine body_from_state(s, b)
    real(rk), intent(in) :: s(NBSTATE)
    type(body_t), intent(inout) :: b
    b%xc = [s(B_XC), s(B_YC)]
    b%vc = [s(B_VX), s(B_VY)]
    b%theta = s(B_THETA)
    b%omega = s(B_OMEGA)
    b%force = [s(B_FX), s(B_FY)]
    b%torque = s(B_TORQUE)
  end subroutine body_from_state

  !> The names of one record ('history', 'body' or 'frame'), or of the contact laws ('contact', models
  !> 1, 2, ...), blank-separated; ok false for another.
  subroutine records_names(which, names, ok)
    character(len=*), intent(in) :: which
    character(len=*), intent(out) :: names
    logical, intent(out) :: ok
    ok = .true.
    select case (which)
    case ('history')
      names = joined(HIST_NAMES)
    case ('body')
      names = joined(BODY_NAMES)
    case ('frame')
      names = joined(FRAME_NAMES)
    case ('contact')
      names = contact_law_names(.false.)
    case default
      names = ''
      ok = .false.
    end select
  end subroutine records_names

  pure function joined(list) result(s)
    character(len=NAME_LEN), intent(in) :: list(:)
    character(len=size(list)*(NAME_LEN + 1)) :: s
    integer :: i
    s = ''
    do i = 1, size(list)
      s = trim(s)//' '//trim(list(i))
    end do
    s = adjustl(s)
  end function joined
end module sph_records
