"""Parameter studies: python -m erosion.sweep (ranges, resume, failures, Dask)."""

import json
import os

import numpy as np
import pytest

from erosion import case
from erosion.analysis import measures as analysis
from erosion.errors import FolderBusy
from erosion.study import sweep


def tiny_base(**sets):
    c = case.load("study")
    for k, v in {"target.spacing_mm": 0.05, **sets}.items():
        c = case.apply_set(c, k, v)
    return c


def test_ranges_and_lists():
    assert sweep.parse_values("orientation", "-180:180:30") == list(range(-180, 180, 30))
    assert len(sweep.parse_values("orientation", "-180:180:30")) == 12
    assert sweep.parse_values("speed", "50,100.5") == [50, 100.5]
    assert sweep.parse_values("angle", "0.1:0.35:0.1") == [0.1, 0.2, 0.3]
    assert sweep.parse_values("angle", "90:0:-45") == [90, 45]
    assert sweep.parse_values("particle", "A, B,C") == ["A", "B", "C"]
    for bad in ("1:2", "0:10:0", "10:0:5", "a:b:c"):
        with pytest.raises(sweep.SweepError, match="orientation"):
            sweep.parse_values("orientation", bad)


def test_the_previous_flow_stress_rate_keeps_the_digest_of_a_case_made_before_the_key():
    """Versions before the key ran the previous step's rate: their cases resume as "previous";
    the default (implicit) is another case."""
    import copy

    sc = sweep.build_cases(tiny_base(), {"impact.orientation_deg": [0]})[0]
    assert sc.case["numerics"]["flow_stress_rate"] == "implicit"
    older = copy.deepcopy(sc.case)
    del older["numerics"]["flow_stress_rate"]  # a resolved case of a version before the key
    previous = copy.deepcopy(sc.case)
    previous["numerics"]["flow_stress_rate"] = "previous"
    assert sweep.StudyCase(0, "x", {}, older).digest == sweep.StudyCase(0, "x", {}, previous).digest
    assert sweep.StudyCase(0, "x", {}, older).digest != sc.digest


def test_cases_are_the_product_and_particles_map_to_shape_and_material():
    cases = sweep.build_cases(tiny_base(), {"particle": ["A", "C"], "impact.orientation_deg": [0, 30, 60]})
    assert len(cases) == 6
    assert [sc.case["particle"]["shape"] for sc in cases[:3]] == ["particle_A"] * 3
    assert cases[3].case["particle"]["material"] == "alumina"
    assert [sc.case["impact"]["orientation_deg"] for sc in cases[:3]] == [0.0, 30.0, 60.0]
    assert len({sc.label for sc in cases}) == 6 and len({sc.digest for sc in cases}) == 6
    with pytest.raises(sweep.SweepError, match="particle"):
        sweep.build_cases(tiny_base(), {"particle": ["Z"]})
    with pytest.raises(sweep.SweepError, match="impact.speed"):
        sweep.build_cases(tiny_base(), {"impact.speed": [-5]})


def test_workers_get_the_longest_predicted_cases_first(monkeypatch):
    cases = sweep.build_cases(tiny_base(), {"impact.orientation_deg": [0, 30, 60, 90]})
    pred = {0.0: 2e-6, 30.0: 9e-6, 60.0: 2e-6, 90.0: float("inf")}  # inf: the model could not run it
    monkeypatch.setattr(sweep, "predicted_time", lambda c: pred[c["impact"]["orientation_deg"]])
    order = [sc.case["impact"]["orientation_deg"] for sc in sweep.longest_first(cases)]
    assert order == [90.0, 30.0, 0.0, 60.0]  # ties keep the case order


def test_the_predicted_time_is_the_rigid_plastic_models_and_grows_with_a_slower_rebound():
    from erosion.rigidplastic import model as rigidplastic

    c = tiny_base()
    rs = rigidplastic.setup(c)
    assert sweep.predicted_time(c) == rigidplastic.summary(rs, rigidplastic.run(rs))["t_end"] > 0
    assert sweep.predicted_time(case.apply_set(c, "impact.speed", 50.0)) > sweep.predicted_time(c)
    bad = json.loads(json.dumps(c))
    bad["particle"]["shape"] = "no-such-shape"
    assert sweep.predicted_time(bad) == float("inf")


