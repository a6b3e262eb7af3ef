!> The solid/impact mode of erosion-sph: a deck written by
!> `python -m erosion.run CASE.toml --deck DIR`, run without Python.
!>
!> Deck groups: &run (mode = 'solid', t_end, max_steps, n_frames, box), &solid
!> (key = value items, the keys of the core's parameter table sph_solid_params,
!> set and checked by name: sph_app_deck; an unknown key is an error; damage
!> other than 0 (none) and the damage constants jc_d1 .. jc_d5, damage_href, damage_length are refused:
!> decks do not carry the damage, deck_solid_param) and &body (the rigid particle: mode, hb,
!> mass, inertia, chi, mu, model, xc, yc, vx, vy, theta, omega). Input files in
!> the deck's directory: target.dat (n, then per node: index, itype, x, y,
!> vx, vy, mass, rho, e, h) and body.dat (nb, then per boundary point: x, y,
!> nx, ny in the body frame, the vertex it lies near or 0). Output: frames.dat (one line per stored frame:
!> index, step, time and the body state, slots BODY_NAMES of sph_records),
!> frame_NNNNNN.dat (per node: the columns FRAME_NAMES of sph_records: x, y,
!> vx, vy, rho, p, e, tau_xx, tau_yy, tau_xy, tau_zz, eps_p, eps_rate,
!> temperature), history.dat (one line per step, the columns HIST_NAMES) and
!> contact.dat (per node: first and last contact time). `python -m erosion.run
!> --post DIR` turns them into results.h5, summary.json and the figures.
module sph_app_solid
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_ok, status_set, SPH_ERR_INPUT
  use sph_params, only: param_t, OP_SET
  use sph_solid, only: solid_config_t, DAMAGE_NONE
  use sph_solid_params, only: solid_param
  use sph_app_deck, only: read_param_group
  use sph_contact, only: body_t, body_check, body_set_constants
  use sph_records, only: NHIST, NBSTATE, NFCOLS => NFRAME, F_X, F_Y, F_VX, F_VY, F_RHO, F_P, F_E, F_TAU_XX, F_TAU_YY, &
                         F_TAU_XY, F_TAU_ZZ, F_EPS_P, F_EPS_RATE, F_TEMP, body_to_state
  use sph_solid_integrator, only: solid_advance
  implicit none
  private
  public :: run_solid_deck

