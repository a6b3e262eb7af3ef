"""The solid's check cases of the command line (``python -m erosion.run elastic-wave``, ``rings``,
``punch``): the product's SPH solid on a problem with a known answer, and their figures. The
checks with solvers of their own (the total-Lagrangian and finite-element bars) are the separate
package erosion_verification."""
