"""What goes in and out: atomic file writes, JSON, the results file (frames in HDF5,
XDMF for ParaView), checkpoints, the study table's schema, safe readers, the progress line.
Imports only :mod:`erosion.errors` and the package version."""
