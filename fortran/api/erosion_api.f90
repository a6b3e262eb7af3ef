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

!> Advance a fluid (Liu & Liu book physics) nsteps leapfrog steps.
!> Switches are 0/1 integers; see sph_fluid's fluid_config_t for their meaning.
subroutine api_fluid_advance(dim, n, x, v, mass, rho, p, u, c, h, itype, dvx, du, drho, av, &
                             istep_in, nsteps, dt, skf, pa_sph, nnps, sle, nsym, summation_density, &
                             nor_density, average_velocity, visc, visc_artificial, heat_artificial, &
                             wall_force, virtual_part, book_sound_speed, book_xsph, alpha, beta, etq, &
                             xsph_eps, gamma, c_water, eta_gas, eta_water, gravity, wall_r0, wall_d, &
                             wall_p1, wall_p2, heat_g1, heat_g2, sle_fac, virt_rho, istep_out, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_status, only: status_t
  use sph_fluid, only: fluid_config_t
  use sph_integrator, only: fluid_advance
  implicit none
  integer, intent(in) :: dim, n
  real(c_double), intent(inout) :: x(dim, n), v(dim, n), mass(n), rho(n), p(n), u(n), c(n), h(n)
  integer, intent(in) :: itype(n)
  real(c_double), intent(inout) :: dvx(dim, n), du(n), drho(n), av(dim, n)
  integer, intent(in) :: istep_in   !< steps done before this call (0 at the start)
  integer, intent(in) :: nsteps
  integer :: istep
  real(c_double), intent(in) :: dt
  integer, intent(in) :: skf, pa_sph, nnps, sle, nsym, summation_density, nor_density, average_velocity, visc, &
                         visc_artificial, heat_artificial, wall_force, virtual_part, book_sound_speed, book_xsph
  real(c_double), intent(in) :: alpha, beta, etq, xsph_eps, gamma, c_water, eta_gas, eta_water, gravity, &
                                wall_r0, wall_d, wall_p1, wall_p2, heat_g1, heat_g2, sle_fac, virt_rho
  integer, intent(out) :: istep_out !< steps done after this call
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  !f2py threadsafe
  type(fluid_config_t) :: cfg
  type(status_t) :: st
  cfg%dim = dim
  cfg%skf = skf
  cfg%pa_sph = pa_sph
  cfg%nnps = nnps
  cfg%sle = sle
  cfg%nsym = nsym
  cfg%summation_density = summation_density /= 0
  cfg%nor_density = nor_density /= 0
  cfg%average_velocity = average_velocity /= 0
  cfg%visc = visc /= 0
  cfg%visc_artificial = visc_artificial /= 0
  cfg%heat_artificial = heat_artificial /= 0
  cfg%wall_force = wall_force /= 0
  cfg%virtual_part = virtual_part /= 0
  cfg%book_sound_speed = book_sound_speed /= 0
  cfg%book_xsph = book_xsph /= 0
  cfg%alpha = alpha
  cfg%beta = beta
  cfg%etq = etq
  cfg%xsph_eps = xsph_eps
  cfg%gamma = gamma
  cfg%c_water = c_water
  cfg%eta_gas = eta_gas
  cfg%eta_water = eta_water
  cfg%gravity = gravity
  cfg%wall_r0 = wall_r0
  cfg%wall_d = wall_d
  cfg%wall_p1 = wall_p1
  cfg%wall_p2 = wall_p2
  cfg%heat_g1 = heat_g1
  cfg%heat_g2 = heat_g2
  cfg%sle_fac = sle_fac
  cfg%virt_rho = virt_rho
  istep = istep_in
  call fluid_advance(cfg, dt, n, x, v, mass, rho, p, u, c, h, itype, dvx, du, drho, av, istep, nsteps, st)
  istep_out = istep
  ierr = st%code
  errmsg = st%msg
end subroutine api_fluid_advance

!> Advance the elastic-plastic solid (and the rigid body, if any) nsteps steps.
!> clock = [steps done, time, dt of the last step]; bstate = [xc, yc, vx, vy,
!> theta, omega, fx, fy, torque, contacts] of the body; hist(18, nsteps) as
!> in sph_solid_integrator. Integers: body_mode 0 none, 1 free, 2 prescribed.
!> damage 0 none, 1 Johnson-Cook (constants jc_d1..jc_d5, per-node damage dmg(n);
!> dmg is not touched with damage 0).
subroutine api_solid_advance(dim, n, nb, x, v, mass, rho, e, p, c, h, itype, tau, eps_p, eps_rate, temp, &
                             dv, drho, de, dtau, tcon, clock, nsteps, dt_fixed, dt_max, box, &
                             skf, form, alpha, beta, etq, art_stress, as_eps, as_n, as_dp, xsph, xsph_eps, &
                             eos, rho0, c0, s, gamma0, shear_modulus, strength, jc_a, jc_b, jc_n, jc_c, jc_m, &
                             t_ref, t_melt, eps_rate_0, cv, beta_tq, cfl, &
                             body_mode, pb, nbf, corner, hb, body_mass, body_inertia, chi, mu, contact_model, &
                             contact_range, bstate, &
                             hist, ierr, errmsg, damage, jc_d1, jc_d2, jc_d3, jc_d4, jc_d5, dmg)
  use iso_c_binding, only: c_double
  use sph_status, only: status_t
  use sph_solid, only: solid_config_t
  use sph_contact, only: body_t
  use sph_solid_integrator, only: solid_advance, NHIST
  implicit none
  integer, intent(in) :: dim, n, nb
  real(c_double), intent(inout) :: x(dim, n), v(dim, n), mass(n), rho(n), e(n), p(n), c(n), h(n)
  integer, intent(in) :: itype(n)
  real(c_double), intent(inout) :: tau(4, n), eps_p(n), eps_rate(n), temp(n)
  real(c_double), intent(inout) :: dv(dim, n), drho(n), de(n), dtau(4, n)
  real(c_double), intent(inout) :: tcon(3, n)
  real(c_double), intent(inout) :: clock(3)
  integer, intent(in) :: nsteps
  real(c_double), intent(in) :: dt_fixed, dt_max, box(4)
  integer, intent(in) :: skf, form, art_stress, xsph, eos, strength, body_mode, contact_model
  real(c_double), intent(in) :: alpha, beta, etq, as_eps, as_n, as_dp, xsph_eps, rho0, c0, s, gamma0, shear_modulus
  real(c_double), intent(in) :: jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, eps_rate_0, cv, beta_tq, cfl
  integer, intent(in) :: corner(nb)
  real(c_double), intent(in) :: pb(2, nb), nbf(2, nb), hb, body_mass, body_inertia, chi, mu
  real(c_double), intent(in) :: contact_range
  real(c_double), intent(inout) :: bstate(10)
  real(c_double), intent(out) :: hist(18, nsteps)
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  integer, intent(in) :: damage
  real(c_double), intent(in) :: jc_d1, jc_d2, jc_d3, jc_d4, jc_d5
  real(c_double), intent(inout) :: dmg(n)
  !f2py threadsafe
  type(solid_config_t) :: cfg
  type(body_t) :: body
  type(status_t) :: st
  integer :: istep
  real(c_double) :: time, dt_prev
  cfg = solid_config_t(dim=dim, skf=skf, form=form, alpha=alpha, beta=beta, etq=etq, art_stress=art_stress /= 0, &
                       as_eps=as_eps, as_n=as_n, as_dp=as_dp, xsph=xsph /= 0, xsph_eps=xsph_eps, &
                       eos=eos, rho0=rho0, c0=c0, s=s, gamma0=gamma0, &
                       shear_modulus=shear_modulus, strength=strength, jc_a=jc_a, jc_b=jc_b, jc_n=jc_n, &
                       jc_c=jc_c, jc_m=jc_m, t_ref=t_ref, t_melt=t_melt, eps_rate_0=eps_rate_0, cv=cv, &
                       beta_tq=beta_tq, cfl=cfl, damage=damage, jc_d1=jc_d1, jc_d2=jc_d2, jc_d3=jc_d3, &
                       jc_d4=jc_d4, jc_d5=jc_d5)
  body%mode = body_mode
  body%nb = nb
  allocate (body%pb(2, nb), body%nbf(2, nb), body%corner(nb))
  body%pb = pb
  body%corner = corner
  body%nbf = nbf
  body%hb = hb
  body%mass = body_mass
  body%inertia = body_inertia
  body%chi = chi
  body%mu = mu
  body%model = contact_model
  body%range = contact_range
  body%xc = bstate(1:2)
  body%vc = bstate(3:4)
  body%theta = bstate(5)
  body%omega = bstate(6)
  body%force = bstate(7:8)
  body%torque = bstate(9)
  istep = nint(clock(1))
  time = clock(2)
  dt_prev = clock(3)
  if (size(hist, 1) /= NHIST) then
    ierr = 2
    errmsg = 'hist must have 18 rows'
    return
  end if
  call solid_advance(cfg, n, x, v, mass, rho, e, p, c, h, itype, tau, eps_p, eps_rate, temp, dv, drho, de, &
                     dtau, tcon, body, istep, time, dt_prev, nsteps, dt_fixed, dt_max, box, hist, st, dmg)
  clock = [real(istep, c_double), time, dt_prev]
  bstate = [body%xc, body%vc, body%theta, body%omega, body%force, body%torque, real(body%ncontact, c_double)]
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
