!> Pair sums of a total-Lagrangian SPH body (erosion_verification.tlsph): the
!> particles' neighbours and kernel gradients are those of the reference
!> configuration, fixed for the run, so each sum is one pass over a fixed
!> half pair list (i, j), adding to both ends. The loops are serial, in the
!> list's order: the sums are the same on every run and thread count.
module sph_tlsph
  use sph_kinds, only: rk
  use sph_eos, only: eos_mie_gruneisen
  use sph_strength, only: von_mises, jc_return, JC_RATE_GIVEN, JC_RATE_OWN
  use sph_damage, only: jc_damage_increment
  implicit none
  private
  public :: tl_gradient_sum, tl_forces, tl_hourglass, tl_step_forces, tl_step_update
  public :: TL_NMAT, TL_RATE_PLASTIC, TL_RATE_IMPLICIT, TL_RATE_TOTAL

  !> The material constants of tl_step_update, in this order: rho0, C0, S, Gamma0, G, the
  !> Johnson-Cook A, B, n, C, m, T_ref, T_melt, the reference rate, D1..D5, the Taylor-Quinney
  !> fraction, c_v, and the bulk viscosity's Q1 and Q2.
  integer, parameter :: TL_NMAT = 22
  !> The strain rate of the flow stress's rate factor: the previous step's plastic rate, that of
  !> the step's own plastic increment (radial_return_rate), or the deviatoric strain rate.
  integer, parameter :: TL_RATE_PLASTIC = 1, TL_RATE_IMPLICIT = 2, TL_RATE_TOTAL = 3

