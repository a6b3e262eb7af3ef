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
!> With damage (cfg%damage = DAMAGE_JOHNSON_COOK) each plastic increment adds
!> deps_p / eps_f to the damage D (sph_damage, at the pressure of this step's
!> rates and the returned von Mises stress); at D >= 1 the node has failed:
!> D is held at 1, tau = 0 and the plastic strain stops growing.
module sph_solid_integrator
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_set, status_ok, SPH_ERR_INPUT, SPH_ERR_NONFINITE, SPH_ERR_RUNAWAY
  use sph_solid, only: solid_config_t, solid_work_t, solid_check, solid_rates, solid_energy_rate, solid_yield_stress, &
                       STRENGTH_ELASTIC, DAMAGE_NONE
  use sph_strength, only: radial_return, plastic_heating, von_mises
  use sph_damage, only: jc_damage_increment
  use sph_contact, only: body_t, contact_forces, body_check, BODY_NONE, BODY_FREE, BODY_PRESCRIBED
  use sph_records, only: NHIST, H_TIME, H_DT, H_XC, H_YC, H_VX, H_VY, H_THETA, H_OMEGA, H_FX, H_FY, H_TORQUE, &
                         H_CONTACTS, H_TARGET_KINETIC, H_TARGET_INTERNAL, H_REACTION_X, H_REACTION_Y, &
                         H_MAX_PENETRATION, H_CORNERS
  implicit none
  private
  public :: solid_advance, NHIST

  integer, parameter :: STATE_BLOCKS = 16 !< fixed blocks of the per-step sums (thread-count independent)