def test_a_failed_case_does_not_stop_the_others(tmp_path):
    # x_mm = 5 lies beyond the 2 mm target: that case fails in its worker
    cases = sweep.build_cases(tiny_base(), {"impact.x_mm": [-0.5, 5.0]})
    rows = sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=False)
    assert [r["status"] for r in rows] == ["done", "failed"]
    assert "x_mm" in rows[1]["error"]
    assert (tmp_path / "cases" / cases[1].label / "error.txt").exists()
    table = sweep.read_table(tmp_path / "sweep.csv")
    assert [r["status"] for r in table] == ["done", "failed"]
    assert table[0]["rebound_speed"] == pytest.approx(rows[0]["rebound_speed"], rel=1e-12)


def test_resume_skips_finished_cases(tmp_path):
    cases = sweep.build_cases(tiny_base(), {"impact.orientation_deg": [0, 45, 90]})
    first = sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=False, stop_after=2)
    assert len(first) == 2  # "killed" after two cases
    stamps = {sc.label: os.stat(tmp_path / "cases" / sc.label / "summary.json").st_mtime_ns for sc in cases[:2]}
    rows = sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=False)
    assert [r["status"] for r in rows] == ["done"] * 3
    for label, t in stamps.items():
        assert os.stat(tmp_path / "cases" / label / "summary.json").st_mtime_ns == t  # not redone
    # a changed case is not taken for a finished one
    changed = sweep.build_cases(tiny_base(**{"impact.speed": 90.0}), {"impact.orientation_deg": [0]})
    assert sweep.finished(changed[0], tmp_path / "cases" / changed[0].label) is None
    # nor is a case whose summary was made with other definitions (an older summary_version)
    folder = tmp_path / "cases" / cases[0].label
    assert sweep.finished(cases[0], folder) is not None
    summ = json.loads((folder / "summary.json").read_text())
    assert summ["summary_version"] == analysis.SUMMARY_VERSION
    del summ["summary_version"]  # as written before the version was recorded
    (folder / "summary.json").write_text(json.dumps(summ))
    assert sweep.finished(cases[0], folder) is None
    rows = sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=False)
    assert json.loads((folder / "summary.json").read_text())["summary_version"] == analysis.SUMMARY_VERSION
    assert os.stat(tmp_path / "cases" / cases[1].label / "summary.json").st_mtime_ns == stamps[cases[1].label]


def test_parallel_pool_gives_the_serial_results(tmp_path):
    cases = sweep.build_cases(tiny_base(), {"impact.orientation_deg": [0, 90]})
    serial = sweep.run_study(cases, tmp_path / "serial", workers=1, quiet=True, figures=False)
    pool = sweep.run_study(cases, tmp_path / "pool", workers=2, quiet=True, figures=False)
    for a, b in zip(serial, pool):
        for k in ("rebound_speed", "rebound_omega", "energy_loss", "crater_depth"):
            assert a[k] == b[k]  # 1 thread per case: bitwise


def test_a_local_dask_cluster_gives_the_same_results(tmp_path):
    pytest.importorskip("dask.distributed")
    cases = sweep.build_cases(tiny_base(), {"impact.orientation_deg": [0, 90]})
    local = sweep.run_study(cases, tmp_path / "local", workers=2, quiet=True, figures=False)
    dask = sweep.run_study(cases, tmp_path / "dask", scheduler="local:2", quiet=True, figures=False)
    assert [r["status"] for r in dask] == ["done", "done"]
    for a, b in zip(local, dask):
        for k in ("rebound_speed", "rebound_omega", "energy_loss", "crater_depth", "mechanism"):
            assert a[k] == b[k]


def test_table_h5_has_units(tmp_path):
    h5py = pytest.importorskip("h5py")
    cases = sweep.build_cases(tiny_base(), {"impact.orientation_deg": [30]})
    rows = sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=False)
    with h5py.File(tmp_path / "sweep.h5") as f:
        t = f["table"]
        assert t["rebound_speed"].attrs["unit"] == "m/s"
        assert t["rebound_speed"][0] == rows[0]["rebound_speed"]
        assert t["mechanism"].asstr()[0] == rows[0]["mechanism"]
        assert np.isfinite(t["rake_angle_deg"][0])


