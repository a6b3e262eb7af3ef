"""Figures (matplotlib, Agg, PNG): the impact's crater and animation, the chip, the
study's sheets and the rigid-plastic model's. The verification cases' figures live in
:mod:`erosion.verify`."""
