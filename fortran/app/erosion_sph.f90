!> erosion-sph: the SPH core without Python.
!>
!> Usage: erosion-sph DECK.nml
!> The deck has the groups &run (a Fortran namelist) and &fluid (key = value
!> items set by name in the core's table, sph_fluid_params; documented in
!> docs/deck.md). Initial particles come from files in the
!> Liu & Liu book's format (ini_xv.dat, ini_state.dat, ini_other.dat and, for
!> virtual particles, xv_vp.dat, state_vp.dat, other_vp.dat) in `input_dir`;
!> results are written in the same format (f_xv.dat, f_state.dat,
!> f_other.dat) into `output_dir`; relative directories are taken from the
!> deck's own directory. Exit status 0 on success, 1 on any error.
program erosion_sph
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_ok
  use sph_fluid, only: fluid_config_t
  use sph_fluid_params, only: fluid_param
  use sph_app_deck, only: read_param_group
  use sph_integrator, only: fluid_advance
  use sph_app_solid, only: run_solid_deck
  use iso_fortran_env, only: error_unit, output_unit
  implicit none

  character(len=4096) :: deck, input_dir, output_dir
  character(len=32) :: mode
  integer :: dim, nsteps, print_step, vp_save_step
  real(rk) :: dt
  namelist /run/ mode, dim, nsteps, dt, input_dir, output_dir, print_step, vp_save_step

  type(fluid_config_t) :: cfg
  type(status_t) :: st
  real(rk), allocatable :: x(:, :), v(:, :), mass(:), rho(:), p(:), u(:), c(:), h(:), dvx(:, :), du(:), &
                           drho(:), av(:, :)
  integer, allocatable :: itype(:)
  integer :: nreal, nvirt, n, istep, ios, unit, todo, chunk, k
  character(len=512) :: msg

  if (command_argument_count() /= 1) call fail('usage: erosion-sph DECK.nml')
  call get_command_argument(1, deck)

  mode = 'fluid'
  dim = 1
  nsteps = 0
  dt = 0.0_rk
  input_dir = '.'
  output_dir = '.'
  print_step = 100
  vp_save_step = 0

  open (newunit=unit, file=trim(deck), status='old', action='read', iostat=ios, iomsg=msg)
  if (ios /= 0) call fail('cannot open the deck '//trim(deck)//': '//trim(msg))
  call peek_mode(unit, mode)
  if (trim(mode) == 'solid') then
    close (unit)
    k = index(deck, '/', back=.true.)
    write (output_unit, '(a)') 'erosion-sph: solid deck '//trim(deck)
    call run_solid_deck(trim(deck), deck(1:k), ios, msg)
    if (ios /= 0) call fail(trim(msg))
    write (output_unit, '(a)') 'erosion-sph: done'
    stop
  end if
  read (unit, nml=run, iostat=ios, iomsg=msg)
  if (ios /= 0) call fail('malformed &run group in '//trim(deck)//': '//trim(msg))
  call read_param_group(unit, 'fluid', fluid_param, cfg, ios, msg)  ! each key set and checked by name
  if (ios /= 0) call fail(trim(msg))
  close (unit)
  ! Relative directories are relative to the deck's own directory.
  k = index(deck, '/', back=.true.)
  if (k > 0) then
    if (input_dir(1:1) /= '/') input_dir = deck(1:k)//trim(input_dir)
    if (output_dir(1:1) /= '/') output_dir = deck(1:k)//trim(output_dir)
  end if
  if (trim(mode) /= 'fluid') call fail("run: mode must be 'fluid' or 'solid' (got '"//trim(mode)//"')")
  if (dim < 1 .or. dim > 3) call fail('run: dim must be 1, 2 or 3')
  if (nsteps < 0) call fail('run: nsteps must be >= 0')
  if (print_step < 0) call fail('run: print_step must be >= 0')
  if (vp_save_step < 0) call fail('run: vp_save_step must be >= 0')
  if (.not. dt > 0.0_rk) call fail('run: dt must be > 0')

  cfg%dim = dim

  nreal = count_lines(trim(input_dir)//'/ini_xv.dat')
  if (nreal <= 0) call fail('no particles in '//trim(input_dir)//'/ini_xv.dat')
  nvirt = 0
  if (cfg%virtual_part) nvirt = count_lines(trim(input_dir)//'/xv_vp.dat') - 1
  nvirt = max(nvirt, 0)
  n = nreal + nvirt
  allocate (x(dim, n), v(dim, n), mass(n), rho(n), p(n), u(n), c(n), h(n), itype(n), dvx(dim, n), du(n), &
            drho(n), av(dim, n))
  c = 0.0_rk
  dvx = 0.0_rk
  du = 0.0_rk
  drho = 0.0_rk
  av = 0.0_rk
  call read_particles(trim(input_dir), 'ini_xv.dat', 'ini_state.dat', 'ini_other.dat', 1, nreal, .false.)
  if (nvirt > 0) call read_particles(trim(input_dir), 'xv_vp.dat', 'state_vp.dat', 'other_vp.dat', &
                                     nreal + 1, n, .true.)

  write (output_unit, '(a,i0,a,i0,a,i0,a)') 'erosion-sph: ', nreal, ' particles + ', nvirt, &
    ' virtual, ', nsteps, ' steps'
  istep = 0
  todo = nsteps
  do while (todo > 0)
    chunk = min(todo, max(print_step, 1))
    call fluid_advance(cfg, dt, n, x, v, mass, rho, p, u, c, h, itype, dvx, du, drho, av, istep, chunk, st)
    if (.not. status_ok(st)) call fail(trim(st%msg))
    todo = todo - chunk
    write (output_unit, '(a,i0,a,es12.5)') '  step ', istep, '  time ', istep*dt
  end do
  call write_particles(trim(output_dir), 'f_xv.dat', 'f_state.dat', 'f_other.dat', 1, nreal, .false.)
  if (nvirt > 0 .and. vp_save_step > 0) then
    if (mod(nsteps, vp_save_step) == 0 .and. nsteps > 0) then
      if (cfg%virt_rho > 0.0_rk) rho(nreal + 1:n) = cfg%virt_rho
      p(nreal + 1:n) = 0.0_rk
      call write_particles(trim(output_dir), 'xv_vp.dat', 'state_vp.dat', 'other_vp.dat', nreal + 1, n, .true.)
    end if
  end if
  write (output_unit, '(a)') 'erosion-sph: done'

contains

  !> The value of mode = '...' in the deck's &run group (default 'fluid').
  subroutine peek_mode(un, md)
    integer, intent(in) :: un
    character(len=*), intent(out) :: md
    character(len=512) :: line
    integer :: io, q1, q2
    md = 'fluid'
    do
      read (un, '(a)', iostat=io) line
      if (io /= 0) exit
      line = adjustl(line)
      if (line(1:4) == 'mode') then
        q1 = scan(line, "'"//'"')
        if (q1 > 0) then
          q2 = scan(line(q1 + 1:), "'"//'"')
          if (q2 > 0) md = line(q1 + 1:q1 + q2 - 1)
        end if
        exit
      end if
    end do
    rewind (un)
  end subroutine peek_mode

  subroutine fail(text)
    character(len=*), intent(in) :: text
    write (error_unit, '(a)') 'erosion-sph: error: '//text
    error stop 1, quiet=.true.
  end subroutine fail

  integer function count_lines(path)
    character(len=*), intent(in) :: path
    integer :: u1, io
    character(len=16) :: line
    count_lines = 0
    open (newunit=u1, file=path, status='old', action='read', iostat=io, iomsg=msg)
    if (io /= 0) call fail('cannot open '//path//': '//trim(msg))
    do
      read (u1, '(a)', iostat=io) line
      if (io /= 0) exit
      if (len_trim(line) > 0) count_lines = count_lines + 1
    end do
    close (u1)
  end function count_lines

  subroutine read_particles(dir, fxv, fstate, fother, i0, i1, counted)
    character(len=*), intent(in) :: dir, fxv, fstate, fother
    integer, intent(in) :: i0, i1
    logical, intent(in) :: counted
    integer :: u1, u2, u3, i, im, io, ncount
    open (newunit=u1, file=dir//'/'//fxv, status='old', action='read', iostat=io, iomsg=msg)
    if (io /= 0) call fail('cannot open '//dir//'/'//fxv//': '//trim(msg))
    open (newunit=u2, file=dir//'/'//fstate, status='old', action='read', iostat=io, iomsg=msg)
    if (io /= 0) call fail('cannot open '//dir//'/'//fstate//': '//trim(msg))
    open (newunit=u3, file=dir//'/'//fother, status='old', action='read', iostat=io, iomsg=msg)
    if (io /= 0) call fail('cannot open '//dir//'/'//fother//': '//trim(msg))
    if (counted) then
      read (u1, *, iostat=io) ncount
      if (io /= 0 .or. ncount /= i1 - i0 + 1) call fail('bad particle count line in '//fxv)
    end if
    do i = i0, i1
      read (u1, *, iostat=io, iomsg=msg) im, x(:, i), v(:, i)
      if (io /= 0) call fail('malformed line in '//fxv//': '//trim(msg))
      read (u2, *, iostat=io, iomsg=msg) im, mass(i), rho(i), p(i), u(i)
      if (io /= 0) call fail('malformed line in '//fstate//': '//trim(msg))
      read (u3, *, iostat=io, iomsg=msg) im, itype(i), h(i)
      if (io /= 0) call fail('malformed line in '//fother//': '//trim(msg))
    end do
    close (u1)
    close (u2)
    close (u3)
  end subroutine read_particles

  !> The book's output format: I6 then 2x,e14.8 per value.
  subroutine write_particles(dir, fxv, fstate, fother, i0, i1, counted)
    character(len=*), intent(in) :: dir, fxv, fstate, fother
    integer, intent(in) :: i0, i1
    logical, intent(in) :: counted
    integer :: u1, u2, u3, i, io
    open (newunit=u1, file=dir//'/'//fxv, status='replace', action='write', iostat=io, iomsg=msg)
    if (io /= 0) call fail('cannot write '//dir//'/'//fxv//': '//trim(msg))
    open (newunit=u2, file=dir//'/'//fstate, status='replace', action='write', iostat=io, iomsg=msg)
    if (io /= 0) call fail('cannot write '//dir//'/'//fstate//': '//trim(msg))
    open (newunit=u3, file=dir//'/'//fother, status='replace', action='write', iostat=io, iomsg=msg)
    if (io /= 0) call fail('cannot write '//dir//'/'//fother//': '//trim(msg))
    if (counted) write (u1, '(i12)') i1 - i0 + 1
    do i = i0, i1
      write (u1, '(1x,i6,6(2x,e14.8))') i, x(:, i), v(:, i)
      write (u2, '(1x,i6,7(2x,e14.8))') i, mass(i), rho(i), p(i), u(i)
      write (u3, '(1x,i6,2x,i4,2x,e14.8)') i, itype(i), h(i)
    end do
    close (u1)
    close (u2)
    close (u3)
  end subroutine write_particles
end program erosion_sph
