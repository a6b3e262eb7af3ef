!> Wall-clock time per phase of the solid step, for the benchmarks' breakdown.
!>
!> timer_lap(k) adds the time since the previous lap (of any phase) to phase k;
!> timer_lap(0) only sets the mark (the start of a step). Laps are taken in the
!> serial parts of a step, between its parallel loops, so the times are wall
!> times of the whole team. The totals are one set per process: two steps run
!> at the same time in one process (threads of a Dask worker) mix theirs.
!> The cost is one system_clock call per lap (about ten per step).
module sph_timers
  use sph_kinds, only: rk
  implicit none
  private
  !> The phases of a step, in the order they run.
  integer, parameter, public :: TIMER_PREDICT = 1, TIMER_NEIGHBOURS = 2, TIMER_FORCES = 3, &
                                TIMER_TIME_STEP = 4, TIMER_CONTACT = 5, TIMER_CORRECT = 6, &
                                TIMER_BODY = 7, NTIMERS = 7
  real(rk), save :: totals(NTIMERS) = 0.0_rk
  integer(8), save :: mark = 0_8
  public :: timer_lap, timers_get, timers_reset

contains

  subroutine timer_lap(k)
    integer, intent(in) :: k
    integer(8) :: now, rate
    call system_clock(now, rate)
    if (k >= 1 .and. k <= NTIMERS .and. mark > 0_8) totals(k) = totals(k) + real(now - mark, rk)/real(rate, rk)
    mark = now
  end subroutine timer_lap

  subroutine timers_get(t)
    real(rk), intent(out) :: t(NTIMERS)
    t = totals
  end subroutine timers_get

  subroutine timers_reset()
    totals = 0.0_rk
    mark = 0_8
  end subroutine timers_reset

end module sph_timers
