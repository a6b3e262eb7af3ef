!> Right-hand sides of the elastic-plastic solid in 2D plane strain (or 1D
!> uniaxial strain): the target of the erosion model (paper Eqs. 1-4).
!>
!> Per pair (i, j), with grad_i W_ij for x_i - x_j and the pair's mean h:
!> * velocity gradient L_i^ab = sum_j m_j/rho_j (v_j^a - v_i^a) dW^b, and the
!>   continuity equation drho_i/dt = -rho_i tr L_i (paper Eq. 1, first line);
!>   with grad_corr, L_i B_i^-1 instead, B_i^cb = sum_j m_j/rho_j (x_j^c - x_i^c) dW^b
!>   (Randles & Libersky 1996, Bonet & Lok 1999): exact for a linear velocity
!>   field also where the kernel is cut by a free surface (the stress rate and
!>   the density rate use it; the momentum equation is not changed);
!> * with delta > 0, the density diffusion of delta-SPH (Molteni & Colagrossi
!>   2009) added to drho_i/dt: delta c0 sum_j V_j h_ij 2 (rho_j - rho_i)
!>   (x_j - x_i) . grad_i W / |x_j - x_i|^2 (zero for a uniform density, also
!>   at a free surface; it damps the density's node-to-node noise);
!> * momentum dv_i/dt = sum_j m_j A_ij . dW + f_i/m_i (paper Eq. 1) with
!>   A_ij = (sigma_i + sigma_j)/(rho_i rho_j) (form 1, the paper's) or
!>   sigma_i/rho_i^2 + sigma_j/rho_j^2 (form 2, Liu & Liu ch. 8), minus the
!>   Monaghan viscosity Pi_ij I, plus the Gray-Monaghan-Swift (2001)
!>   artificial stress f_ij^n (R_i + R_j) when enabled;
!> * energy de_i/dt = 1/2 sum_j m_j A_ij : (v_j - v_i) (x) dW with the same
!>   A_ij, so that kinetic + internal energy is conserved pair by pair;
!> * deviatoric stress by the Jaumann rate (paper Eq. 3), tau_zz carried;
!>   pressure from the equation of state (Mie-Grueneisen, or linear);
!> * the colour-function gradient, whose direction is the outward surface
!>   normal n_i of a target node used by the contact (paper Eq. 8).
!> Particle types: itype > 0 material that moves; itype = 0 material held
!> fixed (the boundary layers: v = 0, but rho, e, tau evolve); itype < 0
!> material driven at its given velocity (a grip: v is kept as set, x moves
!> with it; rho, e, tau evolve). The force on the held and driven nodes is
!> the reaction.
!> With damage (cfg%damage = DAMAGE_JOHNSON_COOK, sph_damage) a failed node
!> (D >= 1) has p >= 0 and no deviator, and a pair with a failed node carries
!> only the compressive pressures (no shear, no tension, no artificial stress)
!> and the viscosity. A failed node's density does not fall while it is below
!> the reference density rho0 (drho_i/dt >= 0 there): a failed node pulled away
!> from its neighbours opens a crack; it does not dilate (without the floor its
!> density fell by continuity towards 0, its volume m/rho and the pair forces
!> A_ij ~ 1/rho_i grew without bound, and the step collapsed to a non-finite state).
module sph_solid
  use sph_kinds, only: rk, pi
  use sph_status, only: status_t, status_set, status_ok, SPH_ERR_INPUT
  use sph_kernels, only: KERNEL_CUBIC, kernel_w_dwdr, kernel_factor, kernel_shape, kernel_support
  use sph_neighbours, only: neighbour_list_t, verlet_t, neighbours_update, skin_fraction, NNPS_CELLS
  use sph_timers, only: timer_lap, TIMER_NEIGHBOURS
  use sph_eos, only: eos_mie_gruneisen
  use sph_strength, only: jaumann_rate, artificial_stress
  implicit none
  private
  public :: solid_config_t, solid_work_t, solid_check, solid_rates, solid_energy_rate, solid_yield_stress, &
            EOS_KIND_MG, EOS_KIND_LINEAR, STRENGTH_ELASTIC, STRENGTH_JOHNSON_COOK, STRENGTH_PERFECT, &
            DAMAGE_NONE, DAMAGE_JOHNSON_COOK, VISC_SWITCH_NONE, VISC_SWITCH_BALSARA, FLOW_RATE_PREVIOUS, &
            FLOW_RATE_IMPLICIT, window_sum

  integer, parameter :: EOS_KIND_MG = 1 !< Hugoniot polynomial form (docs/model.md)
  integer, parameter :: EOS_KIND_LINEAR = 2        !< p = rho0 c0^2 (rho/rho0 - 1) (GMS 2001 rings)
  integer, parameter :: STRENGTH_ELASTIC = 0  !< no yield
  integer, parameter :: STRENGTH_JOHNSON_COOK = 1
  integer, parameter :: STRENGTH_PERFECT = 2  !< perfectly plastic, sigma_y = jc_a
  integer, parameter :: DAMAGE_NONE = 0
  integer, parameter :: DAMAGE_JOHNSON_COOK = 1 !< Johnson-Cook 1985 failure strain (sph_damage)
  integer, parameter :: VISC_SWITCH_NONE = 0
  integer, parameter :: VISC_SWITCH_BALSARA = 1 !< Balsara (1995) shear switch of the viscosity
  integer, parameter :: FLOW_RATE_PREVIOUS = 0 !< the flow stress at the previous step's plastic rate
  integer, parameter :: FLOW_RATE_IMPLICIT = 1 !< at the rate of the step's own increment (radial_return_rate)

  !> Material and numerics of a solid run.
  type :: solid_config_t
    integer :: dim = 2
    integer :: skf = 1
    integer :: form = 1
    real(rk) :: alpha = 1.0_rk, beta = 1.0_rk, etq = 0.1_rk
    !> VISC_SWITCH_BALSARA: each pair's viscosity times (f_i + f_j)/2, f = |div v|/(|div v| + |curl v| + 1e-4 c/h)
    !> (Balsara 1995), so that it acts in compression and not in shear; VISC_SWITCH_NONE: f = 1
    integer :: visc_switch = VISC_SWITCH_NONE
    !> the strain rate of the Johnson-Cook flow stress in the plastic correction: FLOW_RATE_PREVIOUS,
    !> the node's plastic rate of the previous step; FLOW_RATE_IMPLICIT, the rate of this step's
    !> own increment, solved with it (docs/model.md)
    integer :: flow_rate = FLOW_RATE_PREVIOUS
    logical :: art_stress = .false.
    real(rk) :: as_eps = 0.3_rk, as_n = 4.0_rk, as_dp = 0.0_rk !< GMS epsilon, exponent, spacing
    logical :: grad_corr = .false.   !< velocity gradient by the corrected kernel gradient L B^-1 (Bonet & Lok 1999)
    real(rk) :: delta = 0.0_rk       !< density diffusion of delta-SPH (Molteni & Colagrossi 2009); 0: none
    logical :: xsph = .false.        !< XSPH: particles move with v + eps sum_j 2 m_j/(rho_i+rho_j) (v_j-v_i) W_ij
    real(rk) :: xsph_eps = 0.5_rk
    integer :: eos = EOS_KIND_MG
    real(rk) :: rho0 = 8960.0_rk, c0 = 3940.0_rk, s = 1.489_rk, gamma0 = 2.02_rk
    real(rk) :: shear_modulus = 46.0e9_rk
    integer :: strength = STRENGTH_JOHNSON_COOK
    real(rk) :: jc_a = 90.0e6_rk, jc_b = 292.0e6_rk, jc_n = 0.31_rk, jc_c = 0.025_rk, jc_m = 1.09_rk
    real(rk) :: t_ref = 298.0_rk, t_melt = 1356.0_rk, eps_rate_0 = 1.0_rk
    real(rk) :: cv = 383.0_rk, beta_tq = 0.9_rk
    real(rk) :: cfl = 0.3_rk
    integer :: damage = DAMAGE_NONE
    real(rk) :: jc_d1 = 0.54_rk, jc_d2 = 4.89_rk, jc_d3 = -3.03_rk, jc_d4 = 0.014_rk, jc_d5 = 1.12_rk
    !> > 0: the smoothing length at which eps_f holds as fitted; a node of smoothing length h fails at
    !> eps_f damage_href / h (a fracture energy per unit band width, Hillerborg et al. 1976); 0: eps_f as it is
    real(rk) :: damage_href = 0.0_rk
    !> > 0: the material length l (m) of the nonlocal damage (sph_nonlocal: the damage grows with the
    !> implicit-gradient average of eps_p over l); 0: the local damage
    real(rk) :: damage_length = 0.0_rk
  end type solid_config_t

  !> Scratch of the solid rates, kept between steps of one advance call.
  type :: solid_work_t
    type(neighbour_list_t) :: nl
    real(rk), allocatable :: kw(:, :)     !< (2, npairs): (dW/dr)/r and W of each pair (grad_i W = kw(1) (x_i - x_j);
                                          !< kw(1) includes the pair correction, when set)
    real(rk), allocatable :: lgrad(:, :)  !< (4, n): L11, L12, L21, L22 (L_ab = dv_a/dx_b)
    real(rk), allocatable :: normal(:, :) !< (2, n) outward surface normal, 0 inside (and 0 without want_normal)
    logical :: want_normal = .true.       !< compute the normals (only the contact uses them)
    real(rk), allocatable :: sig(:, :)    !< (3, n) in-plane sigma: xx, yy, xy
    real(rk), allocatable :: rart(:, :)   !< (3, n) artificial stress R
    real(rk), allocatable :: fpair(:, :)  !< (2, npairs) A_ij . grad_i W of the momentum equation, reused by the energy
    real(rk), allocatable :: xsph(:, :)   !< (2, n) XSPH velocity correction
    real(rk), allocatable :: rinv(:)      !< (n) 1/rho of this evaluation
    real(rk), allocatable :: vol(:)       !< (n) m/rho of this evaluation
    real(rk), allocatable :: ddiff(:)     !< (n) the density diffusion rate (delta > 0)
    real(rk), allocatable :: fvisc(:)     !< (n) the viscosity switch f of each node (1 without a switch)
    real(rk), allocatable :: s2(:, :)     !< (3, n) sigma/rho^2 (momentum form 2)
    real(rk) :: wdp = 1.0_rk              !< W(as_dp) for the artificial stress
    real(rk) :: reaction(2) = 0.0_rk      !< sum of m a over the fixed nodes: the boundary's reaction
    type(verlet_t) :: vl                  !< the pair list's skin and build state
    ! Pair sums to j go to the accumulator of i's block: a fixed number of blocks of
    ! consecutive i, each with its own window of j (blo .. bjmax) in one pool, added in
    ! block order. The blocks do not depend on the thread count, so neither do the sums.
    integer :: nblk = 0
    integer, allocatable :: blo(:), bhi(:), bjmax(:), boff(:), bfirst(:)
    real(rk), allocatable :: pool(:)      !< the windows of nc components: block b's at nc*boff(b)
    real(rk), allocatable :: acc(:, :)    !< (8, n) the window sums of each particle (window_sums)
    real(rk), allocatable :: x2(:, :), v2(:, :) !< (2, n) x and v with y = 0, for the pair loops in 1D
    logical, allocatable :: failed(:)     !< (n) D >= 1 (set from the damage in solid_rates)
    logical :: any_failed = .false.
    ! The pair correction of a graded lattice (python/erosion/model/consistency.py): grad_i W of a pair
    ! gains W_ij ((x_i - x_j) . (gcor_i - gcor_j)) (x_i - x_j), radial and antisymmetric.
    logical :: corr = .false.
    real(rk), allocatable :: gcor(:, :)   !< (2, n), set by solid_advance when given and not all zero
  end type solid_work_t

  !> Blocks of the pair sums (results are the same for any thread count up to this)
  integer, parameter :: SOLID_BLOCKS = 16

contains

  !> Check a configuration: dim and the conditions between parameters (each parameter's own
  !> allowed values are checked when it is set, sph_solid_params); the message names the keys.
  subroutine solid_check(cfg, st)
    type(solid_config_t), intent(in) :: cfg
    type(status_t), intent(inout) :: st
    if (cfg%dim /= 1 .and. cfg%dim /= 2) call status_set(st, SPH_ERR_INPUT, 'solid: dim must be 1 or 2')
    if (cfg%art_stress .and. .not. cfg%as_dp > 0.0_rk) call status_set(st, SPH_ERR_INPUT, &
      'solid: art_stress needs as_dp (the initial particle spacing) > 0')
    if (cfg%strength /= STRENGTH_ELASTIC .and. .not. cfg%cv > 0.0_rk) call status_set(st, SPH_ERR_INPUT, &
      'solid: cv must be > 0')
    if (cfg%grad_corr .and. cfg%dim /= 2) call status_set(st, SPH_ERR_INPUT, 'solid: grad_corr needs dim = 2')
    if (cfg%damage /= DAMAGE_NONE .and. cfg%strength == STRENGTH_ELASTIC) call status_set(st, SPH_ERR_INPUT, &
      'solid: damage needs a plastic strength (strength 1 or 2)')
    if (cfg%damage /= DAMAGE_NONE .and. .not. (cfg%t_melt > cfg%t_ref .and. cfg%eps_rate_0 > 0.0_rk)) &
      call status_set(st, SPH_ERR_INPUT, 'solid: damage needs t_melt > t_ref and eps_rate_0 > 0')
    if (cfg%damage_length > 0.0_rk .and. cfg%damage == DAMAGE_NONE) call status_set(st, SPH_ERR_INPUT, &
      'solid: damage_length > 0 (the nonlocal damage) needs damage = 1 (johnson-cook)')
    if (cfg%damage_length > 0.0_rk .and. cfg%damage_href > 0.0_rk) call status_set(st, SPH_ERR_INPUT, &
      'solid: damage_length > 0 (the nonlocal damage) and damage_href > 0 (eps_f scaled by h) exclude each other')
  end subroutine solid_check

  !> Current flow stress of one particle, for the strength laws other than Johnson-Cook's (a
  !> Johnson-Cook node returns through the material point sph_strength's jc_return, which
  !> evaluates its flow stress: strength_return in sph_solid_integrator).
  pure real(rk) function solid_yield_stress(cfg) result(sy)
    type(solid_config_t), intent(in) :: cfg
    select case (cfg%strength)
    case (STRENGTH_PERFECT)
      sy = cfg%jc_a
    case default
      sy = huge(1.0_rk)
    end select
  end function solid_yield_stress


  subroutine work_setup(ws, n, npairs)
    type(solid_work_t), intent(inout) :: ws
    integer, intent(in) :: n, npairs
    if (allocated(ws%lgrad)) then
      if (size(ws%lgrad, 2) /= n) deallocate (ws%lgrad, ws%normal, ws%sig, ws%rart, ws%xsph, ws%rinv, ws%s2, ws%vol, &
                                              ws%failed, ws%ddiff, ws%fvisc, ws%acc)
    end if
    if (.not. allocated(ws%lgrad)) allocate (ws%lgrad(4, n), ws%normal(2, n), ws%sig(3, n), ws%rart(3, n), &
                                              ws%xsph(2, n), ws%rinv(n), ws%s2(3, n), ws%vol(n), ws%failed(n), &
                                              ws%ddiff(n), ws%fvisc(n), ws%acc(8, n))
    if (allocated(ws%kw)) then
      if (size(ws%kw, 2) < npairs) deallocate (ws%kw, ws%fpair)
    end if
    if (.not. allocated(ws%kw)) allocate (ws%kw(2, max(npairs + npairs/4, 16)), ws%fpair(2, max(npairs + npairs/4, 16)))
  end subroutine work_setup

  !> The blocks of i and their windows of j, from the current pair list.
  subroutine blocks_setup(ws, n)
    type(solid_work_t), intent(inout) :: ws
    integer, intent(in) :: n
    integer :: b, i, k, total, nb
    nb = max(1, min(SOLID_BLOCKS, n))
    if (allocated(ws%blo)) then
      if (size(ws%blo) /= nb) deallocate (ws%blo, ws%bhi, ws%bjmax, ws%boff, ws%bfirst)
    end if
    if (.not. allocated(ws%blo)) allocate (ws%blo(nb), ws%bhi(nb), ws%bjmax(nb), ws%boff(nb + 1), ws%bfirst(nb))
    ws%nblk = nb
    do b = 1, nb
      ws%blo(b) = int(int(b - 1, 8)*n/nb) + 1
      ws%bhi(b) = int(int(b, 8)*n/nb)
      ws%bjmax(b) = ws%bhi(b)
      do i = ws%blo(b), ws%bhi(b)
        do k = ws%nl%start(i), ws%nl%start(i + 1) - 1
          ws%bjmax(b) = max(ws%bjmax(b), ws%nl%nbr(k))
        end do
      end do
    end do
    ws%boff(1) = 0
    do b = 1, nb
      ws%boff(b + 1) = ws%boff(b) + (ws%bjmax(b) - ws%blo(b) + 1)
    end do
    ! the first block whose window reaches into block b
    do b = 1, nb
      ws%bfirst(b) = b
      do i = 1, b - 1
        if (ws%bjmax(i) >= ws%blo(b)) then
          ws%bfirst(b) = i
          exit
        end if
      end do
    end do
    total = ws%boff(nb + 1)
    if (allocated(ws%pool)) then
      if (size(ws%pool) < 8*total) deallocate (ws%pool)
    end if
    if (.not. allocated(ws%pool)) allocate (ws%pool(8*(total + total/8 + 16)))
  end subroutine blocks_setup

  !> The pair sums of particle i (in block bi): its entries in the windows of
  !> nc components that hold it (block b's window is pool(nc*boff(b) + 1:),
  !> nc values per particle from blo(b) to bjmax(b)), added in block order
  !> (the same order for any thread count).
  pure subroutine window_sum(ws, bi, i, nc, s)
    type(solid_work_t), intent(in) :: ws
    integer, intent(in) :: bi, i, nc
    real(rk), intent(out) :: s(nc)
    integer :: b, o
    s = 0.0_rk
    do b = ws%bfirst(bi), bi
      if (ws%bjmax(b) >= i) then
        o = nc*(ws%boff(b) + i - ws%blo(b))
        s = s + ws%pool(o + 1:o + nc)
      end if
    end do
  end subroutine window_sum

  !> window_sum for every particle of block bi at once, into ws%acc(1:nc, blo(bi):bhi(bi)):
  !> the same additions in the same (block) order for each particle, so bitwise the same
  !> sums, with the loop over the block's particles innermost (contiguous in the pool).
  subroutine window_sums(ws, bi, nc)
    type(solid_work_t), intent(inout) :: ws
    integer, intent(in) :: bi, nc
    integer :: b, i, o, ilo, ihi
    ilo = ws%blo(bi)
    ihi = ws%bhi(bi)
    ws%acc(1:nc, ilo:ihi) = 0.0_rk
    do b = ws%bfirst(bi), bi
      o = nc*(ws%boff(b) - ws%blo(b))
      do i = ilo, min(ihi, ws%bjmax(b))
        ws%acc(1:nc, i) = ws%acc(1:nc, i) + ws%pool(o + nc*i + 1:o + nc*(i + 1))
      end do
    end do
  end subroutine window_sums

  !> Pressure and sound speed of one particle (bulk c from the EOS).
  pure elemental subroutine solid_eos(cfg, rho, e, p, c)
    type(solid_config_t), intent(in) :: cfg
    real(rk), intent(in) :: rho, e
    real(rk), intent(out) :: p, c
    if (cfg%eos == EOS_KIND_LINEAR) then
      p = cfg%rho0*cfg%c0**2*(rho/cfg%rho0 - 1.0_rk)
      c = cfg%c0
    else
      call eos_mie_gruneisen(rho, e, cfg%rho0, cfg%c0, cfg%s, cfg%gamma0, p, c)
    end if
  end subroutine solid_eos

  !> One evaluation of the solid right-hand sides.
  !> In: x, v (predicted), rho, e, tau (4, n: xx, yy, xy, zz), h, mass, itype.
  !> Out: dv (dim, n) internal acceleration, drho, dtau (4, n), p, c (the
  !> longitudinal wave speed sqrt(c_bulk^2 + 4G/(3 rho)), used by the CFL and
  !> the viscosity), and ws%normal for the contact. The energy rate is
  !> solid_energy_rate's, once the time-centred velocity is known; it reuses
  !> the pair forces A_ij . grad_i W kept here (ws%fpair).
  !> dmg (optional, with cfg%damage /= 0): the damage; nodes with dmg >= 1
  !> are failed (their tau must be zero on entry).
  subroutine solid_rates(cfg, n, x, v, mass, rho, e, tau, h, itype, dv, drho, dtau, p, c, ws, st, dmg)
    type(solid_config_t), intent(in) :: cfg
    integer, intent(in) :: n
    real(rk), intent(in) :: x(cfg%dim, n), v(cfg%dim, n), mass(n), rho(n), e(n), tau(4, n), h(n)
    integer, intent(in) :: itype(n)
    real(rk), intent(out) :: dv(cfg%dim, n), drho(n), dtau(4, n)
    real(rk), intent(inout) :: p(n), c(n)
    type(solid_work_t), intent(inout) :: ws
    type(status_t), intent(inout) :: st
    real(rk), intent(in), optional :: dmg(n)
    integer :: i, dim, as_ni
    real(rk) :: hmean, wdp_inv, shape_inv
    logical :: rebuilt

    dim = cfg%dim
    ! The Verlet pair list (sph_neighbours: skin_fraction of max h), and its blocks when rebuilt.
    call neighbours_update(ws%nl, ws%vl, NNPS_CELLS, dim, n, x, h, kernel_support(cfg%skf), skin_fraction, st, &
                           rebuilt)
    if (.not. status_ok(st)) return
    if (rebuilt) call blocks_setup(ws, n)
    call work_setup(ws, n, ws%nl%npairs)
    call timer_lap(TIMER_NEIGHBOURS)
    ws%any_failed = .false.
    if (cfg%damage /= DAMAGE_NONE .and. present(dmg)) then
      ws%failed(:) = dmg >= 1.0_rk
      ws%any_failed = any(ws%failed)
    end if
    as_ni = 0
    wdp_inv = 0.0_rk
    if (cfg%art_stress) then
      if (abs(cfg%as_n - anint(cfg%as_n)) == 0.0_rk .and. cfg%as_n >= 1.0_rk .and. cfg%as_n <= 16.0_rk) &
        as_ni = nint(cfg%as_n)
      hmean = sum(h)/n
      ws%wdp = kernel_factor(cfg%skf, dim, hmean)*kernel_shape(cfg%skf, cfg%as_dp/hmean)
      wdp_inv = 1.0_rk/ws%wdp
    end if
    ! Where h varies (a graded lattice, h following the spacing) each pair is normalised by
    ! W(dp_ij, h_ij) with dp_ij/h_ij = as_dp/min(h): its own spacing, not the mean h's.
    shape_inv = 0.0_rk
    if (cfg%art_stress .and. minval(h) < maxval(h)) shape_inv = 1.0_rk/kernel_shape(cfg%skf, cfg%as_dp/minval(h))
    ! The pair loops work on 2-row positions and velocities (y = 0 in 1D).
    if (dim == 2) then
      call rates_pairs(cfg, n, x, v, mass, rho, e, tau, h, dv, drho, dtau, p, c, ws, as_ni, wdp_inv, shape_inv)
    else
      call two_rows(n, x, ws%x2)
      call two_rows(n, v, ws%v2)
      call rates_pairs(cfg, n, ws%x2, ws%v2, mass, rho, e, tau, h, dv, drho, dtau, p, c, ws, as_ni, wdp_inv, &
                       shape_inv)
    end if
    ! The force of the target on its fixed layers, then hold them.
    ws%reaction = 0.0_rk
    do i = 1, n
      if (itype(i) <= 0) then
        ws%reaction(1:dim) = ws%reaction(1:dim) + mass(i)*dv(:, i)
        dv(:, i) = 0.0_rk
      end if
    end do
  end subroutine solid_rates

  !> a(1, :) into b(2, :) with b(2, :) = 0 (the 1D state for the 2-row pair loops).
  subroutine two_rows(n, a, b)
    integer, intent(in) :: n
    real(rk), intent(in) :: a(n)
    real(rk), intent(inout), allocatable :: b(:, :)
    if (allocated(b)) then
      if (size(b, 2) /= n) deallocate (b)
    end if
    if (.not. allocated(b)) allocate (b(2, n))
    b(1, :) = a
    b(2, :) = 0.0_rk
  end subroutine two_rows

  !> The two pair passes and the per-particle work between them.
  subroutine rates_pairs(cfg, n, x, v, mass, rho, e, tau, h, dv, drho, dtau, p, c, ws, as_ni, wdp_inv, shape_inv)
    type(solid_config_t), intent(in) :: cfg
    integer, intent(in) :: n, as_ni
    real(rk), intent(in) :: x(2, n), v(2, n), mass(n), rho(n), e(n), tau(4, n), h(n), wdp_inv, shape_inv
    real(rk), intent(out) :: dv(cfg%dim, n), drho(n), dtau(4, n)
    real(rk), intent(inout) :: p(n), c(n)
    type(solid_work_t), intent(inout) :: ws
    integer :: i, b, bi, dim
    real(rk) :: s8(8), gi(2), gnorm, lmat(2, 2), divv
    logical :: cubic2d

    dim = cfg%dim
    cubic2d = cfg%skf == KERNEL_CUBIC .and. dim == 2
    !$omp parallel default(shared) private(i, b, bi, s8, gi, gnorm, lmat, divv)
    !$omp do schedule(static)
    do i = 1, n
      ws%vol(i) = mass(i)/rho(i)
    end do
    !$omp end do
    ! Pass 1: kernels, velocity gradient, colour gradient, XSPH.
    !$omp do schedule(static)
    do b = 1, ws%nblk
      call pass1_block(ws%blo(b), ws%bhi(b), ws%bjmax(b), n, cfg%skf, dim, cubic2d, cfg%xsph, ws%want_normal, &
                       x, v, h, ws%vol, &
                       rho, mass, ws%nl%start, ws%nl%nbr, ws%kw, ws%pool(8*ws%boff(b) + 1:8*ws%boff(b + 1)), &
                       ws%corr, ws%gcor)
    end do
    !$omp end do
    !$omp do schedule(static)
    do bi = 1, ws%nblk
      call window_sums(ws, bi, 8)
      do i = ws%blo(bi), ws%bhi(bi)
        s8 = ws%acc(1:8, i)
        ws%lgrad(1:4, i) = s8(1:4)
        gi = s8(5:6)
        ws%xsph(1:2, i) = cfg%xsph_eps*s8(7:8)
        ! grad C points into the body at a free surface: n = -grad C / |grad C|,
        ! and zero where |grad C| h < 0.3 (inside the body, where it vanishes).
        gnorm = sqrt(gi(1)**2 + gi(2)**2)
        if (gnorm*h(i) > 0.3_rk) then
          ws%normal(:, i) = -gi/gnorm
        else
          ws%normal(:, i) = 0.0_rk
        end if
      end do
    end do
    !$omp end do
    if (cfg%grad_corr .or. cfg%delta > 0.0_rk) then
      ! B_i and the density diffusion into the pool (the loop above ended every read of the
      ! pass-1 sums), then L_i B_i^-1
      !$omp do schedule(static)
      do b = 1, ws%nblk
        call extra_block(ws%blo(b), ws%bhi(b), ws%bjmax(b), n, x, h, rho, ws%vol, ws%nl%start, ws%nl%nbr, ws%kw, &
                         ws%pool(5*ws%boff(b) + 1:5*ws%boff(b + 1)))
      end do
      !$omp end do
      !$omp do schedule(static)
      do bi = 1, ws%nblk
        call window_sums(ws, bi, 5)
        do i = ws%blo(bi), ws%bhi(bi)
          s8(1:5) = ws%acc(1:5, i)
          if (cfg%grad_corr) call correct_gradient(s8(1:4), ws%lgrad(:, i))
          ws%ddiff(i) = cfg%delta*cfg%c0*s8(5)
        end do
      end do
      !$omp end do
    end if

    ! Per particle: density rate, EOS, stress rate, stress, artificial stress.
    !$omp do schedule(static)
    do i = 1, n
      drho(i) = -rho(i)*(ws%lgrad(1, i) + ws%lgrad(4, i))
      if (cfg%delta > 0.0_rk) drho(i) = drho(i) + ws%ddiff(i)
      call solid_eos(cfg, rho(i), e(i), p(i), c(i))
      if (ws%any_failed) then
        if (ws%failed(i)) then
          p(i) = max(p(i), 0.0_rk)  ! a failed node carries no tension
          ! nor does it dilate below the reference density: what opens is a crack between nodes
          if (rho(i) < cfg%rho0) drho(i) = max(drho(i), 0.0_rk)
        end if
      end if
      c(i) = sqrt(c(i)**2 + 4.0_rk*cfg%shear_modulus/(3.0_rk*rho(i)))
      lmat(1, 1) = ws%lgrad(1, i)
      lmat(1, 2) = ws%lgrad(2, i)
      lmat(2, 1) = ws%lgrad(3, i)
      lmat(2, 2) = ws%lgrad(4, i)
      if (cfg%shear_modulus > 0.0_rk) then
        call jaumann_rate(tau(1, i), tau(2, i), tau(3, i), lmat, cfg%shear_modulus, &
                          dtau(1, i), dtau(2, i), dtau(3, i), dtau(4, i))
      else
        dtau(:, i) = 0.0_rk
      end if
      ws%sig(1, i) = -p(i) + tau(1, i)
      ws%sig(2, i) = -p(i) + tau(2, i)
      ws%sig(3, i) = tau(3, i)
      ws%rinv(i) = 1.0_rk/rho(i)
      ws%s2(:, i) = ws%sig(:, i)*ws%rinv(i)**2
      if (cfg%visc_switch == VISC_SWITCH_BALSARA) then
        divv = abs(ws%lgrad(1, i) + ws%lgrad(4, i))
        ws%fvisc(i) = divv/(divv + abs(ws%lgrad(3, i) - ws%lgrad(2, i)) + 1.0e-4_rk*c(i)/h(i))
      else
        ws%fvisc(i) = 1.0_rk
      end if
      if (cfg%art_stress) then
        call artificial_stress(ws%sig(:, i), rho(i), cfg%as_eps, ws%rart(:, i))
      else
        ws%rart(:, i) = 0.0_rk
      end if
    end do
    !$omp end do

    ! Pass 2: momentum (the barrier above ended every read of the pass-1 sums in the pool).
    !$omp do schedule(static)
    do b = 1, ws%nblk
      call pass2_block(ws%blo(b), ws%bhi(b), ws%bjmax(b), n, cfg, as_ni, wdp_inv, shape_inv, x, v, h, rho, mass, c, &
                       ws%sig, ws%rinv, ws%s2, ws%rart, ws%nl%start, ws%nl%nbr, ws%kw, ws%fpair, &
                       ws%pool(2*ws%boff(b) + 1:2*ws%boff(b + 1)), ws%any_failed, ws%failed, p, ws%fvisc)
    end do
    !$omp end do
    !$omp do schedule(static)
    do bi = 1, ws%nblk
      call window_sums(ws, bi, 2)
      do i = ws%blo(bi), ws%bhi(bi)
        dv(:, i) = ws%acc(1:dim, i)
      end do
    end do
    !$omp end do
    !$omp end parallel
  end subroutine rates_pairs

  !> Pass 1 over the particles ilo..ihi of one block: W and grad_i W of each
  !> pair (kept for pass 2 and the energy), and the pair sums of the velocity
  !> gradient (1:4), the colour gradient (5:6, if colour) and the XSPH velocity (7:8),
  !> those of i and of j both into the block's window win(:, ilo:jhi).
  subroutine pass1_block(ilo, ihi, jhi, n, skf, dim, cubic2d, xsph, colour, x, v, h, vol, rho, mass, start, nbr, &
                         kw, win, corr, gcor)
    integer, intent(in) :: ilo, ihi, jhi, n, skf, dim
    logical, intent(in) :: cubic2d, xsph, colour, corr
    real(rk), intent(in) :: gcor(2, *)
    real(rk), intent(in) :: x(2, n), v(2, n), h(n), vol(n), rho(n), mass(n)
    integer, intent(in) :: start(n + 1), nbr(*)
    real(rk), intent(inout) :: kw(2, *)
    real(rk), intent(out) :: win(8, ilo:jhi)
    integer :: i, j, k
    real(rk) :: dx(2), dw(2), dvv(2), li(4), gi(2), xi(2), vi(2), rr, hi, hinv_i, hinv, q, t, fac, vo, vj, wk, wq, g
    real(rk) :: rsinv, r2
    logical :: inside
    real(rk), parameter :: CUBIC_2D = 15.0_rk/(7.0_rk*pi)

    win = 0.0_rk
    do i = ilo, ihi
      vo = vol(i)
      hi = h(i)
      hinv_i = 1.0_rk/hi
      li = 0.0_rk
      gi = 0.0_rk
      xi = 0.0_rk
      vi = v(:, i)
      do k = start(i), start(i + 1) - 1
        j = nbr(k)
        dx(1) = x(1, i) - x(1, j)
        dx(2) = x(2, i) - x(2, j)
        r2 = dx(1)**2 + dx(2)**2
        rr = sqrt(r2)
        if (cubic2d) then
          ! The 2D cubic spline with one division per pair (1/r, used on the outer piece
          ! only); inside q <= 1, (dW/dr)/r = fac (1.5 q - 2)/h^2. The arithmetic of
          ! sph_fluid's cubic_pair, written out here so that it stays inlined in the hot
          ! loop (a call into another module is not inlined without LTO) and branch-free.
          if (h(j) == hi) then
            hinv = hinv_i  ! 2/(h + h) is 1/h exactly: no division for equal h
          else
            hinv = 2.0_rk/(hi + h(j))
          end if
          q = rr*hinv
          fac = CUBIC_2D*hinv*hinv
          ! Both pieces, then a selection (no branch to mispredict; 1/r is not used for q <= 1,
          ! where it may be infinite).
          t = 2.0_rk - q
          g = -0.5_rk*fac*t*t*hinv/rr
          if (xsph) rsinv = 1.0_rk/(rho(i) + rho(j))
          ! Zero outside the support by the search's own test, r^2 < (kappa (h_i + h_j)/2)^2,
          ! whatever q rounds to: the extra pairs of a Verlet list add exact zeros.
          inside = q <= 2.0_rk .and. r2 < (hi + h(j))**2
          wk = merge(fac*(2.0_rk/3.0_rk - q*q + 0.5_rk*q*q*q), &
                     merge(fac*t*t*t*(1.0_rk/6.0_rk), 0.0_rk, inside), q <= 1.0_rk)
          g = merge(fac*hinv*hinv*(1.5_rk*q - 2.0_rk), merge(g, 0.0_rk, inside), q <= 1.0_rk)
        else
          call kernel_w_dwdr(skf, dim, rr, 0.5_rk*(hi + h(j)), wk, wq)
          if (rr > 0.0_rk) then
            g = wq/rr
          else
            g = 0.0_rk
          end if
          if (xsph) rsinv = 1.0_rk/(rho(i) + rho(j))
        end if
        if (corr) g = g + wk*(dx(1)*(gcor(1, i) - gcor(1, j)) + dx(2)*(gcor(2, i) - gcor(2, j)))
        dw = g*dx
        kw(1, k) = g
        kw(2, k) = wk
        dvv = v(:, j) - vi
        ! L_ab += V_j (v_j - v_i)_a dW_b ; for j: V_i (v_j - v_i)_a dW_b as well
        vj = vol(j)
        li(1) = li(1) + vj*dvv(1)*dw(1)
        li(2) = li(2) + vj*dvv(1)*dw(2)
        li(3) = li(3) + vj*dvv(2)*dw(1)
        li(4) = li(4) + vj*dvv(2)*dw(2)
        win(1, j) = win(1, j) + vo*dvv(1)*dw(1)
        win(2, j) = win(2, j) + vo*dvv(1)*dw(2)
        win(3, j) = win(3, j) + vo*dvv(2)*dw(1)
        win(4, j) = win(4, j) + vo*dvv(2)*dw(2)
        if (colour) then
          gi = gi + vj*dw
          win(5:6, j) = win(5:6, j) - vo*dw
        end if
        if (xsph) then
          wq = 2.0_rk*wk*rsinv
          xi = xi + mass(j)*wq*dvv
          win(7:8, j) = win(7:8, j) - mass(i)*wq*dvv
        end if
      end do
      win(1:4, i) = win(1:4, i) + li
      win(5:6, i) = win(5:6, i) + gi
      win(7:8, i) = win(7:8, i) + xi
    end do
  end subroutine pass1_block

  !> The sums of the particles ilo..ihi of one block (and of their j) into its window
  !> win(:, ilo:jhi), from the kernel gradients of pass 1: B_i^cb = sum_j V_j (x_j - x_i)^c
  !> grad_i W^b (1:4 = 11, 12, 21, 22) and the density diffusion sum (5)
  !> sum_j V_j h_ij 2 (rho_j - rho_i) (x_j - x_i) . grad_i W / |x_j - x_i|^2.
  subroutine extra_block(ilo, ihi, jhi, n, x, h, rho, vol, start, nbr, kw, win)
    integer, intent(in) :: ilo, ihi, jhi, n
    real(rk), intent(in) :: x(2, n), h(n), rho(n), vol(n)
    integer, intent(in) :: start(n + 1), nbr(*)
    real(rk), intent(in) :: kw(2, *)
    real(rk), intent(out) :: win(5, ilo:jhi)
    integer :: i, j, k
    real(rk) :: dx(2), bi(5), t(5)
    win = 0.0_rk
    do i = ilo, ihi
      bi = 0.0_rk
      do k = start(i), start(i + 1) - 1
        j = nbr(k)
        dx = x(:, j) - x(:, i)
        ! (x_j - x_i) (x) grad_i W with grad_i W = -kw(1) dx, the same for j (with V_i);
        ! (x_j - x_i) . grad_i W / r^2 = -kw(1); the diffusion of j has (rho_i - rho_j)
        t(1:4) = -kw(1, k)*[dx(1)*dx(1), dx(1)*dx(2), dx(2)*dx(1), dx(2)*dx(2)]
        t(5) = -kw(1, k)*(h(i) + h(j))*(rho(j) - rho(i))
        bi = bi + vol(j)*t
        win(1:4, j) = win(1:4, j) + vol(i)*t(1:4)
        win(5, j) = win(5, j) - vol(i)*t(5)
      end do
      win(:, i) = win(:, i) + bi
    end do
  end subroutine extra_block

  !> l (11, 12, 21, 22) times the inverse of b (the same order): the corrected gradient;
  !> l unchanged where b is near singular (a node with too few neighbours to span 2D).
  pure subroutine correct_gradient(b, l)
    real(rk), intent(in) :: b(4)
    real(rk), intent(inout) :: l(4)
    real(rk) :: det, bi(4), l0(4)
    det = b(1)*b(4) - b(2)*b(3)
    if (.not. det > 1.0e-2_rk*max(b(1)*b(4), 1.0e-300_rk)) return
    bi = [b(4), -b(2), -b(3), b(1)]/det
    l0 = l
    l(1) = l0(1)*bi(1) + l0(2)*bi(3)
    l(2) = l0(1)*bi(2) + l0(2)*bi(4)
    l(3) = l0(3)*bi(1) + l0(4)*bi(3)
    l(4) = l0(3)*bi(2) + l0(4)*bi(4)
  end subroutine correct_gradient

  !> Pass 2 over the particles ilo..ihi of one block: A_ij of each pair (kept
  !> for the energy) and the momentum sums into the block's window win(:, ilo:jhi).
  !> With anyf, a pair with a failed node (failed(i) or failed(j)) carries only
  !> the compressive parts max(p, 0) of both pressures, and the viscosity.
  subroutine pass2_block(ilo, ihi, jhi, n, cfg, as_ni, wdp_inv, shape_inv, x, v, h, rho, mass, c, sig, rinv, s2, &
                         rart, start, nbr, kw, fpair, win, anyf, failed, p, fvisc)
    integer, intent(in) :: ilo, ihi, jhi, n, as_ni
    type(solid_config_t), intent(in) :: cfg
    real(rk), intent(in) :: wdp_inv, shape_inv, x(2, n), v(2, n), h(n), rho(n), mass(n), c(n)
    real(rk), intent(in) :: sig(3, n), rinv(n), s2(3, n), rart(3, n)
    integer, intent(in) :: start(n + 1), nbr(*)
    real(rk), intent(in) :: kw(2, *)
    real(rk), intent(inout) :: fpair(2, *)
    real(rk), intent(out) :: win(2, ilo:jhi)
    logical, intent(in) :: anyf, failed(n)
    real(rk), intent(in) :: p(n), fvisc(n)
    integer :: i, j, k
    real(rk) :: dx(2), dw(2), dvv(2), vi(2), fi(2), fij(2), aij(3), fn, vr, rr, mh, rbar, hinv, muv, piv, pc
    logical :: broken

    win = 0.0_rk
    do i = ilo, ihi
      fi = 0.0_rk
      vi = v(:, i)
      do k = start(i), start(i + 1) - 1
        j = nbr(k)
        dx = x(:, i) - x(:, j)
        dw = kw(1, k)*dx
        dvv = v(:, j) - vi
        broken = .false.
        if (anyf) broken = failed(i) .or. failed(j)
        if (broken) then
          ! across a failed pair: compression only, isotropic
          if (cfg%form == 1) then
            pc = -(max(p(i), 0.0_rk) + max(p(j), 0.0_rk))*(rinv(i)*rinv(j))
          else
            pc = -(max(p(i), 0.0_rk)*rinv(i)**2 + max(p(j), 0.0_rk)*rinv(j)**2)
          end if
          aij = [pc, pc, 0.0_rk]
        else if (cfg%form == 1) then
          aij = (sig(:, i) + sig(:, j))*(rinv(i)*rinv(j))
        else
          aij = s2(:, i) + s2(:, j)
        end if
        if (cfg%art_stress .and. .not. broken) then
          if (shape_inv > 0.0_rk) then
            fn = kw(2, k)*shape_inv/kernel_factor(cfg%skf, cfg%dim, 0.5_rk*(h(i) + h(j)))
          else
            fn = kw(2, k)*wdp_inv
          end if
          if (as_ni == 4) then
            fn = fn*fn
            fn = fn*fn  ! GMS's n = 4 by two multiplications
          else if (as_ni > 0) then
            fn = fn**as_ni  ! a whole exponent by multiplications, not pow()
          else
            fn = fn**cfg%as_n
          end if
          aij = aij + fn*(rart(:, i) + rart(:, j))
        end if
        ! Monaghan viscosity (Liu & Liu eq. 4.66) for approaching pairs (vr < 0):
        ! mu = h vr/(r^2 + (eta h)^2), Pi = (beta mu - alpha cbar) mu/rhobar, with one
        ! division, computed for every pair and selected (no branch to mispredict).
        vr = -(dvv(1)*dx(1) + dvv(2)*dx(2))
        rr = dx(1)*dx(1) + dx(2)*dx(2)
        mh = 0.5_rk*(h(i) + h(j))
        rbar = 0.5_rk*(rho(i) + rho(j))
        hinv = 1.0_rk/((rr + (cfg%etq*mh)**2)*rbar)
        muv = mh*vr*rbar*hinv
        piv = merge((cfg%beta*muv - cfg%alpha*0.5_rk*(c(i) + c(j)))*mh*vr*hinv, 0.0_rk, vr < 0.0_rk)
        ! (f = 1 without a switch: 0.5 (1 + 1) = 1 exactly, so the product leaves piv bitwise as it is)
        piv = piv*(0.5_rk*(fvisc(i) + fvisc(j)))
        aij(1) = aij(1) - piv
        aij(2) = aij(2) - piv
        fij(1) = aij(1)*dw(1) + aij(3)*dw(2)
        fij(2) = aij(3)*dw(1) + aij(2)*dw(2)
        fpair(:, k) = fij
        fi = fi + mass(j)*fij
        win(:, j) = win(:, j) - mass(i)*fij
      end do
      win(:, i) = win(:, i) + fi
    end do
  end subroutine pass2_block

  !> The energy equation with the time-centred velocity vbar = (v_{n-1/2} + v_{n+1/2})/2
  !> and the A_ij of this step's momentum equation:
  !> de_i/dt = 1/2 sum_j m_j A_ij : (vbar_j - vbar_i) (x) dW. With the
  !> leapfrog's kinetic energy change m vbar . dv this makes the work of the
  !> internal forces cancel exactly, step by step.
  subroutine solid_energy_rate(cfg, n, mass, vbar, de, ws)
    type(solid_config_t), intent(in) :: cfg
    integer, intent(in) :: n
    real(rk), intent(in) :: mass(n), vbar(cfg%dim, n)
    real(rk), intent(out) :: de(n)
    type(solid_work_t), intent(inout) :: ws
    if (cfg%dim == 2) then
      call energy_pairs(n, mass, vbar, de, ws)
    else
      call two_rows(n, vbar, ws%v2)
      call energy_pairs(n, mass, ws%v2, de, ws)
    end if
  end subroutine solid_energy_rate

  subroutine energy_pairs(n, mass, vbar, de, ws)
    integer, intent(in) :: n
    real(rk), intent(in) :: mass(n), vbar(2, n)
    real(rk), intent(out) :: de(n)
    type(solid_work_t), intent(inout) :: ws
    integer :: i, b, bi
    !$omp parallel default(shared) private(i, b, bi)
    !$omp do schedule(static)
    do b = 1, ws%nblk
      call energy_block(ws%blo(b), ws%bhi(b), ws%bjmax(b), n, mass, vbar, ws%nl%start, ws%nl%nbr, ws%fpair, &
                        ws%pool(ws%boff(b) + 1:ws%boff(b + 1)))
    end do
    !$omp end do
    !$omp do schedule(static)
    do bi = 1, ws%nblk
      call window_sums(ws, bi, 1)
      do i = ws%blo(bi), ws%bhi(bi)
        de(i) = ws%acc(1, i)
      end do
    end do
    !$omp end do
    !$omp end parallel
  end subroutine energy_pairs

  !> The energy sums of the particles ilo..ihi of one block into its window.
  subroutine energy_block(ilo, ihi, jhi, n, mass, vbar, start, nbr, fpair, win)
    integer, intent(in) :: ilo, ihi, jhi, n
    real(rk), intent(in) :: mass(n), vbar(2, n)
    integer, intent(in) :: start(n + 1), nbr(*)
    real(rk), intent(in) :: fpair(2, *)
    real(rk), intent(out) :: win(ilo:jhi)
    integer :: i, j, k
    real(rk) :: dvv(2), vi(2), eij, ei
    win = 0.0_rk
    do i = ilo, ihi
      ei = 0.0_rk
      vi = vbar(:, i)
      do k = start(i), start(i + 1) - 1
        j = nbr(k)
        dvv = vbar(:, j) - vi
        eij = 0.5_rk*(fpair(1, k)*dvv(1) + fpair(2, k)*dvv(2))
        ei = ei + mass(j)*eij
        win(j) = win(j) + mass(i)*eij
      end do
      win(i) = win(i) + ei
    end do
  end subroutine energy_block

end module sph_solid
