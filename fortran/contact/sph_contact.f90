!> The rigid polygonal particle and its contact with the SPH target
!> (paper section 2.2, Eqs. 5-9).
!>
!> The body is given by boundary points at a fixed spacing along its outline,
!> in the body frame (relative to the centroid) with their outward normals
!> (paper Eq. 7, computed in Python from the neighbours k-1, k+1). For a
!> target node i within h_ik = (h_i + h_k)/2 of boundary point k, the
!> penetration (paper Eq. 8) is
!>   p = sqrt(h_ik^2 - r^2 + (n . r)^2) - |n . r|,  r = r_k - r_i,
!> with n the average normal (n_k - n_i)/2 normalised to unit length (the
!> paper leaves its length open; for an interior node n_i = 0 and n = n_k).
!> Each node takes one contact force (paper Eq. 5 sums f_nj over the SPH
!> nodes j in contact), from the nearest boundary point within h_ik.
!> Two penetration models. Model 2 is Eq. 8 as printed, with the force
!> along n_k: the depth of the node inside a circle of radius h_ik about the
!> boundary point, measured along n. That force is not the gradient of any
!> potential (it is normal while the depth changes with the tangential
!> offset), and nodes sliding past the boundary points gain energy (measured
!> here: +15 to +57 % of the impact energy). Model 1 (default) takes the
!> average normal along the line from the boundary point to the node,
!> n = (x_i - x_k)/|x_i - x_k|, in Eqs. 8-9: then p = h_ik - |r| and the
!> force is central; with one partner (the nearest point) per node it derives
!> from the potential of the distance to the nearest boundary point, so the
!> contact conserves energy.
!> The normal force (paper Eq. 9), along n_k and pushing the node out,
!>   f = (1 - chi) max(m_i p / dt^2, 2 m_i c_i p / (dt |r|)),
!> acts on the node and, opposite, on the body; Coulomb friction
!> |f_t| <= mu |f_n| opposes the tangential slip (mu = 0 by default; the paper
!> names a tangential force but gives no law). Force and torque on the body
!> are summed over all contacts (F_tol, T_tol of Eqs. 5-6).
!> The contact distance is the paper's h_ik times the body's `range` (1 by
!> default): the particle rides on the top nodes about h_ik - d/2 above the
!> surface, which at h = 1.2 d is most of a shallow crater; a range tied to
!> the spacing (range = 0.5 d / h_ik: the nodes' half spacing) lets the
!> outline reach the surface itself. h_ik is replaced by range x h_ik in
!> every formula above, so the radial model stays conservative.
module sph_contact
  use, intrinsic :: iso_fortran_env, only: int64
  use sph_kinds, only: rk
  use sph_neighbours, only: neighbour_list_t, neighbours_near
  use sph_status, only: status_t, status_set, SPH_ERR_INPUT
  implicit none
  private
  public :: body_t, contact_forces, body_points_world, body_check, body_set_constants, contact_law_names, BODY_NONE, BODY_FREE, &
            BODY_PRESCRIBED

  integer, parameter :: BODY_NONE = 0        !< no body
  integer, parameter :: BODY_FREE = 1        !< rigid body moved by the contact forces (Eqs. 5-6)
  integer, parameter :: BODY_PRESCRIBED = 2  !< rigid body moving at its given velocity (a punch)

  !> The contact laws (body_t%model): a law is one routine (law_radial, law_paper) and one line
  !> of contact_law; its number is its place in CONTACT_LAWS, the names Python and the case use.
  integer, parameter :: CONTACT_RADIAL = 1, CONTACT_PAPER = 2
  character(len=8), parameter :: CONTACT_LAWS(2) = [character(len=8) :: 'radial', 'paper']

  !> A rigid polygonal body.
  type :: body_t
    integer :: mode = BODY_NONE
    integer :: nb = 0
    real(rk), allocatable :: pb(:, :)   !< (2, nb) boundary points, body frame (centroid at 0)
    real(rk), allocatable :: nbf(:, :)  !< (2, nb) outward unit normals, body frame
    integer, allocatable :: corner(:)   !< (nb) the polygon vertex (1-based) a point lies near, 0: none
    real(rk) :: hb = 0.0_rk             !< smoothing length h_k of the boundary points
    real(rk) :: mass = 1.0_rk, inertia = 1.0_rk
    real(rk) :: xc(2) = 0.0_rk, vc(2) = 0.0_rk, theta = 0.0_rk, omega = 0.0_rk
    real(rk) :: chi = 0.0_rk, mu = 0.0_rk
    integer :: model = CONTACT_RADIAL   !< the contact law: its place in CONTACT_LAWS
    real(rk) :: range = 1.0_rk          !< contact distance as a multiple of h_ik (1: the paper's h_ik)
    ! results of the last force evaluation
    real(rk) :: force(2) = 0.0_rk, torque = 0.0_rk
    integer :: ncontact = 0
    real(rk) :: max_pen = 0.0_rk
    integer(int64) :: corners = 0_int64 !< bit v-1 set: vertex v (v <= 62) touched the target
    ! scratch of contact_forces, kept between steps
    real(rk), allocatable :: best_pen(:), best_r(:), pw(:, :), nw(:, :)
    integer, allocatable :: best_k(:), touched(:)
  end type body_t

contains

  !> The body's constants (all but its boundary points and its state), set in one place for
  !> api_solid_advance and erosion-sph; body_check checks them.
  pure subroutine body_set_constants(b, mode, model, hb, crange, mass, inertia, chi, mu)
    type(body_t), intent(inout) :: b
    integer, intent(in) :: mode, model
    real(rk), intent(in) :: hb, crange, mass, inertia, chi, mu
    b%mode = mode
    b%model = model
    b%hb = hb
    b%range = crange
    b%mass = mass
    b%inertia = inertia
    b%chi = chi
    b%mu = mu
  end subroutine body_set_constants

  !> Check the body's switches and contact constants; the message names the key and what is allowed.
  subroutine body_check(b, st)
    type(body_t), intent(in) :: b
    type(status_t), intent(inout) :: st
    character(len=40) :: buf
    if (b%mode /= BODY_NONE .and. b%mode /= BODY_FREE .and. b%mode /= BODY_PRESCRIBED) then
      write (buf, '(i0)') b%mode
      call status_set(st, SPH_ERR_INPUT, 'body: mode = '//trim(buf)//': must be 0 (none), 1 (free) or 2 (prescribed)')
    end if
    if (b%mode == BODY_NONE) return
    if (b%model < 1 .or. b%model > size(CONTACT_LAWS)) then
      write (buf, '(i0)') b%model
      call status_set(st, SPH_ERR_INPUT, 'body: model = '//trim(buf)//': must be '//trim(contact_law_names(.true.)))
    end if
    write (buf, '(g0.8)') b%chi
    if (.not. (b%chi >= 0.0_rk .and. b%chi < 1.0_rk)) &
      call status_set(st, SPH_ERR_INPUT, 'body: chi = '//trim(adjustl(buf))//': must be in [0, 1)')
    write (buf, '(g0.8)') b%mu
    if (.not. (b%mu >= 0.0_rk .and. b%mu <= huge(b%mu))) &
      call status_set(st, SPH_ERR_INPUT, 'body: mu = '//trim(adjustl(buf))//': must be >= 0')
    write (buf, '(g0.8)') b%range
    if (.not. (b%range > 0.0_rk .and. b%range <= huge(b%range))) &
      call status_set(st, SPH_ERR_INPUT, 'body: range = '//trim(adjustl(buf))//': must be > 0')
    write (buf, '(g0.8)') b%hb
    if (b%nb > 0 .and. .not. (b%hb > 0.0_rk .and. b%hb <= huge(b%hb))) &
      call status_set(st, SPH_ERR_INPUT, 'body: hb = '//trim(adjustl(buf))//': must be > 0')
  end subroutine body_check

  !> Boundary points and normals in the world frame at the body's pose.
  pure subroutine body_points_world(b, pw, nw)
    type(body_t), intent(in) :: b
    real(rk), intent(out) :: pw(2, b%nb), nw(2, b%nb)
    real(rk) :: cs, sn
    integer :: k
    cs = cos(b%theta)
    sn = sin(b%theta)
    do k = 1, b%nb
      pw(1, k) = b%xc(1) + cs*b%pb(1, k) - sn*b%pb(2, k)
      pw(2, k) = b%xc(2) + sn*b%pb(1, k) + cs*b%pb(2, k)
      nw(1, k) = cs*b%nbf(1, k) - sn*b%nbf(2, k)
      nw(2, k) = sn*b%nbf(1, k) + cs*b%nbf(2, k)
    end do
  end subroutine body_points_world

  !> Contact forces between the body and the target nodes (2D).
  !> fnode (2, n) receives the forces on the nodes (added); the body's force,
  !> torque about its centroid, contact count and largest penetration are set.
  !> nl must hold the cell grid of the target built this step; its cell edge
  !> must be at least the largest h_ik (true for kappa h_max >= 2 h_max).
  subroutine contact_forces(b, n, x, v, mass, c, h, normal, itype, dt, time, nl, fnode, tcon, idxbuf)
    type(body_t), intent(inout) :: b
    integer, intent(in) :: n, itype(n)
    real(rk), intent(in) :: x(2, n), v(2, n), mass(n), c(n), h(n), normal(2, n), dt, time
    real(rk), intent(inout) :: tcon(3, n) !< first and last time each node was in contact (< 0: never),
                                          !! and its deepest penetration as a fraction of h_ik
    type(neighbour_list_t), intent(in) :: nl
    real(rk), intent(inout) :: fnode(2, n)
    integer, allocatable, intent(inout) :: idxbuf(:)
    real(rk) :: r(2), nav(2), hik, rn, rr, pen, fmag, ft(2), vrel(2), vt(2), &
                vtn, arm(2), f(2), radius, nlen, vtl, plo(2), phi(2), nlo(2), nhi(2), hnear
    integer :: k, q, i, cnt, m, ntouch
    b%force = 0.0_rk
    b%torque = 0.0_rk
    b%ncontact = 0
    b%max_pen = 0.0_rk
    b%corners = 0_int64
    if (b%mode == BODY_NONE .or. b%nb == 0) return
    if (allocated(b%best_pen)) then
      if (size(b%best_pen) /= n .or. size(b%pw, 2) /= b%nb) deallocate (b%best_pen, b%best_r, b%best_k, b%touched, &
                                                                        b%pw, b%nw)
    end if
    if (.not. allocated(b%best_pen)) then
      allocate (b%best_pen(n), b%best_r(n), b%best_k(n), b%touched(n), b%pw(2, b%nb), b%nw(2, b%nb))
      b%best_pen = 0.0_rk
    end if
    call body_points_world(b, b%pw, b%nw)
    ! The search radius. A node i touches point k only within b%range (h_i + hb)/2
    ! of it, at most radius0 (the largest h): so only the nodes in the points' box
    ! widened by radius0 can touch, and the largest h among them (hnear) bounds
    ! the search exactly. On a graded target hnear is the fine h, not the
    ! coarsest level's. Points farther than that from the box of those nodes
    ! have no partner and are not searched. The partners found, and their
    ! order, are those of the search with radius0.
    radius = b%range*(0.5_rk*(maxval(h) + b%hb))
    plo = minval(b%pw, dim=2) - radius
    phi = maxval(b%pw, dim=2) + radius
    hnear = -1.0_rk
    nlo = huge(1.0_rk)
    nhi = -huge(1.0_rk)
    do i = 1, n
      if (x(1, i) < plo(1) .or. x(1, i) > phi(1) .or. x(2, i) < plo(2) .or. x(2, i) > phi(2)) cycle
      hnear = max(hnear, h(i))
      nlo = min(nlo, x(:, i))
      nhi = max(nhi, x(:, i))
    end do
    radius = b%range*(0.5_rk*(hnear + b%hb))
    ntouch = 0
    ! One contact per SPH node (paper Eq. 5: f_nj is the force on node j): the
    ! boundary point that penetrates it most.
    do k = 1, b%nb
      if (hnear < 0.0_rk) exit
      if (any(b%pw(:, k) < nlo - radius) .or. any(b%pw(:, k) > nhi + radius)) cycle
      do
        call neighbours_near(nl, 2, n, x, b%pw(:, k), radius, idxbuf, cnt)
        if (cnt <= size(idxbuf)) exit
        deallocate (idxbuf)
        allocate (idxbuf(2*cnt))
      end do
      do q = 1, cnt
        i = idxbuf(q)
        hik = b%range*(0.5_rk*(h(i) + b%hb))
        r = b%pw(:, k) - x(:, i)
        rr = r(1)**2 + r(2)**2
        if (rr >= hik*hik .or. rr <= 0.0_rk) cycle
        nav = 0.5_rk*(b%nw(:, k) - normal(:, i))
        nlen = sqrt(nav(1)**2 + nav(2)**2)
        if (nlen <= 1.0e-12_rk) cycle
        nav = nav/nlen
        rn = nav(1)*r(1) + nav(2)*r(2)
        call contact_law(b%model, .false., hik, rr, rn, 0.0_rk, r, 0.0_rk, b%nw(:, k), pen, f)
        if (pen <= 0.0_rk) cycle
        ! the nearest boundary point in range is the node's contact partner
        if (b%best_pen(i) > 0.0_rk .and. rr >= b%best_r(i)**2) cycle
        if (b%best_pen(i) <= 0.0_rk) then
          ntouch = ntouch + 1
          b%touched(ntouch) = i
        end if
        b%best_pen(i) = pen
        b%best_k(i) = k
        b%best_r(i) = sqrt(rr)
      end do
    end do
    do m = 1, ntouch
      i = b%touched(m)
      k = b%best_k(i)
      pen = b%best_pen(i)
      fmag = (1.0_rk - b%chi)*max(mass(i)*pen/dt**2, 2.0_rk*mass(i)*c(i)*pen/(dt*b%best_r(i)))
      call contact_law(b%model, .true., 0.0_rk, 0.0_rk, 0.0_rk, fmag, x(:, i) - b%pw(:, k), b%best_r(i), &
                       b%nw(:, k), pen, f)
      if (b%mu > 0.0_rk) then
        ! Coulomb friction against the slip of the node relative to the body point
        arm = b%pw(:, k) - b%xc
        vrel = v(:, i) - (b%vc + b%omega*[-arm(2), arm(1)])
        vtn = vrel(1)*b%nw(1, k) + vrel(2)*b%nw(2, k)
        vt = vrel - vtn*b%nw(:, k)
        vtl = sqrt(vt(1)**2 + vt(2)**2)
        if (vtl > 0.0_rk) then
          ft = -b%mu*fmag*vt/vtl
          f = f + ft
        end if
      end if
      if (itype(i) > 0) fnode(:, i) = fnode(:, i) + f
      b%force = b%force - f
      arm = x(:, i) - b%xc
      b%torque = b%torque - (arm(1)*f(2) - arm(2)*f(1))
      b%max_pen = max(b%max_pen, pen)
      if (allocated(b%corner)) then
        if (b%corner(k) > 0 .and. b%corner(k) <= 62) b%corners = ibset(b%corners, b%corner(k) - 1)
      end if
      if (tcon(1, i) < 0.0_rk) tcon(1, i) = time
      tcon(2, i) = time
      tcon(3, i) = max(tcon(3, i), pen/(b%range*(0.5_rk*(h(i) + b%hb))))
    end do
    do m = 1, ntouch
      b%best_pen(b%touched(m)) = 0.0_rk
    end do
    b%ncontact = ntouch
  end subroutine contact_forces

  !> The contact law `model`: without force, the penetration pen of a node at r = x_k - x_i
  !> (rr = |r|^2, rn = n . r with n the average normal, hik the contact distance); with force,
  !> the force f of magnitude fmag on the node at d = x_i - x_k (|d| = dist) from its partner
  !> point, whose outward normal is nk. A new law: one routine like these and one line here.
  pure subroutine contact_law(model, force, hik, rr, rn, fmag, d, dist, nk, pen, f)
    integer, intent(in) :: model
    logical, intent(in) :: force
    real(rk), intent(in) :: hik, rr, rn, fmag, d(2), dist, nk(2)
    real(rk), intent(inout) :: pen, f(2)
    select case (model)
    case (CONTACT_PAPER); call law_paper(force, hik, rr, rn, fmag, nk, pen, f)
    case default; call law_radial(force, hik, rr, fmag, d, dist, pen, f)
    end select
  end subroutine contact_law

  !> Model 1 (radial, the default): the average normal along the line from the boundary point to
  !> the node, so p = h_ik - |r| and the force is central (it conserves energy).
  pure subroutine law_radial(force, hik, rr, fmag, d, dist, pen, f)
    logical, intent(in) :: force
    real(rk), intent(in) :: hik, rr, fmag, d(2), dist
    real(rk), intent(inout) :: pen, f(2)
    if (force) then
      f = fmag*d/dist
    else
      pen = hik - sqrt(rr)
    end if
  end subroutine law_radial

  !> Model 2 (paper): Eq. 8 as printed, the depth inside the circle of radius h_ik about the
  !> boundary point along n, and the force along the point's normal n_k.
  pure subroutine law_paper(force, hik, rr, rn, fmag, nk, pen, f)
    logical, intent(in) :: force
    real(rk), intent(in) :: hik, rr, rn, fmag, nk(2)
    real(rk), intent(inout) :: pen, f(2)
    if (force) then
      f = fmag*nk
    else
      pen = sqrt(hik*hik - rr + rn*rn) - abs(rn)
    end if
  end subroutine law_paper

  !> The names of the contact laws in order (model 1, 2, ...), blank-separated; with numbered,
  !> as '1 (radial) or 2 (paper)' for a message.
  function contact_law_names(numbered) result(t)
    logical, intent(in) :: numbered
    character(len=200) :: t
    character(len=12) :: num
    integer :: m
    t = ''
    do m = 1, size(CONTACT_LAWS)
      if (numbered) then
        write (num, '(i0)') m
        if (m > 1 .and. m == size(CONTACT_LAWS)) then
          t = trim(t)//' or'
        else if (m > 1) then
          t = trim(t)//','
        end if
        t = trim(t)//' '//trim(num)//' ('//trim(CONTACT_LAWS(m))//')'
      else
        t = trim(t)//' '//trim(CONTACT_LAWS(m))
      end if
    end do
    t = adjustl(t)
  end function contact_law_names
end module sph_contact
