!> Time integration of the solid target and the rigid body (same step for both).
!>
!> A variable-step leapfrog in the book's form: v, rho, e, tau live at half
!> steps, x (and the body's pose) at whole steps. Step n predicts
!> q_n = q_{n-1/2} + dt_{n-1}/2 (dq/dt)_{n-1}, evaluates the rates at t_n,
!> picks dt_n = cfl min_i min(h_i/(c_i + |v_i|), sqrt(h_i/|a_i|)) (c the
!> longitudinal wave speed; a the internal acceleration), adds the contact forces, then
!> q_{n+1/2} = q_{n-1/2} + (dt_{n-1} + dt_n)/2 (dq/dt)_n, x_{n+1} = x_n + dt_n v_{n+1/2}.
!> After each stress update the radial return (von Mises, Johnson-Cook flow
!> stress) brings tau back to the yield surface; the plastic strain, its rate
!> and the temperature (plastic work, Taylor-Quinney factor) follow.
module sph_solid_integrator
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_set, status_ok, SPH_ERR_INPUT, SPH_ERR_NONFINITE, SPH_ERR_RUNAWAY
  use sph_solid, only: solid_config_t, solid_work_t, solid_check, solid_rates, solid_energy_rate, solid_yield_stress, &
                       STRENGTH_ELASTIC
  use sph_strength, only: radial_return, plastic_heating
  use sph_contact, only: body_t, contact_forces, BODY_NONE, BODY_FREE, BODY_PRESCRIBED
  implicit none
  private
  public :: solid_advance, NHIST

  integer, parameter :: NHIST = 18 !< rows of the per-step history

contains

  !> Advance nsteps steps. dt_prev is the last step's dt (0 before the first
  !> step). If dt_fixed > 0 it is used instead of the CFL step. hist(:, s) of
  !> step s: time, dt, body xc, yc, vx, vy, theta, omega, fx, fy, torque,
  !> contact count, target kinetic energy, target internal energy, force on
  !> the fixed layers (x, y), largest contact penetration, and the bit mask of
  !> the polygon vertices in contact (bit v: vertex v + 1).
  subroutine solid_advance(cfg, n, x, v, mass, rho, e, p, c, h, itype, tau, eps_p, eps_rate, temp, &
                           dv, drho, de, dtau, tcon, body, istep, time, dt_prev, nsteps, dt_fixed, dt_max, &
                           box, hist, st)
    type(solid_config_t), intent(in) :: cfg
    integer, intent(in) :: n, itype(n), nsteps
    real(rk), intent(inout) :: x(cfg%dim, n), v(cfg%dim, n), mass(n), rho(n), e(n), p(n), c(n), h(n)
    real(rk), intent(inout) :: tau(4, n), eps_p(n), eps_rate(n), temp(n)
    real(rk), intent(inout) :: dv(cfg%dim, n), drho(n), de(n), dtau(4, n)
    real(rk), intent(inout) :: tcon(3, n)
    type(body_t), intent(inout) :: body
    integer, intent(inout) :: istep
    real(rk), intent(inout) :: time, dt_prev
    real(rk), intent(in) :: dt_fixed, dt_max, box(4)
    real(rk), intent(out) :: hist(NHIST, nsteps)
    type(status_t), intent(inout) :: st
    type(solid_work_t) :: ws
    real(rk), allocatable :: v_min(:, :), rho_min(:), e_min(:), tau_min(:, :), fnode(:, :), vbar(:, :)
    integer, allocatable :: idxbuf(:)
    real(rk) :: dt, dtbar, half, sy, deps, vb_min(2), om_min, vmag, dtc, dta, amag
    integer :: s, i, m, dim, ibad
    real(rk) :: ekin, eint
    character(len=200) :: buf

    dim = cfg%dim
    hist = 0.0_rk
    call solid_check(cfg, st)
    if (nsteps < 0) call status_set(st, SPH_ERR_INPUT, 'nsteps must be >= 0')
    if (.not. dt_max > 0.0_rk) call status_set(st, SPH_ERR_INPUT, 'dt_max must be > 0')
    if (body%mode /= BODY_NONE .and. dim /= 2) call status_set(st, SPH_ERR_INPUT, 'a rigid body needs dim = 2')
    if (body%mode == BODY_FREE .and. .not. (body%mass > 0.0_rk .and. body%inertia > 0.0_rk)) &
      call status_set(st, SPH_ERR_INPUT, 'body mass and inertia must be > 0')
    if (.not. status_ok(st)) return
    allocate (v_min(dim, n), rho_min(n), e_min(n), tau_min(4, n), fnode(2, n), vbar(dim, n), idxbuf(256))
    fnode = 0.0_rk  ! only the entries of the contact nodes are ever set, and cleared after use

    do s = 1, nsteps
      istep = istep + 1
      half = 0.5_rk*dt_prev
      ! Predictor to t_n (nothing to do before the first step: the rates are at t_0).
      !$omp parallel do default(shared) private(i, sy, deps) schedule(static)
      do i = 1, n
        v_min(:, i) = v(:, i)
        rho_min(i) = rho(i)
        e_min(i) = e(i)
        tau_min(:, i) = tau(:, i)
        if (dt_prev > 0.0_rk) then
          if (itype(i) > 0) v(:, i) = v(:, i) + half*dv(:, i)
          rho(i) = rho(i) + half*drho(i)
          e(i) = e(i) + half*de(i)
          tau(:, i) = tau(:, i) + half*dtau(:, i)
          if (cfg%strength /= STRENGTH_ELASTIC) then
            sy = solid_yield_stress(cfg, eps_p(i), eps_rate(i), temp(i))
            call radial_return(tau(1, i), tau(2, i), tau(3, i), tau(4, i), sy, cfg%shear_modulus, deps)
          end if
        end if
      end do
      !$omp end parallel do
      vb_min = body%vc
      om_min = body%omega
      if (body%mode == BODY_FREE .and. dt_prev > 0.0_rk) then
        body%vc = body%vc + half*body%force/body%mass
        body%omega = body%omega + half*body%torque/body%inertia
      end if

      call solid_rates(cfg, n, x, v, mass, rho, e, tau, h, itype, dv, drho, dtau, p, c, ws, st)
      if (.not. status_ok(st)) return

      ! Time step.
      if (dt_fixed > 0.0_rk) then
        dt = dt_fixed
      else
        dtc = huge(1.0_rk)
        dta = huge(1.0_rk)
        !$omp parallel do default(shared) private(i, vmag, amag) reduction(min:dtc, dta) schedule(static)
        do i = 1, n
          if (itype(i) <= 0) cycle
          vmag = sqrt(sum(v(:, i)**2))
          dtc = min(dtc, h(i)/(c(i) + vmag))
          amag = sqrt(sum(dv(:, i)**2))
          if (amag > 0.0_rk) dta = min(dta, sqrt(h(i)/amag))
        end do
        !$omp end parallel do
        ! CFL on sound speed and velocity, and the acceleration criterion (Monaghan 1992)
        dt = min(cfg%cfl*dtc, cfg%cfl*dta, dt_max)
      end if
      if (dt_prev > 0.0_rk) then
        dtbar = 0.5_rk*(dt_prev + dt)
      else
        dtbar = 0.5_rk*dt
      end if

      ! Contact with the rigid body.
      if (body%mode /= BODY_NONE) then
        call contact_forces(body, n, x, v, mass, c, h, ws%normal, itype, dt, time, ws%nl, fnode, tcon, idxbuf)
        do m = 1, body%ncontact
          i = body%touched(m)
          if (itype(i) > 0) dv(:, i) = dv(:, i) + fnode(:, i)/mass(i)
          fnode(:, i) = 0.0_rk
        end do
      end if

      ! Velocities to t_{n+1/2}; the energy rate with the time-centred velocity.
      !$omp parallel do default(shared) private(i) schedule(static)
      do i = 1, n
        if (itype(i) > 0) then
          v(:, i) = v_min(:, i) + dtbar*dv(:, i)
        else
          v(:, i) = 0.0_rk
        end if
        vbar(:, i) = 0.5_rk*(v(:, i) + v_min(:, i))
      end do
      !$omp end parallel do
      call solid_energy_rate(cfg, n, mass, vbar, de, ws)

      ! Corrector and plasticity.
      !$omp parallel do default(shared) private(i, sy, deps) schedule(static)
      do i = 1, n
        rho(i) = rho_min(i) + dtbar*drho(i)
        e(i) = e_min(i) + dtbar*de(i)
        tau(:, i) = tau_min(:, i) + dtbar*dtau(:, i)
        if (cfg%strength /= STRENGTH_ELASTIC) then
          sy = solid_yield_stress(cfg, eps_p(i), eps_rate(i), temp(i))
          call radial_return(tau(1, i), tau(2, i), tau(3, i), tau(4, i), sy, cfg%shear_modulus, deps)
          eps_p(i) = eps_p(i) + deps
          eps_rate(i) = deps/dtbar
          temp(i) = temp(i) + plastic_heating(sy, deps, rho(i), cfg%cv, cfg%beta_tq)
        end if
        if (itype(i) > 0) then
          if (cfg%xsph) then
            x(:, i) = x(:, i) + dt*(v(:, i) + ws%xsph(1:dim, i))
          else
            x(:, i) = x(:, i) + dt*v(:, i)
          end if
        end if
      end do
      !$omp end parallel do

      select case (body%mode)
      case (BODY_FREE)
        body%vc = vb_min + dtbar*body%force/body%mass
        body%omega = om_min + dtbar*body%torque/body%inertia
        body%xc = body%xc + dt*body%vc
        body%theta = body%theta + dt*body%omega
      case (BODY_PRESCRIBED)
        body%vc = vb_min
        body%omega = om_min
        body%xc = body%xc + dt*body%vc
        body%theta = body%theta + dt*body%omega
      end select

      time = time + dt
      dt_prev = dt
      hist(1:2, s) = [time, dt]
      hist(3:8, s) = [body%xc, body%vc, body%theta, body%omega]
      hist(9:12, s) = [body%force, body%torque, real(body%ncontact, rk)]
      ekin = 0.0_rk
      eint = 0.0_rk
      do i = 1, n
        ekin = ekin + mass(i)*sum(v(:, i)**2)
        eint = eint + mass(i)*e(i)
      end do
      hist(13, s) = 0.5_rk*ekin
      hist(14, s) = eint
      hist(15:16, s) = ws%reaction
      hist(17, s) = body%max_pen
      hist(18, s) = real(body%corners, rk)

      ibad = check_state(n, dim, x, v, rho, e, tau, itype, box)
      if (ibad > 0) then
        write (buf, '(a,i0,a,i0,a,es10.3,a)') 'non-finite state at step ', istep, ', particle ', ibad, &
          ' (t = ', time, ' s)'
        call status_set(st, SPH_ERR_NONFINITE, trim(buf))
        return
      else if (ibad < 0) then
        write (buf, '(a,i0,a,i0,a,es10.3,a)') 'runaway particle ', -ibad, ' left the domain box at step ', &
          istep, ' (t = ', time, ' s)'
        call status_set(st, SPH_ERR_RUNAWAY, trim(buf))
        return
      end if
      if (.not. (all(abs(body%xc) <= huge(1.0_rk)) .and. abs(body%theta) <= huge(1.0_rk))) then
        write (buf, '(a,i0)') 'non-finite rigid body state at step ', istep
        call status_set(st, SPH_ERR_NONFINITE, trim(buf))
        return
      end if
    end do
  end subroutine solid_advance

  !> 0 if all is well; i > 0 for the first non-finite particle; -i for the
  !> first particle outside box = (xmin, xmax, ymin, ymax).
  pure integer function check_state(n, dim, x, v, rho, e, tau, itype, box) result(ibad)
    integer, intent(in) :: n, dim, itype(n)
    real(rk), intent(in) :: x(dim, n), v(dim, n), rho(n), e(n), tau(4, n), box(4)
    integer :: i
    real(rk), parameter :: big = huge(1.0_rk)
    ibad = 0
    do i = 1, n
      if (.not. (all(abs(x(:, i)) <= big) .and. all(abs(v(:, i)) <= big) .and. abs(rho(i)) <= big &
                 .and. abs(e(i)) <= big .and. all(abs(tau(:, i)) <= big))) then
        ibad = i
        return
      end if
    end do
    do i = 1, n
      if (itype(i) <= 0) cycle
      if (x(1, i) < box(1) .or. x(1, i) > box(2)) then
        ibad = -i
        return
      end if
      if (dim > 1) then
        if (x(2, i) < box(3) .or. x(2, i) > box(4)) then
          ibad = -i
          return
        end if
      end if
    end do
  end function check_state
end module sph_solid_integrator