def test_cli_errors_and_list(tmp_path, capsys):
    assert sweep.main(["--orientation", "0:10", "--out", str(tmp_path)]) == 2
    assert "START:STOP:STEP" in capsys.readouterr().err
    assert sweep.main(["--vary", "impact.nope=1,2", "--out", str(tmp_path)]) == 2
    assert "impact.nope" in capsys.readouterr().err
    assert sweep.main(["--particle", "A", "--orientation", "-180:180:30", "--list"]) == 0
    assert len(capsys.readouterr().out.strip().splitlines()) == 12
    assert sweep.main(["--particle", "A,B,C", "--list"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 36  # the paper's study: 3 particles x 12 orientations by default
    meta = [json.dumps(x) for x in out]
    assert "A" in meta[0] and "C" in meta[-1]


def test_sigterm_stops_the_study_and_the_next_run_resumes(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "study"
    cmd = [sys.executable, "-m", "erosion.sweep", "--orientation", "0,30,60,90", "--set", "target.spacing_mm=0.04",
           "--workers", "1", "--no-figures", "--out", str(out)]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    t0 = time.time()
    while not list(out.glob("cases/*/summary.json")) and time.time() - t0 < 120:
        time.sleep(0.05)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    done = len(list(out.glob("cases/*/summary.json")))
    assert p.returncode == 130, err
    assert "interrupted" in err and 1 <= done < 4
    assert not (out / ".sweep.lock").exists()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"{done} finished case(s) kept" in r.stderr
    assert len(sweep.read_table(out / "sweep.csv")) == 4


def test_a_stop_request_whose_interrupt_was_lost_still_stops_the_study(tmp_path):
    """SIGTERM's KeyboardInterrupt can be lost (raised inside a weakref callback during garbage
    collection, which the interpreter ignores: seen once in the test above, whose study then ran
    to its end). The handler also records the request, and the study stops at the next case."""
    cases = sweep.build_cases(tiny_base(), {"impact.orientation_deg": [0, 30]})
    sweep._STOP["requested"] = True  # as if the handler ran and its exception was swallowed
    try:
        with pytest.raises(KeyboardInterrupt):
            sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=False)
    finally:
        sweep._STOP["requested"] = False
    assert not list(tmp_path.glob("cases/*/summary.json"))
    assert not (tmp_path / ".sweep.lock").exists()
    assert len(sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=False)) == 2


def test_a_second_sweep_in_the_same_folder_is_refused(tmp_path):
    (tmp_path / "cases").mkdir()
    (tmp_path / ".sweep.lock").write_text(str(os.getpid()))  # a live process holds it
    cases = sweep.build_cases(tiny_base(), {"impact.orientation_deg": [0]})
    with pytest.raises(FolderBusy, match=rf"another sweep \(pid {os.getpid()} on host "):
        sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=False)
    (tmp_path / ".sweep.lock").write_text("999999999")  # stale: its process is gone
    assert sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=False)[0]["status"] == "done"


def test_a_checkpoint_left_for_another_case_of_the_label_is_dropped(tmp_path):
    """A study made again with other values (another --orientations of a curve, say) reuses
    labels: a checkpoint of the label's earlier case is not resumed, the case starts afresh."""
    from erosion.io import checkpoint

    sc = sweep.build_cases(tiny_base(), {"impact.orientation_deg": [30]})[0]
    other = sweep.build_cases(tiny_base(), {"impact.orientation_deg": [31]})[0]
    folder = tmp_path / "cases" / sc.label
    (folder / "frames.partial").mkdir(parents=True)
    checkpoint.write(folder / "checkpoint.ckpt", {"case": other.case}, {"body": np.zeros(3)})
    (folder / "frames.partial" / "frame_000000.npz").write_bytes(b"x")
    s = sweep.run_one(sc.case, str(folder), 1, sc.digest)
    assert s["status"] == "done", s.get("error")
    assert json.loads((folder / "case.json").read_text())["digest"] == sc.digest
    # one that cannot be read is left for the run to refuse, with its reason
    (folder / "checkpoint.ckpt").write_bytes(b"not a checkpoint")
    s = sweep.run_one(sc.case, str(folder), 1, sc.digest)
    assert s["status"] == "failed" and "checkpoint" in s["error"]


