"""Many runs: the orientation sweep (``python -m erosion.sweep``) and the refinement
study (``python -m erosion.converge``)."""
