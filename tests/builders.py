"""Small impact cases that tests in several folders build on (importable because
tests/ holds conftest.py, so pytest puts it on sys.path)."""

from erosion import case


def small_case(**sets):
    """A quick impact: a 1 mm square on a small copper block at 0.1 mm spacing."""
    c = case.load("default")
    base = {"particle.shape": "square", "particle.side_mm": 1.0, "target.length_mm": 6.0,
            "target.depth_mm": 2.5, "target.spacing_mm": 0.1, "impact.speed": 85.0, "impact.x_mm": 0.0,
            "output.gif": False, "numerics.t_end": 1.5e-4}
    base.update(sets)
    for k, v in base.items():
        c = case.apply_set(c, k, v)
    return c


def tiny_case(**sets):
    """A 1 mm square on a 4 mm x 1.5 mm block at 0.1 mm (about 600 nodes)."""
    c = case.load("default")
    base = {"particle.shape": "square", "particle.side_mm": 1.0, "target.length_mm": 4.0,
            "target.depth_mm": 1.5, "target.spacing_mm": 0.1, "impact.x_mm": 0.0, "output.gif": False,
            "numerics.t_end": 2.0e-5}
    for k, v in {**base, **sets}.items():
        c = case.apply_set(c, k, v)
    return c
