!> Smoothing kernels W(r, h) = alpha_d(h) f(q), q = r/h, and their gradients.
!>
!> Cubic spline (Monaghan & Lattanzio 1985; Liu & Liu eq. 3.75), Gaussian
!> (Gingold & Monaghan 1981; Liu & Liu eq. 3.70) and quintic spline (Morris
!> 1997; Liu & Liu eq. 3.76, with the CORRECT derivative: the book's code
!> writes the q < 1 bracket as (-120 + 120 q - 50 q^2) where dW/dq needs
!> q (-120 + 120 q^2 - 50 q^3)). Normalisations 1/(120 h), 7/(478 pi h^2),
!> 1/(120 pi h^3) (checked by quadrature in tests/unit/test_kernels.py).
module sph_kernels
  use sph_kinds, only: rk, pi
  implicit none
  private
  public :: KERNEL_CUBIC, KERNEL_GAUSS, KERNEL_QUINTIC, kernel_valid, kernel_support, &
            kernel_factor, kernel_shape, kernel_dshape, kernel_pair, kernel_w_dwdr

  integer, parameter :: KERNEL_CUBIC = 1   !< cubic B-spline, support 2h
  integer, parameter :: KERNEL_GAUSS = 2   !< Gaussian truncated at 3h (as the book)
  integer, parameter :: KERNEL_QUINTIC = 3 !< quintic spline, support 3h

contains

  !> True for a known kernel id.
  pure logical function kernel_valid(skf)
    integer, intent(in) :: skf
    kernel_valid = skf >= KERNEL_CUBIC .and. skf <= KERNEL_QUINTIC
  end function kernel_valid

  !> Support radius in units of h (kappa: W = 0 for r >= kappa h).
  pure real(rk) function kernel_support(skf)
    integer, intent(in) :: skf
    select case (skf)
    case (KERNEL_CUBIC)
      kernel_support = 2.0_rk
    case default
      kernel_support = 3.0_rk
    end select
  end function kernel_support

  !> Normalisation alpha_d(h) in dimension dim (1, 2 or 3).
  pure real(rk) function kernel_factor(skf, dim, h)
    integer, intent(in) :: skf, dim
    real(rk), intent(in) :: h
    real(rk), parameter :: cub(3) = [1.0_rk, 15.0_rk/(7.0_rk*pi), 3.0_rk/(2.0_rk*pi)]
    real(rk), parameter :: qui(3) = [1.0_rk/120.0_rk, 7.0_rk/(478.0_rk*pi), 1.0_rk/(120.0_rk*pi)]
    select case (skf)
    case (KERNEL_CUBIC)
      kernel_factor = cub(dim)/h**dim
    case (KERNEL_GAUSS)
      kernel_factor = 1.0_rk/(h**dim*sqrt(pi)**dim)
    case default
      kernel_factor = qui(dim)/h**dim
    end select
  end function kernel_factor

  !> Shape function f(q) (W = alpha_d f).
  pure elemental real(rk) function kernel_shape(skf, q) result(f)
    integer, intent(in) :: skf
    real(rk), intent(in) :: q
    f = 0.0_rk
    select case (skf)
    case (KERNEL_CUBIC)
      if (q <= 1.0_rk) then
        f = 2.0_rk/3.0_rk - q*q + 0.5_rk*q**3
      else if (q <= 2.0_rk) then
        f = (2.0_rk - q)**3/6.0_rk
      end if
    case (KERNEL_GAUSS)
      if (q <= 3.0_rk) f = exp(-q*q)
    case default
      if (q <= 1.0_rk) then
        f = (3.0_rk - q)**5 - 6.0_rk*(2.0_rk - q)**5 + 15.0_rk*(1.0_rk - q)**5
      else if (q <= 2.0_rk) then
        f = (3.0_rk - q)**5 - 6.0_rk*(2.0_rk - q)**5
      else if (q <= 3.0_rk) then
        f = (3.0_rk - q)**5
      end if
    end select
  end function kernel_shape

  !> Derivative df/dq of the shape function.
  pure elemental real(rk) function kernel_dshape(skf, q) result(df)
    integer, intent(in) :: skf
    real(rk), intent(in) :: q
    df = 0.0_rk
    select case (skf)
    case (KERNEL_CUBIC)
      if (q <= 1.0_rk) then
        df = q*(-2.0_rk + 1.5_rk*q)
      else if (q <= 2.0_rk) then
        df = -0.5_rk*(2.0_rk - q)**2
      end if
    case (KERNEL_GAUSS)
      if (q <= 3.0_rk) df = -2.0_rk*q*exp(-q*q)
    case default
      if (q <= 1.0_rk) then
        df = q*(-120.0_rk + q*q*(120.0_rk - 50.0_rk*q))
      else if (q <= 2.0_rk) then
        df = -5.0_rk*(3.0_rk - q)**4 + 30.0_rk*(2.0_rk - q)**4
      else if (q <= 3.0_rk) then
        df = -5.0_rk*(3.0_rk - q)**4
      end if
    end select
  end function kernel_dshape

  !> W(r, h) and dW/dr in one call (the cubic spline without a select per call).
  pure elemental subroutine kernel_w_dwdr(skf, dim, r, h, w, dwdr)
    integer, intent(in) :: skf, dim
    real(rk), intent(in) :: r, h
    real(rk), intent(out) :: w, dwdr
    real(rk) :: q, fac, t
    real(rk), parameter :: cub(3) = [1.0_rk, 15.0_rk/(7.0_rk*pi), 3.0_rk/(2.0_rk*pi)]
    q = r/h
    if (skf == KERNEL_CUBIC) then
      select case (dim)
      case (1)
        fac = cub(1)/h
      case (2)
        fac = cub(2)/(h*h)
      case default
        fac = cub(3)/(h*h*h)
      end select
      if (q <= 1.0_rk) then
        w = fac*(2.0_rk/3.0_rk - q*q + 0.5_rk*q*q*q)
        dwdr = fac*q*(-2.0_rk + 1.5_rk*q)/h
      else if (q <= 2.0_rk) then
        t = 2.0_rk - q
        w = fac*t**3/6.0_rk
        dwdr = -0.5_rk*fac*t*t/h
      else
        w = 0.0_rk
        dwdr = 0.0_rk
      end if
    else
      fac = kernel_factor(skf, dim, h)
      w = fac*kernel_shape(skf, q)
      dwdr = fac*kernel_dshape(skf, q)/h
    end if
  end subroutine kernel_w_dwdr

  !> W and grad_i W for the pair separation dx = x_i - x_j (length dim), h the pair's h.
  pure subroutine kernel_pair(skf, dim, dx, h, w, dwdx)
    integer, intent(in) :: skf, dim
    real(rk), intent(in) :: dx(dim), h
    real(rk), intent(out) :: w, dwdx(dim)
    real(rk) :: r, dwdr
    r = sqrt(sum(dx*dx))
    call kernel_w_dwdr(skf, dim, r, h, w, dwdr)
    if (r > 0.0_rk) then
      dwdx = dwdr/r*dx
    else
      dwdx = 0.0_rk
    end if
  end subroutine kernel_pair
end module sph_kernels
