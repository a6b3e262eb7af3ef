!> Per-thread accumulators for race-free pair loops.
!>
!> A pair loop runs over i in static blocks; the contributions to i are summed
!> in registers and, with those to j, added to the calling thread's slice
!> acc(:, :, tid). `pairsum_reduce` then adds the slices in thread order, so a
!> result is bitwise reproducible at a given thread count.
module sph_pairsum
  use sph_kinds, only: rk
  !$ use omp_lib, only: omp_get_max_threads
  implicit none
  private
  public :: pairsum_t, pairsum_setup, pairsum_threads

  !> acc(ncomp, n, nthreads): one slice per thread.
  type :: pairsum_t
    real(rk), allocatable :: acc(:, :, :)
    integer :: nt = 1
  end type pairsum_t

contains

  !> Number of threads the parallel regions will use.
  integer function pairsum_threads()
    pairsum_threads = 1
    !$ pairsum_threads = omp_get_max_threads()
  end function pairsum_threads

  !> Make sure acc holds ncomp components for n particles and every thread.
  subroutine pairsum_setup(ps, ncomp, n)
    type(pairsum_t), intent(inout) :: ps
    integer, intent(in) :: ncomp, n
    ps%nt = pairsum_threads()
    if (allocated(ps%acc)) then
      if (size(ps%acc, 1) >= ncomp .and. size(ps%acc, 2) == n .and. size(ps%acc, 3) == ps%nt) return
      deallocate (ps%acc)
    end if
    allocate (ps%acc(ncomp, n, ps%nt))
  end subroutine pairsum_setup
end module sph_pairsum