contains

  !> Run the solid deck; ierr /= 0 with msg on failure.
  subroutine run_solid_deck(deck, dir, ierr, msg)
    character(len=*), intent(in) :: deck, dir
    integer, intent(out) :: ierr
    character(len=*), intent(out) :: msg
    ! &run
    character(len=32) :: mode
    real(rk) :: t_end, box(4)
    integer :: max_steps, n_frames, chunk
    ! &body
    integer :: bmode, model
    real(rk) :: hb, mass_b, inertia, chi, mu, xc, yc, vx, vy, theta, omega, crange
    namelist /run/ mode, t_end, max_steps, n_frames, box, chunk
    namelist /body/ bmode, hb, mass_b, inertia, chi, mu, model, xc, yc, vx, vy, theta, omega, crange
    type(solid_config_t) :: cfg
    type(body_t) :: b
    type(status_t) :: st
    real(rk), allocatable :: x(:, :), v(:, :), mass(:), rho(:), e(:), p(:), c(:), h(:), tau(:, :), eps_p(:), &
                             eps_rate(:), temp(:), dv(:, :), drho(:), de(:), dtau(:, :), tcon(:, :), hist(:, :)
    real(rk), allocatable :: gcor(:, :)  ! the graded lattice's pair correction (gcor.dat; zeros without it)
    integer, allocatable :: itype(:)
    integer :: u, io, n, i, k, istep, nframe, ufr, uh
    real(rk) :: time, dt_prev, next_frame
    character(len=300) :: fname

    ierr = 0
    msg = ''
    mode = 'solid'
    t_end = 1.0e-3_rk
    max_steps = 0
    n_frames = 40
    chunk = 50
    box = [-huge(1.0_rk), huge(1.0_rk), -huge(1.0_rk), huge(1.0_rk)]
    bmode = 0
    model = 1
    hb = 0.0_rk
    crange = 1.0_rk
    mass_b = 1.0_rk
    inertia = 1.0_rk
    chi = 0.0_rk
    mu = 0.0_rk
    xc = 0.0_rk
    yc = 0.0_rk
    vx = 0.0_rk
    vy = 0.0_rk
    theta = 0.0_rk
    omega = 0.0_rk

    open (newunit=u, file=deck, status='old', action='read', iostat=io, iomsg=msg)
    if (io_failed()) return
    read (u, nml=run, iostat=io, iomsg=msg)
    if (io /= 0) then
      msg = 'malformed &run group: '//trim(msg)
      call fail_io()
      return
    end if
    call read_param_group(u, 'solid', deck_solid_param, cfg, ierr, msg)
    if (ierr /= 0) then
      close (u)
      return
    end if
    cfg%dim = 2
    rewind (u)
    read (u, nml=body, iostat=io, iomsg=msg)
    if (io /= 0) then
      msg = 'malformed or missing &body group: '//trim(msg)
      call fail_io()
      return
    end if
    close (u)
    call check_values()
    if (ierr /= 0) return
    cfg%dim = 2

    call read_target()
    if (ierr == 0) call read_body()
    if (ierr == 0) call run_steps()

  contains

    !> target.dat: the nodes, and the state that the core starts from.
    subroutine read_target()
      open (newunit=u, file=dir//'target.dat', status='old', action='read', iostat=io, iomsg=msg)
      if (io_failed()) return
      read (u, *, iostat=io, iomsg=msg) n
      if (io /= 0 .or. n <= 0) then
        msg = 'target.dat: bad node count line'
        call fail_io()
        return
      end if
      allocate (x(2, n), v(2, n), mass(n), rho(n), e(n), p(n), c(n), h(n), tau(4, n), eps_p(n), eps_rate(n), &
                temp(n), dv(2, n), drho(n), de(n), dtau(4, n), tcon(3, n), itype(n))
      do i = 1, n
        read (u, *, iostat=io, iomsg=msg) k, itype(i), x(:, i), v(:, i), mass(i), rho(i), e(i), h(i)
        if (io /= 0) then
          msg = 'target.dat: '//trim(msg)
          call fail_io()
          return
        end if
      end do
      close (u)
      p = 0.0_rk
      c = 0.0_rk
      tau = 0.0_rk
      eps_p = 0.0_rk
      eps_rate = 0.0_rk
      temp = cfg%t_ref
      dv = 0.0_rk
      drho = 0.0_rk
      de = 0.0_rk
      dtau = 0.0_rk
      tcon = -1.0_rk
      call read_gcor()
    end subroutine read_target

    !> gcor.dat (optional; a graded target's pair correction, erosion.model.consistency): per node
    !> index, c_x, c_y. Without the file the correction is zero (the core's uncorrected sums).
    subroutine read_gcor()
      logical :: there
      allocate (gcor(2, n))
      gcor = 0.0_rk
      inquire (file=dir//'gcor.dat', exist=there)
      if (.not. there) return
      open (newunit=u, file=dir//'gcor.dat', status='old', action='read', iostat=io, iomsg=msg)
      if (io_failed()) return
      do i = 1, n
        read (u, *, iostat=io, iomsg=msg) k, gcor(:, i)
        if (io /= 0) then
          msg = 'gcor.dat: '//trim(msg)
          call fail_io()
          return
        end if
      end do
      close (u)
    end subroutine read_gcor

    !> body.dat: the boundary points of the body in its frame; the body's constants from &body, checked by the core.
    subroutine read_body()
      open (newunit=u, file=dir//'body.dat', status='old', action='read', iostat=io, iomsg=msg)
      if (io_failed()) return
      read (u, *, iostat=io, iomsg=msg) b%nb
      if (io /= 0 .or. b%nb <= 0) then
        msg = 'body.dat: bad point count line'
        call fail_io()
        return
      end if
      allocate (b%pb(2, b%nb), b%nbf(2, b%nb), b%corner(b%nb))
      do k = 1, b%nb
        read (u, *, iostat=io, iomsg=msg) b%pb(:, k), b%nbf(:, k), b%corner(k)
        if (io /= 0) then
          msg = 'body.dat: '//trim(msg)
          call fail_io()
          return
        end if
      end do
      close (u)
      call body_set_constants(b, bmode, model, hb, crange, mass_b, inertia, chi, mu)
      b%xc = [xc, yc]
      b%vc = [vx, vy]
      b%theta = theta
      b%omega = omega
      call body_check(b, st)  ! the core's check of the contact's switches and constants
      if (.not. status_ok(st)) then
        ierr = st%code
        msg = st%msg
        return
      end if
    end subroutine read_body

    !> The steps in chunks with the core's solid_advance (the same routine as Python's solid.advance):
    !> history.dat, frames.dat and the frame files, then contact.dat.
    subroutine run_steps()
      open (newunit=ufr, file=dir//'frames.dat', status='replace', action='write', iostat=io, iomsg=msg)
      if (io_failed()) return
      open (newunit=uh, file=dir//'history.dat', status='replace', action='write', iostat=io, iomsg=msg)
      if (io_failed()) return
      istep = 0
      time = 0.0_rk
      dt_prev = 0.0_rk
      nframe = 0
      call write_frame()
      next_frame = t_end/n_frames
      allocate (hist(NHIST, chunk))
      do while (time < t_end*(1.0_rk - 1.0e-12_rk))
        k = chunk
        if (max_steps > 0) k = min(k, max_steps - istep)
        if (k <= 0) exit
        call solid_advance(cfg, n, x, v, mass, rho, e, p, c, h, itype, tau, eps_p, eps_rate, temp, dv, drho, de, &
                           dtau, tcon, b, istep, time, dt_prev, k, 0.0_rk, 1.0_rk, box, hist(:, 1:k), st, &
                           gcor=gcor)
        if (.not. status_ok(st)) then
          ierr = st%code
          msg = st%msg
          close (ufr)
          close (uh)
          return
        end if
        do i = 1, k
          write (uh, '(*(es25.17e3,1x))') hist(:, i)
        end do
        if (time >= next_frame - 1.0e-15_rk) then
          call write_frame()
          next_frame = next_frame + t_end/n_frames
        end if
      end do
      call write_frame()
      close (ufr)
      close (uh)
      open (newunit=u, file=dir//'contact.dat', status='replace', action='write', iostat=io, iomsg=msg)
      if (io_failed()) return
      do i = 1, n
        write (u, '(3(es25.17e3,1x))') tcon(:, i)
      end do
      close (u)
    end subroutine run_steps

    !> True (with ierr = 5 and the message) if the last open, read or write failed (io /= 0).
    logical function io_failed()
      io_failed = io /= 0
      if (io_failed) call fail_io()
    end function io_failed

    !> A deck or file error: ierr = 5, with msg as set (or a general one).
    subroutine fail_io()
      ierr = 5
      if (len_trim(msg) == 0) msg = 'cannot read the deck or its files'
    end subroutine fail_io

    !> Every value of &run and &body with the rule and the words of the Python case (erosion.case):
    !> 'GROUP: KEY = VALUE: must be RULE (the case key)'; the first bad value ends the run (exit 1).
    !> The &solid values and the contact's (model, chi, mu) are checked by the core (sph_solid_params,
    !> body_check), with the same kind of message.
    subroutine check_values()
      if (.not. (t_end > 0.0_rk .and. t_end <= huge(t_end))) call bad_real('run', 't_end', t_end, &
        '> 0 (numerics.t_end)')
      if (max_steps < 0) call bad_int('run', 'max_steps', max_steps, '>= 0 (numerics.max_steps; 0 = no limit)')
      if (n_frames < 2) call bad_int('run', 'n_frames', n_frames, '>= 2 (output.frames)')
      if (chunk < 1) call bad_int('run', 'chunk', chunk, '>= 1')
      if (.not. (box(1) < box(2) .and. box(3) < box(4))) then
        ierr = 1
        msg = 'run: box = xmin, xmax, ymin, ymax: must have xmin < xmax and ymin < ymax'
      end if
      if (bmode /= 0 .and. bmode /= 1) call bad_int('body', 'bmode', bmode, '0 (no body) or 1 (a rigid body)')
      if (bmode == 1) then
        if (.not. (hb > 0.0_rk)) call bad_real('body', 'hb', hb, '> 0')
        if (.not. (mass_b > 0.0_rk .and. mass_b <= huge(mass_b))) call bad_real('body', 'mass_b', mass_b, '> 0')
        if (.not. (inertia > 0.0_rk .and. inertia <= huge(inertia))) call bad_real('body', 'inertia', inertia, '> 0')
      end if
      if (.not. all(abs([xc, yc, vx, vy, theta, omega]) <= huge(1.0_rk))) then
        ierr = 1
        msg = 'body: xc, yc, vx, vy, theta, omega: must be finite'
      end if
    end subroutine check_values

    subroutine bad_real(group, key, value, rule)
      character(len=*), intent(in) :: group, key, rule
      real(rk), intent(in) :: value
      character(len=40) :: buf
      if (ierr /= 0) return
      write (buf, '(g0.8)') value
      ierr = 1
      msg = group//': '//key//' = '//trim(adjustl(buf))//': must be '//rule
    end subroutine bad_real

    subroutine bad_int(group, key, value, rule)
      character(len=*), intent(in) :: group, key, rule
      integer, intent(in) :: value
      character(len=20) :: buf
      if (ierr /= 0) return
      write (buf, '(i0)') value
      ierr = 1
      msg = group//': '//key//' = '//trim(buf)//': must be '//rule
    end subroutine bad_int

    subroutine write_frame()
      integer :: uf, j
      real(rk) :: row(NFCOLS), bs(NBSTATE)  ! NFCOLS: NFRAME of sph_records (the counter nframe hides that name here)
      write (fname, '(a,i6.6,a)') 'frame_', nframe, '.dat'
      open (newunit=uf, file=dir//trim(fname), status='replace', action='write')
      do j = 1, n
        row(F_X) = x(1, j)
        row(F_Y) = x(2, j)
        row(F_VX) = v(1, j)
        row(F_VY) = v(2, j)
        row(F_RHO) = rho(j)
        row(F_P) = p(j)
        row(F_E) = e(j)
        row(F_TAU_XX) = tau(1, j)
        row(F_TAU_YY) = tau(2, j)
        row(F_TAU_XY) = tau(3, j)
        row(F_TAU_ZZ) = tau(4, j)
        row(F_EPS_P) = eps_p(j)
        row(F_EPS_RATE) = eps_rate(j)
        row(F_TEMP) = temp(j)
        write (uf, '(*(es25.17e3,1x))') row
      end do
      close (uf)
      call body_to_state(b, bs)
      write (ufr, '(i8,1x,i10,1x,*(es25.17e3,1x))') nframe, istep, time, bs
      nframe = nframe + 1
    end subroutine write_frame
  end subroutine run_solid_deck

  !> The solid's table as a deck sets it: solid_param, refusing a damage model other than
  !> none and the damage constants (the program neither carries nor writes the damage: a
  !> damage run is python -m erosion.run's, and a constant would be ignored).
  subroutine deck_solid_param(i, p, st, found, cfg)
    integer, intent(in) :: i
    type(param_t), intent(inout) :: p
    type(status_t), intent(inout) :: st
    logical, intent(out) :: found
    class(*), intent(inout), optional, target :: cfg
    character(len=40) :: buf
    call solid_param(i, p, st, found, cfg)
    if (.not. (found .and. p%op == OP_SET .and. status_ok(st))) return
    select case (trim(p%name))
    case ('damage')
      if (nint(p%value) /= DAMAGE_NONE) then
        write (buf, '(i0)') nint(p%value)
        call status_set(st, SPH_ERR_INPUT, 'solid: damage = '//trim(adjustl(buf))//': erosion-sph decks do not '// &
                        'support damage (allowed: 0, none); run the case with python -m erosion.run')
      end if
    case ('jc_d1', 'jc_d2', 'jc_d3', 'jc_d4', 'jc_d5', 'damage_href', 'damage_length')
      call status_set(st, SPH_ERR_INPUT, 'solid: '//trim(p%name)//': a damage constant, which erosion-sph '// &
                      'decks do not use (they do not support damage): remove the key')
    end select
  end subroutine deck_solid_param
end module sph_app_solid
