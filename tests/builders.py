"""Small impact cases that tests in several folders build on (importable because
tests/ holds conftest.py, so pytest puts it on sys.path)."""

from erosion import case


def small_case(**sets):
    """A quick impact: a 1 mm square on a small copper block at 0.1 mm spacing."""
    c = case.load("default")
    base = {"particle.shape": "square", "particle.side_mm": 1.0, "target.length_mm": 6.0,
            "target.depth_mm": 2.5, "target.spacing_mm": 0.1, "target.grading": "uniform", "impact.speed": 85.0, "impact.x_mm": 0.0,
            "output.gif": False, "numerics.t_end": 1.5e-4}
    base.update(sets)
    for k, v in base.items():
        c = case.apply_set(c, k, v)
    return c


def tiny_case(**sets):
    """A 1 mm square on a 4 mm x 1.5 mm block at 0.1 mm (about 600 nodes)."""
    c = case.load("default")
    base = {"particle.shape": "square", "particle.side_mm": 1.0, "target.length_mm": 4.0,
            "target.depth_mm": 1.5, "target.spacing_mm": 0.1, "target.grading": "uniform", "impact.x_mm": 0.0, "output.gif": False,
            "numerics.t_end": 2.0e-5}
    for k, v in {**base, **sets}.items():
        c = case.apply_set(c, k, v)
    return c


def assert_same_results(a, b):
    """results.h5 of two impact run folders hold the same frames and body history, bit for bit."""
    import h5py
    import numpy as np

    with h5py.File(a / "results.h5") as fa, h5py.File(b / "results.h5") as fb:
        assert list(fa["frames"]) == list(fb["frames"])
        for g in fa["frames"]:
            for k in fa["frames"][g]:
                np.testing.assert_array_equal(fa["frames"][g][k][()], fb["frames"][g][k][()], err_msg=f"{g}/{k}")
        for k in fa["body"]:
            np.testing.assert_array_equal(fa["body"][k][()], fb["body"][k][()], err_msg=k)


def run_or_die(case, folder, threads, digest, model="sph"):
    """erosion.study.sweep.run_one in a worker process, except that a case folder holding a
    file ``die`` with a count n > 0 has its worker killed (SIGKILL) just after the case's
    first checkpoint; each start takes one off the count."""
    import os
    import signal
    from pathlib import Path

    from erosion.impact import driver
    from erosion.study import sweep

    marker = Path(folder) / "die"
    n = int(marker.read_text()) if marker.is_file() else 0
    if n > 0:
        marker.write_text(str(n - 1))
        save = driver.ImpactRun.save_checkpoint

        def save_and_die(self):
            save(self)
            os.kill(os.getpid(), signal.SIGKILL)

        driver.ImpactRun.save_checkpoint = save_and_die
    return sweep.run_one(case, folder, threads, digest, model)
