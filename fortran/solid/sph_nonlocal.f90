!> Nonlocal (implicit-gradient) Johnson-Cook damage: the damage grows with the
!> nonlocal plastic strain e_bar instead of the node's own, so that the width
!> of a failing band is set by a material length l and not by the node spacing.
!>
!> e_bar solves the implicit-gradient equation of Peerlings, de Borst,
!> Brekelmans & de Vree (Int. J. Numer. Meth. Eng. 39 (1996) 3391-3403):
!>   e_bar - l^2 lap(e_bar) = eps_p,
!> with the natural boundary condition grad(e_bar) . n = 0 at free surfaces.
!> Its Green's function in 1D is exp(-|x|/l)/(2 l): e_bar is eps_p averaged over
!> a few l. The Laplacian is Brookshaw's (Proc. ASA 6 (1985) 207) over the pairs
!> of the solid's list, with the pair's kernel gradient grad_i W = kw(1) (x_i - x_j):
!>   lap(e)_i = sum_j a_ij (e_j - e_i),  a_ij = 2 V_j max(-kw(1), 0)
!> (V_j = m_j/rho_j); a pair only exists between nodes of the body, so nothing
!> flows across a free surface (the natural condition, built in). l may be larger
!> than the kernel's support: the equation couples neighbours only, and the
!> length enters through its coefficient l^2.
!>
!> The solve: NL_SWEEPS Jacobi sweeps per step, warm-started from the last
!> step's e_bar,
!>   e_bar_i <- (eps_p_i + l^2 sum_j a_ij e_bar_j) / (1 + l^2 sum_j a_ij).
!> Jacobi is a contraction here (a_ij >= 0: the diagonal dominates), and as
!> eps_p changes little in one step, the sweeps follow it with a lag of about
!> (1 + l^2 sum_j a_ij)/NL_SWEEPS steps (docs/model.md gives the numbers).
!>
!> The damage (sph_damage) then takes the step's increment of e_bar in place of
!> the plastic increment: dD = max(e_bar_new - e_bar_old, 0) / eps_f, eps_f at
!> the node's own triaxiality, rate and temperature (as the local law); a node
!> reaching D = 1 fails as before (D = 1, tau = 0). Only the stress state of
!> the failing nodes changes: positions, velocities and masses are not touched.
!> The pair sums go by the solid's fixed blocks (sph_solid, window_sum): the same
!> for any thread count.
module sph_nonlocal
  use sph_kinds, only: rk
  use sph_solid, only: solid_config_t, solid_work_t, window_sum
  use sph_strength, only: von_mises
  use sph_damage, only: jc_damage_increment
  implicit none
  private
  public :: nonlocal_damage, nonlocal_sweeps, NL_SWEEPS

  integer, parameter :: NL_SWEEPS = 4  !< Jacobi sweeps per step

contains

  !> After the step's plastic correction: e_bar (enl) to the new eps_p by NL_SWEEPS sweeps, and
  !> the damage of each intact node from its increment of e_bar (a node reaching D = 1: D = 1, tau = 0).
  subroutine nonlocal_damage(cfg, n, ws, eps_p, p, eps_rate, temp, tau, dmg, enl)
    type(solid_config_t), intent(in) :: cfg
    integer, intent(in) :: n
    type(solid_work_t), intent(inout) :: ws
    real(rk), intent(in) :: eps_p(n), p(n), eps_rate(n), temp(n)
    real(rk), intent(inout) :: tau(4, n), dmg(n), enl(n)
    real(rk), allocatable :: old(:)
    real(rk) :: dd
    integer :: i
    allocate (old(n))
    old = enl
    call nonlocal_sweeps(n, ws, cfg%damage_length, eps_p, NL_SWEEPS, enl)
    !$omp parallel do default(shared) private(i, dd) schedule(static)
    do i = 1, n
      if (dmg(i) >= 1.0_rk) cycle
      dd = jc_damage_increment(enl(i) - old(i), p(i), von_mises(tau(1, i), tau(2, i), tau(3, i), tau(4, i)), &
                               eps_rate(i), temp(i), cfg%jc_d1, cfg%jc_d2, cfg%jc_d3, cfg%jc_d4, cfg%jc_d5, &
                               cfg%t_ref, cfg%t_melt, cfg%eps_rate_0)
      dmg(i) = dmg(i) + dd
      if (dmg(i) >= 1.0_rk) then
        dmg(i) = 1.0_rk
        tau(:, i) = 0.0_rk
      end if
    end do
    !$omp end parallel do
  end subroutine nonlocal_damage

  !> nsweeps Jacobi sweeps of e - l^2 lap(e) = src from e (in: the start, out: the result), over the
  !> pairs and kernel gradients of the last solid_rates (ws%kw, ws%vol); the pool of the pair sums
  !> is free between the energy rate and the next rates.
  subroutine nonlocal_sweeps(n, ws, length, src, nsweeps, e)
    integer, intent(in) :: n, nsweeps
    type(solid_work_t), intent(inout) :: ws
    real(rk), intent(in) :: length, src(n)
    real(rk), intent(inout) :: e(n)
    real(rk) :: l2, s2(2)
    integer :: it, b, bi, i
    l2 = length*length
    !$omp parallel default(shared) private(it, b, bi, i, s2)
    do it = 1, nsweeps
      !$omp do schedule(static)
      do b = 1, ws%nblk
        call sweep_block(ws%blo(b), ws%bhi(b), ws%bjmax(b), n, ws%vol, e, ws%nl%start, ws%nl%nbr, ws%kw, &
                         ws%pool(2*ws%boff(b) + 1:2*ws%boff(b + 1)))
      end do
      !$omp end do
      !$omp do schedule(static)
      do bi = 1, ws%nblk
        do i = ws%blo(bi), ws%bhi(bi)
          call window_sum(ws, bi, i, 2, s2)
          e(i) = (src(i) + l2*s2(1))/(1.0_rk + l2*s2(2))
        end do
      end do
      !$omp end do
    end do
    !$omp end parallel
  end subroutine nonlocal_sweeps

  !> The sums of the particles ilo..ihi of one block (and of their j) into its window:
  !> (1) sum_j a_ij e_j and (2) sum_j a_ij, a_ij = 2 V_j max(-kw(1), 0) (a_ji with V_i).
  subroutine sweep_block(ilo, ihi, jhi, n, vol, e, start, nbr, kw, win)
    integer, intent(in) :: ilo, ihi, jhi, n
    real(rk), intent(in) :: vol(n), e(n)
    integer, intent(in) :: start(n + 1), nbr(*)
    real(rk), intent(in) :: kw(2, *)
    real(rk), intent(out) :: win(2, ilo:jhi)
    integer :: i, j, k
    real(rk) :: g, si(2)
    win = 0.0_rk
    do i = ilo, ihi
      si = 0.0_rk
      do k = start(i), start(i + 1) - 1
        j = nbr(k)
        g = 2.0_rk*max(-kw(1, k), 0.0_rk)
        si(1) = si(1) + vol(j)*g*e(j)
        si(2) = si(2) + vol(j)*g
        win(1, j) = win(1, j) + vol(i)*g*e(i)
        win(2, j) = win(2, j) + vol(i)*g
      end do
      win(:, i) = win(:, i) + si
    end do
  end subroutine sweep_block

end module sph_nonlocal
