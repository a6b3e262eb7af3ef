!> The solid's parameters by name: the one table of the fields of
!> solid_config_t that cross a boundary (Python through the api, the deck of
!> erosion-sph), with each one's kind and allowed values. The defaults are
!> those of the type's declaration (sph_solid.f90).
!>
!> Parameter i of the table is one line of solid_param: its name, the field,
!> and the rule its value must follow. Python reads the table back
!> (api_solid_param_info: names, kinds, defaults, rules), builds its
!> SolidConfig from it and hands the values over as one vector in the table's
!> order; the deck reader sets them by name. Every value is checked here: an
!> unknown name, a value outside its rule or a non-integer value of an integer
!> switch is an input error (status, never stop) that names the key.
!> A new scalar parameter: the field in solid_config_t, one line here (and the
!> physics that uses it).
module sph_solid_params
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_set, status_ok, SPH_ERR_INPUT
  use sph_solid, only: solid_config_t, EOS_KIND_MG, STRENGTH_ELASTIC, DAMAGE_NONE
  implicit none
  private
  public :: solid_param_info, solid_param_index, solid_param_count, solid_config_set, solid_config_from_values

  integer, parameter, public :: PKIND_REAL = 1, PKIND_INT = 2, PKIND_BOOL = 3
  integer, parameter, public :: PARAM_NAME_LEN = 16
  integer, parameter, public :: CHOICES_LEN = 200  !< the names of a switch's values, blank-separated
  integer, parameter :: OP_INFO = 0, OP_GET = 1, OP_SET = 2
  real(rk), parameter :: BIG = huge(1.0_rk)

