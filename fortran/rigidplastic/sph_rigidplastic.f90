!> The rigid-plastic model of one impact, compiled (docs/rigid-plastic.md).
!>
!> The same algorithm as the reference engine in python/erosion/rigidplastic/integrate.py (with contact.py, surface.py)
!> (Hutchings 1977; Papini & Spelt 2000): a rigid polygon (per unit thickness,
!> state x, y, vx, vy, theta, omega) on a rigid-perfectly plastic target of
!> flow pressure P. The target is held by columns x_j = x0 + j dx (j = 0..n-1):
!> column j has been swept from lo(j) to hi(j) (unswept: lo = +inf, hi = -inf)
!> and material is y < 0 outside [lo, hi]. An element ds of the outline in the
!> material that moves into it (u . n > 0) carries -P n ds and, with friction,
!> -mu P t ds against the slip; per edge the integrals are exact (u . n is
!> linear along an edge, u . t constant, the material's boundary piecewise
!> linear between columns). m dv/dt and I domega/dt are the sums; the embedded
!> Runge-Kutta 5(4) pair of Dormand & Prince (1980) with error control
!> integrates them, and after every accepted step the region the outline swept
!> (the end outline and the vertices' cubic Hermite paths) is removed.
!> Column and vertex indices in comments are 0-based, as in the Python engine.
module sph_rigidplastic
  use, intrinsic :: iso_fortran_env, only: int64
  use, intrinsic :: ieee_arithmetic, only: ieee_value, ieee_positive_inf, ieee_is_finite
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_set, SPH_ERR_INPUT, SPH_ERR_SIZE, SPH_ERR_NONFINITE
  implicit none
  private
  public :: rp_surface_t, rp_tractions_t, rp_result_t, rp_tractions, rp_simulate
  public :: RP_NHIST, RP_MAX_VERTICES, RP_STOP_STEPS, RP_STOP_REST, RP_STOP_LEFT, RP_STOP_LENGTH

  !> history rows: time, xc, yc, vx, vy, theta, omega, fx, fy, torque, contact_length
  integer, parameter :: RP_NHIST = 11
  !> the corner bit mask is an int64 (bits 0..62)
  integer, parameter :: RP_MAX_VERTICES = 63
  integer, parameter :: RP_STOP_STEPS = 1   !< the step limit
  integer, parameter :: RP_STOP_REST = 2    !< the particle came to rest in the target
  integer, parameter :: RP_STOP_LEFT = 3    !< it left the target and cannot touch it in free flight
  integer, parameter :: RP_STOP_LENGTH = 4  !< it left the target's length

  !> The target's columns (see the module header); smax is the highest material (y = 0).
  type :: rp_surface_t
    integer :: n = 0
    real(rk) :: x0 = 0.0_rk, dx = 1.0_rk, smax = 0.0_rk
    real(rk), allocatable :: lo(:), hi(:)     !< (0:n-1) the swept interval of each column
    real(rk), allocatable :: tlo(:), thi(:)   !< (0:n-1) work: the interval swept in one step
  end type rp_surface_t

  !> The contact tractions at one state.
  type :: rp_tractions_t
    real(rk) :: force(2) = 0.0_rk     !< [N/m]
    real(rk) :: torque = 0.0_rk       !< [N m/m]
    real(rk) :: cut = 0.0_rk          !< sum of u . n ds over the active elements [m^2/s]
    real(rk) :: fpow = 0.0_rk         !< mu P sum |u . t| ds [W/m]
    real(rk) :: length = 0.0_rk       !< active length [m]
    integer(int64) :: corners = 0     !< bit v set: vertex v is in contact
  end type rp_tractions_t

  !> What a run returns besides the history and the swept surface.
  type :: rp_result_t
    real(rk) :: y(8) = 0.0_rk         !< final state, the cut area and the friction work
    real(rk) :: deepest = 0.0_rk      !< lowest point a vertex reached over the target [m]
    integer :: nrows = 0, n_acc = 0, n_rej = 0, stop_code = 0
  end type rp_result_t

  ! Dormand & Prince (1980) RK5(4)7M
  real(rk), parameter :: a21 = 1.0_rk/5
  real(rk), parameter :: a31 = 3.0_rk/40, a32 = 9.0_rk/40
  real(rk), parameter :: a41 = 44.0_rk/45, a42 = -56.0_rk/15, a43 = 32.0_rk/9
  real(rk), parameter :: a51 = 19372.0_rk/6561, a52 = -25360.0_rk/2187, a53 = 64448.0_rk/6561, &
                         a54 = -212.0_rk/729
  real(rk), parameter :: a61 = 9017.0_rk/3168, a62 = -355.0_rk/33, a63 = 46732.0_rk/5247, &
                         a64 = 49.0_rk/176, a65 = -5103.0_rk/18656
  real(rk), parameter :: b1 = 35.0_rk/384, b3 = 500.0_rk/1113, b4 = 125.0_rk/192, b5 = -2187.0_rk/6784, &
                         b6 = 11.0_rk/84
  real(rk), parameter :: e1 = b1 - 5179.0_rk/57600, e3 = b3 - 7571.0_rk/16695, e4 = b4 - 393.0_rk/640, &
                         e5 = b5 - (-92097.0_rk/339200), e6 = b6 - 187.0_rk/2100, e7 = -1.0_rk/40

contains

  !> Column gap: <= 0 where (x_j, y) is in the material (about the depth inside), at most 1.
  pure real(rk) function material_gap(s, j, y, tol) result(g)
    type(rp_surface_t), intent(in) :: s
    integer, intent(in) :: j
    real(rk), intent(in) :: y, tol
    g = min(max(y - tol, min(y - s%lo(j) - tol, s%hi(j) - tol - y)), 1.0_rk)
  end function material_gap

  !> Gap of a point between columns: in the material if it is by either node of its cell;
  !> beyond the grid there is no material.
  pure real(rk) function point_gap(s, x, y, tol) result(g)
    type(rp_surface_t), intent(in) :: s
    real(rk), intent(in) :: x, y, tol
    real(rk) :: u
    integer :: jl
    u = (x - s%x0)/s%dx
    if (.not. (u >= 0.0_rk .and. u <= real(s%n - 1, rk))) then
      g = 1.0_rk
      return
    end if
    jl = min(max(int(floor(u)), 0), s%n - 2)
    g = min(material_gap(s, jl, y, tol), material_gap(s, jl + 1, y, tol))
  end function point_gap

  !> Grid coordinate of x, clamped to [-2, n + 1] (the clamp changes no index range below).
  pure real(rk) function grid_coord(s, x) result(u)
    type(rp_surface_t), intent(in) :: s
    real(rk), intent(in) :: x
    u = min(max((x - s%x0)/s%dx, -2.0_rk), real(s%n + 1, rk))
  end function grid_coord

  !> World positions (2, nv) of the body-frame vertices at centroid (xc, yc) and angle th.
  pure subroutine world_vertices(verts, xc, yc, th, w)
    real(rk), intent(in) :: verts(:, :), xc, yc, th
    real(rk), intent(out) :: w(:, :)
    real(rk) :: c, s
    c = cos(th)
    s = sin(th)
    w(1, :) = verts(1, :)*c - verts(2, :)*s + xc
    w(2, :) = verts(1, :)*s + verts(2, :)*c + yc
  end subroutine world_vertices

  !> The contact tractions on the particle at state (x, y, vx, vy, theta, omega).
  !> verts (2, nv): CCW body-frame vertices. v_slip regularises the friction's sign;
  !> an active element within corner_len of an edge's end puts that vertex in contact.
  subroutine rp_tractions(verts, state, s, p, mu, tol, v_slip, corner_len, tr)
    real(rk), intent(in) :: verts(:, :), state(:)
    type(rp_surface_t), intent(in) :: s
    real(rk), intent(in) :: p, mu, tol, v_slip, corner_len
    type(rp_tractions_t), intent(out) :: tr
    real(rk) :: w(2, size(verts, 2)), a(2), b(2), e(2), t(2), nrm(2), ra(2)
    real(rk) :: level, elen, rxn, rxt, vn, ta, tb, xa, xb, exs, h0, slope, la, sa
    real(rk) :: tp, gp, tc, gc, topen, tx, ut, sig, om
    real(rk) :: sn(2), st(2), sr, srt, sp, ssum, cut
    integer :: nv, i, ip, j0, j1, cnt, m, j
    logical :: inprev, inc, rev
    nv = size(verts, 2)
    call world_vertices(verts, state(1), state(2), state(5), w)
    om = state(6)
    level = s%smax + tol
    sn = 0.0_rk
    st = 0.0_rk
    sr = 0.0_rk
    srt = 0.0_rk
    sp = 0.0_rk
    ssum = 0.0_rk
    cut = 0.0_rk
    tr%corners = 0
    do i = 1, nv
      ip = mod(i, nv) + 1
      a = w(:, i)
      b = w(:, ip)
      if (min(a(2), b(2)) > level) cycle
      e = b - a
      elen = hypot(e(1), e(2))
      t = e/elen
      nrm = [t(2), -t(1)]
      ra = a - state(1:2)
      rxn = ra(1)*nrm(2) - ra(2)*nrm(1)
      rxt = ra(1)*t(2) - ra(2)*t(1)
      vn = state(3)*nrm(1) + state(4)*nrm(2)
      ! the part of the edge below the level
      call below(a(2) - level, b(2) - level, ta, tb)
      if (.not. tb > ta) cycle
      xa = a(1) + ta*e(1)
      xb = a(1) + tb*e(1)
      ! the grid nodes strictly between xa and xb, ordered from xa towards xb
      j0 = max(int(floor(grid_coord(s, min(xa, xb)))) + 1, 0)
      j1 = min(int(ceiling(grid_coord(s, max(xa, xb)))) - 1, s%n - 1)
      cnt = max(j1 - j0 + 1, 0)
      rev = xb < xa
      exs = e(1)
      if (exs == 0.0_rk) exs = 1.0_rk
      h0 = vn + om*rxn          ! u . n = h0 + slope tau along the edge
      slope = -om*elen
      la = 0.0_rk
      sa = 0.0_rk
      ! the runs of breakpoints (ta, the nodes, tb) in the material, cut at the crossings
      tp = ta
      gp = point_gap(s, xa, a(2) + ta*e(2), tol)
      inprev = gp <= 0.0_rk
      topen = ta
      do m = 0, cnt
        if (m < cnt) then
          j = j0 + m
          if (rev) j = j1 - m
          tc = (s%x0 + s%dx*real(j, rk) - a(1))/exs
          gc = material_gap(s, j, a(2) + tc*e(2), tol)
        else
          tc = tb
          gc = point_gap(s, xb, a(2) + tb*e(2), tol)
        end if
        inc = gc <= 0.0_rk
        if (inc .neqv. inprev) then
          tx = tp + gp/(gp - gc)*(tc - tp)
          if (inc) then
            topen = tx
          else
            call add_interval(topen, tx)
          end if
        end if
        tp = tc
        gp = gc
        inprev = inc
      end do
      if (inprev) call add_interval(topen, tb)
      sn = sn + la*nrm
      sr = sr + (rxn*la - sa)
      ssum = ssum + la
      if (mu > 0.0_rk) then
        ut = state(3)*t(1) + state(4)*t(2) + om*rxt
        sig = min(max(ut/v_slip, -1.0_rk), 1.0_rk)
        st = st + (sig*la)*t
        srt = srt + sig*rxt*la
        sp = sp + sig*ut*la
      end if
    end do
    tr%force = -p*sn
    tr%torque = -p*sr
    tr%fpow = 0.0_rk
    if (mu > 0.0_rk) then
      tr%force = tr%force - mu*p*st
      tr%torque = tr%torque - mu*p*srt
      tr%fpow = mu*p*sp
    end if
    tr%cut = cut
    tr%length = ssum

  contains

    !> The part of [o, c] (edge parameter, in the material) that moves into it: active.
    subroutine add_interval(o, c)
      real(rk), intent(in) :: o, c
      real(rk) :: lo_h, hi_h, tlo, thi, ds, tmid
      lo_h = -huge(1.0_rk)
      hi_h = huge(1.0_rk)
      if (slope > 0.0_rk) lo_h = -h0/slope
      if (slope < 0.0_rk) hi_h = -h0/slope
      if (slope == 0.0_rk .and. h0 <= 0.0_rk) return
      tlo = max(o, lo_h)
      thi = min(c, hi_h)
      if (.not. thi > tlo) return
      ds = (thi - tlo)*elen
      tmid = 0.5_rk*(tlo + thi)
      la = la + ds
      sa = sa + ds*(tmid*elen)
      cut = cut + ds*(h0 + slope*tmid)
      if (ds > tol) then  ! a graze of round-off length is no impact
        if (tlo*elen <= corner_len) tr%corners = ibset(tr%corners, i - 1)
        if (thi*elen >= elen - corner_len) tr%corners = ibset(tr%corners, ip - 1)
      end if
    end subroutine add_interval
  end subroutine rp_tractions

  !> Interval [lo, hi] of tau in [0, 1] where f1 + tau (f2 - f1) <= 0 (empty: lo >= hi).
  pure subroutine below(f1, f2, lo, hi)
    real(rk), intent(in) :: f1, f2
    real(rk), intent(out) :: lo, hi
    real(rk) :: tau
    tau = 0.0_rk
    if (f1 /= f2) tau = f1/(f1 - f2)
    lo = merge(0.0_rk, merge(tau, 1.0_rk, f2 <= 0.0_rk), f1 <= 0.0_rk)
    hi = merge(1.0_rk, merge(tau, 0.0_rk, f1 <= 0.0_rk), f2 <= 0.0_rk)
  end subroutine below

  !> Vertices (2, nv, 0:nsub) along a step: cubic Hermite of (x, y, theta) with the end rates.
  pure subroutine path_vertices(verts, y0, y1, dt, nsub, pv)
    real(rk), intent(in) :: verts(:, :), y0(:), y1(:), dt
    integer, intent(in) :: nsub
    real(rk), intent(out) :: pv(:, :, 0:)
    real(rk) :: sf, h00, h10, h01, h11, q(3)
    integer :: k
    integer, parameter :: ip(3) = [1, 2, 5], iv(3) = [3, 4, 6]
    do k = 0, nsub
      sf = real(k, rk)*(1.0_rk/real(nsub, rk))
      if (k == nsub) sf = 1.0_rk
      h00 = 2*sf**3 - 3*sf**2 + 1
      h10 = sf**3 - 2*sf**2 + sf
      h01 = -2*sf**3 + 3*sf**2
      h11 = sf**3 - sf**2
      q = h00*y0(ip) + h10*(y0(iv)*dt) + h01*y1(ip) + h11*(y1(iv)*dt)
      call world_vertices(verts, q(1), q(2), q(3), pv(:, :, k))
    end do
  end subroutine path_vertices

  !> Add the segment (xa, ya)-(xb, yb) to the step's swept columns (tlo, thi over [ja, jb]).
  pure subroutine sweep_segment(s, xa, ya, xb, yb, ja, jb)
    type(rp_surface_t), intent(inout) :: s
    real(rk), intent(in) :: xa, ya, xb, yb
    integer, intent(inout) :: ja, jb
    integer :: j0, j1, j
    real(rk) :: dxs, f, ylo, yhi
    logical :: flat
    j0 = max(int(ceiling(grid_coord(s, min(xa, xb)) - 1.0e-12_rk)), 0)
    j1 = min(int(floor(grid_coord(s, max(xa, xb)) + 1.0e-12_rk)), s%n - 1)
    if (j1 < j0) return
    dxs = xb - xa
    flat = abs(dxs) <= 1.0e-14_rk*s%dx
    do j = j0, j1
      if (flat) then
        ylo = min(ya, yb)
        yhi = max(ya, yb)
      else
        f = min(max((s%x0 + s%dx*real(j, rk) - xa)/dxs, 0.0_rk), 1.0_rk)
        ylo = ya + f*(yb - ya)
        yhi = ylo
      end if
      s%tlo(j) = min(s%tlo(j), ylo)
      s%thi(j) = max(s%thi(j), yhi)
    end do
    ja = min(ja, j0)
    jb = max(jb, j1)
  end subroutine sweep_segment

  !> Remove the material the outline swept in a step: its end outline and its vertex paths
  !> (pv, nsub sub-steps), between the lowest and highest points of each column.
  subroutine sweep_step(s, pv, nsub)
    type(rp_surface_t), intent(inout) :: s
    real(rk), intent(in) :: pv(:, :, 0:)
    integer, intent(in) :: nsub
    integer :: nv, k, i, ja, jb, j
    real(rk) :: inf
    nv = size(pv, 2)
    if (minval(pv(2, :, :)) >= 0.0_rk) return
    ja = s%n
    jb = -1
    do k = 0, nsub - 1
      do i = 1, nv
        call sweep_segment(s, pv(1, i, k), pv(2, i, k), pv(1, i, k + 1), pv(2, i, k + 1), ja, jb)
      end do
    end do
    do i = 1, nv
      k = mod(i, nv) + 1
      call sweep_segment(s, pv(1, i, nsub), pv(2, i, nsub), pv(1, k, nsub), pv(2, k, nsub), ja, jb)
    end do
    inf = ieee_value(1.0_rk, ieee_positive_inf)
    do j = ja, jb
      if (s%tlo(j) < 0.0_rk) then
        s%lo(j) = min(s%lo(j), s%tlo(j))
        s%hi(j) = max(s%hi(j), min(s%thi(j), 0.0_rk))
      end if
      s%tlo(j) = inf
      s%thi(j) = -inf
    end do
  end subroutine sweep_step

  !> Lowest y a vertex reached over the target's length (pv: its sub-sampled paths).
  real(rk) function deepest_point(s, pv) result(d)
    type(rp_surface_t), intent(in) :: s
    real(rk), intent(in) :: pv(:, :, 0:)
    real(rk) :: x_end
    x_end = s%x0 + real(s%n - 1, rk)*s%dx
    if (any(pv(1, :, :) >= s%x0 .and. pv(1, :, :) <= x_end)) then
      d = minval(pv(2, :, :), mask=pv(1, :, :) >= s%x0 .and. pv(1, :, :) <= x_end)
    else
      d = ieee_value(1.0_rk, ieee_positive_inf)  ! no vertex over the target
    end if
  end function deepest_point

  !> Integrate one impact from state0 (x, y, vx, vy, theta, omega) until the particle has left
  !> (the algorithm of python/erosion/rigidplastic.simulate). inertia > huge: it cannot rotate.
  !> s is swept in place; hist(RP_NHIST, :) and corners(:) get a row per accepted step (and the
  !> start); their size must be at least max_steps + 1.
  subroutine rp_simulate(verts, state0, mass, inertia, p, mu, rtol, max_steps, nsub, s, hist, corners, &
                         res, st)
    real(rk), intent(in) :: verts(:, :), state0(6), mass, inertia, p, mu, rtol
    integer, intent(in) :: max_steps, nsub
    type(rp_surface_t), intent(inout) :: s
    real(rk), intent(out) :: hist(:, :)
    integer(int64), intent(out) :: corners(:)
    type(rp_result_t), intent(out) :: res
    type(status_t), intent(inout) :: st
    real(rk) :: y(8), yi(8), y5(8), err(8), k(8, 7), scale(6)
    real(rk) :: radius, size_, speed0, tol, v_slip, corner_len, inv_i, x_lo, x_hi
    real(rk) :: t, dt, vmax, gap, dmax, en, deepest
    real(rk), allocatable :: vlast(:, :), pv(:, :, :), pvd(:, :, :)
    type(rp_tractions_t) :: tr
    integer :: nv, n_acc, n_rej, nrow

    nv = size(verts, 2)
    if (size(verts, 1) /= 2 .or. nv < 3 .or. nv > RP_MAX_VERTICES) then
      call status_set(st, SPH_ERR_SIZE, 'rigid-plastic: verts must be (2, nv), 3 <= nv <= 63')
      return
    end if
    if (size(hist, 1) /= RP_NHIST .or. size(hist, 2) < max_steps + 1 .or. size(corners) < max_steps + 1) then
      call status_set(st, SPH_ERR_SIZE, 'rigid-plastic: hist must be (11, >= max_steps + 1), corners >= max_steps + 1')
      return
    end if
    if (.not. (mass > 0.0_rk .and. inertia > 0.0_rk .and. p > 0.0_rk .and. mu >= 0.0_rk .and. rtol > 0.0_rk)) then
      call status_set(st, SPH_ERR_INPUT, 'rigid-plastic: need mass, inertia, P, rtol > 0 and mu >= 0')
      return
    end if
    if (max_steps < 0 .or. nsub < 1 .or. s%n < 2 .or. .not. s%dx > 0.0_rk) then
      call status_set(st, SPH_ERR_INPUT, 'rigid-plastic: need max_steps >= 0, n_sub >= 1, >= 2 columns, dx > 0')
      return
    end if
    if (.not. all(ieee_is_finite(state0)) .or. .not. all(ieee_is_finite(verts))) then
      call status_set(st, SPH_ERR_NONFINITE, 'rigid-plastic: the initial state or the vertices are not finite')
      return
    end if
    y = 0.0_rk
    y(1:6) = state0
    radius = sqrt(maxval(verts(1, :)**2 + verts(2, :)**2))
    size_ = 2.0_rk*radius
    speed0 = hypot(y(3), y(4)) + abs(y(6))*radius
    if (.not. speed0 > 0.0_rk) then
      call status_set(st, SPH_ERR_INPUT, 'rigid-plastic: the particle does not move')
      return
    end if
    allocate (vlast(2, nv), pv(2, nv, 0:nsub), pvd(2, nv, 0:4*nsub))
    allocate (s%tlo(0:s%n - 1), s%thi(0:s%n - 1))
    s%tlo = ieee_value(1.0_rk, ieee_positive_inf)
    s%thi = -s%tlo
    tol = 1.0e-9_rk*size_
    v_slip = 1.0e-3_rk*speed0   ! friction falls linearly to 0 below this slip speed (no sticking)
    corner_len = 0.02_rk*size_  ! the SPH's corner fraction (analysis.vertex_impacts)
    inv_i = 1.0_rk/inertia
    if (inertia > huge(inertia)) inv_i = 0.0_rk
    scale = [size_, size_, speed0, speed0, 1.0_rk, speed0/radius]
    x_lo = s%x0 - radius
    x_hi = s%x0 + real(s%n - 1, rk)*s%dx + radius

    t = 0.0_rk
    dt = 1.0e-4_rk*size_/speed0
    call deriv(y, k(:, 1), tr)
    nrow = 1
    call record(nrow)
    deepest = ieee_value(1.0_rk, ieee_positive_inf)
    n_acc = 0
    n_rej = 0
    call world_vertices(verts, y(1), y(2), y(5), vlast)
    do
      if (n_acc >= max_steps) then
        res%stop_code = RP_STOP_STEPS
        exit
      end if
      ! largest step: a point moves at most 1 % of the size, or half the gap above the surface
      vmax = hypot(y(3), y(4)) + abs(y(6))*radius
      gap = minval(vlast(2, :)) - s%smax
      dmax = 0.01_rk*size_
      if (tr%length == 0.0_rk) dmax = max(0.01_rk*size_, 0.5_rk*gap)
      dt = min(dt, dmax/max(vmax, 1.0e-300_rk))
      yi = y + dt*(a21*k(:, 1))
      call deriv(yi, k(:, 2))
      yi = y + dt*(a31*k(:, 1) + a32*k(:, 2))
      call deriv(yi, k(:, 3))
      yi = y + dt*(a41*k(:, 1) + a42*k(:, 2) + a43*k(:, 3))
      call deriv(yi, k(:, 4))
      yi = y + dt*(a51*k(:, 1) + a52*k(:, 2) + a53*k(:, 3) + a54*k(:, 4))
      call deriv(yi, k(:, 5))
      yi = y + dt*(a61*k(:, 1) + a62*k(:, 2) + a63*k(:, 3) + a64*k(:, 4) + a65*k(:, 5))
      call deriv(yi, k(:, 6))
      yi = y + dt*(b1*k(:, 1) + b3*k(:, 3) + b4*k(:, 4) + b5*k(:, 5) + b6*k(:, 6))
      call deriv(yi, k(:, 7))
      y5 = yi
      err = dt*(e1*k(:, 1) + e3*k(:, 3) + e4*k(:, 4) + e5*k(:, 5) + e6*k(:, 6) + e7*k(:, 7))
      en = sqrt(sum((err(1:6)/(rtol*scale))**2)/6.0_rk)
      if (.not. all(ieee_is_finite(y5))) then
        call status_set(st, SPH_ERR_NONFINITE, 'rigid-plastic: the state became non-finite')
        exit
      end if
      if (en > 1.0_rk) then
        n_rej = n_rej + 1
        dt = dt*max(0.2_rk, 0.9_rk*en**(-0.2_rk))
        if (dt < 1.0e-14_rk*size_/speed0) then
          call status_set(st, SPH_ERR_INPUT, 'rigid-plastic: the step size underflowed')
          exit
        end if
        cycle
      end if
      ! accepted: add the swept region to the surface
      call path_vertices(verts, y, y5, dt, nsub, pv)
      call sweep_step(s, pv, nsub)
      call path_vertices(verts, y, y5, dt, 4*nsub, pvd)
      deepest = min(deepest, deepest_point(s, pvd))
      t = t + dt
      y = y5
      call world_vertices(verts, y(1), y(2), y(5), vlast)
      n_acc = n_acc + 1
      call deriv(y, k(:, 1), tr)   ! against the swept target
      nrow = nrow + 1
      call record(nrow)
      dt = dt*min(5.0_rk, 0.9_rk*max(en, 1.0e-10_rk)**(-0.2_rk))
      if (hypot(y(3), y(4)) + abs(y(6))*radius < 1.0e-4_rk*speed0) then
        res%stop_code = RP_STOP_REST
        exit
      end if
      if (tr%length == 0.0_rk) then
        if (y(4) > 0.0_rk .and. y(2) - radius > s%smax) then
          res%stop_code = RP_STOP_LEFT
          exit
        end if
        if ((y(1) < x_lo .and. y(3) <= 0.0_rk) .or. (y(1) > x_hi .and. y(3) >= 0.0_rk)) then
          res%stop_code = RP_STOP_LENGTH
          exit
        end if
      end if
    end do
    res%y = y
    res%deepest = deepest
    res%nrows = nrow
    res%n_acc = n_acc
    res%n_rej = n_rej
    deallocate (s%tlo, s%thi)

  contains

    !> The rates of (x, y, vx, vy, theta, omega, cut area, friction work); tro: the tractions.
    subroutine deriv(yv, dy, tro)
      real(rk), intent(in) :: yv(8)
      real(rk), intent(out) :: dy(8)
      type(rp_tractions_t), intent(out), optional :: tro
      type(rp_tractions_t) :: tt
      call rp_tractions(verts, yv, s, p, mu, tol, v_slip, corner_len, tt)
      dy = [yv(3), yv(4), tt%force(1)/mass, tt%force(2)/mass, yv(6), tt%torque*inv_i, tt%cut, tt%fpow]
      if (present(tro)) tro = tt
    end subroutine deriv

    subroutine record(row)
      integer, intent(in) :: row
      hist(:, row) = [t, y(1:6), tr%force, tr%torque, tr%length]
      corners(row) = tr%corners
    end subroutine record
  end subroutine rp_simulate
end module sph_rigidplastic
