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
!> deps_p / eps_f to the damage D (with damage_href > 0: deps_p h / (eps_f damage_href)) (sph_damage, at the pressure of this step's
!> rates and the returned von Mises stress); at D >= 1 the node has failed:
!> D is held at 1, tau = 0 and the plastic strain stops growing. With damage_length > 0 the
!> damage grows instead with the step's increment of the nonlocal plastic strain enl, after the
!> plastic correction of every node (sph_nonlocal).
module sph_solid_integrator
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_set, status_ok, SPH_ERR_INPUT, SPH_ERR_NONFINITE, SPH_ERR_RUNAWAY
  use sph_solid, only: solid_config_t, solid_work_t, solid_check, solid_rates, solid_energy_rate, solid_yield_stress, &
                       STRENGTH_ELASTIC, STRENGTH_JOHNSON_COOK, DAMAGE_NONE, FLOW_RATE_IMPLICIT
  use sph_strength, only: radial_return, jc_return, plastic_heating, von_mises, johnson_cook_floor, JC_RATE_GIVEN, &
                          JC_RATE_OWN
  use sph_damage, only: jc_damage_increment
  use sph_nonlocal, only: nonlocal_damage
  use sph_timers, only: timer_lap, TIMER_PREDICT, TIMER_FORCES, TIMER_TIME_STEP, TIMER_CONTACT, TIMER_CORRECT, &
                        TIMER_BODY
  use sph_contact, only: body_t, contact_forces, body_check, BODY_NONE, BODY_FREE, BODY_PRESCRIBED
  use sph_records, only: NHIST, NBSTATE, body_to_state, H_TIME, H_DT, H_XC, &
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
  !> of each node, needed when cfg%damage /= DAMAGE_NONE (not touched otherwise); enl: the nonlocal
  !> plastic strain of each node, needed when cfg%damage_length > 0 (not touched otherwise).
  !> One step is the routines below in this order: solid_predict and body_predict, solid_rates,
  !> solid_time_step, solid_contact, solid_velocities and solid_energy_rate, solid_correct,
  !> body_advance, history_row and solid_check_state.
  subroutine solid_advance(cfg, n, x, v, mass, rho, e, p, c, h, itype, tau, eps_p, eps_rate, temp, &
                           dv, drho, de, dtau, tcon, body, istep, time, dt_prev, nsteps, dt_fixed, dt_max, &
                           box, hist, st, dmg, gcor, enl)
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
    real(rk), intent(in), optional :: gcor(2, n)
    real(rk), intent(inout), optional :: enl(n)
    type(solid_work_t) :: ws
    real(rk), allocatable :: vp(:, :), rhop(:), ep(:), taup(:, :), fnode(:, :), vbar(:, :), bsum(:, :)
    integer, allocatable :: idxbuf(:), bbad(:, :)
    real(rk) :: dt, dtbar, vb_min(2), om_min
    integer :: s, dim, nb
    logical :: dmgon, nlon

    dim = cfg%dim
    dmgon = cfg%damage /= DAMAGE_NONE
    nlon = dmgon .and. cfg%damage_length > 0.0_rk
    hist = 0.0_rk
    call advance_check(cfg, body, nsteps, dt_max, present(dmg), present(enl), st)
    if (.not. status_ok(st)) return
    allocate (vp(dim, n), rhop(n), ep(n), taup(4, n), fnode(2, n), vbar(dim, n), idxbuf(256))
    ! The sums of the history and the state check go by fixed blocks of particles, added
    ! in block order: the same for any thread count.
    nb = max(1, min(STATE_BLOCKS, n))
    allocate (bsum(2, nb), bbad(2, nb))
    fnode = 0.0_rk  ! only the entries of the contact nodes are ever set, and cleared after use
    ws%want_normal = body%mode /= BODY_NONE  ! the target's surface normals serve only the contact
    ! The pair correction of a graded lattice, only when given and not all zero (the uniform
    ! lattice's arithmetic is then the same as without it).
    if (present(gcor)) ws%corr = any(gcor /= 0.0_rk)
    if (ws%corr) then
      allocate (ws%gcor(2, n))
      ws%gcor = gcor
    else
      allocate (ws%gcor(2, 1))
      ws%gcor = 0.0_rk
    end if

    do s = 1, nsteps
      istep = istep + 1
      call timer_lap(0)
      call solid_predict(cfg, n, itype, dt_prev, v, rho, e, tau, dv, drho, de, dtau, eps_p, eps_rate, temp, &
                         vp, rhop, ep, taup, dmg)
      vb_min = body%vc
      om_min = body%omega
      call body_predict(body, dt_prev)
      call timer_lap(TIMER_PREDICT)
      if (dmgon) then
        call solid_rates(cfg, n, x, vp, mass, rhop, ep, taup, h, itype, dv, drho, dtau, p, c, ws, st, dmg)
      else
        call solid_rates(cfg, n, x, vp, mass, rhop, ep, taup, h, itype, dv, drho, dtau, p, c, ws, st)
      end if
      call timer_lap(TIMER_FORCES)
      if (.not. status_ok(st)) return
      dt = solid_time_step(cfg, n, itype, vp, dv, c, h, dt_fixed, dt_max)
      call timer_lap(TIMER_TIME_STEP)
      if (dt_prev > 0.0_rk) then
        dtbar = 0.5_rk*(dt_prev + dt)
      else
        dtbar = 0.5_rk*dt
      end if
      if (body%mode /= BODY_NONE) call solid_contact(body, n, x, vp, mass, c, h, itype, dt, time, ws, fnode, &
                                                     tcon, idxbuf, dv)
      call timer_lap(TIMER_CONTACT)
      call solid_velocities(dim, n, itype, dtbar, dv, v, vbar)
      call solid_energy_rate(cfg, n, mass, vbar, de, ws)
      call solid_correct(cfg, n, nb, itype, dt, dtbar, box, ws, x, v, mass, rho, e, p, h, tau, eps_p, eps_rate, &
                         temp, drho, de, dtau, bsum, bbad, dmg)
      if (nlon) call nonlocal_damage(cfg, n, ws, eps_p, p, eps_rate, temp, tau, dmg, enl)
      call timer_lap(TIMER_CORRECT)
      call body_advance(body, vb_min, om_min, dt, dtbar)
      time = time + dt
      dt_prev = dt
      call history_row(body, ws%reaction, bsum, time, dt, hist(:, s))
      call solid_check_state(bbad, body, istep, time, st)
      call timer_lap(TIMER_BODY)
      if (.not. status_ok(st)) return
    end do
  end subroutine solid_advance

  !> The input checks of solid_advance: the configuration, the step counts and the body.
  subroutine advance_check(cfg, body, nsteps, dt_max, have_dmg, have_enl, st)
    type(solid_config_t), intent(in) :: cfg
    type(body_t), intent(in) :: body
    integer, intent(in) :: nsteps
    real(rk), intent(in) :: dt_max
    logical, intent(in) :: have_dmg, have_enl
    type(status_t), intent(inout) :: st
    call solid_check(cfg, st)
    if (nsteps < 0) call status_set(st, SPH_ERR_INPUT, 'nsteps must be >= 0')
    if (.not. dt_max > 0.0_rk) call status_set(st, SPH_ERR_INPUT, 'dt_max must be > 0')
    call body_check(body, st)
    if (body%mode /= BODY_NONE .and. cfg%dim /= 2) call status_set(st, SPH_ERR_INPUT, 'a rigid body needs dim = 2')
    if (body%mode == BODY_FREE .and. .not. (body%mass > 0.0_rk .and. body%inertia > 0.0_rk)) &
      call status_set(st, SPH_ERR_INPUT, 'body mass and inertia must be > 0')
    if (cfg%damage /= DAMAGE_NONE .and. .not. have_dmg) &
      call status_set(st, SPH_ERR_INPUT, 'damage: the damage array is missing')
    if (cfg%damage /= DAMAGE_NONE .and. cfg%damage_length > 0.0_rk .and. .not. have_enl) &
      call status_set(st, SPH_ERR_INPUT, 'damage_length: the nonlocal plastic strain array is missing')
  end subroutine advance_check

  !> Predictor to t_n, into vp, rhop, ep, taup (v, rho, e, tau stay at t_{n-1/2}), with the
  !> radial return of the predicted stress; nothing to predict before the first step
  !> (dt_prev = 0): the rates are at t_0.
  subroutine solid_predict(cfg, n, itype, dt_prev, v, rho, e, tau, dv, drho, de, dtau, eps_p, eps_rate, temp, &
                           vp, rhop, ep, taup, dmg)
    type(solid_config_t), intent(in) :: cfg
    integer, intent(in) :: n, itype(n)
    real(rk), intent(in) :: dt_prev, v(cfg%dim, n), rho(n), e(n), tau(4, n), dv(cfg%dim, n), drho(n), de(n), &
                            dtau(4, n), eps_p(n), eps_rate(n), temp(n)
    real(rk), intent(out) :: vp(cfg%dim, n), rhop(n), ep(n), taup(4, n)
    real(rk), intent(in), optional :: dmg(n)
    real(rk) :: half, sy, deps
    integer :: i
    logical :: dmgon
    half = 0.5_rk*dt_prev
    dmgon = cfg%damage /= DAMAGE_NONE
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
          if (.not. surely_elastic(cfg, taup(:, i), temp(i))) then
            call strength_return(cfg, JC_RATE_GIVEN, half, taup(:, i), eps_p(i), eps_rate(i), temp(i), deps, sy)
          end if
        end if
      else
        vp(:, i) = v(:, i)
        rhop(i) = rho(i)
        ep(i) = e(i)
        taup(:, i) = tau(:, i)
      end if
    end do
    !$omp end parallel do
  end subroutine solid_predict

  !> The free body's velocity predicted to t_n (a prescribed body keeps its own).
  subroutine body_predict(body, dt_prev)
    type(body_t), intent(inout) :: body
    real(rk), intent(in) :: dt_prev
    real(rk) :: half
    half = 0.5_rk*dt_prev
    if (body%mode == BODY_FREE .and. dt_prev > 0.0_rk) then
      body%vc = body%vc + half*body%force/body%mass
      body%omega = body%omega + half*body%torque/body%inertia
    end if
  end subroutine body_predict

  !> The step dt_n: dt_fixed if > 0, else the CFL step on sound speed and velocity and the
  !> acceleration criterion (Monaghan 1992), at most dt_max.
  real(rk) function solid_time_step(cfg, n, itype, vp, dv, c, h, dt_fixed, dt_max) result(dt)
    type(solid_config_t), intent(in) :: cfg
    integer, intent(in) :: n, itype(n)
    real(rk), intent(in) :: vp(cfg%dim, n), dv(cfg%dim, n), c(n), h(n), dt_fixed, dt_max
    real(rk) :: dtc, dta, vmag, amag
    integer :: i
    if (dt_fixed > 0.0_rk) then
      dt = dt_fixed
      return
    end if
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
    dt = min(cfg%cfl*dtc, cfg%cfl*dta, dt_max)
  end function solid_time_step

  !> The contact forces of the rigid body on the target nodes, added to their accelerations dv.
  subroutine solid_contact(body, n, x, vp, mass, c, h, itype, dt, time, ws, fnode, tcon, idxbuf, dv)
    type(body_t), intent(inout) :: body
    integer, intent(in) :: n, itype(n)
    real(rk), intent(in) :: x(2, n), vp(2, n), mass(n), c(n), h(n), dt, time
    type(solid_work_t), intent(inout) :: ws
    real(rk), intent(inout) :: fnode(2, n), tcon(3, n), dv(2, n)
    integer, intent(inout), allocatable :: idxbuf(:)
    integer :: m, i
    call contact_forces(body, n, x, vp, mass, c, h, ws%normal, itype, dt, time, ws%nl, fnode, tcon, idxbuf)
    do m = 1, body%ncontact
      i = body%touched(m)
      if (itype(i) > 0) dv(:, i) = dv(:, i) + fnode(:, i)/mass(i)
      fnode(:, i) = 0.0_rk
    end do
  end subroutine solid_contact

  !> Velocities to t_{n+1/2} (the fixed nodes held at rest, the driven ones at their given
  !> velocity) and vbar, the time-centred
  !> velocity of the energy rate.
  subroutine solid_velocities(dim, n, itype, dtbar, dv, v, vbar)
    integer, intent(in) :: dim, n, itype(n)
    real(rk), intent(in) :: dtbar, dv(dim, n)
    real(rk), intent(inout) :: v(dim, n)
    real(rk), intent(out) :: vbar(dim, n)
    real(rk) :: vnew(2)
    integer :: i
    !$omp parallel do default(shared) private(i, vnew) schedule(static)
    do i = 1, n
      if (itype(i) > 0) then
        vnew(1:dim) = v(:, i) + dtbar*dv(:, i)
      else if (itype(i) < 0) then
        vnew(1:dim) = v(:, i)  ! a driven node keeps its given velocity
      else
        vnew(1:dim) = 0.0_rk
      end if
      vbar(:, i) = 0.5_rk*(vnew(1:dim) + v(:, i))
      v(:, i) = vnew(1:dim)
    end do
    !$omp end parallel do
  end subroutine solid_velocities

  !> Corrector to t_{n+1/2} with the plastic correction (plastic_correct), positions to
  !> t_{n+1}; by fixed blocks of particles, the block sums of the history's energies
  !> (bsum(:, b) = sum m v^2, sum m e) and the first bad particle of each block for
  !> solid_check_state (bbad(1, b): non-finite, bbad(2, b): a moving node outside the box).
  subroutine solid_correct(cfg, n, nb, itype, dt, dtbar, box, ws, x, v, mass, rho, e, p, h, tau, eps_p, eps_rate, &
                           temp, drho, de, dtau, bsum, bbad, dmg)
    type(solid_config_t), intent(in) :: cfg
    integer, intent(in) :: n, nb, itype(n)
    real(rk), intent(in) :: dt, dtbar, box(4), v(cfg%dim, n), mass(n), p(n), h(n), drho(n), de(n), dtau(4, n)
    type(solid_work_t), intent(in) :: ws
    real(rk), intent(inout) :: x(cfg%dim, n), rho(n), e(n), tau(4, n), eps_p(n), eps_rate(n), temp(n)
    real(rk), intent(out) :: bsum(2, nb)
    integer, intent(out) :: bbad(2, nb)
    real(rk), intent(inout), optional :: dmg(n)
    real(rk) :: ekin, eint
    integer :: b, i, dim
    logical :: dmgon, failed
    dim = cfg%dim
    dmgon = cfg%damage /= DAMAGE_NONE
    !$omp parallel do default(shared) private(b, i, ekin, eint, failed) schedule(static)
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
          if (dmgon .and. cfg%damage_length == 0.0_rk) then
            call plastic_correct(cfg, dtbar, rho(i), p(i), tau(:, i), eps_p(i), eps_rate(i), temp(i), dmg(i), h(i))
          else
            call plastic_correct(cfg, dtbar, rho(i), p(i), tau(:, i), eps_p(i), eps_rate(i), temp(i))
          end if
        end if
        if (itype(i) > 0) then
          if (cfg%xsph) then
            x(:, i) = x(:, i) + dt*(v(:, i) + ws%xsph(1:dim, i))
          else
            x(:, i) = x(:, i) + dt*v(:, i)
          end if
        else if (itype(i) < 0) then
          x(:, i) = x(:, i) + dt*v(:, i)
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
  end subroutine solid_correct

  !> True when the deviator tau (xx, yy, xy, zz) is surely inside the yield surface, so that
  !> the radial return would leave it unchanged with no plastic strain: sqrt(3 J2) at most
  !> johnson_cook_floor, a lower bound of the flow stress that needs no pow or log. A node
  !> it passes takes the radial return's elastic branch bitwise as it would with sigma_y
  !> computed. False for other strength laws, where no bound is given, and for NaN.
  pure logical function surely_elastic(cfg, tau, temp) result(ok)
    type(solid_config_t), intent(in) :: cfg
    real(rk), intent(in) :: tau(4), temp
    real(rk) :: ylow, j3
    ok = .false.
    if (cfg%strength /= STRENGTH_JOHNSON_COOK) return
    ylow = johnson_cook_floor(temp, cfg%jc_a, cfg%jc_b, cfg%jc_c, cfg%jc_m, cfg%t_ref, cfg%t_melt)
    if (.not. ylow >= 0.0_rk) return
    j3 = 1.5_rk*(tau(1)*tau(1) + tau(2)*tau(2) + tau(4)*tau(4)) + 3.0_rk*tau(3)*tau(3)
    ok = j3 <= ylow*ylow
  end function surely_elastic

  !> The plastic correction of one particle after its stress update: the radial return of
  !> tau to the yield surface, the plastic strain and its rate, the damage increment (with
  !> dmg present: at this step's pressure p, from the rates' EOS, and the returned von Mises
  !> stress; at D >= 1 the node fails: D = 1, tau = 0) and the plastic heating.
  subroutine plastic_correct(cfg, dtbar, rho, p, tau, eps_p, eps_rate, temp, dmg, h)
    type(solid_config_t), intent(in) :: cfg
    real(rk), intent(in) :: dtbar, rho, p
    real(rk), intent(inout) :: tau(4), eps_p, eps_rate, temp
    real(rk), intent(inout), optional :: dmg
    real(rk), intent(in), optional :: h  !< the node's smoothing length (with dmg; used when cfg%damage_href > 0)
    real(rk) :: sy, deps, dd
    if (.not. present(dmg)) then
      ! elastic for sure: deps = 0, so eps_p and temp stay as they are (no heating) and the
      ! rate is 0, what the full path below gives bitwise
      if (surely_elastic(cfg, tau, temp)) then
        deps = 0.0_rk
        eps_rate = deps/dtbar
        return
      end if
    end if
    call strength_return(cfg, merge(JC_RATE_OWN, JC_RATE_GIVEN, cfg%flow_rate == FLOW_RATE_IMPLICIT), dtbar, tau, &
                         eps_p, eps_rate, temp, deps, sy)
    eps_p = eps_p + deps
    eps_rate = deps/dtbar
    if (present(dmg)) then
      dd = jc_damage_increment(deps, p, von_mises(tau(1), tau(2), tau(3), tau(4)), eps_rate, temp, &
                               cfg%jc_d1, cfg%jc_d2, cfg%jc_d3, cfg%jc_d4, cfg%jc_d5, cfg%t_ref, &
                               cfg%t_melt, cfg%eps_rate_0)
      if (cfg%damage_href > 0.0_rk) dd = dd*h/cfg%damage_href  ! eps_f damage_href / h
      dmg = dmg + dd
      if (dmg >= 1.0_rk) then
        dmg = 1.0_rk
        tau = 0.0_rk
      end if
    end if
    temp = temp + plastic_heating(sy, deps, rho, cfg%cv, cfg%beta_tq)
  end subroutine plastic_correct

  !> The return of one node's deviator tau to its strength's surface: a Johnson-Cook node through
  !> the material point jc_return (at the flow stress's rate rule `law`, over the step dt), a
  !> perfectly plastic one to jc_a (solid_yield_stress) by the radial return. deps: the plastic
  !> strain increment; sy: the flow stress returned to.
  pure subroutine strength_return(cfg, law, dt, tau, eps_p, eps_rate, temp, deps, sy)
    type(solid_config_t), intent(in) :: cfg
    integer, intent(in) :: law
    real(rk), intent(in) :: dt, eps_p, eps_rate, temp
    real(rk), intent(inout) :: tau(4)
    real(rk), intent(out) :: deps, sy
    if (cfg%strength == STRENGTH_JOHNSON_COOK) then
      call jc_return(tau(1), tau(2), tau(3), tau(4), eps_p, eps_rate, temp, dt, cfg%shear_modulus, &
                     [cfg%jc_a, cfg%jc_b, cfg%jc_n, cfg%jc_c, cfg%jc_m, cfg%t_ref, cfg%t_melt, cfg%eps_rate_0], law, &
                     deps, sy)
    else
      sy = solid_yield_stress(cfg)
      call radial_return(tau(1), tau(2), tau(3), tau(4), sy, cfg%shear_modulus, deps)
    end if
  end subroutine strength_return

  !> The body's update: the free body's velocity to t_{n+1/2} from the contact force, the
  !> prescribed body's kept, the pose to t_{n+1}.
  subroutine body_advance(body, vb_min, om_min, dt, dtbar)
    type(body_t), intent(inout) :: body
    real(rk), intent(in) :: vb_min(2), om_min, dt, dtbar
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
  end subroutine body_advance

  !> One history row (the columns of sph_records) at the new time; the target's energies
  !> from the block sums of solid_correct, added in block order.
  subroutine history_row(body, reaction, bsum, time, dt, row)
    type(body_t), intent(in) :: body
    real(rk), intent(in) :: reaction(2), bsum(:, :), time, dt
    real(rk), intent(out) :: row(NHIST)
    real(rk) :: ekin, eint, bs(NBSTATE)
    integer :: b
    row(H_TIME) = time
    row(H_DT) = dt
    ! the body's state: the history's columns xc .. contacts are its slots, in its order
    ! (tests/unit/test_records.py checks the names)
    call body_to_state(body, bs)
    row(H_XC:H_CONTACTS) = bs
    ekin = 0.0_rk
    eint = 0.0_rk
    do b = 1, size(bsum, 2)
      ekin = ekin + bsum(1, b)
      eint = eint + bsum(2, b)
    end do
    row(H_TARGET_KINETIC) = 0.5_rk*ekin
    row(H_TARGET_INTERNAL) = eint
    row(H_REACTION_X) = reaction(1)
    row(H_REACTION_Y) = reaction(2)
    row(H_MAX_PENETRATION) = body%max_pen
    row(H_CORNERS) = real(body%corners, rk)
  end subroutine history_row

  !> The state checks after a step: the first non-finite particle (in block order), else the
  !> first moving node outside the box (from solid_correct's bbad), then the body's pose.
  subroutine solid_check_state(bbad, body, istep, time, st)
    integer, intent(in) :: bbad(:, :), istep
    type(body_t), intent(in) :: body
    real(rk), intent(in) :: time
    type(status_t), intent(inout) :: st
    character(len=200) :: buf
    integer :: ibad, b
    ! the first non-finite particle (i > 0), else the first outside the box (-i)
    ibad = 0
    do b = 1, size(bbad, 2)
      if (bbad(1, b) > 0) then
        ibad = bbad(1, b)
        exit
      end if
    end do
    if (ibad == 0) then
      do b = 1, size(bbad, 2)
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
    else if (ibad < 0) then
      write (buf, '(a,i0,a,i0,a,es10.3,a)') 'runaway particle ', -ibad, ' left the domain box at step ', &
        istep, ' (t = ', time, ' s)'
      call status_set(st, SPH_ERR_RUNAWAY, trim(buf))
    else if (.not. (all(abs(body%xc) <= huge(1.0_rk)) .and. abs(body%theta) <= huge(1.0_rk))) then
      write (buf, '(a,i0)') 'non-finite rigid body state at step ', istep
      call status_set(st, SPH_ERR_NONFINITE, trim(buf))
    end if
  end subroutine solid_check_state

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