contains

  !> Advance nsteps steps. dt_prev is the last step's dt (0 before the first
  !> step). If dt_fixed > 0 it is used instead of the CFL step. hist(:, s) of
  !> step s: the columns of sph_records (HIST_NAMES): time, dt, the body's
  !> pose, velocity, force and contact count, the target's kinetic and internal
  !> energy, the force on the fixed layers, the largest contact penetration and
  !> the bit mask of the polygon vertices in contact (bit v: vertex v + 1). dmg: the damage D
  !> of each node, needed when cfg%damage /= DAMAGE_NONE (not touched otherwise).
  subroutine solid_advance(cfg, n, x, v, mass, rho, e, p, c, h, itype, tau, eps_p, eps_rate, temp, &
                           dv, drho, de, dtau, tcon, body, istep, time, dt_prev, nsteps, dt_fixed, dt_max, &
                           box, hist, st, dmg)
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
    real(rk), intent(inout), optional :: dmg(n)
    type(solid_work_t) :: ws
    real(rk), allocatable :: vp(:, :), rhop(:), ep(:), taup(:, :), fnode(:, :), vbar(:, :), bsum(:, :)
    integer, allocatable :: idxbuf(:), bbad(:, :)
    real(rk) :: dt, dtbar, half, sy, deps, vb_min(2), om_min, vmag, dtc, dta, amag, vnew(2)
    integer :: s, i, m, dim, ibad, b, nb
    real(rk) :: ekin, eint
    character(len=200) :: buf
    logical :: dmgon, failed

    dim = cfg%dim
    hist = 0.0_rk
    call solid_check(cfg, st)
    if (nsteps < 0) call status_set(st, SPH_ERR_INPUT, 'nsteps must be >= 0')
    if (.not. dt_max > 0.0_rk) call status_set(st, SPH_ERR_INPUT, 'dt_max must be > 0')
    call body_check(body, st)
    if (body%mode /= BODY_NONE .and. dim /= 2) call status_set(st, SPH_ERR_INPUT, 'a rigid body needs dim = 2')
    if (body%mode == BODY_FREE .and. .not. (body%mass > 0.0_rk .and. body%inertia > 0.0_rk)) &
      call status_set(st, SPH_ERR_INPUT, 'body mass and inertia must be > 0')
    dmgon = cfg%damage /= DAMAGE_NONE
    if (dmgon .and. .not. present(dmg)) call status_set(st, SPH_ERR_INPUT, 'damage: the damage array is missing')
    if (.not. status_ok(st)) return
    allocate (vp(dim, n), rhop(n), ep(n), taup(4, n), fnode(2, n), vbar(dim, n), idxbuf(256))
    ! The sums of the history and the state check go by fixed blocks of particles, added
    ! in block order: the same for any thread count.
    nb = max(1, min(STATE_BLOCKS, n))
    allocate (bsum(2, nb), bbad(2, nb))
    fnode = 0.0_rk  ! only the entries of the contact nodes are ever set, and cleared after use
    ws%want_normal = body%mode /= BODY_NONE  ! the target's surface normals serve only the contact

    do s = 1, nsteps
      istep = istep + 1
      half = 0.5_rk*dt_prev
      ! Predictor to t_n, into vp, rhop, ep, taup (v, rho, e, tau stay at t_{n-1/2});
      ! nothing to predict before the first step: the rates are at t_0.
      !$omp parallel do default(shared) private(i, sy, deps) schedule(static)
      do i = 1, n
        if (dt_prev > 0.0_rk) then
          if (itype(i) > 0) then
            vp(:, i) = v(:, i) + half*dv(:, i)
          else
            vp(:, i) = v(:, i)
          end if
          rhop(i) = rho(i) + half*drho(i)
          ep(i) = e(i) + half*de(i)
          taup(:, i) = tau(:, i) + half*dtau(:, i)
          if (dmgon) then
            if (dmg(i) >= 1.0_rk) taup(:, i) = 0.0_rk
          end if
          if (cfg%strength /= STRENGTH_ELASTIC) then
            sy = solid_yield_stress(cfg, eps_p(i), eps_rate(i), temp(i))
            call radial_return(taup(1, i), taup(2, i), taup(3, i), taup(4, i), sy, cfg%shear_modulus, deps)
          end if
        else
          vp(:, i) = v(:, i)
          rhop(i) = rho(i)
          ep(i) = e(i)
          taup(:, i) = tau(:, i)
        end if
      end do
      !$omp end parallel do
      vb_min = body%vc
      om_min = body%omega
      if (body%mode == BODY_FREE .and. dt_prev > 0.0_rk) then
        body%vc = body%vc + half*body%force/body%mass
        body%omega = body%omega + half*body%torque/body%inertia
      end if

      if (dmgon) then
        call solid_rates(cfg, n, x, vp, mass, rhop, ep, taup, h, itype, dv, drho, dtau, p, c, ws, st, dmg)
      else
        call solid_rates(cfg, n, x, vp, mass, rhop, ep, taup, h, itype, dv, drho, dtau, p, c, ws, st)
      end if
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
          vmag = sqrt(sum(vp(:, i)**2))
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
        call contact_forces(body, n, x, vp, mass, c, h, ws%normal, itype, dt, time, ws%nl, fnode, tcon, idxbuf)
        do m = 1, body%ncontact
          i = body%touched(m)
          if (itype(i) > 0) dv(:, i) = dv(:, i) + fnode(:, i)/mass(i)
          fnode(:, i) = 0.0_rk
        end do
      end if

      ! Velocities to t_{n+1/2}; the energy rate with the time-centred velocity.
      !$omp parallel do default(shared) private(i, vnew) schedule(static)
      do i = 1, n
        if (itype(i) > 0) then
          vnew(1:dim) = v(:, i) + dtbar*dv(:, i)
        else
          vnew(1:dim) = 0.0_rk
        end if
        vbar(:, i) = 0.5_rk*(vnew(1:dim) + v(:, i))
        v(:, i) = vnew(1:dim)
      end do
      !$omp end parallel do
      call solid_energy_rate(cfg, n, mass, vbar, de, ws)

      ! Corrector and plasticity; the energies of the history and the state check.
      !$omp parallel do default(shared) private(b, i, sy, deps, ekin, eint, failed) schedule(static)
      do b = 1, nb
        ekin = 0.0_rk
        eint = 0.0_rk
        bbad(:, b) = 0
        do i = int(int(b - 1, 8)*n/nb) + 1, int(int(b, 8)*n/nb)
          rho(i) = rho(i) + dtbar*drho(i)
          e(i) = e(i) + dtbar*de(i)
          tau(:, i) = tau(:, i) + dtbar*dtau(:, i)
          failed = .false.
          if (dmgon) failed = dmg(i) >= 1.0_rk
          if (failed) then
            tau(:, i) = 0.0_rk
            eps_rate(i) = 0.0_rk
          else if (cfg%strength /= STRENGTH_ELASTIC) then
            sy = solid_yield_stress(cfg, eps_p(i), eps_rate(i), temp(i))
            call radial_return(tau(1, i), tau(2, i), tau(3, i), tau(4, i), sy, cfg%shear_modulus, deps)
            eps_p(i) = eps_p(i) + deps
            eps_rate(i) = deps/dtbar
            if (dmgon) then
              ! at this step's pressure (the rates' EOS) and the returned von Mises stress
              dmg(i) = dmg(i) + jc_damage_increment(deps, p(i), von_mises(tau(1, i), tau(2, i), tau(3, i), &
                                                    tau(4, i)), eps_rate(i), temp(i), cfg%jc_d1, cfg%jc_d2, &
                                                    cfg%jc_d3, cfg%jc_d4, cfg%jc_d5, cfg%t_ref, cfg%t_melt, &
                                                    cfg%eps_rate_0)
              if (dmg(i) >= 1.0_rk) then
                dmg(i) = 1.0_rk
                tau(:, i) = 0.0_rk
              end if
            end if
            temp(i) = temp(i) + plastic_heating(sy, deps, rho(i), cfg%cv, cfg%beta_tq)
          end if
          if (itype(i) > 0) then
            if (cfg%xsph) then
              x(:, i) = x(:, i) + dt*(v(:, i) + ws%xsph(1:dim, i))
            else
              x(:, i) = x(:, i) + dt*v(:, i)
            end if
          end if
          ekin = ekin + mass(i)*sum(v(:, i)**2)
          eint = eint + mass(i)*e(i)
          if (bbad(1, b) == 0) then
            if (.not. particle_finite(dim, x(:, i), v(:, i), rho(i), e(i), tau(:, i))) bbad(1, b) = i
          end if
          if (bbad(2, b) == 0 .and. itype(i) > 0) then
            if (.not. particle_in_box(dim, x(:, i), box)) bbad(2, b) = i
          end if
        end do
        bsum(:, b) = [ekin, eint]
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
      hist(H_TIME, s) = time
      hist(H_DT, s) = dt
      hist(H_XC, s) = body%xc(1)
      hist(H_YC, s) = body%xc(2)
      hist(H_VX, s) = body%vc(1)
      hist(H_VY, s) = body%vc(2)
      hist(H_THETA, s) = body%theta
      hist(H_OMEGA, s) = body%omega
      hist(H_FX, s) = body%force(1)
      hist(H_FY, s) = body%force(2)
      hist(H_TORQUE, s) = body%torque
      hist(H_CONTACTS, s) = real(body%ncontact, rk)
      ekin = 0.0_rk
      eint = 0.0_rk
      do b = 1, nb
        ekin = ekin + bsum(1, b)
        eint = eint + bsum(2, b)
      end do
      hist(H_TARGET_KINETIC, s) = 0.5_rk*ekin
      hist(H_TARGET_INTERNAL, s) = eint
      hist(H_REACTION_X, s) = ws%reaction(1)
      hist(H_REACTION_Y, s) = ws%reaction(2)
      hist(H_MAX_PENETRATION, s) = body%max_pen
      hist(H_CORNERS, s) = real(body%corners, rk)

      ! the first non-finite particle (i > 0), else the first outside the box (-i)
      ibad = 0
      do b = 1, nb
        if (bbad(1, b) > 0) then
          ibad = bbad(1, b)
          exit
        end if
      end do
      if (ibad == 0) then
        do b = 1, nb
          if (bbad(2, b) > 0) then
            ibad = -bbad(2, b)
            exit
          end if
        end do
      end if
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

  !> True if every value of one particle is finite.
  pure logical function particle_finite(dim, x, v, rho, e, tau) result(ok)
    integer, intent(in) :: dim
    real(rk), intent(in) :: x(dim), v(dim), rho, e, tau(4)
    real(rk), parameter :: big = huge(1.0_rk)
    ok = all(abs(x) <= big) .and. all(abs(v) <= big) .and. abs(rho) <= big .and. abs(e) <= big &
         .and. all(abs(tau) <= big)
  end function particle_finite

  !> True if x lies in box = (xmin, xmax, ymin, ymax) (y only in 2D).
  pure logical function particle_in_box(dim, x, box) result(ok)
    integer, intent(in) :: dim
    real(rk), intent(in) :: x(dim), box(4)
    ok = x(1) >= box(1) .and. x(1) <= box(2)
    if (dim > 1) ok = ok .and. x(2) >= box(3) .and. x(2) <= box(4)
  end function particle_in_box
end module sph_solid_integrator
