"""Faults of the machine, not of the input: a full or read-only disk, a second writer, a
lost worker. Each ends with one message naming the path (or the other process), exit
status 4 (a sweep: a failed row, exit 1), no traceback and no final file half-written;
once the fault is gone, running again (--resume) gives the uninterrupted result bit for bit.

A real small file system (a tmpfs) is used where the platform allows it (Linux, root,
mount permitted), else those tests are skipped; a simulated full disk runs everywhere.
"""

import errno
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest

from erosion import run as runmod
from erosion.errors import EXIT_MACHINE, FolderBusy, MachineError
from erosion.impact import driver as impact
from erosion.io import checkpoint
from erosion.io.lock import FolderLock, run_lock

from builders import assert_same_results, run_or_die, tiny_case
from test_reliability import _toml

pytestmark = pytest.mark.faults

#: a run that writes a checkpoint after every chunk of 50 steps (3000 steps, 6 frames)
FAULT_CASE = {"numerics.t_end": 1.0, "numerics.max_steps": 3000, "output.frames": 6, "output.checkpoint_s": 1e-9}


def _mount(d, size):
    if not sys.platform.startswith("linux") or os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("a small tmpfs needs Linux, root and mount")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "erosion-test", str(d)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"no tmpfs can be mounted here: {r.stderr.strip()}")


def _umount(d):
    subprocess.run(["umount", "-l", str(d)], capture_output=True)


@pytest.fixture(scope="module")
def small_fs(tmp_path_factory):
    """A 4 MiB tmpfs."""
    d = tmp_path_factory.mktemp("fs")
    _mount(d, "4m")
    yield d
    _umount(d)


