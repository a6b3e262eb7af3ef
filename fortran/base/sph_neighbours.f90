!> Neighbour search: all pairs (i, j), j > i, with |x_i - x_j| < kappa (h_i + h_j)/2.
!>
!> Two methods behind one interface (`neighbours_build`):
!> * NNPS_DIRECT: the O(N^2) all-pairs search of the book (Liu & Liu sec. 4.4.1),
!>   kept as the oracle of the fast search;
!> * NNPS_CELLS: a cell linked list (counting sort by cell), O(N), any h per
!>   particle, any domain size, no caps: the cell edge is kappa max(h), enlarged
!>   only when a sparse domain would need more than `4 n + 64` cells.
!> The result is a half list grouped by i (CSR: `start`, `nbr`) in ascending i,
!> built in parallel by contiguous blocks of i with per-thread buffers that are
!> concatenated in thread order, so the list is the same for any thread count.
!> When h varies (a graded lattice, h from 1.2 d to 1.2 x 16 d), cells sized
!> for max(h) would hold hundreds of the finest particles each; then the cells
!> are sized for min(h), each particle searches the cells within its own reach
!> kappa h_i + skin_i and keeps the partners of smaller h (equal h: larger
!> index), since kappa (h_i + h_j)/2 <= kappa max(h_i, h_j): every pair is found
!> once, from its larger-h side, and filed under its smaller index.
!> Buffers grow when needed and are kept between calls. `neighbours_update`
!> keeps a Verlet list (the pairs within kappa h + skin, rebuilt once a particle
!> has moved skin/2) for the solid and the fluid's cell list.
module sph_neighbours
  use sph_kinds, only: rk
  use sph_status, only: status_t, status_set, status_ok, SPH_ERR_INPUT, SPH_ERR_NONFINITE
  !$ use omp_lib, only: omp_get_thread_num, omp_get_num_threads
  implicit none
  private
  public :: neighbour_list_t, neighbours_build, neighbours_near, NNPS_DIRECT, NNPS_CELLS
  public :: verlet_t, neighbours_update, skin_fraction, pair_within

  integer, parameter :: NNPS_DIRECT = 1 !< all-pairs search
  integer, parameter :: NNPS_CELLS = 2  !< cell linked list

  type :: int_buffer_t
    integer, allocatable :: j(:)
    integer :: n = 0
  end type int_buffer_t

  !> A half neighbour list grouped by i: the neighbours of i are
  !> nbr(start(i) : start(i+1)-1), all > i.
  type :: neighbour_list_t
    integer :: n = 0        !< particles
    integer :: npairs = 0   !< pairs
    integer, allocatable :: start(:), nbr(:), count(:)
    type(int_buffer_t), allocatable :: buf(:)
    integer, allocatable :: cell_start(:), cell_fill(:), cell_of(:), order(:)
    real(rk) :: xmin(3) = 0.0_rk, cell = 1.0_rk
    integer :: ncell(3) = 1
  end type neighbour_list_t

  !> A Verlet list: the pairs within kappa h + skin, kept until a particle has
  !> moved skin/2 since the build (or any h has changed).
  type :: verlet_t
    real(rk), allocatable :: x_build(:, :), h_build(:) !< positions and h at the last build
    real(rk) :: skin = 0.0_rk    !< skin of the current list (a length)
    real(rk) :: frac = 0.0_rk    !< with scaled: the skin of each pair is frac (h_i + h_j)/2
    logical :: scaled = .false.  !< per-pair skins (h varies): rebuilt once any particle has moved frac h_i/2
    logical :: have_list = .false.
    integer :: builds = 0        !< builds so far
  end type verlet_t

  !> Verlet skin of the cell-list searches as a fraction of max(h): the list
  !> holds the pairs within kappa h + skin. Pairs beyond the kernel's support
  !> add exact zeros to the pair sums, so the results do not depend on it;
  !> 0 rebuilds the list at every evaluation.
  real(rk) :: skin_fraction = 0.1_rk

