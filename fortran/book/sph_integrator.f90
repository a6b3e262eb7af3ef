!> Time integration apart from the rates: the Liu & Liu book's leapfrog
!> (time_integration.f), with its special first step.
!>
!> v, u (and rho with the continuity density) live at half steps, x at whole
!> steps. Step n > 1: predict q_n = q_{n-1/2} + dt/2 (dq/dt)_{n-1}, evaluate the
!> rates at (x_n, q_n), then q_{n+1/2} = q_{n-1/2} + dt (dq/dt)_n and
!> x_{n+1} = x_n + dt v_{n+1/2}. Step 1: q_{1/2} = q_0 + dt/2 (dq/dt)_0.
!> Only particles with itype > 0 move; itype <= 0 (virtual, fixed) are held.
!> XSPH: the correction `av` moves the particle (x += dt (v + av)); in book
!> mode it is added to the stored velocity instead (defect 3 of the book).
!> 1D symmetry (nsym = 1 axial, 2 central) adds the book's geometric terms
!> -nsym p v/(x rho) to du/dt and -nsym rho v/x to drho/dt.
module sph_integrator
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_set, status_ok, SPH_ERR_NONFINITE, SPH_ERR_INPUT
  use sph_fluid, only: fluid_config_t, fluid_work_t, fluid_check, fluid_rates
  implicit none
  private
  public :: fluid_advance

contains

  !> Advance nsteps leapfrog steps of size dt; istep counts the steps done so far
  !> (0 before the first) and is advanced. Arrays: x, v, dvx, av (dim, n); others (n).
  subroutine fluid_advance(cfg, dt, n, x, v, mass, rho, p, u, c, h, itype, dvx, du, drho, av, &
                           istep, nsteps, st)
    type(fluid_config_t), intent(in) :: cfg
    real(rk), intent(in) :: dt
    integer, intent(in) :: n, nsteps
    real(rk), intent(inout) :: x(cfg%dim, n), v(cfg%dim, n), mass(n), rho(n), p(n), u(n), c(n), h(n)
    integer, intent(in) :: itype(n)
    real(rk), intent(inout) :: dvx(cfg%dim, n), du(n), drho(n), av(cfg%dim, n)
    integer, intent(inout) :: istep
    type(status_t), intent(inout) :: st
    type(fluid_work_t) :: ws
    real(rk), allocatable :: u_min(:), rho_min(:), v_min(:, :)
    integer :: s, i
    character(len=160) :: buf

    call fluid_check(cfg, st)
    if (.not. (dt > 0.0_rk)) call status_set(st, SPH_ERR_INPUT, 'dt must be > 0')
    if (nsteps < 0) call status_set(st, SPH_ERR_INPUT, 'nsteps must be >= 0')
    if (.not. status_ok(st)) return
    allocate (u_min(n), rho_min(n), v_min(cfg%dim, n))

    do s = 1, nsteps
      istep = istep + 1
      if (istep /= 1) then
        !$omp parallel do default(shared) private(i) schedule(static)
        do i = 1, n
          if (itype(i) <= 0) cycle
          u_min(i) = u(i)
          u(i) = max(u(i) + 0.5_rk*dt*(du(i) + sym_u(i)), 0.0_rk)
          if (.not. cfg%summation_density) then
            rho_min(i) = rho(i)
            rho(i) = rho(i) + 0.5_rk*dt*(drho(i) + sym_rho(i))
          end if
          v_min(:, i) = v(:, i)
          v(:, i) = v(:, i) + 0.5_rk*dt*dvx(:, i)
        end do
        !$omp end parallel do
      end if

      call fluid_rates(cfg, dt, n, x, v, mass, rho, p, u, c, h, itype, dvx, du, drho, av, ws, st)
      if (.not. status_ok(st)) return

      !$omp parallel do default(shared) private(i) schedule(static)
      do i = 1, n
        if (itype(i) <= 0) cycle
        if (istep == 1) then
          u(i) = max(u(i) + 0.5_rk*dt*(du(i) + sym_u(i)), 0.0_rk)
          if (.not. cfg%summation_density) rho(i) = rho(i) + 0.5_rk*dt*(drho(i) + sym_rho(i))
          v(:, i) = v(:, i) + 0.5_rk*dt*dvx(:, i)
        else
          u(i) = max(u_min(i) + dt*(du(i) + sym_u(i)), 0.0_rk)
          if (.not. cfg%summation_density) rho(i) = rho_min(i) + dt*(drho(i) + sym_rho(i))
          v(:, i) = v_min(:, i) + dt*dvx(:, i)
        end if
        if (cfg%book_xsph) then
          v(:, i) = v(:, i) + av(:, i)
          x(:, i) = x(:, i) + dt*v(:, i)
        else
          x(:, i) = x(:, i) + dt*(v(:, i) + av(:, i))
        end if
      end do
      !$omp end parallel do

      i = first_nonfinite(n, x, v, rho, u, cfg%dim)
      if (i > 0) then
        write (buf, '(a,i0,a,i0,a)') 'non-finite state at step ', istep, ', particle ', i, &
          ' (x, v, rho or u is NaN or Inf)'
        call status_set(st, SPH_ERR_NONFINITE, trim(buf))
        return
      end if
    end do

  contains

    !> The book's 1D symmetry terms (time_integration.f), from the current values.
    pure real(rk) function sym_u(i)
      integer, intent(in) :: i
      sym_u = 0.0_rk
      if (cfg%nsym /= 0) sym_u = -cfg%nsym*p(i)*v(1, i)/x(1, i)/rho(i)
    end function sym_u

    pure real(rk) function sym_rho(i)
      integer, intent(in) :: i
      sym_rho = 0.0_rk
      if (cfg%nsym /= 0) sym_rho = -cfg%nsym*rho(i)*v(1, i)/x(1, i)
    end function sym_rho
  end subroutine fluid_advance

  !> Index of the first particle with a non-finite x, v, rho or u (0 if none).
  pure integer function first_nonfinite(n, x, v, rho, u, dim) result(ibad)
    integer, intent(in) :: n, dim
    real(rk), intent(in) :: x(dim, n), v(dim, n), rho(n), u(n)
    integer :: i
    real(rk), parameter :: big = huge(1.0_rk)
    ibad = 0
    do i = 1, n
      if (.not. (all(abs(x(:, i)) <= big) .and. all(abs(v(:, i)) <= big) .and. abs(rho(i)) <= big &
                 .and. abs(u(i)) <= big)) then
        ibad = i
        return
      end if
    end do
  end function first_nonfinite
end module sph_integrator
