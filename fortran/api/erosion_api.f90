!> The only file f2py sees: plain-array routines over the core.
!>
!> Conventions: arrays are float64 in Fortran order, owned by Python and
!> updated in place (intent(inout) refuses copies); every routine that can
!> fail returns ierr (0 = success, else an sph_status code) and errmsg;
!> nothing here stops the program. `!f2py threadsafe` releases the GIL.
subroutine api_threads(nthreads)
  use sph_pairsum, only: pairsum_threads
  implicit none
  integer, intent(out) :: nthreads
  nthreads = pairsum_threads()
end subroutine api_threads

subroutine api_set_threads(nthreads, ierr, errmsg)
  !$ use omp_lib, only: omp_set_num_threads
  implicit none
  integer, intent(in) :: nthreads
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  ierr = 0
  errmsg = ''
  if (nthreads < 1) then
    ierr = 1
    errmsg = 'threads must be >= 1'
    return
  end if
  !$ call omp_set_num_threads(nthreads)
end subroutine api_set_threads

!> The wall time of each phase of the solid step since the last reset (sph_timers: predict,
!> neighbours, forces, time step, contact, correct, body and checks), in seconds; with
!> reset = 1 the totals are then set to zero.
subroutine api_step_timers(reset, t)
  use iso_c_binding, only: c_double
  use sph_timers, only: timers_get, timers_reset, NTIMERS
  implicit none
  integer, intent(in) :: reset
  real(c_double), intent(out) :: t(7)
  if (NTIMERS /= 7) then
    t = -1.0_c_double
    return
  end if
  call timers_get(t)
  if (reset /= 0) call timers_reset()
end subroutine api_step_timers