def test_the_time_left_of_a_two_level_refinement_counts_the_work_of_each_level():
    """A halving has 4 x the nodes and 2 x the steps per simulated time: the fine level's two
    cases weigh 8 x the coarse's each, and once the coarse cases have taken T the time left is
    about 8 T, not the T that counting cases would give. The order (predicted_work) puts the
    fine cases first."""
    from erosion.study import converge

    base = case.apply_set(tiny_base(), "target.grading", "uniform")
    coarse, fine = converge.level_cases(base, [0.05, 0.025])
    runs = converge.realised_cases([coarse, fine], 2, 0)
    work = {sc.label: sweep.work_rate(sc.case) for sc in runs}
    assert all(sc.label.startswith(fine.label) for sc in sweep.longest_first(runs)[:2])
    by_level = {lv.label: [w for k, w in work.items() if k.startswith(lv.label)] for lv in (coarse, fine)}
    ratio = np.mean(by_level[fine.label]) / np.mean(by_level[coarse.label])
    assert ratio == pytest.approx(8.0, rel=0.02)  # 4 x the nodes of the uniform block, 2 x the steps
    prog = sweep.StudyProgress(len(runs), quiet=True, work=work)
    prog.t0 -= 10.0  # the two coarse cases took 10 s
    for sc in runs:
        if sc.label.startswith(coarse.label):
            prog.done += 1
            prog.update(sc.label, "done")
    assert prog.left_s() == pytest.approx(10.0 * ratio, rel=0.05)
    counted = sweep.StudyProgress(len(runs), quiet=True)
    counted.t0 -= 10.0
    counted.done = 2
    assert counted.left_s() == pytest.approx(10.0, rel=0.05)  # what counting cases says


def test_a_dask_cluster_started_by_its_own_commands_runs_the_cases(tmp_path):
    """The several-machines path on one machine: `dask scheduler` and `dask worker` started as
    commands (as on a cluster, docs/sweep.md), the sweep given the scheduler's tcp:// address;
    the results are those of the local pool, and a second sweep resumes from the run folders."""
    pytest.importorskip("dask.distributed")
    import socket
    import subprocess
    import sys
    import time

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    py = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    sched = subprocess.Popen(py + ["--host", "127.0.0.1", "--port", str(port), "--dashboard-address", ":0"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = None
    try:
        worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
                                   "--nthreads", "1", "--no-dashboard"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        from dask.distributed import Client

        deadline = time.time() + 60
        while True:  # until the worker has joined
            try:
                with Client(address, timeout=5) as c:
                    if c.scheduler_info()["workers"]:
                        break
            except OSError:
                pass
            assert time.time() < deadline, "the dask worker did not join its scheduler in 60 s"
            time.sleep(0.5)
        cases = sweep.build_cases(tiny_base(), {"impact.orientation_deg": [0, 90]})
        remote = sweep.run_study(cases, tmp_path / "remote", scheduler=address, quiet=True, figures=False)
        local = sweep.run_study(cases, tmp_path / "local", workers=1, quiet=True, figures=False)
        assert [r["status"] for r in remote] == ["done", "done"]
        for a, b in zip(local, remote):
            for k in ("rebound_speed", "rebound_omega", "energy_loss", "crater_depth", "mechanism"):
                assert a[k] == b[k]
        stamps = [os.stat(tmp_path / "remote" / "cases" / sc.label / "summary.json").st_mtime_ns for sc in cases]
        again = sweep.run_study(cases, tmp_path / "remote", scheduler=address, quiet=True, figures=False)
        assert [r["rebound_speed"] for r in again] == [r["rebound_speed"] for r in remote]
        assert [os.stat(tmp_path / "remote" / "cases" / sc.label / "summary.json").st_mtime_ns
                for sc in cases] == stamps  # kept, not run again
    finally:
        for p in (worker, sched):
            if p is not None:
                p.terminate()
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    p.kill()
