"""The Liu & Liu (2003) book code reproduced: its fluid solver, cases, the exact
Riemann solution, the parity check against the book's output, and their figures."""
