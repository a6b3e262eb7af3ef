"""The solid's verification cases (elastic wave, colliding rings, flat punch), the
Johnson-Cook tensile bar, and their figures."""
