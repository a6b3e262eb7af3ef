"""The checks of erosion's solid solver that are no part of the product: the total-Lagrangian
SPH notched bar (``tlsph``, with its compiled step in this package's own extension), the
finite-element bar (``febar``), the Johnson-Cook tensile bar run with the product's SPH
(``tensile``), the neck comparison of the three (``neck``) and the plane wave across a graded
target (``planewave``). Each imports erosion; no module of erosion imports this package
(docs/verification.md)."""
