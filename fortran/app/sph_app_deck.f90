!> The parameter groups of an erosion-sph deck (&solid, &fluid): `key = value`
!> items (one or more per line, separated by commas; `!` starts a comment) up
!> to the `/` that ends the group, each set by name in the core's table
!> (sph_params), which checks it. Booleans are .true./.false. (or T/F).
module sph_app_deck
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_ok, SPH_ERR_INPUT
  use sph_params, only: param_table, param_set
  implicit none
  private
  public :: read_param_group

contains

  !> Read the group &group from unit (rewound first) into cfg through table; ierr /= 0 with msg
  !> naming the key on the first unknown key or bad value, or when the group is missing.
  subroutine read_param_group(unit, group, table, cfg, ierr, msg)
    integer, intent(in) :: unit
    character(len=*), intent(in) :: group
    procedure(param_table) :: table
    class(*), intent(inout), target :: cfg
    integer, intent(out) :: ierr
    character(len=*), intent(out) :: msg
    character(len=1024) :: line
    integer :: io, k, bang
    logical :: inside
    ierr = 0
    msg = ''
    inside = .false.
    rewind (unit)
    do
      read (unit, '(a)', iostat=io) line
      if (io /= 0) exit
      bang = index(line, '!')
      if (bang > 0) line(bang:) = ' '
      line = adjustl(line)
      if (.not. inside) then
        k = len_trim(group) + 1
        if (lower(line(1:k)) /= '&'//lower(trim(group))) cycle
        if (line(k + 1:k + 1) /= ' ' .and. line(k + 1:k + 1) /= '/') cycle
        inside = .true.
        line = line(k + 1:)
      end if
      k = index(line, '/')
      if (k > 0) then
        call items(line(:k - 1))
        return
      end if
      call items(line)
      if (ierr /= 0) return
    end do
    ierr = 5
    msg = 'malformed or missing &'//trim(group)//' group (no &'//trim(group)//' ... / in the deck)'

  contains

    !> The key = value items of one piece of a line.
    subroutine items(text)
      character(len=*), intent(in) :: text
      integer :: a, b, eq
      a = 1
      do while (a <= len_trim(text) .and. ierr == 0)
        b = index(text(a:), ',')
        if (b == 0) then
          b = len_trim(text) + 1
        else
          b = a + b - 1
        end if
        if (len_trim(text(a:b - 1)) > 0) then
          eq = index(text(a:b - 1), '=')
          if (eq == 0) then
            ierr = SPH_ERR_INPUT
            msg = trim(group)//': expected key = value, got: '//trim(adjustl(text(a:b - 1)))
            return
          end if
          call item(trim(adjustl(text(a:a + eq - 2))), trim(adjustl(text(a + eq:b - 1))))
        end if
        a = b + 1
      end do
    end subroutine items

    subroutine item(key, text)
      character(len=*), intent(in) :: key, text
      type(status_t) :: st
      real(rk) :: value
      integer :: io2
      select case (lower(text))
      case ('.true.', 't', '.t.', 'true')
        value = 1.0_rk
      case ('.false.', 'f', '.f.', 'false')
        value = 0.0_rk
      case default
        read (text, *, iostat=io2) value
        if (io2 /= 0 .or. len(text) == 0) then
          ierr = SPH_ERR_INPUT
          msg = trim(group)//': '//lower(key)//' = '//text//': not a number'
          return
        end if
      end select
      call param_set(table, cfg, lower(key), value, st)
      if (.not. status_ok(st)) then
        ierr = st%code
        msg = st%msg
      end if
    end subroutine item
  end subroutine read_param_group

  pure function lower(t) result(r)
    character(len=*), intent(in) :: t
    character(len=len(t)) :: r
    integer :: i
    r = t
    do i = 1, len(t)
      if (t(i:i) >= 'A' .and. t(i:i) <= 'Z') r(i:i) = achar(iachar(t(i:i)) + 32)
    end do
  end function lower
end module sph_app_deck
