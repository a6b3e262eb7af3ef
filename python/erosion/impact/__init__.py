"""One impact run: set-up from a case, the driver (stop, checkpoint, progress), the
end-time estimate, the case's resource guards, and the erosion-sph deck."""