!> The Verlet skin of the cell-list neighbour lists (the solid's, and the
!> fluid's with nnps = 2), as a fraction of max(h) (0: rebuild the list at
!> every rate evaluation). Returns the value in force.
subroutine api_neighbour_skin(fraction, set, current, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_neighbours, only: skin_fraction
  implicit none
  real(c_double), intent(in) :: fraction
  integer, intent(in) :: set
  real(c_double), intent(out) :: current
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  ierr = 0
  errmsg = ''
  if (set /= 0) then
    if (.not. (fraction >= 0.0_c_double .and. fraction <= 1.0_c_double)) then
      ierr = 1
      errmsg = 'neighbour skin must be in [0, 1] (a fraction of h)'
    else
      skin_fraction = fraction
    end if
  end if
  current = skin_fraction
end subroutine api_neighbour_skin

!> Kernel W(r, h) and dW/dr at n distances (for tests and plots).
subroutine api_kernel(skf, dim, n, r, h, w, dwdr, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_kernels, only: kernel_valid, kernel_factor, kernel_shape, kernel_dshape
  implicit none
  integer, intent(in) :: skf, dim, n
  real(c_double), intent(in) :: r(n), h
  real(c_double), intent(out) :: w(n), dwdr(n)
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  ierr = 0
  errmsg = ''
  w = 0.0_c_double
  dwdr = 0.0_c_double
  if (.not. kernel_valid(skf)) then
    ierr = 1
    errmsg = 'skf must be 1 (cubic spline), 2 (Gauss) or 3 (quintic)'
    return
  end if
  if (dim < 1 .or. dim > 3 .or. .not. h > 0.0_c_double) then
    ierr = 1
    errmsg = 'dim must be 1, 2 or 3 and h > 0'
    return
  end if
  w = kernel_factor(skf, dim, h)*kernel_shape(skf, r/h)
  dwdr = kernel_factor(skf, dim, h)*kernel_dshape(skf, r/h)/h
end subroutine api_kernel

!> Half pair list (i < j) by the direct search (nnps=1) or the cell list (2).
!> On entry cap is the room in pi, pj; if it is too small, ierr = 2 and npairs
!> says how many are needed (call again with more room).
subroutine api_neighbours(nnps, dim, n, x, h, kappa, cap, npairs, pi, pj, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_status, only: status_t, SPH_ERR_SIZE
  use sph_neighbours, only: neighbour_list_t, neighbours_build
  implicit none
  integer, intent(in) :: nnps, dim, n, cap
  real(c_double), intent(in) :: x(dim, n), h(n), kappa
  integer, intent(out) :: npairs, pi(cap), pj(cap)
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  !f2py threadsafe
  type(neighbour_list_t) :: nl
  type(status_t) :: st
  integer :: i, k
  pi = 0
  pj = 0
  npairs = 0
  call neighbours_build(nl, nnps, dim, n, x, h, kappa, st)
  ierr = st%code
  errmsg = st%msg
  if (ierr /= 0) return
  npairs = nl%npairs
  if (npairs > cap) then
    ierr = SPH_ERR_SIZE
    errmsg = 'neighbours: the pair arrays are too small (npairs says how many are needed)'
    return
  end if
  do i = 1, n
    do k = nl%start(i), nl%start(i + 1) - 1
      pi(k) = i
      pj(k) = nl%nbr(k)
    end do
  end do
end subroutine api_neighbours

!> The names of a record of the core, blank-separated: which = 'history' (the
!> columns of hist), 'body' (the slots of bstate), 'frame' (the per-node
!> columns of erosion-sph's frame files; sph_records defines these three) or
!> 'contact' (the contact laws, models 1, 2, ...: sph_contact).
subroutine api_names(which, names, ierr, errmsg)
  use sph_records, only: records_names
  implicit none
  character(len=*), intent(in) :: which
  character(len=1024), intent(out) :: names
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  logical :: ok
  ierr = 0
  errmsg = ''
  call records_names(which, names, ok)
  if (.not. ok) then
    ierr = 1
    errmsg = "names: unknown record '"//trim(which)//"' (history, body, frame or contact)"
  end if
end subroutine api_names

!> Parameter i (1, 2, ...) of a parameter table (which = 'solid': sph_solid_params, 'fluid':
!> sph_fluid_params): name, kind (1 real, 2 integer, 3 boolean), default, allowed range lo..hi
!> with rule ('[]', '(]', ...: which ends are allowed), the rule in words and, for a switch, the
!> names of its values lo, lo + 1, ... (blank-separated); found = 0 past the last one.
subroutine api_param_info(which, i, name, kind, default, lo, hi, rule, words, choices, found, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_params, only: param_t, param_table, param_info, param_rule_text
  use sph_tables, only: table_named
  implicit none
  character(len=*), intent(in) :: which
  integer, intent(in) :: i
  character(len=32), intent(out) :: name
  integer, intent(out) :: kind, found
  real(c_double), intent(out) :: default, lo, hi
  character(len=2), intent(out) :: rule
  character(len=280), intent(out) :: words
  character(len=200), intent(out) :: choices
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  procedure(param_table), pointer :: tab
  type(param_t) :: p
  logical :: ok
  ierr = 0
  errmsg = ''
  found = 0
  call table_named(which, tab, ok)
  if (.not. ok) then
    ierr = 1
    errmsg = "params: unknown table '"//trim(which)//"' (solid or fluid)"
    return
  end if
  call param_info(tab, i, p, ok)
  if (.not. ok) return
  found = 1
  name = p%name
  kind = p%kind
  default = p%value
  lo = p%lo
  hi = p%hi
  rule = p%rule
  words = param_rule_text(p)
  choices = p%choices
end subroutine api_param_info

!> Check one parameter of a table (which = 'solid' or 'fluid') by name: ierr /= 0 with a message
!> naming the key for an unknown key or a value its rule refuses (the check the advance routines make).
subroutine api_param_check(which, key, value, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_status, only: status_t, SPH_ERR_INPUT
  use sph_params, only: param_table, param_set
  use sph_tables, only: table_named
  use sph_solid, only: solid_config_t
  use sph_fluid, only: fluid_config_t
  implicit none
  character(len=*), intent(in) :: which, key
  real(c_double), intent(in) :: value
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  procedure(param_table), pointer :: tab
  type(solid_config_t) :: scfg
  type(fluid_config_t) :: fcfg
  type(status_t) :: st
  logical :: ok
  call table_named(which, tab, ok)
  if (.not. ok) then
    ierr = SPH_ERR_INPUT
    errmsg = "params: unknown table '"//trim(which)//"' (solid or fluid)"
    return
  end if
  if (which == 'solid') then
    call param_set(tab, scfg, key, value, st)
  else
    call param_set(tab, fcfg, key, value, st)
  end if
  ierr = st%code
  errmsg = st%msg
end subroutine api_param_check

!> Advance a fluid (Liu & Liu book physics) nsteps leapfrog steps.
!> params: the fluid's parameters in the order of the table of sph_fluid_params
!> (api_param_info('fluid', ...)), each checked there (booleans as 0/1).
subroutine api_fluid_advance(dim, n, x, v, mass, rho, p, u, c, h, itype, dvx, du, drho, av, &
                             istep_in, nsteps, dt, np, params, istep_out, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_status, only: status_t, status_ok
  use sph_fluid, only: fluid_config_t
  use sph_params, only: param_from_values
  use sph_fluid_params, only: fluid_param
  use sph_integrator, only: fluid_advance
  implicit none
  integer, intent(in) :: dim, n, np
  real(c_double), intent(inout) :: x(dim, n), v(dim, n), mass(n), rho(n), p(n), u(n), c(n), h(n)
  integer, intent(in) :: itype(n)
  real(c_double), intent(inout) :: dvx(dim, n), du(n), drho(n), av(dim, n)
  integer, intent(in) :: istep_in   !< steps done before this call (0 at the start)
  integer, intent(in) :: nsteps
  integer :: istep
  real(c_double), intent(in) :: dt
  real(c_double), intent(in) :: params(np)
  integer, intent(out) :: istep_out !< steps done after this call
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  !f2py threadsafe
  type(fluid_config_t) :: cfg
  type(status_t) :: st
  istep_out = istep_in
  cfg%dim = dim
  call param_from_values(fluid_param, cfg, params, st)
  if (.not. status_ok(st)) then
    ierr = st%code
    errmsg = st%msg
    return
  end if
  istep = istep_in
  call fluid_advance(cfg, dt, n, x, v, mass, rho, p, u, c, h, itype, dvx, du, drho, av, istep, nsteps, st)
  istep_out = istep
  ierr = st%code
  errmsg = st%msg
end subroutine api_fluid_advance

!> Advance the elastic-plastic solid (and the rigid body, if any) nsteps steps.
!> clock = [steps done, time, dt of the last step]; bstate: the body's state,
!> slots BODY_NAMES of sph_records; hist(NHIST, nsteps): the columns HIST_NAMES.
!> params: the solid's parameters in the order of the table of sph_solid_params
!> (api_param_info('solid', ...)), each checked there. Integers: body_mode 0 none, 1 free,
!> 2 prescribed. With the parameter damage = 1 (Johnson-Cook) the per-node damage
!> dmg(n) is advanced; it is not touched with damage 0. With damage_length > 0 (the nonlocal
!> damage, sph_nonlocal) enl(n), the nonlocal plastic strain, is advanced too; else not touched.
subroutine api_solid_advance(dim, n, nb, x, v, mass, rho, e, p, c, h, itype, tau, eps_p, eps_rate, temp, &
                             dv, drho, de, dtau, tcon, clock, nsteps, dt_fixed, dt_max, box, np, params, &
                             body_mode, pb, nbf, corner, hb, body_mass, body_inertia, chi, mu, contact_model, &
                             contact_range, bslots, bstate, &
                             hcols, hist, ierr, errmsg, dmg, gcor, enl)
  use iso_c_binding, only: c_double
  use sph_status, only: status_t, status_ok
  use sph_solid, only: solid_config_t
  use sph_params, only: param_from_values
  use sph_solid_params, only: solid_param
  use sph_contact, only: body_t, body_set_constants
  use sph_records, only: NBSTATE, body_from_state, body_to_state
  use sph_solid_integrator, only: solid_advance, NHIST
  implicit none
  integer, intent(in) :: dim, n, nb, np, bslots, hcols
  real(c_double), intent(inout) :: x(dim, n), v(dim, n), mass(n), rho(n), e(n), p(n), c(n), h(n)
  integer, intent(in) :: itype(n)
  real(c_double), intent(inout) :: tau(4, n), eps_p(n), eps_rate(n), temp(n)
  real(c_double), intent(inout) :: dv(dim, n), drho(n), de(n), dtau(4, n)
  real(c_double), intent(inout) :: tcon(3, n)
  real(c_double), intent(inout) :: clock(3)
  integer, intent(in) :: nsteps
  real(c_double), intent(in) :: dt_fixed, dt_max, box(4)
  real(c_double), intent(in) :: params(np)
  integer, intent(in) :: body_mode, contact_model
  integer, intent(in) :: corner(nb)
  real(c_double), intent(in) :: pb(2, nb), nbf(2, nb), hb, body_mass, body_inertia, chi, mu
  real(c_double), intent(in) :: contact_range
  real(c_double), intent(inout) :: bstate(bslots)  !< NBSTATE slots
  real(c_double), intent(out) :: hist(hcols, nsteps)  !< NHIST columns
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  real(c_double), intent(inout) :: dmg(n)
  real(c_double), intent(in) :: gcor(2, n)  !< the pair correction of a graded lattice (zeros: none)
  real(c_double), intent(inout) :: enl(n)   !< the nonlocal plastic strain (damage_length > 0)
  !f2py threadsafe
  type(solid_config_t) :: cfg
  type(body_t) :: body
  type(status_t) :: st
  integer :: istep
  real(c_double) :: time, dt_prev
  if (bslots /= NBSTATE .or. hcols /= NHIST) then
    ierr = 2
    write (errmsg, '(a,i0,a,i0,a)') 'bstate must have ', NBSTATE, ' slots and hist ', NHIST, &
      ' rows (the names of api_names)'
    return
  end if
  cfg%dim = dim
  call param_from_values(solid_param, cfg, params, st)
  if (.not. status_ok(st)) then
    ierr = st%code
    errmsg = st%msg
    return
  end if
  call body_set_constants(body, body_mode, contact_model, hb, contact_range, body_mass, body_inertia, chi, mu)
  body%nb = nb
  allocate (body%pb(2, nb), body%nbf(2, nb), body%corner(nb))
  body%pb = pb
  body%corner = corner
  body%nbf = nbf
  call body_from_state(bstate, body)
  istep = nint(clock(1))
  time = clock(2)
  dt_prev = clock(3)
  call solid_advance(cfg, n, x, v, mass, rho, e, p, c, h, itype, tau, eps_p, eps_rate, temp, dv, drho, de, &
                     dtau, tcon, body, istep, time, dt_prev, nsteps, dt_fixed, dt_max, box, hist, st, dmg, gcor, enl)
  clock = [real(istep, c_double), time, dt_prev]
  call body_to_state(body, bstate)
  ierr = st%code
  errmsg = st%msg
end subroutine api_solid_advance

!> The rigid-plastic model of one impact (sph_rigidplastic; docs/rigid-plastic.md).
!> verts(2, nv): CCW body-frame vertices; state0 = [x, y, vx, vy, theta, omega];
!> inertia > huge: the particle cannot rotate. The target's columns x0 + j dx
!> (j = 0..ns-1) with their swept intervals lo, hi (updated in place). Out:
!> hist(11, cap) (time, xc, yc, vx, vy, theta, omega, fx, fy, torque,
!> contact_length) and corners(cap) for rows 1..nrows, cap >= max_steps + 1;
!> yend = [final state, cut area, friction work]; info = [nrows, accepted
!> steps, rejected steps, stop code (1 step limit, 2 at rest, 3 left the
!> target, 4 left its length)].
subroutine api_rigid_plastic(nv, verts, state0, mass, inertia, p, mu, rtol, max_steps, n_sub, ns, x0, dx, lo, hi, &
                             cap, hist, corners, yend, deepest, info, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_status, only: status_t
  use sph_rigidplastic, only: rp_surface_t, rp_result_t, rp_simulate
  implicit none
  integer, intent(in) :: nv, max_steps, n_sub, ns, cap
  real(c_double), intent(in) :: verts(2, nv), state0(6), mass, inertia, p, mu, rtol, x0, dx
  real(c_double), intent(inout) :: lo(ns), hi(ns)
  real(c_double), intent(inout) :: hist(11, cap)
  integer(kind=8), intent(inout) :: corners(cap)  ! f2py: int64 (c_int64_t misses its C typedef)
  real(c_double), intent(out) :: yend(8), deepest
  integer, intent(out) :: info(4)
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  !f2py threadsafe
  type(rp_surface_t) :: s
  type(rp_result_t) :: res
  type(status_t) :: st
  yend = 0.0_c_double
  deepest = 0.0_c_double
  info = 0
  s%n = ns
  s%x0 = x0
  s%dx = dx
  allocate (s%lo(0:ns - 1), s%hi(0:ns - 1))
  s%lo = lo
  s%hi = hi
  call rp_simulate(verts, state0, mass, inertia, p, mu, rtol, max_steps, n_sub, s, hist, corners, res, st)
  lo = s%lo
  hi = s%hi
  yend = res%y
  deepest = res%deepest
  info = [res%nrows, res%n_acc, res%n_rej, res%stop_code]
  ierr = st%code
  errmsg = st%msg
end subroutine api_rigid_plastic
