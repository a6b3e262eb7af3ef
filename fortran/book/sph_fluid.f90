!> Right-hand sides of the fluid equations: what the Liu & Liu book's
!> `single_step` computes, term by term (Liu & Liu, ch. 4 and the book's code).
!>
!> Each term is its own routine that only accumulates into arrays it is given;
!> all pair loops are race-free (sph_pairsum). The switches of the book's
!> param.inc are the fields of `fluid_config_t`, read at run time.
!> Particle types (as the book): itype = 1 ideal gas, 2 water (artificial EOS);
!> negative itype = virtual (boundary) particle of that material.
module sph_fluid
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_set, status_ok, SPH_ERR_INPUT
  use sph_kernels, only: kernel_pair, kernel_factor, kernel_shape, kernel_support, KERNEL_CUBIC
  use sph_neighbours, only: neighbour_list_t, neighbours_build, verlet_t, neighbours_update, skin_fraction, &
                            pair_within, NNPS_CELLS
  use sph_pairsum, only: pairsum_t, pairsum_setup
  !$ use omp_lib, only: omp_get_thread_num
  implicit none
  private
  public :: fluid_config_t, fluid_work_t, fluid_check, fluid_rates

  !> Run-time switches and constants (the book's param.inc and hard-wired values).
  type :: fluid_config_t
    integer :: dim = 1               !< space dimension 1..3
    integer :: skf = 1               !< kernel: 1 cubic, 2 Gauss, 3 quintic
    integer :: pa_sph = 2            !< momentum form: 1 (p_i+p_j)/(rho_i rho_j), 2 p/rho^2 sum
    integer :: nnps = 2              !< 1 direct search, 2 cell list (the same pairs)
    integer :: sle = 0               !< h update: 0 fixed, 1 h = fac (m/rho)^(1/d), 2 dh/dt = -h/(d rho) drho/dt
    integer :: nsym = 0              !< 1D symmetry: 0 none, 1 axial (cylindrical), 2 central (spherical)
    logical :: summation_density = .true.
    logical :: nor_density = .false. !< normalised summation (Randles & Libersky)
    logical :: average_velocity = .false. !< XSPH (Monaghan 1992)
    logical :: visc = .false.        !< physical (Newtonian) viscosity
    logical :: visc_artificial = .true.
    logical :: heat_artificial = .false.
    logical :: wall_force = .false.  !< the book's Lennard-Jones-like repulsion from virtual particles
    logical :: virtual_part = .false.
    logical :: book_sound_speed = .false. !< reproduce the book's c = sqrt((gamma-1) u)
    logical :: book_xsph = .false.   !< reproduce the book's XSPH added to the stored velocity
    real(rk) :: alpha = 1.0_rk, beta = 1.0_rk, etq = 0.1_rk  !< Monaghan viscosity
    real(rk) :: xsph_eps = 0.3_rk
    real(rk) :: gamma = 1.4_rk       !< ideal gas
    real(rk) :: c_water = 0.01_rk    !< artificial water p = c^2 rho (Morris 1997)
    real(rk) :: eta_gas = 0.0_rk, eta_water = 1.0e-3_rk !< dynamic viscosity by material
    real(rk) :: gravity = 0.0_rk     !< acceleration along -x_dim (book: 9.8 when self_gravity)
    real(rk) :: wall_r0 = 1.25e-5_rk, wall_d = 1.0e-2_rk, wall_p1 = 12.0_rk, wall_p2 = 4.0_rk
    real(rk) :: heat_g1 = 0.1_rk, heat_g2 = 1.0_rk
    real(rk) :: sle_fac = 2.0_rk
    real(rk) :: virt_rho = 0.0_rk    !< if > 0, virtual particles' rho is reset to it every step (book)
  end type fluid_config_t

  !> Scratch kept between steps of one advance call.
  type :: fluid_work_t
    type(neighbour_list_t) :: nl
    type(verlet_t) :: vl    !< the cell list's skin and build state (no skin for the direct search)
    type(pairsum_t) :: ps
    real(rk), allocatable :: w(:), dwdx(:, :)
    real(rk), allocatable :: indvxdt(:, :), ardvxdt(:, :), exdvxdt(:, :)
    real(rk), allocatable :: avdudt(:), ahdudt(:), eta(:), tdsdt(:), vcc(:), tau(:, :)
    real(rk), allocatable :: mor(:), por(:), eor(:) !< per particle m/rho, p/rho^2, eta/rho^2 (not per pair)
  end type fluid_work_t

contains

  !> Check a configuration: dim and what joins several parameters (each parameter's own allowed
  !> values are checked when it is set, sph_fluid_params); the message names the keys.
  subroutine fluid_check(cfg, st)
    type(fluid_config_t), intent(in) :: cfg
    type(status_t), intent(inout) :: st
    if (cfg%dim < 1 .or. cfg%dim > 3) call status_set(st, SPH_ERR_INPUT, 'dim must be 1, 2 or 3')
    if (cfg%nsym /= 0 .and. cfg%dim /= 1) call status_set(st, SPH_ERR_INPUT, 'nsym needs dim = 1')
  end subroutine fluid_check

  subroutine work_setup(ws, dim, n, npairs)
    type(fluid_work_t), intent(inout) :: ws
    integer, intent(in) :: dim, n, npairs
    if (allocated(ws%indvxdt)) then
      if (size(ws%indvxdt, 1) /= dim .or. size(ws%indvxdt, 2) /= n) then
        deallocate (ws%indvxdt, ws%ardvxdt, ws%exdvxdt, ws%avdudt, ws%ahdudt, ws%eta, ws%tdsdt, &
                    ws%vcc, ws%tau, ws%mor, ws%por, ws%eor)
      end if
    end if
    if (.not. allocated(ws%indvxdt)) then
      allocate (ws%indvxdt(dim, n), ws%ardvxdt(dim, n), ws%exdvxdt(dim, n), ws%avdudt(n), &
                ws%ahdudt(n), ws%eta(n), ws%tdsdt(n), ws%vcc(n), ws%tau(6, n), ws%mor(n), ws%por(n), ws%eor(n))
    end if
    if (allocated(ws%w)) then
      if (size(ws%w) < npairs .or. size(ws%dwdx, 1) /= dim) deallocate (ws%w, ws%dwdx)
    end if
    if (.not. allocated(ws%w)) allocate (ws%w(max(npairs + npairs/4, 16)), ws%dwdx(dim, max(npairs + npairs/4, 16)))
  end subroutine work_setup

  !> One evaluation of the right-hand sides (the book's single_step).
  !> In: x, v, mass, u, h, itype (and rho for continuity density).
  !> Out: dvx, du, drho, av, and rho (summation), p, c; h is updated after
  !> the forces when sle /= 0.
  subroutine fluid_rates(cfg, dt, n, x, v, mass, rho, p, u, c, h, itype, dvx, du, drho, av, ws, st)
    type(fluid_config_t), intent(in) :: cfg
    real(rk), intent(in) :: dt
    integer, intent(in) :: n
    real(rk), intent(in) :: x(cfg%dim, n), v(cfg%dim, n), mass(n), u(n)
    real(rk), intent(inout) :: rho(n), p(n), c(n), h(n)
    integer, intent(in) :: itype(n)
    real(rk), intent(out) :: dvx(cfg%dim, n), du(n), drho(n), av(cfg%dim, n)
    type(fluid_work_t), intent(inout) :: ws
    type(status_t), intent(inout) :: st
    integer :: i
    logical :: rebuilt

    if (cfg%virtual_part .and. cfg%virt_rho > 0.0_rk) then
      where (itype < 0) rho = cfg%virt_rho
    end if
    if (cfg%nnps == NNPS_CELLS) then
      ! A Verlet list: pairs beyond the support add exact zeros to every kernel-weighted
      ! sum, and ext_force skips them, so the rates are those of a list built every step.
      call neighbours_update(ws%nl, ws%vl, cfg%nnps, cfg%dim, n, x, h, kernel_support(cfg%skf), skin_fraction, &
                             st, rebuilt)
    else
      call neighbours_build(ws%nl, cfg%nnps, cfg%dim, n, x, h, kernel_support(cfg%skf), st)  ! the book's search
    end if
    if (.not. status_ok(st)) return
    call work_setup(ws, cfg%dim, n, ws%nl%npairs)
    call pairsum_setup(ws%ps, 8, n)
    call pair_kernels(cfg, n, x, h, ws)

    if (cfg%summation_density) then
      call sum_density(cfg, n, mass, h, rho, ws)
      drho = 0.0_rk
    else
      call con_density(cfg, n, mass, v, drho, ws)
    end if
    ws%eta = 0.0_rk
    if (cfg%visc) then
      where (abs(itype) == 1) ws%eta = cfg%eta_gas
      where (abs(itype) == 2) ws%eta = cfg%eta_water
    end if
    call eos(cfg, n, rho, u, itype, p, c)
    call int_force(cfg, n, mass, rho, p, v, ws, du)
    ws%ardvxdt = 0.0_rk
    ws%avdudt = 0.0_rk
    if (cfg%visc_artificial) call art_visc(cfg, n, x, v, mass, rho, c, h, ws)
    call ext_force(cfg, n, x, h, itype, ws)
    if (cfg%sle /= 0) call h_update(cfg, dt, n, mass, v, rho, itype, h, ws)
    ws%ahdudt = 0.0_rk
    if (cfg%heat_artificial) call art_heat(cfg, n, x, v, mass, rho, u, c, h, ws)
    av = 0.0_rk
    if (cfg%average_velocity) call av_vel(cfg, n, mass, v, rho, av, ws)
    do i = 1, n
      dvx(:, i) = ws%indvxdt(:, i) + ws%exdvxdt(:, i) + ws%ardvxdt(:, i)
      du(i) = du(i) + ws%avdudt(i) + ws%ahdudt(i)
    end do
  end subroutine fluid_rates

  !> W_ij and grad_i W_ij of every pair with the pair's mean h (book: direct_find).
  subroutine pair_kernels(cfg, n, x, h, ws)
    type(fluid_config_t), intent(in) :: cfg
    integer, intent(in) :: n
    real(rk), intent(in) :: x(cfg%dim, n), h(n)
    type(fluid_work_t), intent(inout) :: ws
    integer :: i, k, j
    real(rk) :: dx(cfg%dim), dx1, r2, g, cfac
    if (cfg%skf == KERNEL_CUBIC) then
      ! The cubic spline inline, with two divisions per pair instead of kernel_pair's four
      ! (the same kernel to round-off); 1D on its own (no loops over the dimension).
      cfac = kernel_factor(KERNEL_CUBIC, cfg%dim, 1.0_rk)
      if (cfg%dim == 1) then
        !$omp parallel do default(shared) private(i, k, j, dx1, r2, g) schedule(static)
        do i = 1, n
          do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
            j = ws%nl%nbr(k)
            dx1 = x(1, i) - x(1, j)
            r2 = dx1**2
            call cubic_pair(r2, h(i) + h(j), cfac, 1, ws%w(k), g)
            ws%dwdx(1, k) = g*dx1
          end do
        end do
        !$omp end parallel do
      else
        !$omp parallel do default(shared) private(i, k, j, dx, r2, g) schedule(static)
        do i = 1, n
          do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
            j = ws%nl%nbr(k)
            dx = x(:, i) - x(:, j)
            r2 = sum(dx*dx)
            call cubic_pair(r2, h(i) + h(j), cfac, cfg%dim, ws%w(k), g)
            ws%dwdx(:, k) = g*dx
          end do
        end do
        !$omp end parallel do
      end if
      return
    end if
    !$omp parallel do default(shared) private(i, k, j, dx) schedule(static)
    do i = 1, n
      do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
        j = ws%nl%nbr(k)
        dx = x(:, i) - x(:, j)
        call kernel_pair(cfg%skf, cfg%dim, dx, 0.5_rk*(h(i) + h(j)), ws%w(k), ws%dwdx(:, k))
      end do
    end do
    !$omp end parallel do
  end subroutine pair_kernels

  !> The cubic spline of a pair at squared distance r2 with h_i + h_j = hsum: W and
  !> (dW/dr)/r (grad_i W = g (x_i - x_j)), with 1/h of the mean h and, on the outer
  !> piece, 1/r; inside q <= 1, g = fac (1.5 q - 2)/h^2. Zero outside the support by
  !> the search's own test, r^2 < (h_i + h_j)^2, whatever q rounds to: the extra pairs
  !> of a Verlet list, and those at exactly 2 h, add exact zeros.
  pure subroutine cubic_pair(r2, hsum, cfac, dim, w, g)
    real(rk), intent(in) :: r2, hsum, cfac
    integer, intent(in) :: dim
    real(rk), intent(out) :: w, g
    real(rk) :: r, hinv, q, t, fac
    r = sqrt(r2)
    hinv = 2.0_rk/hsum
    q = r*hinv
    fac = cfac*hinv
    if (dim > 1) fac = fac*hinv
    if (dim > 2) fac = fac*hinv
    if (q <= 1.0_rk) then
      w = fac*(2.0_rk/3.0_rk - q*q + 0.5_rk*q*q*q)
      g = fac*hinv*hinv*(1.5_rk*q - 2.0_rk)
    else if (q <= 2.0_rk .and. r2 < hsum**2) then
      t = 2.0_rk - q
      w = fac*t*t*t*(1.0_rk/6.0_rk)
      g = -0.5_rk*fac*t*t*hinv/r
    else
      w = 0.0_rk
      g = 0.0_rk
    end if
  end subroutine cubic_pair

  integer function thread_id()
    thread_id = 1
    !$ thread_id = omp_get_thread_num() + 1
  end function thread_id

  !> Summation density, Liu & Liu eq. 4.35; normalised by sum (m/rho) W (eq. 4.36).
  subroutine sum_density(cfg, n, mass, h, rho, ws)
    type(fluid_config_t), intent(in) :: cfg
    integer, intent(in) :: n
    real(rk), intent(in) :: mass(n), h(n)
    real(rk), intent(inout) :: rho(n)
    type(fluid_work_t), intent(inout) :: ws
    integer :: i, k, j, t
    real(rk) :: si, wi, w0
    associate (acc => ws%ps%acc)
      !$omp parallel default(shared) private(i, k, j, t, si, wi, w0)
      t = thread_id()
      acc(1:2, :, t) = 0.0_rk
      !$omp do schedule(static)
      do i = 1, n
        ws%mor(i) = mass(i)/rho(i)
      end do
      !$omp end do
      !$omp do schedule(static)
      do i = 1, n
        si = 0.0_rk
        wi = 0.0_rk
        do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
          j = ws%nl%nbr(k)
          si = si + mass(j)*ws%w(k)
          wi = wi + ws%mor(j)*ws%w(k)
          acc(1, j, t) = acc(1, j, t) + mass(i)*ws%w(k)
          acc(2, j, t) = acc(2, j, t) + ws%mor(i)*ws%w(k)
        end do
        acc(1, i, t) = acc(1, i, t) + si
        acc(2, i, t) = acc(2, i, t) + wi
      end do
      !$omp end do
      !$omp do schedule(static)
      do i = 1, n
        w0 = kernel_factor(cfg%skf, cfg%dim, h(i))*kernel_shape(cfg%skf, 0.0_rk)
        si = w0*mass(i) + sum(acc(1, i, 1:ws%ps%nt))
        wi = w0*mass(i)/rho(i) + sum(acc(2, i, 1:ws%ps%nt))
        ws%vcc(i) = wi
        if (cfg%nor_density) then
          ws%tdsdt(i) = si/wi
        else
          ws%tdsdt(i) = si
        end if
      end do
      !$omp end do
      !$omp do schedule(static)
      do i = 1, n
        rho(i) = ws%tdsdt(i)
      end do
      !$omp end do
      !$omp end parallel
    end associate
  end subroutine sum_density

  !> Continuity density drho_i/dt = sum_j m_j (v_i - v_j).grad_i W_ij (Liu & Liu eq. 4.34).
  subroutine con_density(cfg, n, mass, v, drho, ws)
    type(fluid_config_t), intent(in) :: cfg
    integer, intent(in) :: n
    real(rk), intent(in) :: mass(n), v(cfg%dim, n)
    real(rk), intent(out) :: drho(n)
    type(fluid_work_t), intent(inout) :: ws
    integer :: i, k, j, t
    real(rk) :: si, vcc
    associate (acc => ws%ps%acc)
      !$omp parallel default(shared) private(i, k, j, t, si, vcc)
      t = thread_id()
      acc(1, :, t) = 0.0_rk
      !$omp do schedule(static)
      do i = 1, n
        si = 0.0_rk
        do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
          j = ws%nl%nbr(k)
          vcc = dot_product(v(:, i) - v(:, j), ws%dwdx(:, k))
          si = si + mass(j)*vcc
          acc(1, j, t) = acc(1, j, t) + mass(i)*vcc
        end do
        acc(1, i, t) = acc(1, i, t) + si
      end do
      !$omp end do
      !$omp do schedule(static)
      do i = 1, n
        drho(i) = sum(acc(1, i, 1:ws%ps%nt))
      end do
      !$omp end do
      !$omp end parallel
    end associate
  end subroutine con_density

  !> Pressure and sound speed by material (book: p_gas, p_art_water).
  subroutine eos(cfg, n, rho, u, itype, p, c)
    type(fluid_config_t), intent(in) :: cfg
    integer, intent(in) :: n, itype(n)
    real(rk), intent(in) :: rho(n), u(n)
    real(rk), intent(inout) :: p(n), c(n)
    integer :: i
    do i = 1, n
      select case (abs(itype(i)))
      case (1)
        p(i) = (cfg%gamma - 1.0_rk)*rho(i)*u(i)
        if (cfg%book_sound_speed) then
          c(i) = sqrt(max((cfg%gamma - 1.0_rk)*u(i), 0.0_rk))
        else
          c(i) = sqrt(max(cfg%gamma*(cfg%gamma - 1.0_rk)*u(i), 0.0_rk))
        end if
      case (2)
        c(i) = cfg%c_water
        p(i) = cfg%c_water**2*rho(i)
      end select
    end do
  end subroutine eos

  !> Pressure and viscous forces and de/dt (Liu & Liu eqs. 4.42-4.47; the
  !> book's int_force with both pa_sph forms). The viscous shear tensor
  !> T_ab = v_a,b + v_b,a - 2/3 delta_ab v_c,c is summed first.
  subroutine int_force(cfg, n, mass, rho, p, v, ws, dedt)
    type(fluid_config_t), intent(in) :: cfg
    integer, intent(in) :: n
    real(rk), intent(in) :: mass(n), rho(n), p(n), v(cfg%dim, n)
    type(fluid_work_t), intent(inout) :: ws
    real(rk), intent(out) :: dedt(n)
    integer :: i, k, j, t, d, dim
    real(rk) :: dv(3), dw(3), hh(6), ti(6), fi(3), hv(3), he, hei, rhoij, pi_, pj_
    real(rk) :: tv(3)
    dim = cfg%dim
    associate (acc => ws%ps%acc, tau => ws%tau, eta => ws%eta)
      tau = 0.0_rk
      ws%tdsdt = 0.0_rk
      if (cfg%visc) then
        ! tau(1:6) = (xx, xy, xz, yy, yz, zz) of T_ab
        !$omp parallel default(shared) private(i, k, j, t, dv, dw, hh, ti)
        t = thread_id()
        acc(1:6, :, t) = 0.0_rk
        !$omp do schedule(static)
        do i = 1, n
          ws%mor(i) = mass(i)/rho(i)
        end do
        !$omp end do
        !$omp do schedule(static)
        do i = 1, n
          ti = 0.0_rk
          do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
            j = ws%nl%nbr(k)
            dv = 0.0_rk
            dw = 0.0_rk
            dv(1:dim) = v(:, j) - v(:, i)
            dw(1:dim) = ws%dwdx(:, k)
            hh(1) = 2.0_rk*dv(1)*dw(1) - dv(2)*dw(2) - dv(3)*dw(3)
            hh(2) = dv(1)*dw(2) + dv(2)*dw(1)
            hh(3) = dv(1)*dw(3) + dv(3)*dw(1)
            hh(4) = 2.0_rk*dv(2)*dw(2) - dv(1)*dw(1) - dv(3)*dw(3)
            hh(5) = dv(2)*dw(3) + dv(3)*dw(2)
            hh(6) = 2.0_rk*dv(3)*dw(3) - dv(1)*dw(1) - dv(2)*dw(2)
            hh(1) = 2.0_rk/3.0_rk*hh(1)
            hh(4) = 2.0_rk/3.0_rk*hh(4)
            hh(6) = 2.0_rk/3.0_rk*hh(6)
            ti = ti + ws%mor(j)*hh
            acc(1:6, j, t) = acc(1:6, j, t) + ws%mor(i)*hh
          end do
          acc(1:6, i, t) = acc(1:6, i, t) + ti
        end do
        !$omp end do
        !$omp do schedule(static)
        do i = 1, n
          do d = 1, 6
            tau(d, i) = sum(acc(d, i, 1:ws%ps%nt))
          end do
          if (dim < 3) tau(3, i) = 0.0_rk
          if (dim < 3) tau(5, i) = 0.0_rk
          if (dim < 3) tau(6, i) = 0.0_rk
          if (dim < 2) tau(2, i) = 0.0_rk
          if (dim < 2) tau(4, i) = 0.0_rk
          ! Viscous entropy T ds/dt = 1/2 eta/rho T_ab T_ab
          ws%tdsdt(i) = 0.5_rk*eta(i)/rho(i)*(tau(1, i)**2 + 2.0_rk*tau(2, i)**2 + 2.0_rk*tau(3, i)**2 &
                        + tau(4, i)**2 + 2.0_rk*tau(5, i)**2 + tau(6, i)**2)
        end do
        !$omp end do
        !$omp end parallel
      end if

      !$omp parallel default(shared) private(i, k, j, t, dv, dw, fi, hv, he, hei, rhoij, pi_, pj_, tv, d)
      t = thread_id()
      acc(1:dim + 1, :, t) = 0.0_rk
      !$omp do schedule(static)
      do i = 1, n
        ws%por(i) = p(i)/rho(i)**2
        ws%eor(i) = eta(i)/rho(i)**2
      end do
      !$omp end do
      !$omp do schedule(static)
      do i = 1, n
        fi = 0.0_rk
        hei = 0.0_rk
        do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
          j = ws%nl%nbr(k)
          dw = 0.0_rk
          dw(1:dim) = ws%dwdx(:, k)
          dv = 0.0_rk
          dv(1:dim) = v(:, j) - v(:, i)
          if (cfg%pa_sph == 1) then
            rhoij = 1.0_rk/(rho(i)*rho(j))
            pi_ = p(i)
            pj_ = p(j)
          else
            rhoij = 1.0_rk
            pi_ = ws%por(i)
            pj_ = ws%por(j)
          end if
          hv = -(pi_ + pj_)*dw
          he = dot_product(dv, hv)
          if (cfg%visc) then
            if (cfg%pa_sph == 1) then
              tv = visc_force(eta(i), tau(:, i), eta(j), tau(:, j), dw)
            else
              tv = visc_force(ws%eor(i), tau(:, i), ws%eor(j), tau(:, j), dw)
            end if
            hv = hv + tv
          end if
          hv = hv*rhoij
          he = he*rhoij
          fi = fi + mass(j)*hv
          hei = hei + mass(j)*he
          acc(1:dim, j, t) = acc(1:dim, j, t) - mass(i)*hv(1:dim)
          acc(dim + 1, j, t) = acc(dim + 1, j, t) + mass(i)*he
        end do
        acc(1:dim, i, t) = acc(1:dim, i, t) + fi(1:dim)
        acc(dim + 1, i, t) = acc(dim + 1, i, t) + hei
      end do
      !$omp end do
      !$omp do schedule(static)
      do i = 1, n
        do d = 1, dim
          ws%indvxdt(d, i) = sum(acc(d, i, 1:ws%ps%nt))
        end do
        dedt(i) = ws%tdsdt(i) + 0.5_rk*sum(acc(dim + 1, i, 1:ws%ps%nt))
      end do
      !$omp end do
      !$omp end parallel
    end associate
  end subroutine int_force

  !> (S . grad W) for S = a ti + b tj, symmetric tensors stored as (xx, xy, xz, yy, yz, zz).
  pure function visc_force(a, ti, b, tj, dw) result(f)
    real(rk), intent(in) :: a, ti(6), b, tj(6), dw(3)
    real(rk) :: f(3), s(6)
    s = a*ti + b*tj
    f(1) = s(1)*dw(1) + s(2)*dw(2) + s(3)*dw(3)
    f(2) = s(2)*dw(1) + s(4)*dw(2) + s(5)*dw(3)
    f(3) = s(3)*dw(1) + s(5)*dw(2) + s(6)*dw(3)
  end function visc_force

  !> Monaghan (1992) artificial viscosity, Liu & Liu eqs. 4.62-4.66.
  subroutine art_visc(cfg, n, x, v, mass, rho, c, h, ws)
    type(fluid_config_t), intent(in) :: cfg
    integer, intent(in) :: n
    real(rk), intent(in) :: x(cfg%dim, n), v(cfg%dim, n), mass(n), rho(n), c(n), h(n)
    type(fluid_work_t), intent(inout) :: ws
    integer :: i, k, j, t, d, dim
    real(rk) :: dv(cfg%dim), dx(cfg%dim), vr, rr, mh, muv, piv, hv(cfg%dim), fi(cfg%dim), ei, eij
    dim = cfg%dim
    associate (acc => ws%ps%acc)
      !$omp parallel default(shared) private(i, k, j, t, d, dv, dx, vr, rr, mh, muv, piv, hv, fi, ei, eij)
      t = thread_id()
      acc(1:dim + 1, :, t) = 0.0_rk
      !$omp do schedule(static)
      do i = 1, n
        fi = 0.0_rk
        ei = 0.0_rk
        do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
          j = ws%nl%nbr(k)
          dv = v(:, i) - v(:, j)
          dx = x(:, i) - x(:, j)
          vr = dot_product(dv, dx)
          if (vr < 0.0_rk) then
            rr = dot_product(dx, dx)
            mh = 0.5_rk*(h(i) + h(j))
            muv = mh*vr/(rr + mh*mh*cfg%etq**2)
            piv = (cfg%beta*muv - cfg%alpha*0.5_rk*(c(i) + c(j)))*muv/(0.5_rk*(rho(i) + rho(j)))
            hv = -piv*ws%dwdx(:, k)
            eij = dot_product(dv, hv)
            fi = fi + mass(j)*hv
            ei = ei - mass(j)*eij
            acc(1:dim, j, t) = acc(1:dim, j, t) - mass(i)*hv
            acc(dim + 1, j, t) = acc(dim + 1, j, t) - mass(i)*eij
          end if
        end do
        acc(1:dim, i, t) = acc(1:dim, i, t) + fi
        acc(dim + 1, i, t) = acc(dim + 1, i, t) + ei
      end do
      !$omp end do
      !$omp do schedule(static)
      do i = 1, n
        do d = 1, dim
          ws%ardvxdt(d, i) = sum(acc(d, i, 1:ws%ps%nt))
        end do
        ws%avdudt(i) = 0.5_rk*sum(acc(dim + 1, i, 1:ws%ps%nt))
      end do
      !$omp end do
      !$omp end parallel
    end associate
  end subroutine art_visc

  !> Gravity and the book's repulsive force of virtual on real particles
  !> (Liu & Liu eq. 4.93: f = D ((r0/r)^p1 - (r0/r)^p2)/r^2 for r < r0).
  subroutine ext_force(cfg, n, x, h, itype, ws)
    type(fluid_config_t), intent(in) :: cfg
    integer, intent(in) :: n, itype(n)
    real(rk), intent(in) :: x(cfg%dim, n), h(n)
    type(fluid_work_t), intent(inout) :: ws
    integer :: i, k, j, t, d, dim
    real(rk) :: dx(cfg%dim), rr, f, fi(cfg%dim), kappa
    dim = cfg%dim
    kappa = kernel_support(cfg%skf)
    ws%exdvxdt = 0.0_rk
    if (cfg%gravity /= 0.0_rk) then
      do i = 1, n
        ws%exdvxdt(dim, i) = -cfg%gravity
      end do
    end if
    if (.not. cfg%wall_force) return
    associate (acc => ws%ps%acc)
      !$omp parallel default(shared) private(i, k, j, t, d, dx, rr, f, fi)
      t = thread_id()
      acc(1:dim, :, t) = 0.0_rk
      !$omp do schedule(static)
      do i = 1, n
        fi = 0.0_rk
        do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
          j = ws%nl%nbr(k)
          if ((itype(i) > 0) .eqv. (itype(j) > 0)) cycle
          if (ws%vl%skin > 0.0_rk) then
            if (.not. pair_within(dim, x(:, i), x(:, j), h(i), h(j), kappa)) cycle
          end if
          dx = x(:, i) - x(:, j)
          rr = sqrt(dot_product(dx, dx))
          if (rr < cfg%wall_r0) then
            f = ((cfg%wall_r0/rr)**cfg%wall_p1 - (cfg%wall_r0/rr)**cfg%wall_p2)/rr**2
            if (itype(i) > 0) then
              fi = fi + cfg%wall_d*dx*f
            else
              acc(1:dim, j, t) = acc(1:dim, j, t) - cfg%wall_d*dx*f
            end if
          end if
        end do
        acc(1:dim, i, t) = acc(1:dim, i, t) + fi
      end do
      !$omp end do
      !$omp do schedule(static)
      do i = 1, n
        do d = 1, dim
          ws%exdvxdt(d, i) = ws%exdvxdt(d, i) + sum(acc(d, i, 1:ws%ps%nt))
        end do
      end do
      !$omp end do
      !$omp end parallel
    end associate
  end subroutine ext_force

  !> Velocity divergence sum_j m_j/rho_j (v_j - v_i).grad_i W_ij into ws%vcc.
  subroutine div_velocity(cfg, n, mass, v, rho, ws)
    type(fluid_config_t), intent(in) :: cfg
    integer, intent(in) :: n
    real(rk), intent(in) :: mass(n), v(cfg%dim, n), rho(n)
    type(fluid_work_t), intent(inout) :: ws
    integer :: i, k, j, t
    real(rk) :: si, hv
    associate (acc => ws%ps%acc)
      !$omp parallel default(shared) private(i, k, j, t, si, hv)
      t = thread_id()
      acc(1, :, t) = 0.0_rk
      !$omp do schedule(static)
      do i = 1, n
        si = 0.0_rk
        do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
          j = ws%nl%nbr(k)
          hv = dot_product(v(:, j) - v(:, i), ws%dwdx(:, k))
          si = si + mass(j)*hv/rho(j)
          acc(1, j, t) = acc(1, j, t) + mass(i)*hv/rho(i)
        end do
        acc(1, i, t) = acc(1, i, t) + si
      end do
      !$omp end do
      !$omp do schedule(static)
      do i = 1, n
        ws%vcc(i) = sum(acc(1, i, 1:ws%ps%nt))
      end do
      !$omp end do
      !$omp end parallel
    end associate
  end subroutine div_velocity

  !> Smoothing-length update of the real particles (book's h_upgrade).
  subroutine h_update(cfg, dt, n, mass, v, rho, itype, h, ws)
    type(fluid_config_t), intent(in) :: cfg
    real(rk), intent(in) :: dt
    integer, intent(in) :: n, itype(n)
    real(rk), intent(in) :: mass(n), v(cfg%dim, n), rho(n)
    real(rk), intent(inout) :: h(n)
    type(fluid_work_t), intent(inout) :: ws
    integer :: i
    real(rk) :: dh
    if (cfg%sle == 2) then
      call div_velocity(cfg, n, mass, v, rho, ws)
      do i = 1, n
        if (itype(i) <= 0) cycle
        dh = h(i)/cfg%dim*ws%vcc(i)
        h(i) = h(i) + dt*dh
        if (h(i) <= 0.0_rk) h(i) = h(i) - dt*dh
      end do
    else if (cfg%sle == 1) then
      do i = 1, n
        if (itype(i) > 0) h(i) = cfg%sle_fac*(mass(i)/rho(i))**(1.0_rk/cfg%dim)
      end do
    end if
  end subroutine h_update

  !> Artificial heat (Fulk 1994; Liu & Liu eq. 4.74).
  subroutine art_heat(cfg, n, x, v, mass, rho, u, c, h, ws)
    type(fluid_config_t), intent(in) :: cfg
    integer, intent(in) :: n
    real(rk), intent(in) :: x(cfg%dim, n), v(cfg%dim, n), mass(n), rho(n), u(n), c(n), h(n)
    type(fluid_work_t), intent(inout) :: ws
    integer :: i, k, j, t
    real(rk) :: dx(cfg%dim), rr, rdwdx, mh, mrho, mui, muj, hh, ei
    call div_velocity(cfg, n, mass, v, rho, ws)
    associate (acc => ws%ps%acc, vcc => ws%vcc)
      !$omp parallel default(shared) private(i, k, j, t, dx, rr, rdwdx, mh, mrho, mui, muj, hh, ei)
      t = thread_id()
      acc(1, :, t) = 0.0_rk
      !$omp do schedule(static)
      do i = 1, n
        ei = 0.0_rk
        mui = cfg%heat_g1*h(i)*c(i) + cfg%heat_g2*h(i)**2*(abs(vcc(i)) - vcc(i))
        do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
          j = ws%nl%nbr(k)
          mh = 0.5_rk*(h(i) + h(j))
          mrho = 0.5_rk*(rho(i) + rho(j))
          dx = x(:, i) - x(:, j)
          rr = dot_product(dx, dx)
          rdwdx = dot_product(dx, ws%dwdx(:, k))
          muj = cfg%heat_g1*h(j)*c(j) + cfg%heat_g2*h(j)**2*(abs(vcc(j)) - vcc(j))
          hh = 0.5_rk*(mui + muj)/(mrho*(rr + 0.01_rk*mh**2))*rdwdx
          ei = ei + mass(j)*hh*(u(i) - u(j))
          acc(1, j, t) = acc(1, j, t) + mass(i)*hh*(u(j) - u(i))
        end do
        acc(1, i, t) = acc(1, i, t) + ei
      end do
      !$omp end do
      !$omp do schedule(static)
      do i = 1, n
        ws%ahdudt(i) = 2.0_rk*sum(acc(1, i, 1:ws%ps%nt))
      end do
      !$omp end do
      !$omp end parallel
    end associate
  end subroutine art_heat

  !> XSPH average velocity (Monaghan 1992; Liu & Liu eq. 4.92).
  subroutine av_vel(cfg, n, mass, v, rho, av, ws)
    type(fluid_config_t), intent(in) :: cfg
    integer, intent(in) :: n
    real(rk), intent(in) :: mass(n), v(cfg%dim, n), rho(n)
    real(rk), intent(out) :: av(cfg%dim, n)
    type(fluid_work_t), intent(inout) :: ws
    integer :: i, k, j, t, d, dim
    real(rk) :: dv(cfg%dim), fi(cfg%dim), q
    dim = cfg%dim
    associate (acc => ws%ps%acc)
      !$omp parallel default(shared) private(i, k, j, t, d, dv, fi, q)
      t = thread_id()
      acc(1:dim, :, t) = 0.0_rk
      !$omp do schedule(static)
      do i = 1, n
        fi = 0.0_rk
        do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
          j = ws%nl%nbr(k)
          dv = v(:, i) - v(:, j)
          q = 2.0_rk*ws%w(k)/(rho(i) + rho(j))
          fi = fi - mass(j)*dv*q
          acc(1:dim, j, t) = acc(1:dim, j, t) + mass(i)*dv*q
        end do
        acc(1:dim, i, t) = acc(1:dim, i, t) + fi
      end do
      !$omp end do
      !$omp do schedule(static)
      do i = 1, n
        do d = 1, dim
          av(d, i) = cfg%xsph_eps*sum(acc(d, i, 1:ws%ps%nt))
        end do
      end do
      !$omp end do
      !$omp end parallel
    end associate
  end subroutine av_vel
end module sph_fluid