contains

  !> Parameter i of the table (1, 2, ...): its name, kind and rule (lo, hi; rule is '[]', '(]', '[)'
  !> or '()': which ends are allowed; a switch also names its values lo, lo + 1, ... in choices);
  !> with op = OP_GET value = cfg's field, with OP_SET cfg's field = value after the check (st names
  !> the key on failure). found is false past the last one.
  subroutine solid_param(i, op, cfg, value, st, name, kind, lo, hi, rule, found, choices)
    integer, intent(in) :: i, op
    type(solid_config_t), intent(inout) :: cfg
    real(rk), intent(inout) :: value
    type(status_t), intent(inout) :: st
    character(len=PARAM_NAME_LEN), intent(out) :: name
    integer, intent(out) :: kind
    real(rk), intent(out) :: lo, hi
    character(len=2), intent(out) :: rule
    logical, intent(out) :: found
    character(len=CHOICES_LEN), intent(out), optional :: choices
    character(len=CHOICES_LEN) :: names
    found = .true.
    names = ''
    select case (i)
    case (1); call pswitch('skf', cfg%skf, 1, 'cubic gauss quintic')  ! the kernel (sph_kernels)
    case (2); call pint('form', cfg%form, 1, 2)            ! momentum sums: 1 (s_i + s_j)/(rho_i rho_j), 2 s/rho^2
    case (3); call preal('alpha', cfg%alpha, 0.0_rk, BIG, '[]')  ! Monaghan artificial viscosity
    case (4); call preal('beta', cfg%beta, 0.0_rk, BIG, '[]')
    case (5); call preal('etq', cfg%etq, 0.0_rk, BIG, '(]')
    case (6); call pbool('art_stress', cfg%art_stress)     ! Gray-Monaghan-Swift artificial stress
    case (7); call preal('as_eps', cfg%as_eps, 0.0_rk, BIG, '[]')
    case (8); call preal('as_n', cfg%as_n, 0.0_rk, BIG, '(]')
    case (9); call preal('as_dp', cfg%as_dp, 0.0_rk, BIG, '[]')
    case (10); call pbool('xsph', cfg%xsph)                ! XSPH velocity smoothing
    case (11); call preal('xsph_eps', cfg%xsph_eps, 0.0_rk, 1.0_rk, '[]')
    case (12); call pswitch('eos', cfg%eos, EOS_KIND_MG, 'mie-gruneisen linear')
    case (13); call preal('rho0', cfg%rho0, 0.0_rk, BIG, '(]')
    case (14); call preal('c0', cfg%c0, 0.0_rk, BIG, '(]')
    case (15); call preal('s', cfg%s, 0.0_rk, BIG, '[]')
    case (16); call preal('gamma0', cfg%gamma0, 0.0_rk, BIG, '[]')
    case (17); call preal('shear_modulus', cfg%shear_modulus, 0.0_rk, BIG, '[]')
    case (18); call pswitch('strength', cfg%strength, STRENGTH_ELASTIC, 'elastic johnson-cook perfectly-plastic')
    case (19); call preal('jc_a', cfg%jc_a, 0.0_rk, BIG, '[]')
    case (20); call preal('jc_b', cfg%jc_b, 0.0_rk, BIG, '[]')
    case (21); call preal('jc_n', cfg%jc_n, 0.0_rk, BIG, '[]')
    case (22); call preal('jc_c', cfg%jc_c, 0.0_rk, BIG, '[]')
    case (23); call preal('jc_m', cfg%jc_m, 0.0_rk, BIG, '(]')
    case (24); call preal('t_ref', cfg%t_ref, 0.0_rk, BIG, '(]')
    case (25); call preal('t_melt', cfg%t_melt, 0.0_rk, BIG, '(]')
    case (26); call preal('eps_rate_0', cfg%eps_rate_0, 0.0_rk, BIG, '(]')
    case (27); call preal('cv', cfg%cv, 0.0_rk, BIG, '[]')
    case (28); call preal('beta_tq', cfg%beta_tq, 0.0_rk, 1.0_rk, '[]')  ! Taylor-Quinney factor
    case (29); call preal('cfl', cfg%cfl, 0.0_rk, 1.0_rk, '(]')
    case (30); call pswitch('damage', cfg%damage, DAMAGE_NONE, 'none johnson-cook')  ! JC 1985 failure
    case (31); call preal('jc_d1', cfg%jc_d1, -BIG, BIG, '[]')
    case (32); call preal('jc_d2', cfg%jc_d2, -BIG, BIG, '[]')
    case (33); call preal('jc_d3', cfg%jc_d3, -BIG, BIG, '[]')
    case (34); call preal('jc_d4', cfg%jc_d4, -BIG, BIG, '[]')
    case (35); call preal('jc_d5', cfg%jc_d5, -BIG, BIG, '[]')
    case default
      found = .false.
      name = ''
      kind = 0
      lo = 0.0_rk
      hi = 0.0_rk
      rule = ''
    end select
    if (present(choices)) choices = names

  contains

    !> A switch: an integer first, first + 1, ... whose values are named (blank-separated) in order.
    subroutine pswitch(nm, field, first, choice_names)
      character(len=*), intent(in) :: nm, choice_names
      integer, intent(inout) :: field
      integer, intent(in) :: first
      integer :: k, count
      count = 0
      do k = 1, len_trim(choice_names)  ! words: a non-blank after a blank or at the start
        if (choice_names(k:k) == ' ') cycle
        if (k == 1) then
          count = count + 1
        else if (choice_names(k - 1:k - 1) == ' ') then
          count = count + 1
        end if
      end do
      names = choice_names
      call pint(nm, field, first, first + count - 1)
    end subroutine pswitch

    subroutine preal(nm, field, a, b, r)
      character(len=*), intent(in) :: nm, r
      real(rk), intent(inout) :: field
      real(rk), intent(in) :: a, b
      call describe(nm, PKIND_REAL, a, b, r)
      if (op == OP_GET) value = field
      if (op == OP_SET) then
        if (allowed(value)) then
          field = value
        else
          call refuse()
        end if
      end if
    end subroutine preal

    subroutine pint(nm, field, a, b)
      character(len=*), intent(in) :: nm
      integer, intent(inout) :: field
      integer, intent(in) :: a, b
      call describe(nm, PKIND_INT, real(a, rk), real(b, rk), '[]')
      if (op == OP_GET) value = real(field, rk)
      if (op == OP_SET) then
        if (allowed(value) .and. value == aint(value)) then
          field = nint(value)
        else
          call refuse()
        end if
      end if
    end subroutine pint

    subroutine pbool(nm, field)
      character(len=*), intent(in) :: nm
      logical, intent(inout) :: field
      call describe(nm, PKIND_BOOL, 0.0_rk, 1.0_rk, '[]')
      if (op == OP_GET) value = merge(1.0_rk, 0.0_rk, field)
      if (op == OP_SET) then
        if (value == 0.0_rk .or. value == 1.0_rk) then
          field = value /= 0.0_rk
        else
          call refuse()
        end if
      end if
    end subroutine pbool

    subroutine describe(nm, k, a, b, r)
      character(len=*), intent(in) :: nm, r
      integer, intent(in) :: k
      real(rk), intent(in) :: a, b
      name = nm
      kind = k
      lo = a
      hi = b
      rule = r
    end subroutine describe

    logical function allowed(v)
      real(rk), intent(in) :: v
      allowed = (v > lo .or. (v == lo .and. rule(1:1) == '[')) .and. (v < hi .or. (v == hi .and. rule(2:2) == ']'))
    end function allowed

    subroutine refuse()
      character(len=40) :: buf
      write (buf, '(g0.8)') value
      call status_set(st, SPH_ERR_INPUT, 'solid: '//trim(name)//' = '//trim(adjustl(buf))//': must be '// &
                      trim(rule_text(kind, lo, hi, rule, names)))
    end subroutine refuse
  end subroutine solid_param

  !> What a value must be, in words.
  function rule_text(kind, lo, hi, rule, choices) result(t)
    integer, intent(in) :: kind
    real(rk), intent(in) :: lo, hi
    character(len=2), intent(in) :: rule
    character(len=*), intent(in) :: choices
    character(len=CHOICES_LEN + 80) :: t
    integer :: k, a, code
    if (len_trim(choices) > 0) then  ! '0 (elastic), 1 (johnson-cook) or 2 (perfectly-plastic)'
      t = ''
      code = nint(lo)
      a = 1
      do k = 1, len_trim(choices) + 1
        if (k > len_trim(choices) .or. choices(min(k, len(choices)):min(k, len(choices))) == ' ') then
          if (k > a) then
            if (code > nint(lo) .and. code == nint(hi)) then
              t = trim(t)//' or'
            else if (code > nint(lo)) then
              t = trim(t)//','
            end if
            t = trim(t)//' '//num(real(code, rk))//' ('//choices(a:k - 1)//')'
            code = code + 1
          end if
          a = k + 1
        end if
      end do
      t = adjustl(t)
    else if (kind == PKIND_BOOL) then
      t = '0 or 1 (false or true)'
    else if (kind == PKIND_INT) then
      t = 'an integer from '//num(lo)//' to '//num(hi)
    else if (lo <= -BIG .and. hi >= BIG) then
      t = 'finite'
    else if (hi >= BIG) then
      t = trim(merge('>=', '> ', rule(1:1) == '['))//' '//num(lo)
    else
      t = 'in '//rule(1:1)//num(lo)//', '//num(hi)//rule(2:2)
    end if
  end function rule_text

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

  !> Number of parameters of the table.
  integer function solid_param_count() result(np)
    integer :: i
    call scan_table('', i, np)
  end function solid_param_count

  !> The index of a parameter in the table, 0 if there is none of that name.
  integer function solid_param_index(key) result(i)
    character(len=*), intent(in) :: key
    integer :: np
    call scan_table(key, i, np)
  end function solid_param_index

  !> One pass over the table: the index of key (0: none) and the number of parameters.
  subroutine scan_table(key, i, np)
    character(len=*), intent(in) :: key
    integer, intent(out) :: i, np
    type(solid_config_t) :: cfg
    type(status_t) :: st
    character(len=PARAM_NAME_LEN) :: name
    integer :: kind
    real(rk) :: lo, hi, value
    character(len=2) :: rule
    logical :: found
    i = 0
    np = 0
    do
      call solid_param(np + 1, OP_INFO, cfg, value, st, name, kind, lo, hi, rule, found)
      if (.not. found) return
      np = np + 1
      if (i == 0 .and. len_trim(key) > 0 .and. trim(name) == trim(key)) i = np
    end do
  end subroutine scan_table

  !> Parameter i: name, kind (PKIND_*), default, allowed range and rule, that rule in words, and the
  !> names of a switch's values (blank-separated, for lo, lo + 1, ...; blank for other parameters).
  subroutine solid_param_info(i, name, kind, default, lo, hi, rule, words, choices, found)
    integer, intent(in) :: i
    character(len=PARAM_NAME_LEN), intent(out) :: name
    integer, intent(out) :: kind
    real(rk), intent(out) :: default, lo, hi
    character(len=2), intent(out) :: rule
    character(len=*), intent(out) :: words
    character(len=CHOICES_LEN), intent(out) :: choices
    logical, intent(out) :: found
    type(solid_config_t) :: cfg
    type(status_t) :: st
    default = 0.0_rk
    call solid_param(i, OP_GET, cfg, default, st, name, kind, lo, hi, rule, found, choices)
    words = ''
    if (found) words = rule_text(kind, lo, hi, rule, choices)
  end subroutine solid_param_info

  !> cfg's parameter key = value (booleans and switches as numbers); an unknown key or a bad value
  !> is an input error naming it.
  subroutine solid_config_set(cfg, key, value, st)
    type(solid_config_t), intent(inout) :: cfg
    character(len=*), intent(in) :: key
    real(rk), intent(in) :: value
    type(status_t), intent(inout) :: st
    integer :: i
    i = solid_param_index(key)
    if (i == 0) then
      call status_set(st, SPH_ERR_INPUT, "solid: unknown parameter '"//trim(key)//"'")
      return
    end if
    call set_param(cfg, i, value, st)
  end subroutine solid_config_set

  !> Every parameter from a vector in the table's order (its length must be the table's); each value is
  !> checked, the first bad one is the error. Fields not in the table (dim) are left as they are.
  subroutine solid_config_from_values(values, cfg, st)
    real(rk), intent(in) :: values(:)
    type(solid_config_t), intent(inout) :: cfg
    type(status_t), intent(inout) :: st
    integer :: i
    character(len=60) :: buf
    if (size(values) /= solid_param_count()) then
      write (buf, '(a,i0,a,i0)') 'got ', size(values), ', the table has ', solid_param_count()
      call status_set(st, SPH_ERR_INPUT, 'solid: wrong number of parameter values ('//trim(buf)//')')
      return
    end if
    do i = 1, size(values)
      call set_param(cfg, i, values(i), st)
      if (.not. status_ok(st)) return
    end do
  end subroutine solid_config_from_values

  !> Parameter i of cfg = value, checked.
  subroutine set_param(cfg, i, value, st)
    type(solid_config_t), intent(inout) :: cfg
    integer, intent(in) :: i
    real(rk), intent(in) :: value
    type(status_t), intent(inout) :: st
    character(len=PARAM_NAME_LEN) :: name
    integer :: kind
    real(rk) :: lo, hi, v
    character(len=2) :: rule
    logical :: found
    v = value
    call solid_param(i, OP_SET, cfg, v, st, name, kind, lo, hi, rule, found)
  end subroutine set_param
end module sph_solid_params
