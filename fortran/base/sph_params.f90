!> Parameters by name: the machinery behind the parameter tables of the solid
!> (sph_solid_params) and the fluid (sph_fluid_params).
!>
!> A table is one routine with one line per parameter, `case (i); call preal(p,
!> st, 'alpha', c%alpha, 0.0_rk, BIG, '[]')`: its name, the field of the
!> table's configuration type, and the rule its value must follow (a real in
!> [lo, hi] with each end allowed or not, an integer in lo..hi, a switch whose
!> values are named, or a boolean). The routines here read a table (its names,
!> kinds, defaults and rules), set a parameter by name or all of them from a
!> vector in the table's order, and check every value on the way: an unknown
!> name or a value outside its rule is an input error whose message names the
!> key ('solid: cfl = 0.0000000: must be in (0, 1]'); nothing stops.
module sph_params
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_set, status_ok, SPH_ERR_INPUT
  implicit none
  private
  public :: param_t, param_table, preal, pint, pbool, pswitch, param_count, param_index, param_info, &
            param_set, param_from_values, param_rule_text

  integer, parameter, public :: PKIND_REAL = 1, PKIND_INT = 2, PKIND_BOOL = 3
  integer, parameter, public :: PARAM_NAME_LEN = 32
  integer, parameter, public :: CHOICES_LEN = 200  !< the names of a switch's values, blank-separated
  integer, parameter, public :: OP_INFO = 0, OP_GET = 1, OP_SET = 2
  real(rk), parameter, public :: BIG = huge(1.0_rk)

  !> One line of a table as it describes its parameter, and the operation on it.
  type :: param_t
    character(len=8) :: group = ''   !< the table: 'solid', 'fluid' (the first word of its messages)
    integer :: op = OP_INFO
    real(rk) :: value = 0.0_rk       !< OP_SET: the value to set; OP_GET: the field's value
    character(len=PARAM_NAME_LEN) :: name = ''
    integer :: kind = 0
    real(rk) :: lo = 0.0_rk, hi = 0.0_rk
    character(len=2) :: rule = ''    !< which ends of [lo, hi] are allowed: '[]', '(]', '[)', '()'
    character(len=CHOICES_LEN) :: choices = ''
  end type param_t

  abstract interface
    !> A table: its parameter i (found false past the last one) of cfg, the table's own
    !> configuration type (absent: a default-initialised one).
    subroutine param_table(i, p, st, found, cfg)
      import :: param_t, status_t
      integer, intent(in) :: i
      type(param_t), intent(inout) :: p
      type(status_t), intent(inout) :: st
      logical, intent(out) :: found
      class(*), intent(inout), optional, target :: cfg
    end subroutine param_table
  end interface

