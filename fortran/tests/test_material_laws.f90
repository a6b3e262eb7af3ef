!> Unit and verification tests of the material laws (modules sph_eos and
!> sph_strength) with OFHC copper data (data and sources: docs/definitions.md).
!> Expected values were computed by hand (30-digit arithmetic) from the
!> formulas in the module headers; the material-point problems follow
!> docs/definitions.md (homogeneous plane-strain loading of one point).
!> Prints one line per check, "PASS|FAIL name value expected", then
!> "N passed, M failed"; exits non-zero if any check failed.
program test_material_laws
  use sph_kinds, only: rk, pi
  use sph_eos, only: eos_ideal_gas, eos_ideal_gas_book, eos_art_water_book, &
                     eos_weakly_compressible, eos_mie_gruneisen, mg_c2_floor_fraction
  use sph_strength, only: johnson_cook_flow_stress, johnson_cook_floor, jaumann_rate, radial_return, von_mises, &
                          plastic_heating, artificial_stress, radial_return_rate, jc_return, JC_RATE_GIVEN, &
                          JC_RATE_OWN
  use sph_damage, only: jc_failure_strain, jc_damage_increment
  implicit none

  ! OFHC copper (docs/definitions.md)
  real(rk), parameter :: rho0 = 8960.0_rk, c0 = 3940.0_rk, s_hug = 1.489_rk, gamma0 = 2.02_rk
  real(rk), parameter :: jc_a = 90.0e6_rk, jc_b = 292.0e6_rk, jc_n = 0.31_rk
  real(rk), parameter :: jc_c = 0.025_rk, jc_m = 1.09_rk
  real(rk), parameter :: t_ref = 298.0_rk, t_melt = 1356.0_rk, rate0 = 1.0_rk
  real(rk), parameter :: shear_g = 46.0e9_rk, cv = 383.0_rk, beta_tq = 0.9_rk
  real(rk), parameter :: bulk_k = 139.0e9_rk
  ! Johnson-Cook 1985 failure constants of OFHC copper
  real(rk), parameter :: jc_d1 = 0.54_rk, jc_d2 = 4.89_rk, jc_d3 = -3.03_rk, jc_d4 = 0.014_rk, jc_d5 = 1.12_rk
  integer, parameter :: LOAD_TENSION = 1, LOAD_SHEAR = 2, LOAD_UNIAXIAL_STRAIN = 3

  integer :: n_pass, n_fail

  n_pass = 0
  n_fail = 0

  call test_eos()
  call test_johnson_cook()
  call test_johnson_cook_floor()
  call test_jaumann_pointwise()
  call test_uniaxial_strain()
  call test_pure_shear()
  call test_simple_shear()
  call test_rigid_spin()
  call test_radial_return_melt()
  call test_return_at_own_rate()
  call test_jc_material_point()
  call test_return_rate_first_estimate()
  call test_artificial_stress()
  call test_damage_points()

  write (*, '(i0,a,i0,a)') n_pass, ' passed, ', n_fail, ' failed'
  if (n_fail > 0) error stop 1