def _fill(fs, leave: int):
    """Fill fs but ``leave`` bytes with a file (returned; remove it to free the space)."""
    f = fs / "filler"
    with open(f, "ab") as fh:
        while shutil.disk_usage(fs).free > leave:
            try:
                fh.write(b"\0" * min(65536, shutil.disk_usage(fs).free - leave))
                fh.flush()
            except OSError:
                break
    return f


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run of FAULT_CASE: (case file, its folder)."""
    d = tmp_path_factory.mktemp("ref")
    toml = d / "c.toml"
    toml.write_text(_toml(tiny_case(**FAULT_CASE)))
    assert runmod.main([str(toml), "--out", str(d / "full"), "--quiet", "--no-figures", "--threads", "1"]) == 0
    return toml, d / "full"


def _leftovers(d):
    """Temporary or partial files left in a folder (none may be)."""
    return sorted(p.name for p in d.rglob("*") if p.name.startswith(".") and p.name != ".erosion.lock"
                  or p.name.endswith(".partial") and p.is_file())


def _stopped_by_the_disk(capsys, argv, d):
    """main(argv) stops with exit 4 and one message; what it leaves is resumable and whole."""
    rc = runmod.main(argv)
    err = capsys.readouterr().err
    assert rc == EXIT_MACHINE, err
    lines = [line for line in err.splitlines() if not line.startswith("warning: ")]  # the free-space check's
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    assert not (d / "results.h5").exists() and not (d / "summary.json").exists()
    assert _leftovers(d) == []
    assert not (d / ".erosion.lock").exists()  # given back
    meta, arrays = checkpoint.read(d / "checkpoint.ckpt")  # the last good checkpoint reads back
    return err, int(arrays["state.clock"][0])


def test_a_full_disk_stops_the_run_with_its_checkpoint_and_resume_is_bitwise(small_fs, reference, capsys):
    toml, full = reference
    d = small_fs / "run"
    filler = _fill(small_fs, 800_000)  # the run needs about 1.4 MB at its peak
    argv = [str(toml), "--out", str(d), "--quiet", "--no-figures", "--threads", "1"]
    try:
        # the pre-flight check: the estimate (1.6 MB) is more than the free space
        rc = runmod.main([*argv, "--strict"])
        err = capsys.readouterr().err
        assert rc == EXIT_MACHINE and "the run's output needs about 1.56 MiB" in err and "free" in err, err
        assert not (d / "frames.partial").exists()
        err, step = _stopped_by_the_disk(capsys, argv, d)
        assert str(small_fs) in err and "no space left on the device" in err, err
        assert f"the checkpoint of step {step} is kept" in err and "--resume" in err, err
        assert 0 < step < 3000
    finally:
        filler.unlink()
    assert runmod.main([*argv, "--resume"]) == 0
    assert_same_results(full, d)
    assert not (d / "checkpoint.ckpt").exists() and _leftovers(d) == []


def test_a_simulated_full_disk_gives_the_same_and_resume_is_bitwise(reference, tmp_path, capsys, monkeypatch):
    """Where no small file system can be mounted: every file made in the run's folder after
    the 30th fails as on a full disk (ENOSPC), through the same atomic writes."""
    toml, full = reference
    d = tmp_path / "run"
    made = {"n": 0}
    mkstemp = tempfile.mkstemp

    def full_after_30(*a, **k):
        if str(k.get("dir", "")).startswith(str(d)):
            made["n"] += 1
            if made["n"] > 30:
                raise OSError(errno.ENOSPC, "No space left on device")
        return mkstemp(*a, **k)

    monkeypatch.setattr(tempfile, "mkstemp", full_after_30)
    argv = [str(toml), "--out", str(d), "--quiet", "--no-figures", "--threads", "1"]
    err, step = _stopped_by_the_disk(capsys, argv, d)
    assert "no space left on the device" in err and str(d) in err, err
    monkeypatch.undo()
    assert 0 < step < 3000
    assert runmod.main([*argv, "--resume"]) == 0
    assert_same_results(full, d)


def _write(what, d):
    """One write of each kind the package makes, into folder d."""
    from erosion.io import files as io
    from erosion.plots.common import _save
    from erosion.study import sweep

    big = np.arange(200_000, dtype=float)
    if what == "summary.json":
        io.write_json(d / "summary.json", {"a": big[:1000]})
    elif what == "checkpoint.ckpt":
        checkpoint.write(d / "checkpoint.ckpt", {"case": {}}, {"x": big})
    elif what == "frame_000000.npz":
        io.FrameStore(d / "frames.partial").append(0, 0.0, {"x": big}, np.zeros(10))
    elif what == "results.h5":
        w = io.ResultsWriter(d / "results.h5", "c", {})
        try:
            w.add_frame(0, 0.0, {"x": big.reshape(2, -1)})
            w.close()
        except BaseException:
            w.abort()
            raise
    elif what == "figure.png":
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots()
        ax.plot(big[:1000])
        _save(fig, d / "figure.png")
    elif what == "sweep.csv":
        sweep.write_table(d, [{"case_id": 0, "label": "x", "status": "done"}])


WRITES = ("summary.json", "checkpoint.ckpt", "frame_000000.npz", "results.h5", "figure.png", "sweep.csv")


@pytest.mark.parametrize("what", WRITES)
def test_every_writer_on_a_full_disk_names_the_file_and_leaves_nothing(small_fs, what):
    d = small_fs / "w"
    d.mkdir(exist_ok=True)
    filler = _fill(small_fs, 0)
    try:
        with pytest.raises(MachineError) as e:
            _write(what, d)
    finally:
        filler.unlink()
    assert what in str(e.value) and "no space left on the device" in str(e.value), str(e.value)
    assert sorted(p.name for p in d.rglob("*") if p.is_file()) == []  # neither the file nor a temporary one
    shutil.rmtree(d)


@pytest.mark.parametrize("what", WRITES)
def test_every_writer_on_a_read_only_disk_says_so(tmp_path, what):
    ro = tmp_path / "ro"
    ro.mkdir()
    _mount(ro, "1m")
    try:
        (ro / "w").mkdir()
        subprocess.run(["mount", "-o", "remount,ro", str(ro)], check=True, capture_output=True)
        with pytest.raises(MachineError) as e:
            _write(what, ro / "w")
        assert "not writable (a read-only file system)" in str(e.value) and str(ro / "w") in str(e.value)
        assert list((ro / "w").iterdir()) == []
    finally:
        _umount(ro)


def test_the_free_space_check_warns_or_refuses_with_strict(tmp_path, capsys, monkeypatch):
    from erosion.io import faults

    monkeypatch.setattr(faults, "free_bytes", lambda path: 1000)  # a disk with 1000 bytes free
    toml = tmp_path / "c.toml"
    toml.write_text(_toml(tiny_case(**{"numerics.max_steps": 60})))
    argv = [str(toml), "--out", str(tmp_path / "o"), "--quiet", "--no-figures", "--threads", "1"]
    assert runmod.main([*argv, "--strict"]) == EXIT_MACHINE
    err = capsys.readouterr().err
    assert "error: " in err and "the run's output needs about 8.17 MiB" in err and "1000 B free" in err, err
    assert "--strict" in err and not (tmp_path / "o" / "frames.partial").exists()
    assert runmod.main(argv) == 0  # without --strict: a warning, and the run goes on
    err = capsys.readouterr().err
    assert err.startswith("warning: ") and "--resume" in err and (tmp_path / "o" / "results.h5").is_file()


def test_a_sweep_whose_own_files_cannot_be_written_exits_4(small_fs, capsys):
    from erosion.study import sweep

    filler = _fill(small_fs, 0)
    try:
        rc = sweep.main(["--orientation", "0", "--set", "target.spacing_mm=0.05", "--workers", "1", "--no-figures",
                         "--quiet", "--out", str(small_fs / "s")])
    finally:
        filler.unlink()
    err = capsys.readouterr().err
    assert rc == EXIT_MACHINE and err.startswith("error: ") and "Traceback" not in err, err
    assert str(small_fs / "s") in err and "no space left on the device" in err, err


# ---------------------------------------------------------------- a second writer
def test_a_second_run_into_a_folder_being_written_is_refused(tmp_path, capsys):
    toml = tmp_path / "c.toml"
    toml.write_text(_toml(tiny_case(**FAULT_CASE)))
    d = tmp_path / "o"
    cmd = [sys.executable, "-m", "erosion.run", str(toml), "--out", str(d), "--quiet", "--no-figures",
           "--threads", "1"]
    first = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not (d / "checkpoint.ckpt").exists() and first.poll() is None and time.time() - t0 < 60:
        time.sleep(0.01)
    rc = runmod.main([str(toml), "--out", str(d), "--quiet", "--no-figures"])  # a second later
    err = capsys.readouterr().err
    assert first.poll() is None, "the first run ended before the second started"
    assert rc == EXIT_MACHINE, err
    assert f"another run (pid {first.pid} on host " in err and str(d) in err and "Traceback" not in err, err
    assert first.wait(timeout=120) == 0, first.stderr.read()
    assert (d / "results.h5").is_file() and not (d / ".erosion.lock").exists()


def test_a_lock_left_by_a_crash_is_taken_and_one_of_another_host_is_not(tmp_path, capsys):
    d = tmp_path / "o"
    d.mkdir()
    lock = d / ".erosion.lock"
    with open(lock, "w") as fh:  # a crashed run: its process is gone
        json.dump({"pid": 999_999_999, "host": FolderLock(lock).record["host"], "started": "then"}, fh)
    with run_lock(d):
        assert json.loads(lock.read_text())["pid"] == os.getpid()
    assert not lock.exists()
    lock.write_text(json.dumps({"pid": 1, "host": "elsewhere", "started": "now"}))
    with pytest.raises(FolderBusy, match=r"another run \(pid 1 on host elsewhere, started now\).*remove .*lock"):
        run_lock(d).acquire()
    assert runmod.main(["default", "--out", str(d), "--quiet"]) == EXIT_MACHINE
    assert "pid 1 on host elsewhere" in capsys.readouterr().err
    lock.unlink()
    with run_lock(d), pytest.raises(FolderBusy, match=f"pid {os.getpid()}"):  # nor is it taken twice
        run_lock(d).acquire()


def test_resume_after_a_crash_takes_the_dead_runs_lock(tmp_path, capsys):
    from erosion import case

    toml = tmp_path / "c.toml"
    toml.write_text(_toml(tiny_case()))
    r = impact.ImpactRun(impact.setup(case.load(str(toml))), tmp_path, quiet=True)
    r.interrupt_after_steps = 150
    with pytest.raises(impact.Interrupted):
        r.run()
    (tmp_path / ".erosion.lock").write_text("999999999")  # an older version's lock: the pid alone
    assert runmod.main([str(toml), "--out", str(tmp_path), "--resume", "--quiet"]) == 0
    assert (tmp_path / "results.h5").is_file() and not (tmp_path / ".erosion.lock").exists()


# ---------------------------------------------------------------- conflicting options
@pytest.mark.parametrize("argv, fragment", [
    (["--max-steps", "5", "--set", "numerics.max_steps=1.5"],
     "--max-steps 5 and --set numerics.max_steps=1.5 both set numerics.max_steps: give only one of them"),
    (["--max-memory-gib", "8", "--set", "limits.memory_gib=2"],
     "--max-memory-gib 8.0 and --set limits.memory_gib=2 both set limits.memory_gib"),
    (["elastic-wave", "--max-steps", "5", "--set", "max_steps=7"], "--max-steps 5 and --set max_steps=7"),
])
def test_conflicting_options_are_refused_naming_both(tmp_path, capsys, argv, fragment):
    rc = runmod.main([*argv, "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: ") and fragment in err, err
    assert not (tmp_path / "o" / "results.h5").exists()


def test_conflicting_memory_limits_of_a_sweep_are_refused(tmp_path, capsys):
    from erosion.study import sweep

    assert sweep.main(["--max-memory-gib", "8", "--set", "limits.memory_gib=2", "--out", str(tmp_path / "s")]) == 2
    assert "--max-memory-gib 8.0 and --set limits.memory_gib=2" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


# ---------------------------------------------------------------- lost workers
def _study(**sets):
    from erosion import case
    from erosion.study import sweep

    c = case.load("study")
    for k, v in {"target.spacing_mm": 0.05, "output.checkpoint_s": 1e-9, **sets}.items():
        c = case.apply_set(c, k, v)
    return sweep.build_cases(c, {"impact.orientation_deg": [0, 45, 90]})


KEYS = ("rebound_speed", "rebound_omega", "energy_loss", "crater_depth", "n_steps")


@pytest.fixture(scope="module")
def study_reference(tmp_path_factory):
    from erosion.study import sweep

    d = tmp_path_factory.mktemp("study")
    return d, sweep.run_study(_study(), d, workers=1, quiet=True, figures=False)


def _die(out, cases, counts):
    for sc, n in zip(cases, counts):
        (out / "cases" / sc.label).mkdir(parents=True, exist_ok=True)
        (out / "cases" / sc.label / "die").write_text(str(n))


def _same_study(rows, ref, out):
    assert [r["status"] for r in rows] == ["done"] * 3
    for a, b in zip(rows, ref[1]):
        for k in KEYS:
            assert a[k] == b[k], (a["label"], k)  # bit for bit
    for r in rows:
        assert_same_results(ref[0] / "cases" / r["label"], out / "cases" / r["label"])


def test_a_killed_pool_worker_is_run_again_then_failed_and_resume_completes(tmp_path, monkeypatch, capsys,
                                                                            study_reference):
    from erosion.study import sweep

    cases = _study()
    # case 1 is killed every time it runs (three times: once in the shared pool, twice alone);
    # case 0 is killed once, in the shared pool or (having lost its process beside case 1 there)
    # in its first run alone: either way it is done, whatever the timing
    _die(tmp_path, cases, (1, 3, 0))
    monkeypatch.setattr(sweep, "run_one", run_or_die)
    rows = sweep.run_study(cases, tmp_path, workers=2, quiet=True, figures=False)
    monkeypatch.undo()
    assert [r["status"] for r in rows] == ["done", "failed", "done"], [r["error"] for r in rows]
    # the signal is named when the dead process's exit status can still be read; the pool's own
    # thread may reap it first (seen once in four runs of the suite), and the row then says "died"
    err = rows[1]["error"]
    assert ("worker lost 2 times in a process of its own: its process was killed by signal 9 (SIGKILL)" in err
            or "worker lost 2 times in a process of its own: its process died (killed, or out of memory)" in err), err
    assert "run the same command again" in rows[1]["error"]
    assert [r["status"] for r in sweep.read_table(tmp_path / "sweep.csv")] == ["done", "failed", "done"]
    assert "it runs again in a process of its own" in capsys.readouterr().err
    assert (tmp_path / "cases" / cases[1].label / "checkpoint.ckpt").is_file()  # what it computed is kept
    rows = sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=False)  # the same command again
    _same_study(rows, study_reference, tmp_path)


def test_a_killed_dask_worker_is_run_again_then_failed_and_resume_completes(tmp_path, monkeypatch, study_reference):
    pytest.importorskip("dask.distributed")
    from erosion.study import sweep

    cases = _study()
    _die(tmp_path, cases, (1, 2, 0))
    monkeypatch.setattr(sweep, "run_one", run_or_die)
    rows = sweep.run_study(cases, tmp_path, scheduler="local:2", quiet=True, figures=False)
    monkeypatch.undo()
    assert [r["status"] for r in rows] == ["done", "failed", "done"], [r["error"] for r in rows]
    assert rows[1]["error"].startswith("dask: worker lost: its process died") and "KilledWorker" in rows[1]["error"]
    assert [r["status"] for r in sweep.read_table(tmp_path / "sweep.csv")] == ["done", "failed", "done"]
    rows = sweep.run_study(cases, tmp_path, workers=1, quiet=True, figures=False)
    _same_study(rows, study_reference, tmp_path)
