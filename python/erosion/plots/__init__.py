"""Figures (matplotlib, Agg, PNG): the impact's crater and animation, the chip, the
study's sheets and the rigid-plastic model's. The figures of the solid check cases of the
command line are in :mod:`erosion.solidcases.plots`, the book cases' in :mod:`erosion.book.plots`."""
