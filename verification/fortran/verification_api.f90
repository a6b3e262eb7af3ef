!> The f2py routines of erosion_verification._core: the total-Lagrangian SPH step of the
!> notched-bar check (sph_tlsph, this folder) and the product's Johnson-Cook material point
!> (fortran/material) for the finite-element bar of erosion_verification.febar. Linked with the
!> product's core library: the material laws are the product's compiled routines. Each routine
!> returns a status code and a message (ierr, errmsg) and never stops the process.

!> The pair sums of a total-Lagrangian SPH body (sph_tlsph; erosion_verification.tlsph):
!> which = 1: out(:, :, i) = sum_j V_j (x_j - x_i) (x) g_ij (the gradient sum of the field x);
!> which = 2: f(2, n), the forces of bmat(:, :, i) = P_i L_i^-T;
!> which = 3: f(2, n), the hourglass penalty on the field u with gradients bmat, at positions x,
!> with the reference separations dq and the pair coefficients coef; work: sum coef delta^2 / 2.
!> Pairs (pi, pj) are 1-based, each once.
subroutine api_tl_pairs(which, n, npairs, pi, pj, dq, g, vol, x, u, bmat, coef, out, f, work, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_tlsph, only: tl_gradient_sum, tl_forces, tl_hourglass
  implicit none
  integer, intent(in) :: which, n, npairs, pi(npairs), pj(npairs)
  real(c_double), intent(in) :: dq(2, npairs), g(2, npairs), vol(n), x(2, n), u(2, n), bmat(2, 2, n)
  real(c_double), intent(in) :: coef(npairs)
  real(c_double), intent(out) :: out(2, 2, n), f(2, n), work
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  !f2py threadsafe
  ierr = 0
  errmsg = ''
  out = 0.0_c_double
  f = 0.0_c_double
  work = 0.0_c_double
  call tl_check_pair_indices(n, npairs, pi, pj, ierr, errmsg)
  if (ierr /= 0) return
  select case (which)
  case (1)
    call tl_gradient_sum(n, npairs, pi, pj, x, g, vol, out)
  case (2)
    call tl_forces(n, npairs, pi, pj, g, vol, bmat, f)
  case (3)
    call tl_hourglass(n, npairs, pi, pj, x, u, bmat, dq, coef, f, work)
  case default
    ierr = 1
    errmsg = 'tl pairs: which must be 1 (gradient sum), 2 (forces) or 3 (hourglass)'
  end select
end subroutine api_tl_pairs

!> The fused step of a total-Lagrangian SPH bar (sph_tlsph; erosion_verification.tlsph, backend
!> "fused"), first half: the internal forces fint and the hourglass control fhg (and its
!> stiffness's energy) of the particles' stresses at the deformation gradients fmat. bmat, tk,
!> hk, wk: work arrays, kept by the caller from step to step.
subroutine api_tl_step_forces(n, npairs, pi, pj, ptr, ent, g, vol, dx0, x, v, fmat, fdot, linv, tau, p, q, cstiff, &
                              cdamp, damped, fint, fhg, energy, bmat, tk, hk, wk, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_tlsph, only: tl_step_forces
  implicit none
  integer, intent(in) :: n, npairs, pi(npairs), pj(npairs), ptr(n + 1), ent(2*npairs), damped
  real(c_double), intent(in) :: g(2, npairs), vol(n), dx0(2, npairs), x(2, n), v(2, n)
  real(c_double), intent(in) :: fmat(2, 2, n), fdot(2, 2, n), linv(2, 2, n), tau(n, 4), p(n), q(n)
  real(c_double), intent(in) :: cstiff(npairs), cdamp(npairs)
  real(c_double), intent(out) :: fint(2, n), fhg(2, n), energy
  real(c_double), intent(inout) :: bmat(2, 2, n), tk(2, npairs), hk(2, npairs), wk(npairs)
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  !f2py threadsafe
  fint = 0.0_c_double
  fhg = 0.0_c_double
  energy = 0.0_c_double
  call tl_check_pairs(n, npairs, pi, pj, ptr, ent, ierr, errmsg)
  if (ierr /= 0) return
  call tl_step_forces(n, npairs, pi, pj, ptr, ent, g, vol, dx0, x, v, fmat, fdot, linv, tau, p, q, cstiff, cdamp, &
                      damped /= 0, fint, fhg, energy, bmat, tk, hk, wk)
end subroutine api_tl_step_forces

!> The fused step's second half: at the step's end velocities v, dF/dt (fdot), the material
!> update of every particle and F to the step's end, all in place; inverted = 1 where a particle
!> not failed has det F <= 0 (then only fdot, F, the deviator and the plastic strain have been
!> updated). mat: sph_tlsph's TL_NMAT constants; rate_law 1 (the previous step's plastic
!> rate), 2 (the step's own), 3 (the deviatoric strain rate); damage 0 or 1; failed 0 or 1;
!> lv, deps, sy, jac: work arrays.
subroutine api_tl_step_update(n, npairs, nmat, pi, pj, ptr, ent, g, vol, v, linv, dt, spacing, mat, rate_law, &
                              damage, fmat, fdot, tau, p, q, e, eps_p, rate, temp, dmg, failed, w_eta, w_rate, w_temp, &
                              rho, c2, inverted, lv, deps, sy, jac, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_tlsph, only: tl_step_update, TL_NMAT, TL_RATE_PLASTIC, TL_RATE_TOTAL
  implicit none
  integer, intent(in) :: n, npairs, nmat, pi(npairs), pj(npairs), ptr(n + 1), ent(2*npairs), rate_law, damage
  real(c_double), intent(in) :: g(2, npairs), vol(n), v(2, n), linv(2, 2, n), dt, spacing, mat(nmat)
  real(c_double), intent(inout) :: fmat(2, 2, n), fdot(2, 2, n), tau(n, 4), p(n), q(n), e(n), eps_p(n)
  real(c_double), intent(inout) :: rate(n), temp(n), dmg(n), w_eta(n), w_rate(n), w_temp(n), rho(n), c2(n)
  integer, intent(inout) :: failed(n)
  real(c_double), intent(inout) :: lv(2, 2, n), deps(n), sy(n), jac(n)
  integer, intent(out) :: inverted, ierr
  character(len=512), intent(out) :: errmsg
  !f2py threadsafe
  inverted = 0
  call tl_check_pairs(n, npairs, pi, pj, ptr, ent, ierr, errmsg)
  if (ierr /= 0) return
  if (nmat /= TL_NMAT) then
    ierr = 1
    write (errmsg, '(a, i0, a, i0)') 'tl step: mat has ', nmat, ' constants, not ', TL_NMAT
    return
  end if
  if (rate_law < TL_RATE_PLASTIC .or. rate_law > TL_RATE_TOTAL) then
    ierr = 1
    errmsg = 'tl step: rate_law must be 1 (plastic), 2 (implicit) or 3 (total)'
    return
  end if
  if (.not. dt > 0.0_c_double) then
    ierr = 1
    errmsg = 'tl step: dt must be > 0'
    return
  end if
  call tl_step_update(n, npairs, pi, pj, ptr, ent, g, vol, v, linv, dt, spacing, mat, rate_law, damage /= 0, &
                      fmat, fdot, tau, p, q, e, eps_p, rate, temp, dmg, failed, w_eta, w_rate, w_temp, rho, c2, &
                      inverted, lv, deps, sy, jac)
end subroutine api_tl_step_update

!> ierr = 1 unless every pair index is in 1..n and the pairs' list by particle (ptr, ent) can be
!> read safely: ptr(1) = 1, ptr(n + 1) = 2 npairs + 1, non-decreasing, and every entry +k or -k
!> with k in 1..npairs. (That each entry of particle i names a pair of i is the list's builder's
!> to ensure, erosion_verification.tlsph.pairs_by_particle: checking it cost a tenth of a step.)
subroutine tl_check_pairs(n, npairs, pi, pj, ptr, ent, ierr, errmsg)
  implicit none
  integer, intent(in) :: n, npairs, pi(npairs), pj(npairs), ptr(n + 1), ent(2*npairs)
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  call tl_check_pair_indices(n, npairs, pi, pj, ierr, errmsg)
  if (ierr /= 0) return
  if (npairs > 0) then
    if (any(ent == 0) .or. maxval(abs(ent)) > npairs) then
      ierr = 1
      errmsg = 'tl step: a list entry names no pair'
      return
    end if
  end if
  if (ptr(1) /= 1 .or. ptr(n + 1) /= 2*npairs + 1) then
    ierr = 1
    errmsg = 'tl step: the list by particle must start at 1 and end after 2 npairs entries'
    return
  end if
  if (any(ptr(2:) < ptr(:n))) then
    ierr = 1
    errmsg = 'tl step: the list by particle must be non-decreasing'
  end if
end subroutine tl_check_pairs

!> ierr = 1 unless every pair index is in 1..n.
subroutine tl_check_pair_indices(n, npairs, pi, pj, ierr, errmsg)
  implicit none
  integer, intent(in) :: n, npairs, pi(npairs), pj(npairs)
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  ierr = 0
  errmsg = ''
  if (npairs == 0) return
  if (minval(pi) < 1 .or. minval(pj) < 1 .or. maxval(pi) > n .or. maxval(pj) > n) then
    ierr = 1
    errmsg = 'tl pairs: pair indices must be in 1..n'
  end if
end subroutine tl_check_pair_indices

!> The product's Johnson-Cook material point (sph_strength's jc_return) at n points, for the
!> finite-element bar of erosion_verification.febar: the trial deviators tau_in (xx, yy, xy, zz)
!> returned to the surface at the plastic strains eps_p and temperatures temp, the flow stress's
!> strain rate by the rule law (0: the rates `rate`; 1: each step's own increment over dt). jc:
!> A, B, n, C, m, T_ref, T_melt, the reference rate; g: the shear modulus. Out: the returned
!> deviators tau, the plastic strain increments deps and the flow stresses sy returned to.
subroutine api_jc_return(n, law, jc, g, dt, eps_p, rate, temp, tau_in, tau, deps, sy, ierr, errmsg)
  use iso_c_binding, only: c_double
  use sph_strength, only: jc_return, JC_RATE_GIVEN, JC_RATE_OWN
  implicit none
  integer, intent(in) :: n, law
  real(c_double), intent(in) :: jc(8), g, dt, eps_p(n), rate(n), temp(n), tau_in(4, n)
  real(c_double), intent(out) :: tau(4, n), deps(n), sy(n)
  integer, intent(out) :: ierr
  character(len=512), intent(out) :: errmsg
  integer :: i
  ierr = 0
  errmsg = ''
  tau = tau_in
  deps = 0.0_c_double
  sy = 0.0_c_double
  if (law /= JC_RATE_GIVEN .and. law /= JC_RATE_OWN) then
    ierr = 1
    errmsg = 'jc return: law must be 0 (the rate given) or 1 (the rate of the increment)'
    return
  end if
  if (.not. (dt > 0.0_c_double .and. g > 0.0_c_double)) then
    ierr = 1
    errmsg = 'jc return: dt and g must be > 0'
    return
  end if
  do i = 1, n
    call jc_return(tau(1, i), tau(2, i), tau(3, i), tau(4, i), eps_p(i), rate(i), temp(i), dt, g, jc, law, &
                   deps(i), sy(i))
  end do
end subroutine api_jc_return

!> The product's Johnson-Cook damage (sph_damage) at n points: the increments dd of the plastic
!> increments deps at the pressures p, von Mises stresses sigma_eq, plastic rates and temperatures
!> (jc_damage_increment), and the failure strains eps_f at the triaxialities triax, the same rates
!> and temperatures (jc_failure_strain; huge() below the cut-off). dc: D1..D5, T_ref, T_melt, the
!> reference rate.
subroutine api_jc_damage(n, dc, deps, p, sigma_eq, triax, rate, temp, dd, eps_f)
  use iso_c_binding, only: c_double
  use sph_damage, only: jc_damage_increment, jc_failure_strain
  implicit none
  integer, intent(in) :: n
  real(c_double), intent(in) :: dc(8), deps(n), p(n), sigma_eq(n), triax(n), rate(n), temp(n)
  real(c_double), intent(out) :: dd(n), eps_f(n)
  dd = jc_damage_increment(deps, p, sigma_eq, rate, temp, dc(1), dc(2), dc(3), dc(4), dc(5), dc(6), dc(7), dc(8))
  eps_f = jc_failure_strain(triax, rate, temp, dc(1), dc(2), dc(3), dc(4), dc(5), dc(6), dc(7), dc(8))
end subroutine api_jc_damage