contains

  !> out(:, :, i) = sum_j V_j (q_j - q_i) (x) g_ij for a field q(2, n) and
  !> g(:, k) = grad_j W(|X_j - X_i|) of pair k; the pair adds V_j dq (x) g to i
  !> and V_i dq (x) g to j (dq and g both change sign from j's side).
  pure subroutine tl_gradient_sum(n, npairs, pi, pj, q, g, vol, out)
    integer, intent(in) :: n, npairs, pi(npairs), pj(npairs)
    real(rk), intent(in) :: q(2, n), g(2, npairs), vol(n)
    real(rk), intent(out) :: out(2, 2, n)
    integer :: k, i, j, a, b
    real(rk) :: t(2, 2), dq(2)
    out = 0.0_rk
    do k = 1, npairs
      i = pi(k)
      j = pj(k)
      dq = q(:, j) - q(:, i)
      do b = 1, 2
        do a = 1, 2
          t(a, b) = dq(a)*g(b, k)
        end do
      end do
      out(:, :, i) = out(:, :, i) + vol(j)*t
      out(:, :, j) = out(:, :, j) + vol(i)*t
    end do
  end subroutine tl_gradient_sum

  !> The internal forces f(2, n) of bmat(:, :, i) = P_i L_i^-T (P the first
  !> Piola-Kirchhoff stress, L the kernel correction): pair k adds
  !> V_i V_j (B_i + B_j) g to i and its opposite to j.
  pure subroutine tl_forces(n, npairs, pi, pj, g, vol, bmat, f)
    integer, intent(in) :: n, npairs, pi(npairs), pj(npairs)
    real(rk), intent(in) :: g(2, npairs), vol(n), bmat(2, 2, n)
    real(rk), intent(out) :: f(2, n)
    integer :: k, i, j
    real(rk) :: fk(2), bs(2, 2)
    f = 0.0_rk
    do k = 1, npairs
      i = pi(k)
      j = pj(k)
      bs = bmat(:, :, i) + bmat(:, :, j)
      fk = vol(i)*vol(j)*matmul(bs, g(:, k))
      f(:, i) = f(:, i) + fk
      f(:, j) = f(:, j) - fk
    end do
  end subroutine tl_forces

  !> The hourglass penalty f(2, n) on a field u(2, n) with gradients ugrad(2, 2, n):
  !> for pair k with reference separation dx0(:, k), delta = [(G_i + G_j) dx0 / 2 -
  !> (u_j - u_i)] . e, e the pair's current direction (from the positions x); i gets
  !> -coef(k) delta e and j the opposite. With u = x and G = F it is a stiffness on the
  !> part of the pair's separation that F does not predict, with u = v and G = dF/dt a
  !> damping of its rate. work: the sum over the pairs of coef delta^2 / 2.
  pure subroutine tl_hourglass(n, npairs, pi, pj, x, u, ugrad, dx0, coef, f, work)
    integer, intent(in) :: n, npairs, pi(npairs), pj(npairs)
    real(rk), intent(in) :: x(2, n), u(2, n), ugrad(2, 2, n), dx0(2, npairs), coef(npairs)
    real(rk), intent(out) :: f(2, n), work
    integer :: k, i, j
    real(rk) :: dx(2), r, e(2), pred(2), delta, fk(2)
    f = 0.0_rk
    work = 0.0_rk
    do k = 1, npairs
      i = pi(k)
      j = pj(k)
      dx = x(:, j) - x(:, i)
      r = sqrt(dx(1)**2 + dx(2)**2)
      if (.not. r > 0.0_rk) cycle
      e = dx/r
      pred = 0.5_rk*matmul(ugrad(:, :, i) + ugrad(:, :, j), dx0(:, k))
      delta = dot_product(pred - (u(:, j) - u(:, i)), e)
      fk = -coef(k)*delta*e
      f(:, i) = f(:, i) + fk
      f(:, j) = f(:, j) - fk
      work = work + 0.5_rk*coef(k)*delta*delta
    end do
  end subroutine tl_hourglass

  !> The first half of one step of the bar (erosion_verification.tlsph, backend "fused"): the
  !> internal forces fint of the particles' stresses (deviator tau(i, 1:4) = xx, yy, xy, zz,
  !> pressure p and bulk viscosity q) at deformation gradients fmat, through P = J sigma F^-T
  !> and B = P L^-T (linv = L^-1), and the hourglass control fhg: the stiffness cstiff on the
  !> positions x with F, and with damped the damping cdamp on the velocities v with fdot (the
  !> terms of tl_forces and tl_hourglass); energy: the stiffness's sum of coef delta^2 / 2.
  !> Threaded: each pair's terms are computed once, into the work arrays tk, hk, wk, and each
  !> particle sums its own from the list ptr, ent (tl_gather), in the list's order, so the sums
  !> are the same on every thread count. bmat, tk, hk, wk: the caller's work arrays (memory
  !> that stays mapped from step to step: fresh memory on every call cost more than the sums).
  subroutine tl_step_forces(n, npairs, pi, pj, ptr, ent, g, vol, dx0, x, v, fmat, fdot, linv, tau, p, q, cstiff, &
                            cdamp, damped, fint, fhg, energy, bmat, tk, hk, wk)
    integer, intent(in) :: n, npairs, pi(npairs), pj(npairs), ptr(n + 1), ent(2*npairs)
    real(rk), intent(in) :: g(2, npairs), vol(n), dx0(2, npairs), x(2, n), v(2, n)
    real(rk), intent(in) :: fmat(2, 2, n), fdot(2, 2, n), linv(2, 2, n), tau(n, 4), p(n), q(n)
    real(rk), intent(in) :: cstiff(npairs), cdamp(npairs)
    logical, intent(in) :: damped
    real(rk), intent(out) :: fint(2, n), fhg(2, n), energy
    real(rk), intent(inout) :: bmat(2, 2, n), tk(2, npairs), hk(2, npairs), wk(npairs)
    real(rk) :: s11, s22, s12, pk(2, 2), adj(2, 2), dx(2), r, e(2), pred(2), delta, dl
    integer :: i, j, k
    !$omp parallel default(shared) private(i, j, k, s11, s22, s12, pk, adj, dx, r, e, pred, delta, dl)
    !$omp do schedule(static)
    do i = 1, n
      s11 = tau(i, 1) - p(i) - q(i)
      s22 = tau(i, 2) - p(i) - q(i)
      s12 = tau(i, 3)
      ! J F^-T is the cofactor matrix of F
      adj(1, 1) = fmat(2, 2, i)
      adj(1, 2) = -fmat(2, 1, i)
      adj(2, 1) = -fmat(1, 2, i)
      adj(2, 2) = fmat(1, 1, i)
      pk(1, :) = s11*adj(1, :) + s12*adj(2, :)
      pk(2, :) = s12*adj(1, :) + s22*adj(2, :)
      bmat(:, :, i) = matmul(pk, transpose(linv(:, :, i)))
    end do
    !$omp end do
    !$omp do schedule(static)
    do k = 1, npairs
      i = pi(k)
      j = pj(k)
      tk(:, k) = vol(i)*vol(j)*matmul(bmat(:, :, i) + bmat(:, :, j), g(:, k))
      hk(:, k) = 0.0_rk
      wk(k) = 0.0_rk
      dx = x(:, j) - x(:, i)
      r = sqrt(dx(1)**2 + dx(2)**2)
      if (.not. r > 0.0_rk) cycle
      e = dx/r
      pred = 0.5_rk*matmul(fmat(:, :, i) + fmat(:, :, j), dx0(:, k))
      delta = dot_product(pred - dx, e)
      hk(:, k) = -cstiff(k)*delta*e
      wk(k) = 0.5_rk*cstiff(k)*delta*delta
      if (damped) then
        pred = 0.5_rk*matmul(fdot(:, :, i) + fdot(:, :, j), dx0(:, k))
        dl = dot_product(pred - (v(:, j) - v(:, i)), e)
        hk(:, k) = hk(:, k) - cdamp(k)*dl*e
      end if
    end do
    !$omp end do
    !$omp end parallel
    call tl_gather(n, npairs, ptr, ent, tk, fint)
    call tl_gather(n, npairs, ptr, ent, hk, fhg)
    energy = sum(wk)
  end subroutine tl_step_forces

  !> f(:, i) = the sum over particle i's entries of the list (ptr, ent: ent(ptr(i):ptr(i+1)-1) =
  !> +k where i is pair k's first particle, -k where it is its second) of tk(:, k), or -tk(:, k).
  subroutine tl_gather(n, npairs, ptr, ent, tk, f)
    integer, intent(in) :: n, npairs, ptr(n + 1), ent(2*npairs)
    real(rk), intent(in) :: tk(2, npairs)
    real(rk), intent(out) :: f(2, n)
    integer :: i, l, k
    real(rk) :: s(2)
    !$omp parallel do default(shared) private(i, l, k, s) schedule(static)
    do i = 1, n
      s = 0.0_rk
      do l = ptr(i), ptr(i + 1) - 1
        k = ent(l)
        if (k > 0) then
          s = s + tk(:, k)
        else
          s = s - tk(:, -k)
        end if
      end do
      f(:, i) = s
    end do
    !$omp end parallel do
  end subroutine tl_gather

  !> The second half of one step of the bar, at the step's end velocities v: fdot = (sum_j V_j
  !> (v_j - v_i) (x) g_ij) L^-1, the velocity gradient of the half step fdot (F + dt fdot / 2)^-1,
  !> the Jaumann rate of the deviator and the radial return (rate_law: TL_RATE_*), F to F + dt
  !> fdot; then, unless a particle not failed has det F <= 0 (inverted = 1, and nothing more is
  !> updated), at the density rho0 / |det F| the energy, the Mie-Grueneisen pressure, with damage
  !> the Johnson-Cook damage and failure (a failed particle: no deviator, p >= 0), the heating, the
  !> bulk viscosity on the length spacing sqrt|det F|, and the plastic-history weights of the
  !> triaxiality, rate and temperature. c2: the bulk sound speed squared. The same law, step for
  !> step, as erosion_verification.febar.MaterialPoints. Threaded over the particles (the
  !> gradient sum over each particle's entries of the list ptr, ent, in its order): the same on
  !> every thread count. lv, deps, sy, jac: the caller's work arrays.
  subroutine tl_step_update(n, npairs, pi, pj, ptr, ent, g, vol, v, linv, dt, spacing, mat, rate_law, damage, &
                            fmat, fdot, tau, p, q, e, eps_p, rate, temp, dmg, failed, w_eta, w_rate, w_temp, rho, c2, &
                            inverted, lv, deps, sy, jac)
    integer, intent(in) :: n, npairs, pi(npairs), pj(npairs), ptr(n + 1), ent(2*npairs), rate_law
    real(rk), intent(in) :: g(2, npairs), vol(n), v(2, n), linv(2, 2, n), dt, spacing, mat(TL_NMAT)
    logical, intent(in) :: damage
    real(rk), intent(inout) :: fmat(2, 2, n), fdot(2, 2, n), tau(n, 4), p(n), q(n), e(n), eps_p(n), rate(n)
    real(rk), intent(inout) :: temp(n), dmg(n), w_eta(n), w_rate(n), w_temp(n), rho(n), c2(n)
    integer, intent(inout) :: failed(n)
    integer, intent(out) :: inverted
    real(rk), intent(inout) :: lv(2, 2, n), deps(n), sy(n), jac(n)
    real(rk) :: h(2, 2), hinv(2, 2), det, gm, l11, l22, d12, w12, tr, tr3, flow_rate, pn, c, vmr, eta, lch
    real(rk) :: s(2, 2), dq(2)
    integer :: i, l, k, j, inv
    gm = mat(5)
    inv = 0
    !$omp parallel default(shared) private(i, l, k, j, s, dq, h, hinv, det, l11, l22, d12, w12, tr, tr3, &
    !$omp   flow_rate, pn, c, vmr, eta, lch)
    !$omp do schedule(static) reduction(max: inv)
    do i = 1, n
      ! the gradient sum of v at i, over i's entries of the list in its order (tl_gradient_sum's terms)
      s = 0.0_rk
      do l = ptr(i), ptr(i + 1) - 1
        k = abs(ent(l))
        j = merge(pj(k), pi(k), ent(l) > 0)  ! the pair's other particle
        dq = v(:, pj(k)) - v(:, pi(k))
        s(:, 1) = s(:, 1) + vol(j)*dq*g(1, k)
        s(:, 2) = s(:, 2) + vol(j)*dq*g(2, k)
      end do
      fdot(:, :, i) = matmul(s, linv(:, :, i))
      h = fmat(:, :, i) + 0.5_rk*dt*fdot(:, :, i)
      det = h(1, 1)*h(2, 2) - h(1, 2)*h(2, 1)
      hinv(1, 1) = h(2, 2)/det
      hinv(2, 2) = h(1, 1)/det
      hinv(1, 2) = -h(1, 2)/det
      hinv(2, 1) = -h(2, 1)/det
      lv(:, :, i) = matmul(fdot(:, :, i), hinv)
      l11 = lv(1, 1, i)
      l22 = lv(2, 2, i)
      d12 = 0.5_rk*(lv(1, 2, i) + lv(2, 1, i))
      w12 = 0.5_rk*(lv(1, 2, i) - lv(2, 1, i))
      tr3 = (l11 + l22)/3.0_rk
      ! the Jaumann rate, with the rates of the deviator at the step's start
      h(1, 1) = 2.0_rk*gm*(l11 - tr3) + 2.0_rk*w12*tau(i, 3)
      h(2, 2) = 2.0_rk*gm*(l22 - tr3) - 2.0_rk*w12*tau(i, 3)
      h(1, 2) = 2.0_rk*gm*d12 + w12*(tau(i, 2) - tau(i, 1))
      tau(i, 1) = tau(i, 1) + dt*h(1, 1)
      tau(i, 2) = tau(i, 2) + dt*h(2, 2)
      tau(i, 3) = tau(i, 3) + dt*h(1, 2)
      tau(i, 4) = tau(i, 4) + dt*(-2.0_rk*gm*tr3)
      ! the Johnson-Cook return of the product's material point (sph_strength's jc_return)
      if (rate_law == TL_RATE_TOTAL) then
        flow_rate = sqrt(2.0_rk/3.0_rk*((l11 - tr3)**2 + (l22 - tr3)**2 + tr3**2 + 2.0_rk*d12**2))
      else
        flow_rate = rate(i)
      end if
      call jc_return(tau(i, 1), tau(i, 2), tau(i, 3), tau(i, 4), eps_p(i), flow_rate, temp(i), dt, gm, mat(6:13), &
                     merge(JC_RATE_OWN, JC_RATE_GIVEN, rate_law == TL_RATE_IMPLICIT), deps(i), sy(i))
      if (failed(i) /= 0) then
        deps(i) = 0.0_rk
        tau(i, :) = 0.0_rk
      end if
      eps_p(i) = eps_p(i) + deps(i)
      rate(i) = deps(i)/dt
      fmat(:, :, i) = fmat(:, :, i) + dt*fdot(:, :, i)
      jac(i) = fmat(1, 1, i)*fmat(2, 2, i) - fmat(1, 2, i)*fmat(2, 1, i)
      if (.not. jac(i) > 0.0_rk .and. failed(i) == 0) inv = 1
    end do
    !$omp end do
    !$omp end parallel
    inverted = inv
    if (inverted /= 0) return
    !$omp parallel do default(shared) private(i, l11, l22, d12, tr, pn, c, vmr, eta, lch) schedule(static)
    do i = 1, n
      rho(i) = mat(1)/abs(jac(i))
      lch = spacing*sqrt(abs(jac(i)))
      l11 = lv(1, 1, i)
      l22 = lv(2, 2, i)
      d12 = 0.5_rk*(lv(1, 2, i) + lv(2, 1, i))
      tr = l11 + l22
      e(i) = e(i) + dt/rho(i)*(tau(i, 1)*l11 + tau(i, 2)*l22 + 2.0_rk*tau(i, 3)*d12 - (p(i) + q(i))*tr)
      call eos_mie_gruneisen(rho(i), e(i), mat(1), mat(2), mat(3), mat(4), pn, c)
      c2(i) = c*c
      vmr = von_mises(tau(i, 1), tau(i, 2), tau(i, 3), tau(i, 4))
      eta = 0.0_rk
      if (vmr > 0.0_rk) eta = -pn/vmr
      if (damage) then
        dmg(i) = dmg(i) + jc_damage_increment(deps(i), pn, vmr, rate(i), temp(i), mat(14), mat(15), mat(16), &
                                              mat(17), mat(18), mat(11), mat(12), mat(13))
        if (failed(i) == 0 .and. dmg(i) >= 1.0_rk) then
          dmg(i) = 1.0_rk
          tau(i, :) = 0.0_rk
          failed(i) = 1
        end if
      end if
      p(i) = pn
      if (failed(i) /= 0) p(i) = max(pn, 0.0_rk)
      temp(i) = temp(i) + mat(19)*sy(i)*deps(i)/(rho(i)*mat(20))
      q(i) = 0.0_rk
      if (tr < 0.0_rk) q(i) = rho(i)*lch*(mat(21)*lch*tr*tr - mat(22)*c*tr)
      w_eta(i) = w_eta(i) + eta*deps(i)
      w_rate(i) = w_rate(i) + rate(i)*deps(i)
      w_temp(i) = w_temp(i) + temp(i)*deps(i)
    end do
    !$omp end parallel do
  end subroutine tl_step_update

end module sph_tlsph