contains

  ! ---------------------------------------------------------------- the lines of a table

  !> A real parameter in [a, b] (r: which ends are allowed).
  subroutine preal(p, st, nm, field, a, b, r)
    type(param_t), intent(inout) :: p
    type(status_t), intent(inout) :: st
    character(len=*), intent(in) :: nm, r
    real(rk), intent(inout) :: field
    real(rk), intent(in) :: a, b
    call describe(p, nm, PKIND_REAL, a, b, r)
    if (p%op == OP_GET) p%value = field
    if (p%op == OP_SET) then
      if (allowed(p, p%value)) then
        field = p%value
      else
        call refuse(p, st)
      end if
    end if
  end subroutine preal

  !> An integer parameter from a to b.
  subroutine pint(p, st, nm, field, a, b)
    type(param_t), intent(inout) :: p
    type(status_t), intent(inout) :: st
    character(len=*), intent(in) :: nm
    integer, intent(inout) :: field
    integer, intent(in) :: a, b
    call describe(p, nm, PKIND_INT, real(a, rk), real(b, rk), '[]')
    if (p%op == OP_GET) p%value = real(field, rk)
    if (p%op == OP_SET) then
      if (allowed(p, p%value) .and. p%value == aint(p%value)) then
        field = nint(p%value)
      else
        call refuse(p, st)
      end if
    end if
  end subroutine pint

  !> A switch: an integer first, first + 1, ... whose values are named (blank-separated) in order.
  subroutine pswitch(p, st, nm, field, first, names)
    type(param_t), intent(inout) :: p
    type(status_t), intent(inout) :: st
    character(len=*), intent(in) :: nm, names
    integer, intent(inout) :: field
    integer, intent(in) :: first
    p%choices = names
    call pint(p, st, nm, field, first, first + count_words(names) - 1)
  end subroutine pswitch

  !> A boolean parameter (0 or 1 as a number).
  subroutine pbool(p, st, nm, field)
    type(param_t), intent(inout) :: p
    type(status_t), intent(inout) :: st
    character(len=*), intent(in) :: nm
    logical, intent(inout) :: field
    call describe(p, nm, PKIND_BOOL, 0.0_rk, 1.0_rk, '[]')
    if (p%op == OP_GET) p%value = merge(1.0_rk, 0.0_rk, field)
    if (p%op == OP_SET) then
      if (p%value == 0.0_rk .or. p%value == 1.0_rk) then
        field = p%value /= 0.0_rk
      else
        call refuse(p, st)
      end if
    end if
  end subroutine pbool

  subroutine describe(p, nm, k, a, b, r)
    type(param_t), intent(inout) :: p
    character(len=*), intent(in) :: nm, r
    integer, intent(in) :: k
    real(rk), intent(in) :: a, b
    p%name = nm
    p%kind = k
    p%lo = a
    p%hi = b
    p%rule = r
  end subroutine describe

  logical function allowed(p, v)
    type(param_t), intent(in) :: p
    real(rk), intent(in) :: v
    allowed = (v > p%lo .or. (v == p%lo .and. p%rule(1:1) == '[')) .and. &
              (v < p%hi .or. (v == p%hi .and. p%rule(2:2) == ']'))
  end function allowed

  subroutine refuse(p, st)
    type(param_t), intent(in) :: p
    type(status_t), intent(inout) :: st
    character(len=40) :: buf
    write (buf, '(g0.8)') p%value
    call status_set(st, SPH_ERR_INPUT, trim(p%group)//': '//trim(p%name)//' = '//trim(adjustl(buf))// &
                    ': must be '//trim(param_rule_text(p)))
  end subroutine refuse

  integer function count_words(t) result(nw)
    character(len=*), intent(in) :: t
    integer :: k
    nw = 0
    do k = 1, len_trim(t)  ! a word starts at a non-blank after a blank or at the start
      if (t(k:k) == ' ') cycle
      if (k == 1) then
        nw = nw + 1
      else if (t(k - 1:k - 1) == ' ') then
        nw = nw + 1
      end if
    end do
  end function count_words

  !> What a parameter's value must be, in words.
  function param_rule_text(p) result(t)
    type(param_t), intent(in) :: p
    character(len=CHOICES_LEN + 80) :: t
    integer :: k, a, code
    if (len_trim(p%choices) > 0) then  ! '0 (elastic), 1 (johnson-cook) or 2 (perfectly-plastic)'
      t = ''
      code = nint(p%lo)
      a = 1
      do k = 1, len_trim(p%choices) + 1
        if (k <= len_trim(p%choices)) then
          if (p%choices(k:k) /= ' ') cycle
        end if
        if (k > a) then
          if (code > nint(p%lo) .and. code == nint(p%hi)) then
            t = trim(t)//' or'
          else if (code > nint(p%lo)) then
            t = trim(t)//','
          end if
          t = trim(t)//' '//num(real(code, rk))//' ('//p%choices(a:k - 1)//')'
          code = code + 1
        end if
        a = k + 1
      end do
      t = adjustl(t)
    else if (p%kind == PKIND_BOOL) then
      t = '0 or 1 (false or true)'
    else if (p%kind == PKIND_INT) then
      t = 'an integer from '//num(p%lo)//' to '//num(p%hi)
    else if (p%lo <= -BIG .and. p%hi >= BIG) then
      t = 'finite'
    else if (p%hi >= BIG) then
      t = trim(merge('>=', '> ', p%rule(1:1) == '['))//' '//num(p%lo)
    else
      t = 'in '//p%rule(1:1)//num(p%lo)//', '//num(p%hi)//p%rule(2:2)
    end if
  end function param_rule_text

  !> A bound in words: a whole number without a decimal point.
  function num(x) result(t)
    real(rk), intent(in) :: x
    character(len=:), allocatable :: t
    character(len=30) :: buf
    if (x == aint(x) .and. abs(x) < 1.0e15_rk) then
      write (buf, '(i0)') nint(x, kind=8)
    else
      write (buf, '(g0.8)') x
    end if
    t = trim(adjustl(buf))
  end function num

  ! ---------------------------------------------------------------- reading and setting a table

  !> Number of parameters of a table.
  integer function param_count(table) result(np)
    procedure(param_table) :: table
    integer :: i
    call scan_table(table, '', i, np)
  end function param_count

  !> The index of a parameter of a table, 0 if there is none of that name.
  integer function param_index(table, key) result(i)
    procedure(param_table) :: table
    character(len=*), intent(in) :: key
    integer :: np
    call scan_table(table, key, i, np)
  end function param_index

  !> One pass over a table: the index of key (0: none) and the number of parameters.
  subroutine scan_table(table, key, i, np)
    procedure(param_table) :: table
    character(len=*), intent(in) :: key
    integer, intent(out) :: i, np
    type(param_t) :: p
    type(status_t) :: st
    logical :: found
    i = 0
    np = 0
    do
      p = param_t(op=OP_INFO)
      call table(np + 1, p, st, found)
      if (.not. found) return
      np = np + 1
      if (i == 0 .and. len_trim(key) > 0 .and. trim(p%name) == trim(key)) i = np
    end do
  end subroutine scan_table

  !> Parameter i of a table with its default (p%value); found false past the last one.
  subroutine param_info(table, i, p, found)
    procedure(param_table) :: table
    integer, intent(in) :: i
    type(param_t), intent(out) :: p
    logical, intent(out) :: found
    type(status_t) :: st
    p = param_t(op=OP_GET)
    call table(i, p, st, found)
  end subroutine param_info

  !> cfg's parameter key = value (booleans and switches as numbers); an unknown key or a bad value
  !> is an input error naming it.
  subroutine param_set(table, cfg, key, value, st)
    procedure(param_table) :: table
    class(*), intent(inout), target :: cfg
    character(len=*), intent(in) :: key
    real(rk), intent(in) :: value
    type(status_t), intent(inout) :: st
    type(param_t) :: p
    integer :: i
    logical :: found
    i = param_index(table, key)
    if (i == 0) then
      p = param_t(op=OP_INFO)
      call table(1, p, st, found)  ! the table's group, for the message
      call status_set(st, SPH_ERR_INPUT, trim(p%group)//": unknown parameter '"//trim(key)//"'")
      return
    end if
    p = param_t(op=OP_SET, value=value)
    call table(i, p, st, found, cfg)
  end subroutine param_set

  !> Every parameter of cfg from a vector in the table's order (its length must be the table's);
  !> each value is checked, the first bad one is the error. Fields not in the table stay as they are.
  subroutine param_from_values(table, cfg, values, st)
    procedure(param_table) :: table
    class(*), intent(inout), target :: cfg
    real(rk), intent(in) :: values(:)
    type(status_t), intent(inout) :: st
    type(param_t) :: p
    integer :: i, np
    logical :: found
    character(len=60) :: buf
    np = param_count(table)
    if (size(values) /= np) then
      p = param_t(op=OP_INFO)
      call table(1, p, st, found)
      write (buf, '(a,i0,a,i0)') 'got ', size(values), ', the table has ', np
      call status_set(st, SPH_ERR_INPUT, trim(p%group)//': wrong number of parameter values ('//trim(buf)//')')
      return
    end if
    do i = 1, np
      p = param_t(op=OP_SET, value=values(i))
      call table(i, p, st, found, cfg)
      if (.not. status_ok(st)) return
    end do
  end subroutine param_from_values
end module sph_params