contains

  !> The pair list of x, h: rebuilt (with a skin of fraction max(h)) when there is
  !> none yet, n, dim or an h has changed, or a particle has moved skin/2 since the
  !> last build; kept otherwise. rebuilt tells which. Where h varies, the skin of a
  !> pair is the fraction of its mean h instead (a skin of max(h) would multiply the
  !> finest particles' pairs), and the list is rebuilt once any particle i has moved
  !> fraction h_i/2: a pair closer than kappa hbar then was within kappa hbar + skin.
  subroutine neighbours_update(nl, vl, method, dim, n, x, h, kappa, fraction, st, rebuilt)
    type(neighbour_list_t), intent(inout) :: nl
    type(verlet_t), intent(inout) :: vl
    integer, intent(in) :: method, dim, n
    real(rk), intent(in) :: x(dim, n), h(n), kappa, fraction
    type(status_t), intent(inout) :: st
    logical, intent(out) :: rebuilt
    rebuilt = list_is_stale(vl, nl, dim, n, x, h)
    if (.not. rebuilt) return
    vl%skin = max(fraction, 0.0_rk)*maxval(h)
    vl%frac = max(fraction, 0.0_rk)
    vl%scaled = minval(h) < maxval(h)
    if (vl%scaled) then
      call neighbours_build(nl, method, dim, n, x, h, kappa, st, skin_frac=vl%frac)
    else
      call neighbours_build(nl, method, dim, n, x, h, kappa, st, vl%skin)
    end if
    vl%have_list = .false.
    if (.not. status_ok(st)) return
    if (allocated(vl%x_build)) then
      if (size(vl%x_build, 2) /= n .or. size(vl%x_build, 1) /= dim) deallocate (vl%x_build, vl%h_build)
    end if
    if (.not. allocated(vl%x_build)) allocate (vl%x_build(dim, n), vl%h_build(n))
    vl%x_build = x
    vl%h_build = h
    vl%have_list = .true.
    vl%builds = vl%builds + 1
  end subroutine neighbours_update

  !> True if i and j are closer than kappa (h_i + h_j)/2: the criterion of the
  !> search without a skin, in its arithmetic (to skip a Verlet list's extra pairs).
  pure logical function pair_within(dim, xi, xj, hi, hj, kappa) result(yes)
    integer, intent(in) :: dim
    real(rk), intent(in) :: xi(dim), xj(dim), hi, hj, kappa
    real(rk) :: r2, rc
    integer :: m
    r2 = 0.0_rk
    do m = 1, dim
      r2 = r2 + (xi(m) - xj(m))**2
    end do
    rc = kappa*0.5_rk*(hi + hj)
    yes = r2 < rc*rc
  end function pair_within

  !> True when the list must be rebuilt: none yet, no skin, another n, dim or h, or a
  !> particle has moved more than skin/2 since the build.
  logical function list_is_stale(vl, nl, dim, n, x, h) result(stale)
    type(verlet_t), intent(in) :: vl
    type(neighbour_list_t), intent(in) :: nl
    integer, intent(in) :: dim, n
    real(rk), intent(in) :: x(dim, n), h(n)
    real(rk) :: d2
    integer :: i
    logical :: hchanged
    stale = .true.
    if (.not. vl%have_list .or. vl%skin <= 0.0_rk) return
    if (nl%n /= n .or. size(vl%x_build, 1) /= dim) return
    d2 = 0.0_rk
    hchanged = .false.
    if (vl%scaled) then
      ! d2: the largest (moved / (frac h_i))^2
      !$omp parallel do default(shared) private(i) reduction(max:d2) reduction(.or.:hchanged) schedule(static)
      do i = 1, n
        d2 = max(d2, sum((x(:, i) - vl%x_build(:, i))**2)/(vl%frac*vl%h_build(i))**2)
        hchanged = hchanged .or. h(i) /= vl%h_build(i)
      end do
      !$omp end parallel do
      stale = hchanged .or. 4.0_rk*d2 >= 1.0_rk
      return
    end if
    !$omp parallel do default(shared) private(i) reduction(max:d2) reduction(.or.:hchanged) schedule(static)
    do i = 1, n
      d2 = max(d2, sum((x(:, i) - vl%x_build(:, i))**2))
      hchanged = hchanged .or. h(i) /= vl%h_build(i)
    end do
    !$omp end parallel do
    stale = hchanged .or. 4.0_rk*d2 >= vl%skin**2
  end function list_is_stale

  !> Build the half pair list of the n particles at x(dim, n) with smoothing lengths h(n).
  !> skin (optional, >= 0, a length): list the pairs closer than kappa (h_i + h_j)/2 + skin,
  !> so that the list stays complete while no particle moves more than skin/2.
  !> skin_frac (optional, >= 0, instead of skin): the skin of a pair is skin_frac (h_i + h_j)/2.
  subroutine neighbours_build(nl, method, dim, n, x, h, kappa, st, skin, skin_frac)
    type(neighbour_list_t), intent(inout) :: nl
    integer, intent(in) :: method, dim, n
    real(rk), intent(in) :: x(dim, n), h(n), kappa
    type(status_t), intent(inout) :: st
    real(rk), intent(in), optional :: skin, skin_frac
    integer :: nt, tid, i, k, p
    real(rk) :: sk, sf
    if (dim < 1 .or. dim > 3) then
      call status_set(st, SPH_ERR_INPUT, 'neighbours: dim must be 1, 2 or 3')
      return
    end if
    if (method /= NNPS_DIRECT .and. method /= NNPS_CELLS) then
      call status_set(st, SPH_ERR_INPUT, 'neighbours: nnps must be 1 (direct) or 2 (cell list)')
      return
    end if
    if (.not. all(abs(x) <= huge(1.0_rk)) .or. .not. all(abs(h) <= huge(1.0_rk))) then
      call status_set(st, SPH_ERR_NONFINITE, 'neighbours: a position or smoothing length is not finite')
      return
    end if
    nt = 1
    !$omp parallel
    !$omp single
    !$ nt = omp_get_num_threads()
    !$omp end single
    !$omp end parallel
    sk = 0.0_rk
    if (present(skin)) sk = max(skin, 0.0_rk)
    sf = 0.0_rk
    if (present(skin_frac)) sf = max(skin_frac, 0.0_rk)
    call ensure_capacity(nl, n, nt)
    if (n > 0 .and. (present(skin_frac) .or. (method == NNPS_CELLS .and. minval(h) < maxval(h)))) then
      call build_varying(nl, method, dim, n, x, h, kappa, sk, sf, nt)
      return
    end if
    if (method == NNPS_CELLS) call bin_particles(nl, dim, n, x, maxval(h)*kappa + sk)

    !$omp parallel default(shared) private(tid) num_threads(nt)
    tid = 0
    !$ tid = omp_get_thread_num()
    call search_block(nl, method, dim, n, x, h, kappa, sk, tid, nt)
    !$omp end parallel

    ! Concatenate the per-thread buffers in thread order (= ascending i).
    call rows_from_counts(nl, n)
    p = 0
    do tid = 1, nt
      k = nl%buf(tid)%n
      nl%nbr(p + 1:p + k) = nl%buf(tid)%j(1:k)
      p = p + k
    end do
    nl%n = n
  end subroutine neighbours_build

  !> start(:) from count(:), and room in nbr for the pairs.
  subroutine rows_from_counts(nl, n)
    type(neighbour_list_t), intent(inout) :: nl
    integer, intent(in) :: n
    integer :: i
    nl%start(1) = 1
    do i = 1, n
      nl%start(i + 1) = nl%start(i) + nl%count(i)
    end do
    nl%npairs = nl%start(n + 1) - 1
    if (size(nl%nbr) < nl%npairs) then
      deallocate (nl%nbr)
      allocate (nl%nbr(max(nl%npairs + nl%npairs/4, 16)))
    end if
  end subroutine rows_from_counts

  subroutine ensure_capacity(nl, n, nt)
    type(neighbour_list_t), intent(inout) :: nl
    integer, intent(in) :: n, nt
    integer :: t
    if (allocated(nl%start)) then
      if (size(nl%start) /= n + 1) deallocate (nl%start, nl%count, nl%cell_of, nl%order)
    end if
    if (.not. allocated(nl%start)) then
      allocate (nl%start(n + 1), nl%count(n), nl%cell_of(n), nl%order(n))
    end if
    if (.not. allocated(nl%nbr)) allocate (nl%nbr(max(16, 8*n)))
    if (allocated(nl%buf)) then
      if (size(nl%buf) /= nt) deallocate (nl%buf)
    end if
    if (.not. allocated(nl%buf)) then
      allocate (nl%buf(nt))
      do t = 1, nt
        allocate (nl%buf(t)%j(max(16, 8*n/nt)))
      end do
    end if
  end subroutine ensure_capacity

  !> Cell geometry shared by binning and search.
  pure subroutine cell_grid(dim, n, x, cell_in, xmin, cell, ncell)
    integer, intent(in) :: dim, n
    real(rk), intent(in) :: x(dim, n), cell_in
    real(rk), intent(out) :: xmin(3), cell
    integer, intent(out) :: ncell(3)
    real(rk) :: ext(3), total
    integer :: d
    real(rk), parameter :: tiny_cell = 1.0e-300_rk
    xmin = 0.0_rk
    ext = 0.0_rk
    do d = 1, dim
      xmin(d) = minval(x(d, :))
      ext(d) = maxval(x(d, :)) - xmin(d)
    end do
    cell = max(cell_in, tiny_cell)
    do
      ncell = 1
      total = 1.0_rk
      do d = 1, dim
        total = total*(aint(ext(d)/cell) + 1.0_rk)  ! in reals: an integer floor could overflow
      end do
      if (total <= 4.0_rk*n + 64.0_rk) exit
      cell = cell*(total/(4.0_rk*n + 64.0_rk))**(1.0_rk/dim)*1.0001_rk
    end do
    do d = 1, dim
      ncell(d) = int(aint(ext(d)/cell)) + 1  ! at most 4 n + 64 in all
    end do
  end subroutine cell_grid

  pure integer function cell_coord(xd, xmin, cell, nc)
    real(rk), intent(in) :: xd, xmin, cell
    integer, intent(in) :: nc
    cell_coord = int(min(max((xd - xmin)/cell, 0.0_rk), real(nc - 1, rk)))  ! clipped before the conversion
  end function cell_coord

  !> The block of cells (0-based, per dimension) around the cell of a point: the
  !> neighbouring cells, or with reach (a length) beyond the cell edge, all cells within it.
  pure subroutine cell_range(nl, dim, point, lo, hi, reach)
    type(neighbour_list_t), intent(in) :: nl
    integer, intent(in) :: dim
    real(rk), intent(in) :: point(dim)
    integer, intent(out) :: lo(3), hi(3)
    real(rk), intent(in), optional :: reach
    integer :: m, c3, nr
    nr = 1
    if (present(reach)) then
      if (reach > nl%cell) nr = int(reach/nl%cell) + 1
    end if
    lo = 0
    hi = 0
    do m = 1, dim
      c3 = cell_coord(point(m), nl%xmin(m), nl%cell, nl%ncell(m))
      lo(m) = max(c3 - nr, 0)
      hi(m) = min(c3 + nr, nl%ncell(m) - 1)
    end do
  end subroutine cell_range

  !> Counting sort of the particles by cell.
  subroutine bin_particles(nl, dim, n, x, cell_in)
    type(neighbour_list_t), intent(inout) :: nl
    integer, intent(in) :: dim, n
    real(rk), intent(in) :: x(dim, n), cell_in
    real(rk) :: xmin(3), cell
    integer :: ncell(3), i, d, c, nct, stride
    call cell_grid(dim, n, x, cell_in, xmin, cell, ncell)
    nct = product(ncell)
    if (allocated(nl%cell_start)) then
      if (size(nl%cell_start) < nct + 1) deallocate (nl%cell_start, nl%cell_fill)
    end if
    if (.not. allocated(nl%cell_start)) allocate (nl%cell_start(nct + 1), nl%cell_fill(nct))
    nl%xmin = xmin
    nl%cell = cell
    nl%ncell = ncell
    nl%cell_start(1:nct + 1) = 0
    do i = 1, n
      c = 1
      stride = 1
      do d = 1, dim
        c = c + cell_coord(x(d, i), xmin(d), cell, ncell(d))*stride
        stride = stride*ncell(d)
      end do
      nl%cell_of(i) = c
      nl%cell_start(c + 1) = nl%cell_start(c + 1) + 1
    end do
    nl%cell_start(1) = 1
    do c = 1, nct
      nl%cell_start(c + 1) = nl%cell_start(c + 1) + nl%cell_start(c)
    end do
    ! Stable fill: particles of a cell in ascending index.
    nl%cell_fill(1:nct) = 0
    do i = 1, n
      c = nl%cell_of(i)
      nl%order(nl%cell_start(c) + nl%cell_fill(c)) = i
      nl%cell_fill(c) = nl%cell_fill(c) + 1
    end do
  end subroutine bin_particles

  !> Search the neighbours of the block of i owned by thread tid.
  subroutine search_block(nl, method, dim, n, x, h, kappa, skin, tid, nt)
    type(neighbour_list_t), intent(inout) :: nl
    integer, intent(in) :: method, dim, n, tid, nt
    real(rk), intent(in) :: x(dim, n), h(n), kappa, skin
    integer :: ibeg, iend, i, j, m, cnt, lo(3), hi(3), a, b, e, c, kc
    real(rk) :: r2, rc
    ibeg = int(int(tid, 8)*n/nt) + 1
    iend = int(int(tid + 1, 8)*n/nt)
    nl%buf(tid + 1)%n = 0
    do i = ibeg, iend
      cnt = 0
      if (method == NNPS_DIRECT) then
        do j = i + 1, n
          r2 = 0.0_rk
          do m = 1, dim
            r2 = r2 + (x(m, i) - x(m, j))**2
          end do
          rc = kappa*0.5_rk*(h(i) + h(j)) + skin
          if (r2 < rc*rc) call push(nl%buf(tid + 1), j, cnt)
        end do
      else
        call cell_range(nl, dim, x(:, i), lo, hi)
        do e = lo(3), hi(3)
          do b = lo(2), hi(2)
            do a = lo(1), hi(1)
              c = 1 + a + nl%ncell(1)*(b + nl%ncell(2)*e)
              do kc = nl%cell_start(c), nl%cell_start(c + 1) - 1
                j = nl%order(kc)
                if (j <= i) cycle
                r2 = 0.0_rk
                do m = 1, dim
                  r2 = r2 + (x(m, i) - x(m, j))**2
                end do
                rc = kappa*0.5_rk*(h(i) + h(j)) + skin
                if (r2 < rc*rc) call push(nl%buf(tid + 1), j, cnt)
              end do
            end do
          end do
        end do
        ! Sort i's neighbours ascending so both methods give the same list.
        call sort_tail(nl%buf(tid + 1), cnt)
      end if
      nl%count(i) = cnt
    end do
  end subroutine search_block

  !> The pair list where h varies (see the module header), or with per-pair skins
  !> sk + sf (h_i + h_j)/2. Each thread files the pairs it finds as (row, column) =
  !> (smaller, larger index); they are counted into rows, and each row is sorted,
  !> so the list is the same for any thread count and equals the uniform search's.
  subroutine build_varying(nl, method, dim, n, x, h, kappa, sk, sf, nt)
    type(neighbour_list_t), intent(inout) :: nl
    integer, intent(in) :: method, dim, n, nt
    real(rk), intent(in) :: x(dim, n), h(n), kappa, sk, sf
    integer :: tid, i, k, p, t, row
    integer, allocatable :: fill(:)
    if (method == NNPS_CELLS) call bin_particles(nl, dim, n, x, minval(h)*kappa + sk + sf*minval(h))
    !$omp parallel default(shared) private(tid) num_threads(nt)
    tid = 0
    !$ tid = omp_get_thread_num()
    call search_varying(nl, method, dim, n, x, h, kappa, sk, sf, tid, nt)
    !$omp end parallel
    nl%count(1:n) = 0
    do t = 1, nt
      do k = 1, nl%buf(t)%n, 2
        row = nl%buf(t)%j(k)
        nl%count(row) = nl%count(row) + 1
      end do
    end do
    call rows_from_counts(nl, n)
    allocate (fill(n))
    fill = nl%start(1:n)
    do t = 1, nt
      do k = 1, nl%buf(t)%n, 2
        row = nl%buf(t)%j(k)
        nl%nbr(fill(row)) = nl%buf(t)%j(k + 1)
        fill(row) = fill(row) + 1
      end do
    end do
    !$omp parallel do default(shared) private(i, p) schedule(static)
    do i = 1, n
      p = nl%start(i)
      call sort_range(nl%nbr(p:nl%start(i + 1) - 1))
    end do
    !$omp end parallel do
    nl%n = n
  end subroutine build_varying

  !> The pairs of the block of i owned by thread tid that i finds from its side:
  !> partners j of smaller h, or of equal h and larger index, within kappa hbar + skin.
  subroutine search_varying(nl, method, dim, n, x, h, kappa, sk, sf, tid, nt)
    type(neighbour_list_t), intent(inout) :: nl
    integer, intent(in) :: method, dim, n, tid, nt
    real(rk), intent(in) :: x(dim, n), h(n), kappa, sk, sf
    integer :: ibeg, iend, i, j, m, lo(3), hi(3), a, b, e, c, kc
    real(rk) :: r2, rc, hm, reach
    ibeg = int(int(tid, 8)*n/nt) + 1
    iend = int(int(tid + 1, 8)*n/nt)
    nl%buf(tid + 1)%n = 0
    do i = ibeg, iend
      if (method == NNPS_DIRECT) then
        do j = 1, n
          if (mine(i, j)) call test(j)
        end do
        cycle
      end if
      reach = kappa*h(i) + sk + sf*h(i)
      call cell_range(nl, dim, x(:, i), lo, hi, reach)
      do e = lo(3), hi(3)
        do b = lo(2), hi(2)
          do a = lo(1), hi(1)
            c = 1 + a + nl%ncell(1)*(b + nl%ncell(2)*e)
            do kc = nl%cell_start(c), nl%cell_start(c + 1) - 1
              j = nl%order(kc)
              if (mine(i, j)) call test(j)
            end do
          end do
        end do
      end do
    end do
  contains
    logical function mine(i, j)
      integer, intent(in) :: i, j
      mine = h(j) < h(i) .or. (h(j) == h(i) .and. j > i)
    end function mine
    subroutine test(j)
      integer, intent(in) :: j
      integer :: dummy
      r2 = 0.0_rk
      do m = 1, dim
        r2 = r2 + (x(m, i) - x(m, j))**2
      end do
      hm = 0.5_rk*(h(i) + h(j))
      rc = kappa*hm + sk + sf*hm
      if (r2 < rc*rc) then
        call push(nl%buf(tid + 1), min(i, j), dummy)
        call push(nl%buf(tid + 1), max(i, j), dummy)
      end if
    end subroutine test
  end subroutine search_varying

  !> Insertion sort of a short array.
  pure subroutine sort_range(a)
    integer, intent(inout) :: a(:)
    integer :: p, q, key
    do p = 2, size(a)
      key = a(p)
      q = p - 1
      do while (q >= 1)
        if (a(q) <= key) exit
        a(q + 1) = a(q)
        q = q - 1
      end do
      a(q + 1) = key
    end do
  end subroutine sort_range

  !> Particles j with |x_j - point| < radius, from the cell grid of the last
  !> cell-list build (cells within reach of the radius). idx must have room
  !> for all of them; cnt > size(idx) on return means it had not.
  subroutine neighbours_near(nl, dim, n, x, point, radius, idx, cnt)
    type(neighbour_list_t), intent(in) :: nl
    integer, intent(in) :: dim, n
    real(rk), intent(in) :: x(dim, n), point(dim), radius
    integer, intent(out) :: idx(:), cnt
    integer :: m, lo(3), hi(3), a, b, e, c, kc, j
    real(rk) :: r2
    cnt = 0
    call cell_range(nl, dim, point, lo, hi, radius)  ! beyond the cell edge: a graded lattice's cells
    do e = lo(3), hi(3)
      do b = lo(2), hi(2)
        do a = lo(1), hi(1)
          c = 1 + a + nl%ncell(1)*(b + nl%ncell(2)*e)
          do kc = nl%cell_start(c), nl%cell_start(c + 1) - 1
            j = nl%order(kc)
            r2 = 0.0_rk
            do m = 1, dim
              r2 = r2 + (x(m, j) - point(m))**2
            end do
            if (r2 < radius*radius) then
              cnt = cnt + 1
              if (cnt <= size(idx)) idx(cnt) = j
            end if
          end do
        end do
      end do
    end do
  end subroutine neighbours_near

  subroutine push(bf, j, cnt)
    type(int_buffer_t), intent(inout) :: bf
    integer, intent(in) :: j
    integer, intent(inout) :: cnt
    integer, allocatable :: tmp(:)
    if (bf%n >= size(bf%j)) then
      allocate (tmp(2*size(bf%j) + 16))
      tmp(1:bf%n) = bf%j(1:bf%n)
      call move_alloc(tmp, bf%j)
    end if
    bf%n = bf%n + 1
    bf%j(bf%n) = j
    cnt = cnt + 1
  end subroutine push

  !> Insertion sort of the last cnt entries of the buffer (short lists).
  pure subroutine sort_tail(bf, cnt)
    type(int_buffer_t), intent(inout) :: bf
    integer, intent(in) :: cnt
    integer :: a, b, key, s
    s = bf%n - cnt
    do a = s + 2, bf%n
      key = bf%j(a)
      b = a - 1
      do while (b > s)
        if (bf%j(b) <= key) exit
        bf%j(b + 1) = bf%j(b)
        b = b - 1
      end do
      bf%j(b + 1) = key
    end do
  end subroutine sort_tail
end module sph_neighbours
