!> Kinds and constants shared by every module of the erosion SPH core.
module sph_kinds
  use, intrinsic :: iso_fortran_env, only: real64, int32, int64
  implicit none
  private
  public :: rk, ik, pi

  !> Working real kind of the whole core (IEEE double).
  integer, parameter :: rk = real64
  !> Default integer kind.
  integer, parameter :: ik = int32
  !> pi to double precision.
  real(rk), parameter :: pi = 3.141592653589793238462643383279502884_rk
end module sph_kinds