contains

  !> Record one comparison: pass if |value - expected| <= max(atol, rtol |expected|).
  subroutine check(name, value, expected, rtol, atol)
    character(len=*), intent(in) :: name
    real(rk), intent(in) :: value, expected, rtol, atol
    if (abs(value - expected) <= max(atol, rtol*abs(expected))) then
      n_pass = n_pass + 1
      write (*, '(a,1x,a,1x,es24.16,1x,es24.16)') 'PASS', name, value, expected
    else
      n_fail = n_fail + 1
      write (*, '(a,1x,a,1x,es24.16,1x,es24.16)') 'FAIL', name, value, expected
    end if
  end subroutine check

  !> Record a one-sided comparison: pass if value <= bound.
  subroutine check_le(name, value, bound)
    character(len=*), intent(in) :: name
    real(rk), intent(in) :: value, bound
    if (value <= bound) then
      n_pass = n_pass + 1
      write (*, '(a,1x,a,1x,es24.16,1x,es24.16)') 'PASS', name, value, bound
    else
      n_fail = n_fail + 1
      write (*, '(a,1x,a,1x,es24.16,1x,es24.16)') 'FAIL', name, value, bound
    end if
  end subroutine check_le

  !> c^2 of Mie-Grueneisen against a centred difference of p(rho) at fixed e
  !> plus the energy term (p/rho^2) dp/de, dp/de = Gamma0 rho0.
  subroutine check_mg_sound_speed(name, rho, e)
    character(len=*), intent(in) :: name
    real(rk), intent(in) :: rho, e
    real(rk) :: p, c, p_plus, p_minus, c_dummy, h, c2_fd
    h = 1.0e-5_rk*rho0
    call eos_mie_gruneisen(rho, e, rho0, c0, s_hug, gamma0, p, c)
    call eos_mie_gruneisen(rho + h, e, rho0, c0, s_hug, gamma0, p_plus, c_dummy)
    call eos_mie_gruneisen(rho - h, e, rho0, c0, s_hug, gamma0, p_minus, c_dummy)
    c2_fd = (p_plus - p_minus)/(2.0_rk*h) + gamma0*rho0*p/(rho*rho)
    call check(name, c*c, c2_fd, 1.0e-8_rk, 0.0_rk)
  end subroutine check_mg_sound_speed

  subroutine test_eos()
    real(rk) :: p, c, p_plus, p_minus, c_dummy, h
    ! Mie-Grueneisen, compression eta = +0.02 (rho = 9139.2), cold and hot.
    call eos_mie_gruneisen(9139.2_rk, 0.0_rk, rho0, c0, s_hug, gamma0, p, c)
    call check('mg_p_compression_cold', p, 2835310715.8182948299_rk, 1.0e-12_rk, 0.0_rk)
    call check('mg_c_compression_cold', c, 4090.5475201230736693_rk, 1.0e-12_rk, 0.0_rk)
    call eos_mie_gruneisen(9139.2_rk, 1.0e5_rk, rho0, c0, s_hug, gamma0, p, c)
    call check('mg_p_compression_hot', p, 4645230715.8182948299_rk, 1.0e-12_rk, 0.0_rk)
    call check('mg_c_compression_hot', c, 4138.2090720360390394_rk, 1.0e-12_rk, 0.0_rk)
    ! Tension eta = -0.01 (rho = 8870.4), cold and hot.
    call eos_mie_gruneisen(8870.4_rk, 0.0_rk, rho0, c0, s_hug, gamma0, p, c)
    call check('mg_p_tension_cold', p, -1390914560.0_rk, 1.0e-12_rk, 0.0_rk)
    call check('mg_c_tension_cold', c, 3899.1866334413793432_rk, 1.0e-12_rk, 0.0_rk)
    call eos_mie_gruneisen(8870.4_rk, 1.0e5_rk, rho0, c0, s_hug, gamma0, p, c)
    call check('mg_p_tension_hot', p, 419005440.0_rk, 1.0e-12_rk, 0.0_rk)
    call check('mg_c_tension_hot', c, 3952.2121991636065054_rk, 1.0e-12_rk, 0.0_rk)
    ! Reference state: p = 0, c = C0.
    call eos_mie_gruneisen(rho0, 0.0_rk, rho0, c0, s_hug, gamma0, p, c)
    call check('mg_p_reference', p, 0.0_rk, 0.0_rk, 1.0e-6_rk)
    call check('mg_c_reference', c, c0, 1.0e-14_rk, 0.0_rk)
    ! Sound speed against finite differences.
    call check_mg_sound_speed('mg_c2_fd_compression_cold', 9139.2_rk, 0.0_rk)
    call check_mg_sound_speed('mg_c2_fd_compression_hot', 9139.2_rk, 1.0e5_rk)
    call check_mg_sound_speed('mg_c2_fd_tension_cold', 8870.4_rk, 0.0_rk)
    call check_mg_sound_speed('mg_c2_fd_tension_hot', 8870.4_rk, 1.0e5_rk)
    ! Deep tension, eta = -0.5: formal c^2 = C0^2 (1 - 4 Gamma0) < 0 -> floor.
    call eos_mie_gruneisen(0.5_rk*rho0, 0.0_rk, rho0, c0, s_hug, gamma0, p, c)
    call check('mg_c_floor', c, sqrt(mg_c2_floor_fraction)*c0, 1.0e-14_rk, 0.0_rk)

    ! Ideal gas, the shock-tube left state: rho 1, u 2.5, gamma 1.4.
    call eos_ideal_gas(1.0_rk, 2.5_rk, 1.4_rk, p, c)
    call check('ideal_gas_p', p, 1.0_rk, 1.0e-14_rk, 0.0_rk)
    call check('ideal_gas_c', c, 1.1832159566199232085_rk, 1.0e-14_rk, 0.0_rk)
    call eos_ideal_gas_book(1.0_rk, 2.5_rk, 1.4_rk, p, c)
    call check('ideal_gas_book_p', p, 1.0_rk, 1.0e-14_rk, 0.0_rk)
    call check('ideal_gas_book_c', c, 1.0_rk, 1.0e-14_rk, 0.0_rk)

    ! Book artificial water, the cavity case: rho 1000, c0 0.01.
    call eos_art_water_book(1000.0_rk, 0.01_rk, p, c)
    call check('art_water_book_p', p, 0.1_rk, 1.0e-14_rk, 0.0_rk)
    call check('art_water_book_c', c, 0.01_rk, 1.0e-14_rk, 0.0_rk)

    ! Tait: rho 1010, rho0 1000, c0 1480, gamma 7.
    call eos_weakly_compressible(1010.0_rk, 1000.0_rk, 1480.0_rk, 7.0_rk, p, c)
    call check('tait_p', p, 22572182.179313529143_rk, 1.0e-12_rk, 0.0_rk)
    call check('tait_c', c, 1524.84548_rk, 1.0e-13_rk, 0.0_rk)
    h = 1.0e-3_rk
    call eos_weakly_compressible(1010.0_rk + h, 1000.0_rk, 1480.0_rk, 7.0_rk, p_plus, c_dummy)
    call eos_weakly_compressible(1010.0_rk - h, 1000.0_rk, 1480.0_rk, 7.0_rk, p_minus, c_dummy)
    call check('tait_c2_fd', c*c, (p_plus - p_minus)/(2.0_rk*h), 1.0e-8_rk, 0.0_rk)
  end subroutine test_eos

  subroutine test_johnson_cook()
    real(rk) :: y
    y = johnson_cook_flow_stress(0.0_rk, 1.0_rk, t_ref, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
    call check('jc_eps0_tref_rate1', y, jc_a, 1.0e-14_rk, 0.0_rk)
    y = johnson_cook_flow_stress(0.1_rk, 1.0_rk, t_ref, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
    call check('jc_eps0.1', y, 233015415.25558628921_rk, 1.0e-13_rk, 0.0_rk)
    y = johnson_cook_flow_stress(0.1_rk, 1.0e4_rk, t_ref, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
    call check('jc_eps0.1_rate1e4', y, 286669197.41611932191_rk, 1.0e-13_rk, 0.0_rk)
    y = johnson_cook_flow_stress(0.1_rk, 0.1_rk, t_ref, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
    call check('jc_eps0.1_rate0.1_floored', y, 233015415.25558628921_rk, 1.0e-13_rk, 0.0_rk)
    y = johnson_cook_flow_stress(0.1_rk, 1.0_rk, 800.0_rk, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
    call check('jc_eps0.1_T800', y, 129629273.84292652949_rk, 1.0e-13_rk, 0.0_rk)
    y = johnson_cook_flow_stress(0.1_rk, 1.0_rk, 1400.0_rk, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
    call check('jc_T1400_melted', y, 0.0_rk, 0.0_rk, 0.0_rk)
    y = johnson_cook_flow_stress(0.1_rk, 1.0_rk, t_melt, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
    call check('jc_T_melt', y, 0.0_rk, 0.0_rk, 0.0_rk)
    y = johnson_cook_flow_stress(0.1_rk, 1.0_rk, 200.0_rk, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
    call check('jc_T200_clipped', y, 233015415.25558628921_rk, 1.0e-13_rk, 0.0_rk)
  end subroutine test_johnson_cook

  !> The flow-stress floor behind the elastic fast path of the integrator: never above the
  !> flow stress over a grid of strains, rates and temperatures up to T* = 1/2 (eps_p = 0
  !> and rates below rate0 included, where they are equal up to the margin); A (1 - 1e-9)
  !> at room temperature; no bound (-1) above T* = 1/2, for m < 1, or for C < 0; and a
  !> deviator exactly at the floor comes back from the radial return unchanged.
  subroutine test_johnson_cook_floor()
    real(rk), parameter :: eps(6) = [0.0_rk, 1.0e-14_rk, 1.0e-4_rk, 0.1_rk, 1.0_rk, 10.0_rk]
    real(rk), parameter :: rate(5) = [0.0_rk, 0.5_rk, 1.0_rk, 1.0e3_rk, 1.0e8_rk]
    real(rk) :: y, lo, worst, tstar, temp, tau(4), tau0(4), deps
    integer :: i, j, k, nbad
    nbad = 0
    worst = huge(1.0_rk)
    do k = 0, 60
      temp = t_ref - 10.0_rk + k*(0.5_rk*(t_melt - t_ref) + 10.0_rk)/60.0_rk
      lo = johnson_cook_floor(temp, jc_a, jc_b, jc_c, jc_m, t_ref, t_melt)
      if (.not. lo >= 0.0_rk) nbad = nbad + 1
      do j = 1, size(rate)
        do i = 1, size(eps)
          y = johnson_cook_flow_stress(eps(i), rate(j), temp, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
          worst = min(worst, y - lo)
        end do
      end do
    end do
    call check('jc_floor_given_to_tstar_half', real(nbad, rk), 0.0_rk, 0.0_rk, 0.0_rk)
    call check('jc_floor_below_flow_stress', merge(1.0_rk, 0.0_rk, worst >= 0.0_rk), 1.0_rk, 0.0_rk, 0.0_rk)
    ! the margin is the only gap where the bound is attained (eps_p = 0, rate <= rate0, T* = 0)
    y = johnson_cook_floor(t_ref, jc_a, jc_b, jc_c, jc_m, t_ref, t_melt)
    call check('jc_floor_room_temperature', y, jc_a*(1.0_rk - 1.0e-9_rk), 1.0e-15_rk, 0.0_rk)
    ! A (1 - T*) at T* = 0.3 (T*^m < T* for m = 1.09, so the flow stress lies above it)
    tstar = 0.3_rk
    temp = t_ref + tstar*(t_melt - t_ref)
    y = johnson_cook_floor(temp, jc_a, jc_b, jc_c, jc_m, t_ref, t_melt)
    call check('jc_floor_tstar_0.3', y, jc_a*0.7_rk*(1.0_rk - 1.0e-9_rk), 1.0e-14_rk, 0.0_rk)
    y = johnson_cook_floor(t_ref + 0.51_rk*(t_melt - t_ref), jc_a, jc_b, jc_c, jc_m, t_ref, t_melt)
    call check('jc_floor_none_above_tstar_half', y, -1.0_rk, 0.0_rk, 0.0_rk)
    y = johnson_cook_floor(t_ref + 10.0_rk, jc_a, jc_b, jc_c, 0.9_rk, t_ref, t_melt)
    call check('jc_floor_none_for_m_below_1', y, -1.0_rk, 0.0_rk, 0.0_rk)
    y = johnson_cook_floor(t_ref, jc_a, jc_b, -0.01_rk, jc_m, t_ref, t_melt)
    call check('jc_floor_none_for_negative_c', y, -1.0_rk, 0.0_rk, 0.0_rk)
    ! a deviator with sqrt(3 J2) at the floor: the radial return leaves it as it is
    lo = johnson_cook_floor(t_ref + 100.0_rk, jc_a, jc_b, jc_c, jc_m, t_ref, t_melt)
    tau0 = [2.0_rk, -1.0_rk, 0.7_rk, -1.0_rk]
    tau0 = tau0*lo/von_mises(tau0(1), tau0(2), tau0(3), tau0(4))
    tau = tau0
    y = johnson_cook_flow_stress(0.2_rk, 10.0_rk, t_ref + 100.0_rk, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
    call radial_return(tau(1), tau(2), tau(3), tau(4), y, shear_g, deps)
    call check('jc_floor_elastic_return_deps', deps, 0.0_rk, 0.0_rk, 0.0_rk)
    call check('jc_floor_elastic_return_tau', maxval(abs(tau - tau0)), 0.0_rk, 0.0_rk, 0.0_rk)
  end subroutine test_johnson_cook_floor

  !> The rate against paper Eq. 3 written with indices, and hand values.
  subroutine test_jaumann_pointwise()
    real(rk) :: dvdx(2, 2), tau(3, 3), eps(3, 3), gam(3, 3), eq3(3, 3), lfull(3, 3)
    real(rk) :: d_xx, d_yy, d_xy, d_zz, tr
    integer :: a, b, k
    tau = 0.0_rk
    tau(1, 1) = 30.0e6_rk
    tau(2, 2) = -10.0e6_rk
    tau(3, 3) = -20.0e6_rk
    tau(1, 2) = 7.0e6_rk
    tau(2, 1) = 7.0e6_rk
    dvdx = reshape([0.3_rk, -1.1_rk, 0.7_rk, -0.2_rk], [2, 2])
    call jaumann_rate(tau(1, 1), tau(2, 2), tau(1, 2), dvdx, shear_g, d_xx, d_yy, d_xy, d_zz)
    ! Paper Eq. 3: 2G(eps^ab - delta^ab eps^cc/3) + tau^ac gam^bc + tau^cb gam^ac,
    ! eps^ab = (v^a,b + v^b,a)/2, gam^ab = (v^a,b - v^b,a)/2.
    lfull = 0.0_rk
    lfull(1:2, 1:2) = dvdx
    do b = 1, 3
      do a = 1, 3
        eps(a, b) = 0.5_rk*(lfull(a, b) + lfull(b, a))
        gam(a, b) = 0.5_rk*(lfull(a, b) - lfull(b, a))
      end do
    end do
    tr = eps(1, 1) + eps(2, 2) + eps(3, 3)
    do b = 1, 3
      do a = 1, 3
        eq3(a, b) = 2.0_rk*shear_g*eps(a, b)
        if (a == b) eq3(a, b) = eq3(a, b) - 2.0_rk*shear_g*tr/3.0_rk
        do k = 1, 3
          eq3(a, b) = eq3(a, b) + tau(a, k)*gam(b, k) + tau(k, b)*gam(a, k)
        end do
      end do
    end do
    call check('jaumann_eq3_xx', d_xx, eq3(1, 1), 1.0e-13_rk, 0.0_rk)
    call check('jaumann_eq3_yy', d_yy, eq3(2, 2), 1.0e-13_rk, 0.0_rk)
    call check('jaumann_eq3_xy', d_xy, eq3(1, 2), 1.0e-13_rk, 0.0_rk)
    call check('jaumann_eq3_zz', d_zz, eq3(3, 3), 1.0e-13_rk, 0.0_rk)
    call check('jaumann_traceless', d_xx + d_yy + d_zz, 0.0_rk, 0.0_rk, 1.0e-3_rk)
    ! Hand value, uniaxial strain rate d = 1: dtau_xx = 4G/3, dtau_yy = dtau_zz = -2G/3.
    dvdx = reshape([1.0_rk, 0.0_rk, 0.0_rk, 0.0_rk], [2, 2])
    call jaumann_rate(0.0_rk, 0.0_rk, 0.0_rk, dvdx, shear_g, d_xx, d_yy, d_xy, d_zz)
    call check('jaumann_uniaxial_xx', d_xx, 4.0_rk*shear_g/3.0_rk, 1.0e-14_rk, 0.0_rk)
    call check('jaumann_uniaxial_yy', d_yy, -2.0_rk*shear_g/3.0_rk, 1.0e-14_rk, 0.0_rk)
    call check('jaumann_uniaxial_zz', d_zz, -2.0_rk*shear_g/3.0_rk, 1.0e-14_rk, 0.0_rk)
    ! Hand value, counter-clockwise spin omega = 1 on tau = diag(1e6, -1e6, 0):
    ! W tau - tau W gives dtau_xy = omega (tau_xx - tau_yy) = 2e6, dtau_xx = 0.
    dvdx = reshape([0.0_rk, 1.0_rk, -1.0_rk, 0.0_rk], [2, 2])
    call jaumann_rate(1.0e6_rk, -1.0e6_rk, 0.0_rk, dvdx, shear_g, d_xx, d_yy, d_xy, d_zz)
    call check('jaumann_spin_xy', d_xy, 2.0e6_rk, 1.0e-14_rk, 0.0_rk)
    call check('jaumann_spin_xx', d_xx, 0.0_rk, 0.0_rk, 1.0e-9_rk)
  end subroutine test_jaumann_pointwise

  !> One forward-Euler step of the deviator, then the return.
  subroutine point_step(tau, dvdx, dt, sigma_y, deps_p)
    real(rk), intent(inout) :: tau(4)
    real(rk), intent(in) :: dvdx(2, 2), dt, sigma_y
    real(rk), intent(out) :: deps_p
    real(rk) :: d(4)
    call jaumann_rate(tau(1), tau(2), tau(3), dvdx, shear_g, d(1), d(2), d(3), d(4))
    tau = tau + dt*d
    call radial_return(tau(1), tau(2), tau(3), tau(4), sigma_y, shear_g, deps_p)
  end subroutine point_step

  !> Uniaxial strain in compression, perfectly plastic Y = A (B = 0, C = 0,
  !> m large), hypoelastic pressure p = -K tr(eps): first yield at the
  !> Hugoniot elastic limit sigma_xx = -Y (1 - nu)/(1 - 2 nu), then a
  !> plateau of the deviator |tau_xx - tau_yy| = Y.
  subroutine test_uniaxial_strain()
    real(rk), parameter :: d = -1.0e3_rk, dt = 1.0e-11_rk   ! 1e-8 strain per step
    real(rk), parameter :: m_large = 10.0_rk   ! T* <= 3e-5 here: T*^m < 1e-45, no underflow
    integer, parameter :: n_steps = 300000
    real(rk) :: tau(4), dvdx(2, 2), eps_vol, p, y, deps_p, sum_deps, temp, dtemp_sum
    real(rk) :: sigma_first, eps_first, ratio_max, nu, hel, eps_y
    integer :: step
    logical :: yielded
    dvdx = reshape([d, 0.0_rk, 0.0_rk, 0.0_rk], [2, 2])
    tau = 0.0_rk
    eps_vol = 0.0_rk
    sum_deps = 0.0_rk
    dtemp_sum = 0.0_rk
    temp = t_ref
    ratio_max = 0.0_rk
    yielded = .false.
    sigma_first = 0.0_rk
    eps_first = 0.0_rk
    do step = 1, n_steps
      eps_vol = eps_vol + dt*d
      p = -bulk_k*eps_vol
      y = johnson_cook_flow_stress(sum_deps, 0.0_rk, temp, jc_a, 0.0_rk, jc_n, 0.0_rk, m_large, &
                                   t_ref, t_melt, rate0)
      call point_step(tau, dvdx, dt, y, deps_p)
      ratio_max = max(ratio_max, von_mises(tau(1), tau(2), tau(3), tau(4))/y)
      if (deps_p > 0.0_rk .and. .not. yielded) then
        yielded = .true.
        sigma_first = -p + tau(1)
        eps_first = eps_vol
      end if
      sum_deps = sum_deps + deps_p
      dtemp_sum = dtemp_sum + plastic_heating(y, deps_p, rho0, cv, beta_tq)
      temp = t_ref + dtemp_sum
    end do
    nu = (3.0_rk*bulk_k - 2.0_rk*shear_g)/(2.0_rk*(3.0_rk*bulk_k + shear_g))
    hel = jc_a*(1.0_rk - nu)/(1.0_rk - 2.0_rk*nu)
    call check('uniaxial_hel_value', hel, 195978260.86956521739_rk, 1.0e-13_rk, 0.0_rk)
    call check('uniaxial_sigma_xx_first_yield', sigma_first, -hel, 2.0e-5_rk, 0.0_rk)
    eps_y = -jc_a/(2.0_rk*shear_g)
    call check('uniaxial_strain_first_yield', eps_first, eps_y, 2.0e-5_rk, 0.0_rk)
    call check('uniaxial_plateau_tau_xx_minus_tau_yy', abs(tau(1) - tau(2)), jc_a, 1.0e-12_rk, 0.0_rk)
    call check('uniaxial_plateau_tau_xx', tau(1), -2.0_rk*jc_a/3.0_rk, 1.0e-12_rk, 0.0_rk)
    call check('uniaxial_plateau_sigma_xx', -p + tau(1), bulk_k*eps_vol - 2.0_rk*jc_a/3.0_rk, &
               1.0e-12_rk, 0.0_rk)
    call check_le('uniaxial_max_vm_over_y_minus_1', ratio_max - 1.0_rk, 1.0e-12_rk)
    ! Perfect plasticity in uniaxial strain: d eps_p = (2/3) |d eps| past yield.
    call check('uniaxial_plastic_strain', sum_deps, 2.0_rk/3.0_rk*(abs(eps_vol) - abs(eps_y)), &
               1.0e-4_rk, 0.0_rk)
    call check('uniaxial_heating_sum', dtemp_sum, beta_tq*jc_a*sum_deps/(rho0*cv), 1.0e-10_rk, 0.0_rk)
    call check('uniaxial_heating_value', dtemp_sum, &
               beta_tq*jc_a*2.0_rk/3.0_rk*(abs(eps_vol) - abs(eps_y))/(rho0*cv), 1.0e-4_rk, 0.0_rk)
  end subroutine test_uniaxial_strain

  !> Pure shear without spin, L = [[0, g], [g, 0]]: yields at tau_xy = Y/sqrt(3).
  subroutine test_pure_shear()
    real(rk), parameter :: g_rate = 1.0e3_rk, dt = 1.0e-11_rk
    integer, parameter :: n_steps = 200000
    real(rk) :: tau(4), dvdx(2, 2), deps_p, tau_first, eps_first, ratio_max
    integer :: step
    logical :: yielded
    dvdx = reshape([0.0_rk, g_rate, g_rate, 0.0_rk], [2, 2])
    tau = 0.0_rk
    yielded = .false.
    tau_first = 0.0_rk
    eps_first = 0.0_rk
    ratio_max = 0.0_rk
    do step = 1, n_steps
      call point_step(tau, dvdx, dt, jc_a, deps_p)
      ratio_max = max(ratio_max, von_mises(tau(1), tau(2), tau(3), tau(4))/jc_a)
      if (deps_p > 0.0_rk .and. .not. yielded) then
        yielded = .true.
        tau_first = tau(3)
        eps_first = real(step, rk)*dt*g_rate
      end if
    end do
    call check('pure_shear_tau_xy_first_yield', tau_first, jc_a/sqrt(3.0_rk), 1.0e-12_rk, 0.0_rk)
    call check('pure_shear_strain_first_yield', eps_first, jc_a/(2.0_rk*sqrt(3.0_rk)*shear_g), &
               2.0e-5_rk, 0.0_rk)
    call check('pure_shear_tau_xy_end', tau(3), jc_a/sqrt(3.0_rk), 1.0e-12_rk, 0.0_rk)
    call check('pure_shear_tau_xx_end', tau(1), 0.0_rk, 0.0_rk, 1.0e-6_rk)
    call check_le('pure_shear_max_vm_over_y_minus_1', ratio_max - 1.0_rk, 1.0e-12_rk)
  end subroutine test_pure_shear

  !> Simple shear, L = [[0, g], [0, 0]] (strain rate plus spin): first yield
  !> at tau_xy = Y/sqrt(3) cos(gamma/2), within 2e-7 of Y/sqrt(3) here.
  subroutine test_simple_shear()
    real(rk), parameter :: g_rate = 2.0e3_rk, dt = 1.0e-11_rk
    integer, parameter :: n_steps = 200000
    real(rk) :: tau(4), dvdx(2, 2), deps_p, tau_first, ratio_max
    integer :: step
    logical :: yielded
    dvdx = reshape([0.0_rk, 0.0_rk, g_rate, 0.0_rk], [2, 2])
    tau = 0.0_rk
    yielded = .false.
    tau_first = 0.0_rk
    ratio_max = 0.0_rk
    do step = 1, n_steps
      call point_step(tau, dvdx, dt, jc_a, deps_p)
      ratio_max = max(ratio_max, von_mises(tau(1), tau(2), tau(3), tau(4))/jc_a)
      if (deps_p > 0.0_rk .and. .not. yielded) then
        yielded = .true.
        tau_first = tau(3)
      end if
    end do
    call check('simple_shear_tau_xy_first_yield', tau_first, jc_a/sqrt(3.0_rk), 1.0e-5_rk, 0.0_rk)
    call check('simple_shear_vm_end', von_mises(tau(1), tau(2), tau(3), tau(4)), jc_a, 1.0e-12_rk, 0.0_rk)
    call check('simple_shear_deviator_traceless', tau(1) + tau(2) + tau(4), 0.0_rk, 0.0_rk, 1.0e-6_rk)
    call check_le('simple_shear_max_vm_over_y_minus_1', ratio_max - 1.0_rk, 1.0e-12_rk)
  end subroutine test_simple_shear

  !> Rigid counter-clockwise spin omega, L = [[0, -omega], [omega, 0]], for a
  !> time theta/omega, explicit midpoint steps, no yield: tau -> R tau R^T.
  subroutine spin_run(theta, tau)
    real(rk), intent(in) :: theta
    real(rk), intent(inout) :: tau(4)
    real(rk), parameter :: omega = 1.0_rk
    integer, parameter :: n_steps = 20000
    real(rk) :: dvdx(2, 2), dt, d(4), half(4)
    integer :: step
    dvdx = reshape([0.0_rk, omega, -omega, 0.0_rk], [2, 2])
    dt = theta/omega/real(n_steps, rk)
    do step = 1, n_steps
      call jaumann_rate(tau(1), tau(2), tau(3), dvdx, shear_g, d(1), d(2), d(3), d(4))
      half = tau + 0.5_rk*dt*d
      call jaumann_rate(half(1), half(2), half(3), dvdx, shear_g, d(1), d(2), d(3), d(4))
      tau = tau + dt*d
    end do
  end subroutine spin_run

  subroutine test_rigid_spin()
    real(rk), parameter :: tau0(4) = [50.0e6_rk, -20.0e6_rk, 10.0e6_rk, -30.0e6_rk]
    real(rk) :: tau(4), vm0, cs, sn
    vm0 = von_mises(tau0(1), tau0(2), tau0(3), tau0(4))
    ! Quarter turn: R = [[0, -1], [1, 0]] swaps xx and yy and flips xy.
    tau = tau0
    call spin_run(0.5_rk*pi, tau)
    call check('spin90_tau_xx', tau(1), -20.0e6_rk, 0.0_rk, 1.0_rk)
    call check('spin90_tau_yy', tau(2), 50.0e6_rk, 0.0_rk, 1.0_rk)
    call check('spin90_tau_xy', tau(3), -10.0e6_rk, 0.0_rk, 1.0_rk)
    call check('spin90_tau_zz', tau(4), -30.0e6_rk, 1.0e-14_rk, 0.0_rk)
    call check('spin90_von_mises', von_mises(tau(1), tau(2), tau(3), tau(4)), vm0, 1.0e-9_rk, 0.0_rk)
    ! 30 degrees: tau' = R tau R^T with R = [[c, -s], [s, c]].
    cs = cos(pi/6.0_rk)
    sn = sin(pi/6.0_rk)
    tau = tau0
    call spin_run(pi/6.0_rk, tau)
    call check('spin30_tau_xx', tau(1), cs*cs*tau0(1) - 2.0_rk*cs*sn*tau0(3) + sn*sn*tau0(2), 0.0_rk, 1.0_rk)
    call check('spin30_tau_yy', tau(2), sn*sn*tau0(1) + 2.0_rk*cs*sn*tau0(3) + cs*cs*tau0(2), 0.0_rk, 1.0_rk)
    call check('spin30_tau_xy', tau(3), cs*sn*(tau0(1) - tau0(2)) + (cs*cs - sn*sn)*tau0(3), 0.0_rk, 1.0_rk)
    call check('spin30_von_mises', von_mises(tau(1), tau(2), tau(3), tau(4)), vm0, 1.0e-9_rk, 0.0_rk)
  end subroutine test_rigid_spin

  !> Return at melt (sigma_y = 0) and a hand-computed return.
  !> The return at the rate of its own increment (radial_return_rate), a material point in
  !> steady plane-strain extension d_xx = -d_yy = 1e4 /s: once yielding, it yields at every step
  !> (the plastic rate never 0, and it tends to the applied equivalent rate 2/sqrt(3) 1e4 /s), on
  !> the Johnson-Cook surface at its own rate (the consistency equation to round-off); an elastic
  !> trial state is left alone. With the previous step's rate (radial_return at
  !> johnson_cook_flow_stress(eps_p, rate_prev, T)) the same point has rate 0 at every other step.
  subroutine test_return_at_own_rate()
    real(rk), parameter :: d = 1.0e4_rk, dt = 1.0e-9_rk
    integer, parameter :: n_steps = 20000
    real(rk) :: tau(4), tau_b(4), dvdx(2, 2), dj(4), eps_p, eps_b, rate_b, deps, sy, temp, worst, y, last_rate
    integer :: step, zeros_own, zeros_prev, yielding
    dvdx = reshape([d, 0.0_rk, 0.0_rk, -d], [2, 2])
    tau = 0.0_rk
    tau_b = 0.0_rk
    eps_p = 0.0_rk
    eps_b = 0.0_rk
    rate_b = 0.0_rk
    temp = t_ref
    zeros_own = 0
    zeros_prev = 0
    yielding = 0
    worst = 0.0_rk
    do step = 1, n_steps
      call jaumann_rate(tau(1), tau(2), tau(3), dvdx, shear_g, dj(1), dj(2), dj(3), dj(4))
      tau = tau + dt*dj
      call radial_return_rate(tau(1), tau(2), tau(3), tau(4), eps_p, temp, dt, jc_a, jc_b, jc_n, jc_c, jc_m, &
                              t_ref, t_melt, rate0, shear_g, deps, sy)
      eps_p = eps_p + deps
      last_rate = deps/dt
      if (eps_p > 0.0_rk) then
        yielding = yielding + 1
        if (deps == 0.0_rk) zeros_own = zeros_own + 1
        y = johnson_cook_flow_stress(eps_p, deps/dt, temp, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
        worst = max(worst, abs(von_mises(tau(1), tau(2), tau(3), tau(4)) - y)/y)
      end if
      ! the same point with the previous step's rate
      call jaumann_rate(tau_b(1), tau_b(2), tau_b(3), dvdx, shear_g, dj(1), dj(2), dj(3), dj(4))
      tau_b = tau_b + dt*dj
      y = johnson_cook_flow_stress(eps_b, rate_b, temp, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
      call radial_return(tau_b(1), tau_b(2), tau_b(3), tau_b(4), y, shear_g, deps)
      eps_b = eps_b + deps
      rate_b = deps/dt
      if (eps_b > 0.0_rk .and. deps == 0.0_rk) zeros_prev = zeros_prev + 1
    end do
    call check('own_rate_yields_every_step', real(zeros_own, rk), 0.0_rk, 0.0_rk, 0.0_rk)
    call check('own_rate_on_the_surface', worst, 0.0_rk, 0.0_rk, 1.0e-12_rk)
    call check('own_rate_tends_to_the_applied_rate', last_rate, 2.0_rk/sqrt(3.0_rk)*d, 0.02_rk, 0.0_rk)
    call check_le('previous_rate_alternates_(steps_at_rate_0_over_yielding/3)', real(yielding, rk)/3.0_rk, &
                  real(zeros_prev, rk))
    ! an elastic trial state: nothing changes
    tau = [1.0e7_rk, -1.0e7_rk, 0.0_rk, 0.0_rk]
    call radial_return_rate(tau(1), tau(2), tau(3), tau(4), 0.1_rk, t_ref, dt, jc_a, jc_b, jc_n, jc_c, jc_m, &
                            t_ref, t_melt, rate0, shear_g, deps, sy)
    call check('own_rate_elastic_deps', deps, 0.0_rk, 0.0_rk, 0.0_rk)
    call check('own_rate_elastic_tau', tau(1), 1.0e7_rk, 0.0_rk, 0.0_rk)
  end subroutine test_return_at_own_rate

  !> The Johnson-Cook material point (jc_return) on trial states elastic, yielding at a low and
  !> a high rate, hot and molten: with JC_RATE_GIVEN the flow stress at the given rate (floored
  !> at 0) and the radial return, with JC_RATE_OWN the return at the increment's own rate, bit
  !> for bit; the returned deviator on the surface it names (sqrt(3 J2) = sy), the increment
  !> (sqrt(3 J2_trial) - sy) / 3G, and an elastic state left alone.
  subroutine test_jc_material_point()
    real(rk), parameter :: dt = 1.0e-9_rk
    real(rk) :: jc(8), trial(4, 4), temps(4), rates(4), tau(4), ref(4), deps, sy, deps_r, sy_r, vm0
    integer :: k, law, nbad, noff
    character(len=8) :: tag
    jc = [jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0]
    trial(:, 1) = [1.0e7_rk, -1.0e7_rk, 0.0_rk, 0.0_rk]          ! elastic
    trial(:, 2) = [80.0e6_rk, -20.0e6_rk, 40.0e6_rk, -60.0e6_rk]   ! yielding
    trial(:, 3) = [300.0e6_rk, -250.0e6_rk, 90.0e6_rk, -50.0e6_rk] ! yielding far out
    trial(:, 4) = trial(:, 2)
    temps = [t_ref, t_ref, 800.0_rk, t_melt + 10.0_rk]              ! the last molten
    rates = [0.0_rk, 1.0e4_rk, 0.5_rk, 1.0e3_rk]
    nbad = 0
    noff = 0
    do law = JC_RATE_GIVEN, JC_RATE_OWN
      do k = 1, 4
        tau = trial(:, k)
        vm0 = von_mises(tau(1), tau(2), tau(3), tau(4))
        call jc_return(tau(1), tau(2), tau(3), tau(4), 0.05_rk, rates(k), temps(k), dt, shear_g, jc, law, deps, sy)
        ref = trial(:, k)
        if (law == JC_RATE_GIVEN) then
          sy_r = max(johnson_cook_flow_stress(0.05_rk, rates(k), temps(k), jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, &
                                              t_melt, rate0), 0.0_rk)
          call radial_return(ref(1), ref(2), ref(3), ref(4), sy_r, shear_g, deps_r)
        else
          call radial_return_rate(ref(1), ref(2), ref(3), ref(4), 0.05_rk, temps(k), dt, jc_a, jc_b, jc_n, jc_c, &
                                  jc_m, t_ref, t_melt, rate0, shear_g, deps_r, sy_r, rates(k)*dt)
        end if
        if (any(tau /= ref) .or. deps /= deps_r .or. sy /= sy_r) nbad = nbad + 1
        if (deps > 0.0_rk) then
          if (abs(von_mises(tau(1), tau(2), tau(3), tau(4)) - sy) > 1.0e-12_rk*vm0) noff = noff + 1
          if (abs(deps - (vm0 - sy)/(3.0_rk*shear_g)) > 1.0e-12_rk*deps) noff = noff + 1
        end if
        if (.not. sy >= 0.0_rk) noff = noff + 1
      end do
      write (tag, '(i0)') law
      tau = trial(:, 1)
      call jc_return(tau(1), tau(2), tau(3), tau(4), 0.05_rk, 0.0_rk, t_ref, dt, shear_g, jc, law, deps, sy)
      call check('jc_point_elastic_deps_law'//trim(tag), deps, 0.0_rk, 0.0_rk, 0.0_rk)
      call check('jc_point_elastic_tau_law'//trim(tag), tau(1), trial(1, 1), 0.0_rk, 0.0_rk)
    end do
    call check('jc_point_is_the_two_returns_bitwise', real(nbad, rk), 0.0_rk, 0.0_rk, 0.0_rk)
    call check('jc_point_on_its_surface', real(noff, rk), 0.0_rk, 0.0_rk, 0.0_rk)
    ! molten: the deviator goes to zero at either rule
    do law = JC_RATE_GIVEN, JC_RATE_OWN
      tau = trial(:, 4)
      call jc_return(tau(1), tau(2), tau(3), tau(4), 0.05_rk, 1.0e3_rk, temps(4), dt, shear_g, jc, law, deps, sy)
      write (tag, '(i0)') law
      call check('jc_point_molten_tau_law'//trim(tag), maxval(abs(tau)), 0.0_rk, 0.0_rk, 0.0_rk)
      call check('jc_point_molten_sy_law'//trim(tag), sy, 0.0_rk, 0.0_rk, 0.0_rk)
    end do
  end subroutine test_jc_material_point

  !> The own-rate return's first estimate changes the path of its Newton iteration, not its
  !> root: from no estimate (the bracket's top), from estimates at 0.1x, 1x and 10x the root and
  !> from one outside the bracket, the increment agrees to 1e-12 (the iteration stops within
  !> 1e-13 of the bracket) at trial stresses 1 %, 30 % and 3x above the rate-free flow stress.
  subroutine test_return_rate_first_estimate()
    real(rk), parameter :: dt = 2.0e-9_rk
    real(rk) :: tau(4), deps0, deps, sy, y0, over(3), guesses(4), worst
    integer :: k, g
    over = [1.01_rk, 1.3_rk, 3.0_rk]
    worst = 0.0_rk
    do k = 1, 3
      y0 = johnson_cook_flow_stress(0.05_rk, 0.0_rk, 400.0_rk, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
      tau = [2.0_rk, -1.0_rk, 0.0_rk, -1.0_rk]*over(k)*y0/3.0_rk  ! von Mises over(k) * y0
      call radial_return_rate(tau(1), tau(2), tau(3), tau(4), 0.05_rk, 400.0_rk, dt, jc_a, jc_b, jc_n, jc_c, jc_m, &
                              t_ref, t_melt, rate0, shear_g, deps0, sy)
      guesses = [0.1_rk*deps0, deps0, 10.0_rk*deps0, -1.0_rk]
      do g = 1, 4
        tau = [2.0_rk, -1.0_rk, 0.0_rk, -1.0_rk]*over(k)*y0/3.0_rk
        call radial_return_rate(tau(1), tau(2), tau(3), tau(4), 0.05_rk, 400.0_rk, dt, jc_a, jc_b, jc_n, jc_c, &
                                jc_m, t_ref, t_melt, rate0, shear_g, deps, sy, guesses(g))
        worst = max(worst, abs(deps - deps0)/deps0)
      end do
    end do
    call check_le('return_rate_first_estimate_same_root', worst, 1.0e-12_rk)
  end subroutine test_return_rate_first_estimate

  subroutine test_radial_return_melt()
    real(rk), parameter :: vm_trial = 2.0e6_rk*sqrt(5100.0_rk)  ! 142.8 MPa > Y
    real(rk) :: t_xx, t_yy, t_xy, t_zz, deps_p, vm
    ! Trial deviator (80, -20, 40, -60) MPa (traceless):
    ! sqrt(3 J2) = sqrt(1.5 (6400 + 400 + 3600) + 3*1600) MPa = 2 sqrt(5100) MPa.
    t_xx = 80.0e6_rk
    t_yy = -20.0e6_rk
    t_xy = 40.0e6_rk
    t_zz = -60.0e6_rk
    call check('return_trial_von_mises', von_mises(t_xx, t_yy, t_xy, t_zz), vm_trial, 1.0e-14_rk, 0.0_rk)
    call radial_return(t_xx, t_yy, t_xy, t_zz, 0.0_rk, shear_g, deps_p)
    call check('return_melt_deviator', abs(t_xx) + abs(t_yy) + abs(t_xy) + abs(t_zz), 0.0_rk, 0.0_rk, 0.0_rk)
    call check('return_melt_deps_p', deps_p, vm_trial/(3.0_rk*shear_g), 1.0e-14_rk, 0.0_rk)
    t_xx = 80.0e6_rk
    t_yy = -20.0e6_rk
    t_xy = 40.0e6_rk
    t_zz = -60.0e6_rk
    call radial_return(t_xx, t_yy, t_xy, t_zz, jc_a, shear_g, deps_p)
    vm = von_mises(t_xx, t_yy, t_xy, t_zz)
    call check('return_onto_surface', vm, jc_a, 1.0e-14_rk, 0.0_rk)
    call check('return_scaled_xy', t_xy, 40.0e6_rk*jc_a/vm_trial, 1.0e-14_rk, 0.0_rk)
    call check('return_scaled_zz', t_zz, -60.0e6_rk*jc_a/vm_trial, 1.0e-14_rk, 0.0_rk)
    call check('return_deps_p', deps_p, (vm_trial - jc_a)/(3.0_rk*shear_g), 1.0e-13_rk, 0.0_rk)
    ! Elastic state: untouched, no plastic strain.
    t_xx = 4.0e6_rk
    t_yy = -1.0e6_rk
    t_xy = 2.0e6_rk
    t_zz = -3.0e6_rk
    call radial_return(t_xx, t_yy, t_xy, t_zz, jc_a, shear_g, deps_p)
    call check('return_elastic_deps_p', deps_p, 0.0_rk, 0.0_rk, 0.0_rk)
    call check('return_elastic_xy', t_xy, 2.0e6_rk, 0.0_rk, 0.0_rk)
  end subroutine test_radial_return_melt

  !> The artificial stress against its definition on the principal axes found by
  !> an angle (Gray, Monaghan & Swift 2001, eqs. 14-16), and two hand values.
  subroutine test_artificial_stress()
    real(rk), parameter :: eps = 0.3_rk, rho = 8960.0_rk
    real(rk) :: states(3, 6), r(3), rr(3), th, cs, sn, s1, s2, r1, r2, scale
    character(len=32) :: name
    integer :: k, a
    states(:, 1) = [3.0e6_rk, 1.0e6_rk, 1.0e6_rk]    ! both principal stresses in tension
    states(:, 2) = [2.0e6_rk, -4.0e6_rk, 3.0e6_rk]   ! one in tension
    states(:, 3) = [-5.0e6_rk, -2.0e6_rk, 0.5e6_rk]  ! both in compression: R = 0
    states(:, 4) = [3.0e6_rk, 3.0e6_rk, 0.0_rk]      ! isotropic: no principal axes
    states(:, 5) = [0.0_rk, 0.0_rk, 5.0e6_rk]        ! pure shear
    states(:, 6) = [-1.0e6_rk, 4.0e6_rk, -2.0e6_rk]  ! tension along a rotated axis
    do k = 1, size(states, 2)
      call artificial_stress(states(:, k), rho, eps, r)
      th = 0.5_rk*atan2(2.0_rk*states(3, k), states(1, k) - states(2, k))
      cs = cos(th)
      sn = sin(th)
      s1 = cs*cs*states(1, k) + 2.0_rk*cs*sn*states(3, k) + sn*sn*states(2, k)
      s2 = sn*sn*states(1, k) - 2.0_rk*cs*sn*states(3, k) + cs*cs*states(2, k)
      r1 = 0.0_rk
      r2 = 0.0_rk
      if (s1 > 0.0_rk) r1 = -eps*s1/rho**2
      if (s2 > 0.0_rk) r2 = -eps*s2/rho**2
      rr = [cs*cs*r1 + sn*sn*r2, sn*sn*r1 + cs*cs*r2, cs*sn*(r1 - r2)]
      scale = eps*maxval(abs(states(:, k)))/rho**2
      do a = 1, 3
        write (name, '(a,i0,a,i0)') 'art_stress_state', k, '_', a
        call check(trim(name), r(a), rr(a), 0.0_rk, 1.0e-14_rk*scale)
      end do
    end do
    call artificial_stress(states(:, 3), rho, eps, r)
    call check('art_stress_compression_zero', sum(abs(r)), 0.0_rk, 0.0_rk, 0.0_rk)
    call artificial_stress(states(:, 5), rho, eps, r)
    ! s = +-5 MPa on the diagonals: R = -eps 5e6/rho^2 n n, n = (1, 1)/sqrt 2
    call check('art_stress_shear_xx', r(1), -0.5_rk*eps*5.0e6_rk/rho**2, 1.0e-14_rk, 0.0_rk)
    call check('art_stress_shear_xy', r(3), -0.5_rk*eps*5.0e6_rk/rho**2, 1.0e-14_rk, 0.0_rk)
    call artificial_stress(states(:, 4), rho, eps, r)
    call check('art_stress_isotropic_xx', r(1), -eps*3.0e6_rk/rho**2, 1.0e-15_rk, 0.0_rk)
    call check('art_stress_isotropic_xy', r(3), 0.0_rk, 0.0_rk, 0.0_rk)
  end subroutine test_artificial_stress

  !> Johnson-Cook damage of single material points (no SPH) with copper's
  !> Johnson-Cook flow stress (hardening, no heating: the temperature is
  !> held at its value), driven at a constant equivalent strain rate:
  !> * uniaxial tension (3D, lateral stresses held at zero by bisection on the
  !>   lateral strain rate each step): the triaxiality that comes out is 1/3
  !>   and the node fails at eps_f(1/3) = D1 + D2 exp(D3/3);
  !> * pure shear (plane, p = 0): fails at D1 + D2;
  !> * pure shear at 1e3 /s: the ratio to the quasi-static failure strain is
  !>   1 + D4 ln(eps_dot*) (eps_dot* the plastic rate at failure);
  !> * pure shear at T* = 1/2: the ratio is 1 + D5/2;
  !> * elastic tension (half the yield strain): D = 0;
  !> * uniaxial strain compression (sigma* < -1/3, below the cut-off): D = 0.
  subroutine test_damage_points()
    real(rk) :: eps_fail, triax, rate_p, d_end, ref_shear, t_half
    ! pointwise values (hand: 30-digit arithmetic)
    call check('jc_eps_f_triax_third', jc_failure_strain(1.0_rk/3.0_rk, 1.0_rk, t_ref, jc_d1, jc_d2, jc_d3, jc_d4, &
               jc_d5, t_ref, t_melt, rate0), 2.32103081010474903361195638567_rk, 1.0e-14_rk, 0.0_rk)
    call check('jc_eps_f_rate1e3_T_half', jc_failure_strain(0.0_rk, 1.0e3_rk, t_ref + 0.5_rk*(t_melt - t_ref), &
               jc_d1, jc_d2, jc_d3, jc_d4, jc_d5, t_ref, t_melt, rate0), 9.2899989878408264115675432846_rk, &
               1.0e-14_rk, 0.0_rk)
    call check('jc_eps_f_slow_rate_floor', jc_failure_strain(0.0_rk, 1.0e-3_rk, t_ref, jc_d1, jc_d2, jc_d3, jc_d4, &
               jc_d5, t_ref, t_melt, rate0), jc_d1 + jc_d2, 1.0e-15_rk, 0.0_rk)
    call check('jc_damage_below_cutoff', jc_damage_increment(0.1_rk, 2.0e8_rk, 1.0e8_rk, 1.0_rk, t_ref, jc_d1, &
               jc_d2, jc_d3, jc_d4, jc_d5, t_ref, t_melt, rate0), 0.0_rk, 0.0_rk, 0.0_rk)

    call damage_point(LOAD_TENSION, 0.5_rk, t_ref, 10.0_rk, eps_fail, triax, rate_p, d_end)
    call check('damage_tension_triaxiality', triax, 1.0_rk/3.0_rk, 1.0e-6_rk, 0.0_rk)
    call check('damage_tension_eps_f_third', eps_fail, jc_d1 + jc_d2*exp(jc_d3/3.0_rk), 1.0e-2_rk, 0.0_rk)
    call check('damage_tension_eps_f_third_tight', eps_fail, jc_d1 + jc_d2*exp(jc_d3/3.0_rk), 2.0e-4_rk, 0.0_rk)

    call damage_point(LOAD_SHEAR, 0.5_rk, t_ref, 10.0_rk, eps_fail, triax, rate_p, d_end)
    ref_shear = eps_fail
    call check('damage_shear_triaxiality', triax, 0.0_rk, 0.0_rk, 1.0e-12_rk)
    call check('damage_shear_eps_f_d1_d2', eps_fail, jc_d1 + jc_d2, 2.0e-4_rk, 0.0_rk)

    call damage_point(LOAD_SHEAR, 1.0e3_rk, t_ref, 10.0_rk, eps_fail, triax, rate_p, d_end)
    call check('damage_shear_rate_plastic_rate', rate_p, 1.0e3_rk, 1.0e-2_rk, 0.0_rk)
    call check('damage_shear_rate_factor', eps_fail/ref_shear, 1.0_rk + jc_d4*log(rate_p), 3.0e-4_rk, 0.0_rk)

    t_half = t_ref + 0.5_rk*(t_melt - t_ref)
    call damage_point(LOAD_SHEAR, 0.5_rk, t_half, 20.0_rk, eps_fail, triax, rate_p, d_end)
    call check('damage_shear_temperature_factor', eps_fail/ref_shear, 1.0_rk + 0.5_rk*jc_d5, 3.0e-4_rk, 0.0_rk)

    ! elastic: half the yield strain in tension (sigma = E eps, E = 9 K G/(3 K + G))
    call damage_point(LOAD_TENSION, 0.5_rk, t_ref, 0.5_rk*jc_a*(3.0_rk*bulk_k + shear_g)/(9.0_rk*bulk_k*shear_g), &
                      eps_fail, triax, rate_p, d_end)
    call check('damage_elastic_zero', d_end, 0.0_rk, 0.0_rk, 0.0_rk)
    call check('damage_elastic_no_failure', eps_fail, -1.0_rk, 0.0_rk, 0.0_rk)
    ! uniaxial strain compression to 10 % strain: triaxiality far below -1/3, no damage
    call damage_point(LOAD_UNIAXIAL_STRAIN, 0.5_rk, t_ref, 0.1_rk, eps_fail, triax, rate_p, d_end)
    call check_le('damage_compression_triaxiality_below_cutoff', triax, -1.0_rk/3.0_rk - 0.5_rk)
    call check('damage_compression_zero', d_end, 0.0_rk, 0.0_rk, 0.0_rk)
  end subroutine test_damage_points

  !> One material point loaded at the equivalent strain rate `rate` up to
  !> the equivalent strain eps_stop, or to failure (D >= 1), at the fixed
  !> temperature temp. Returns the plastic strain at failure (-1: none), the
  !> triaxiality and the plastic strain rate of the last step, and D.
  subroutine damage_point(load, rate, temp, eps_stop, eps_fail, triax, rate_p, d_end)
    integer, intent(in) :: load
    real(rk), intent(in) :: rate, temp, eps_stop
    real(rk), intent(out) :: eps_fail, triax, rate_p, d_end
    real(rk), parameter :: deq = 2.0e-4_rk   ! equivalent strain per step
    real(rk) :: dt, tau(4), trial(4), eps_v, p, y, deps, eps_p, dmg, g, dvdx(2, 2), lo, hi, b, sig_yy, a
    real(rk) :: dtau(4), eps_eq, sy_eq
    integer :: it, step
    dt = deq/rate
    tau = 0.0_rk
    eps_v = 0.0_rk
    eps_p = 0.0_rk
    dmg = 0.0_rk
    eps_fail = -1.0_rk
    triax = 0.0_rk
    rate_p = 0.0_rk
    eps_eq = 0.0_rk
    g = rate*sqrt(3.0_rk)/2.0_rk   ! pure shear: D12 = g gives sqrt(2/3 D:D) = rate
    a = rate                       ! tension: eps_dot_xx (the equivalent rate once plastic)
    step = 0
    do while (eps_eq < eps_stop - 0.5_rk*deq)
      step = step + 1
      eps_eq = eps_eq + deq
      ! the flow stress at the imposed rate (the plastic rate of the last step would
      ! alternate between 0 and twice the rate in this explicit update)
      y = johnson_cook_flow_stress(eps_p, rate, temp, jc_a, jc_b, jc_n, jc_c, jc_m, t_ref, t_melt, rate0)
      select case (load)
      case (LOAD_TENSION)
        ! lateral strain rate b (y and z) with sigma_yy = sigma_zz = 0 after the return
        lo = -2.0_rk*a
        hi = 2.0_rk*a
        do it = 1, 200
          b = 0.5_rk*(lo + hi)
          call tension_trial(a, b, dt, tau, eps_v, y, trial, p, deps)
          sig_yy = -p + trial(2)
          if (sig_yy > 0.0_rk) then
            hi = b
          else
            lo = b
          end if
          if (hi - lo <= 1.0e-15_rk*a) exit
        end do
        call tension_trial(a, 0.5_rk*(lo + hi), dt, tau, eps_v, y, trial, p, deps)
        eps_v = eps_v + dt*(a + 2.0_rk*0.5_rk*(lo + hi))
        tau = trial
      case (LOAD_SHEAR)
        dvdx = reshape([0.0_rk, g, g, 0.0_rk], [2, 2])
        call point_step(tau, dvdx, dt, y, deps)
        p = 0.0_rk
      case default  ! uniaxial strain compression at the rate: eps_dot_xx = -rate
        dvdx = reshape([-rate, 0.0_rk, 0.0_rk, 0.0_rk], [2, 2])
        call jaumann_rate(tau(1), tau(2), tau(3), dvdx, shear_g, dtau(1), dtau(2), dtau(3), dtau(4))
        tau = tau + dt*dtau
        call radial_return(tau(1), tau(2), tau(3), tau(4), y, shear_g, deps)
        eps_v = eps_v - dt*rate
        p = -bulk_k*eps_v
      end select
      eps_p = eps_p + deps
      rate_p = deps/dt
      sy_eq = von_mises(tau(1), tau(2), tau(3), tau(4))
      if (sy_eq > 0.0_rk) triax = -p/sy_eq
      dmg = dmg + jc_damage_increment(deps, p, sy_eq, rate_p, temp, jc_d1, jc_d2, jc_d3, jc_d4, jc_d5, &
                                      t_ref, t_melt, rate0)
      if (dmg >= 1.0_rk) then
        eps_fail = eps_p
        exit
      end if
    end do
    d_end = dmg
  end subroutine damage_point

  !> One step of the 3D axisymmetric tension point: strain rates diag(a, b, b),
  !> trial deviator, return, pressure p = -K eps_v of the step's end.
  subroutine tension_trial(a, b, dt, tau, eps_v, y, trial, p, deps)
    real(rk), intent(in) :: a, b, dt, tau(4), eps_v, y
    real(rk), intent(out) :: trial(4), p, deps
    real(rk) :: m
    m = (a + 2.0_rk*b)/3.0_rk
    trial(1) = tau(1) + 2.0_rk*shear_g*(a - m)*dt
    trial(2) = tau(2) + 2.0_rk*shear_g*(b - m)*dt
    trial(3) = 0.0_rk
    trial(4) = tau(4) + 2.0_rk*shear_g*(b - m)*dt
    call radial_return(trial(1), trial(2), trial(3), trial(4), y, shear_g, deps)
    p = -bulk_k*(eps_v + dt*(a + 2.0_rk*b))
  end subroutine tension_trial

end program test_material_laws
