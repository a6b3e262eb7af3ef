"""The independent second model: a rigid-plastic (Hutchings-type) integration of the
particle's motion, compiled in fortran/rigidplastic with a Python reference."""
