"""The reliability battery: nothing read from disk runs code, nothing bad gets a traceback.

Every class of fault (checkpoints, files read, resources, physical sanity, keys the
options ignore, output paths, the sweep, messages, erosion-sph's namelist) is refused
with exit status 2 (1 for erosion-sph), one message naming the fault, no traceback and
no results written. A property-based test feeds the case loader arbitrary TOML.
"""

import json
import os
import pickle
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from erosion import case
from erosion.io import checkpoint
from erosion.impact import driver as impact
from erosion import run as runmod

from builders import assert_same_results, tiny_case

RESULTS = ("results.h5", "results.xdmf", "summary.json", "crater_profile.png", "study.json", "sweep.csv",
           "deck.nml", "target.dat")


def no_results(d):
    return not any((d / f).exists() for f in RESULTS) if d.exists() else True


def refused(capsys, argv, fragment, out=None, main=runmod.main):
    """main(argv) returns 2 with one 'error: ' message holding fragment, and writes no results."""
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, (argv, err)
    assert err.startswith("error: ") and "Traceback" not in err, err
    assert fragment in err, (fragment, err)
    if out is not None:
        assert no_results(out), sorted(p.name for p in out.iterdir())
    return err


# ---------------------------------------------------------------- checkpoints
@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """An interrupted tiny run: (case, folder with checkpoint.ckpt and frames.partial/)."""
    d = tmp_path_factory.mktemp("cut")
    c = tiny_case()
    r = impact.ImpactRun(impact.setup(c), d, quiet=True)
    r.interrupt_after_steps = 150
    with pytest.raises(impact.Interrupted):
        r.run()
    return c, d


def _copy(src, dst):
    import shutil

    shutil.copytree(src, dst)
    return dst


def _resume(c, d):
    return impact.ImpactRun(impact.setup(c), d, quiet=True).run(resume=True)


def test_checkpoint_is_data_with_header_and_digest(interrupted):
    c, d = interrupted
    raw = (d / "checkpoint.ckpt").read_bytes()
    assert raw.startswith(b"EROSION-CHECKPOINT {") and b"pickle" not in raw[:200]
    meta, arrays = checkpoint.read(d / "checkpoint.ckpt")
    assert meta["case"] == json.loads(json.dumps(c)) and all(a.dtype != object for a in arrays.values())


@pytest.mark.parametrize("damage", ["truncated", "empty", "extended", "flipped", "header", "foreign"])
def test_damaged_checkpoint_is_refused_before_use(interrupted, tmp_path, damage):
    c, d = interrupted
    d = _copy(d, tmp_path / "r")
    f = d / "checkpoint.ckpt"
    raw = f.read_bytes()
    bad = {"truncated": raw[:len(raw) // 2], "empty": b"", "extended": raw + b"\0",
           "flipped": raw[:-100] + bytes([raw[-100] ^ 1]) + raw[-99:],
           "header": raw.replace(b'"format": 1', b'"format": 9', 1),
           "foreign": b"PK\x03\x04 not a checkpoint"}[damage]
    f.write_bytes(bad)
    want = {"truncated": "truncated", "empty": "not a checkpoint", "extended": "truncated or extended",
            "flipped": "SHA-256 does not match", "header": "format 9", "foreign": "not a checkpoint"}[damage]
    with pytest.raises(case.CaseError, match=want) as e:
        _resume(c, d)
    assert str(f) in str(e.value) and "run without --resume" in str(e.value)


class _Evil:
    """Creates a marker file if it is ever unpickled."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def test_a_crafted_checkpoint_cannot_run_code(interrupted, tmp_path):
    c, d = interrupted
    marker = tmp_path / "pwned"
    evil = pickle.dumps(_Evil(marker))
    # 1. a pickle under the checkpoint's name
    r1 = _copy(d, tmp_path / "r1")
    (r1 / "checkpoint.ckpt").write_bytes(evil)
    with pytest.raises(case.CaseError, match="not a checkpoint"):
        _resume(c, r1)
    # 2. a well-formed checkpoint (right header and digest) whose payload holds an object array
    r2 = _copy(d, tmp_path / "r2")
    meta, arrays = checkpoint.read(r2 / "checkpoint.ckpt")
    arrays["body"] = np.array([_Evil(marker)] * 10, dtype=object)
    import hashlib
    import io as _io

    buf = _io.BytesIO()
    np.savez(buf, **arrays)  # np.savez pickles an object array into the archive
    meta_b = json.dumps(meta, sort_keys=True).encode()
    payload = buf.getvalue()
    head = json.dumps({"format": 1, "meta_bytes": len(meta_b), "payload_bytes": len(payload),
                       "sha256": hashlib.sha256(meta_b + payload).hexdigest()}).encode()
    (r2 / "checkpoint.ckpt").write_bytes(b"EROSION-CHECKPOINT " + head + b"\n" + meta_b + payload)
    with pytest.raises(case.CaseError, match="cannot be read"):
        _resume(c, r2)
    # 3. a checkpoint.pkl of an older version is never loaded
    r3 = _copy(d, tmp_path / "r3")
    (r3 / "checkpoint.ckpt").unlink()
    (r3 / "checkpoint.pkl").write_bytes(evil)
    with pytest.raises(case.CaseError, match="pickle of an older version; it is not read"):
        _resume(c, r3)
    # 4. an evil frame file: frames are checked against their digests on resume
    r4 = _copy(d, tmp_path / "r4")
    (r4 / "frames.partial" / "frame_000000.npz").write_bytes(evil)
    with pytest.raises(case.CaseError, match="frame_000000.npz: a frame of the checkpoint was altered"):
        _resume(c, r4)
    assert not marker.exists()


def test_checkpoint_of_another_case_or_shape_is_refused(interrupted, tmp_path):
    c, d = interrupted
    d = _copy(d, tmp_path / "r")
    with pytest.raises(case.CaseError, match="another case"):
        _resume(case.apply_set(c, "impact.speed", 50.0), d)
    # a raised memory limit is not another case
    _resume(case.apply_set(c, "limits.memory_gib", 8.0), _copy(d, tmp_path / "raised"))
    # the same case but arrays of another size (a doctored case record) are refused by name
    meta, arrays = checkpoint.read(d / "checkpoint.ckpt")
    arrays["state.rho"] = arrays["state.rho"][:-1]
    checkpoint.write(d / "checkpoint.ckpt", meta, arrays)
    with pytest.raises(case.CaseError, match="'state.rho' has shape"):
        _resume(c, d)


def test_truncated_frame_is_refused_when_the_run_resumes(interrupted, tmp_path):
    c, d = interrupted
    d = _copy(d, tmp_path / "r")
    f = d / "frames.partial" / "frame_000001.npz"
    f.write_bytes(f.read_bytes()[:100])
    t0 = time.perf_counter()
    with pytest.raises(case.CaseError, match="frame_000001.npz: a frame of the checkpoint was altered"):
        _resume(c, d)
    assert time.perf_counter() - t0 < 30  # refused at the start, not after the run


def test_cli_resume_of_a_damaged_checkpoint_exits_2(interrupted, tmp_path, capsys):
    c, d = interrupted
    d = _copy(d, tmp_path / "r")
    (d / "checkpoint.ckpt").write_bytes(b"garbage")
    toml = tmp_path / "c.toml"
    toml.write_text(_toml(c))
    refused(capsys, [str(toml), "--out", str(d), "--resume", "--quiet"], "not a checkpoint", out=d)


def _toml(c):
    """A case file for a resolved case (the keys that differ from the defaults)."""
    dflt = case.defaults()
    lines = [f"name = {json.dumps(c['name'])}"]
    for t in case.SCHEMA:
        lines.append(f"[{t}]")
        for k, v in c[t].items():
            if v != dflt[t][k] and v is not None:
                lines.append(f"{k} = {json.dumps(v) if not isinstance(v, bool) else str(v).lower()}")
    return "\n".join(lines) + "\n"


def test_resume_after_sigkill_from_a_periodic_checkpoint_is_bitwise(tmp_path):
    """Kill -9 a run that writes a checkpoint every chunk; --resume gives the uninterrupted results."""
    # 6000 steps take over a second even on a quiet machine: the kill, 0.1 s after the first
    # checkpoint, lands in the middle of the run (1500 steps ended before a 0.5 s wait there)
    c = tiny_case(**{"numerics.t_end": 1.0, "numerics.max_steps": 6000, "output.frames": 6,
                     "output.checkpoint_s": 1e-9})
    toml = tmp_path / "c.toml"
    toml.write_text(_toml(c))
    cmd = [sys.executable, "-m", "erosion.run", str(toml), "--quiet", "--no-figures", "--threads", "1"]
    subprocess.run([*cmd, "--out", str(tmp_path / "full")], check=True, capture_output=True)
    p = subprocess.Popen([*cmd, "--out", str(tmp_path / "cut")], stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    ck = tmp_path / "cut" / "checkpoint.ckpt"
    t0 = time.time()
    while not ck.exists() and p.poll() is None and time.time() - t0 < 60:
        time.sleep(0.02)
    time.sleep(0.1)
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert ck.exists() and not (tmp_path / "cut" / "results.h5").exists(), "the run ended before the kill"
    step = checkpoint.read(ck)[1]["state.clock"][0]
    assert 0 < step < 6000
    r = subprocess.run([*cmd, "--out", str(tmp_path / "cut"), "--resume"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert_same_results(tmp_path / "full", tmp_path / "cut")
    print(f"killed at step {int(step)} of 6000, resumed bitwise")


def test_a_failure_in_the_core_keeps_the_last_good_checkpoint(tmp_path, monkeypatch):
    """A step that fails in the core (here: non-finite velocities injected into the state the
    core is handed at the fourth chunk) leaves the checkpoint of the chunk before it, finite
    and resumable; the failed state is not written over it."""
    from erosion import core
    from erosion.model import solid

    c = tiny_case(**{"numerics.max_steps": 400, "output.checkpoint_s": 1e-9})
    real = solid.advance
    calls = []

    def failing(cfg, st, k, **kw):
        calls.append(st.step)
        if len(calls) == 4:
            st.v[:, 0] = np.nan
        return real(cfg, st, k, **kw)

    monkeypatch.setattr(solid, "advance", failing)
    with pytest.raises(core.CoreNonFiniteError):
        impact.ImpactRun(impact.setup(c), tmp_path, quiet=True).run()
    meta, arrays = checkpoint.read(tmp_path / "checkpoint.ckpt")
    assert arrays["state.clock"][0] == calls[3] > 0, (arrays["state.clock"][0], calls)
    assert all(np.all(np.isfinite(a)) for k, a in arrays.items() if k.startswith("state."))
    monkeypatch.setattr(solid, "advance", real)
    assert _resume(c, tmp_path).s.state.step == 400


# ---------------------------------------------------------------- files read
def _polygon_case(tmp_path, vfile):
    toml = tmp_path / "c.toml"
    toml.write_text(f"[particle]\nshape = 'polygon'\nvertices_file = '{vfile}'\n"
                    "[target]\nspacing_mm = 0.05\nlength_mm = 2.0\ndepth_mm = 0.6\n[impact]\nx_mm = 0.0\n")
    return toml


@pytest.mark.parametrize("content, fragment", [
    (b"0, 0\n0.4, 0.05\n0.3 0.35\n0.05, 0.3\n", "line 3: '0.3 0.35' is not one 'x,y' pair"),
    (b"0, 0\n0.4, 0.05\n0.3, abc\n0.05, 0.3\n", "line 3 ('0.3, abc'): expected numbers"),
    (b"0, 0\n0.4, 0.05, 7\n0.3, 0.35\n", "line 2: '0.4, 0.05, 7' is not one 'x,y' pair"),
    (b"0, 0\n0.4, 0.05\n0.3, nan\n", "line 3 ('0.3, nan'): numbers must be finite"),
    (b"# x y\n0, 0\n\xff\xfe0.3, 0.35\n", "line 3: not UTF-8 text"),
    (b"0, 0\n1, 1\n", "2 vertices, a polygon needs at least 3"),
])
def test_bad_vertex_file_names_the_line(tmp_path, capsys, content, fragment):
    (tmp_path / "v.csv").write_bytes(content)
    refused(capsys, [str(_polygon_case(tmp_path, "v.csv")), "--out", str(tmp_path / "o"), "--quiet"], fragment,
            out=tmp_path / "o")


@pytest.mark.parametrize("content, fragment", [
    (b"[[0, 0], [0.4, 0.05], [0.3, 0.35]", "not valid JSON"),
    (b'[[0, 0], [0.4, "a"], [0.3, 0.35]]', "vertex 1: [0.4, 'a'] is not a pair of numbers"),
    (b'{"x": 1}', "expected a JSON list of [x, y] pairs"),
])
def test_bad_json_vertex_file(tmp_path, capsys, content, fragment):
    (tmp_path / "v.json").write_bytes(content)
    refused(capsys, [str(_polygon_case(tmp_path, "v.json")), "--out", str(tmp_path / "o"), "--quiet"], fragment)


def test_case_file_encoding_and_kind(tmp_path, capsys):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes("name = 'caf\xe9'\n".encode("latin-1"))
    refused(capsys, [str(bad), "--out", str(tmp_path / "o")], "line 1: not UTF-8 text", out=tmp_path / "o")
    (tmp_path / "dir.toml").mkdir()
    refused(capsys, [str(tmp_path / "dir.toml"), "--out", str(tmp_path / "o")], "is not a file")
    (tmp_path / "garbage.toml").write_bytes(b"[impact\nspeed = = 3\n")
    refused(capsys, [str(tmp_path / "garbage.toml"), "--out", str(tmp_path / "o")], "not valid TOML")


@pytest.fixture(scope="module")
def deck_run(tmp_path_factory, erosion_sph):
    """A tiny impact deck run by erosion-sph (100 steps)."""
    d = tmp_path_factory.mktemp("deck")
    impact.write_deck(tiny_case(**{"numerics.max_steps": 100}), d)
    r = subprocess.run([str(erosion_sph), str(d / "deck.nml")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return d


def _damage(d, what):
    if what == "no case.json":
        (d / "case.json").unlink()
    elif what == "garbage case.json":
        (d / "case.json").write_text("{not json")
    elif what == "case.json of another case":
        impact.write_deck(tiny_case(**{"impact.speed": 50.0, "numerics.max_steps": 100}), d.parent / "other")
        (d / "case.json").write_bytes((d.parent / "other" / "case.json").read_bytes())
    elif what == "truncated frame":
        f = d / "frame_000001.dat"
        f.write_text("\n".join(f.read_text().splitlines()[:-3]) + "\n")
    elif what == "garbage frame":
        f = d / "frame_000000.dat"
        lines = f.read_text().splitlines()
        lines[5] = lines[5].replace("E", "Q", 1)
        f.write_text("\n".join(lines) + "\n")
    elif what == "missing frame":
        (d / "frame_000001.dat").unlink()
    elif what == "short history line":
        f = d / "history.dat"
        f.write_text(f.read_text()[:-40] + "\n")
    elif what == "binary contact":
        (d / "contact.dat").write_bytes(b"\x00\xff" * 64)


@pytest.mark.parametrize("what, fragment", [
    ("no case.json", "case record"), ("garbage case.json", "not valid JSON"),
    ("case.json of another case", "the files are of another case"),
    ("truncated frame", "frame_000001.dat': 597 lines, expected 600"),
    ("garbage frame", "frame_000000.dat', line 6"), ("missing frame", "frame_000001.dat' not found"),
    ("short history line", "history.dat', line"), ("binary contact", "contact.dat', line 1: not UTF-8"),
])
def test_post_refuses_bad_inputs(deck_run, tmp_path, capsys, what, fragment):
    d = _copy(deck_run, tmp_path / "deck")
    _damage(d, what)
    refused(capsys, ["--post", str(d), "--out", str(tmp_path / "o"), "--no-figures"], fragment, out=tmp_path / "o")
    assert not (d / "results.h5").exists() and not (d / "summary.json").exists()


def test_post_of_an_intact_deck_runs(deck_run, tmp_path, capsys):
    d = _copy(deck_run, tmp_path / "deck")
    assert runmod.main(["--post", str(d), "--out", str(tmp_path / "o"), "--no-figures"]) == 0
    assert (tmp_path / "o" / "results.h5").is_file()
    refused(capsys, ["--post", str(tmp_path / "nowhere")], "no such directory")


# ---------------------------------------------------------------- resources
#: the default case on a uniform 0.1 mm block (160 x 50 nodes), whose sizes the guards' numbers below are of
UNIFORM = ["--set", "target.spacing_mm=0.1", "--set", "target.grading=uniform"]


@pytest.mark.parametrize("sets, fragment, cause", [
    (["target.spacing_mm=1e-9"], "nodes), more than the limit limits.memory_gib = 4.0 GiB",
     "target.spacing_mm = 1e-09 drives it (8e+19 target nodes); with everything else as it is, "
     "target.spacing_mm >= 0.00513 fits the limit"),
    (["target.length_mm=1e9"], "500,000,000,000 nodes", "target.length_mm = 1000000000.0 drives it "
     "(500,000,000,000 target nodes); with everything else as it is, target.length_mm <= 6.08e+03 fits"),
    (["particle.boundary_spacing_mm=1e-9"], "boundary points on 4 vertices",
     "particle.boundary_spacing_mm = 1e-09 drives it (3.99e+03 GiB for the particle's boundary points); "
     "with everything else as it is, particle.boundary_spacing_mm >= 1.01e-06 fits"),
    (["particle.shape=regular_polygon", "particle.n_sides=100000"], "100,000 vertices",
     "particle.n_sides = 100000 drives it (224 GiB for the particle's boundary points); with everything else "
     "as it is, particle.n_sides <= 13,264 fits the limit"),
    (["target.depth_mm=1e7"], "16,000,000,000 nodes", "target.depth_mm = 10000000.0 drives it"),
])
def test_memory_guard_refuses_before_allocating(tmp_path, capsys, sets, fragment, cause):
    import resource

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    argv = ["default", "--out", str(tmp_path / "o"), "--quiet", *UNIFORM] + [a for s in sets for a in ("--set", s)]
    err = refused(capsys, argv, fragment, out=tmp_path / "o")
    assert cause in err
    assert "GiB" in err and "raise the limit" in err
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000  # KiB: nothing large allocated


def test_memory_limit_can_be_raised_and_dry_run_prints_the_estimate(tmp_path, capsys):
    argv = ["default", *UNIFORM, "--set", "target.spacing_mm=0.005", "--out", str(tmp_path / "o")]
    refused(capsys, argv, "more than the limit limits.memory_gib = 4.0")
    assert runmod.main([*argv, "--max-memory-gib", "8", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "nodes: 3,200,000 (3,200 x 1,000)" in out and "limit 8 GiB" in out and "steps" in out
    assert "wall time" in out and not (tmp_path / "o").exists()
    assert runmod.main(["default", "--dry-run", "--set", "limits.memory_gib=8", "--set",
                        "target.spacing_mm=0.005"]) == 0  # graded: too large to build for a count
    assert "3,200 x 1,000 at the surface spacing: a graded target has fewer, this is a bound" in capsys.readouterr().out
    assert runmod.main(["--dry-run"]) == 0
    assert "nodes: 10,517 (graded; 32,000 on a uniform block at the surface spacing)" in capsys.readouterr().out


def test_dry_run_of_a_graded_case_counts_the_nodes_it_builds(capsys):
    from erosion import case as casemod
    from erosion.impact.driver import setup

    sets = ["--set", "target.grading=graded", "--set", "target.spacing_mm=0.05"]
    assert runmod.main(["default", *sets, "--dry-run"]) == 0
    out = capsys.readouterr().out
    c = casemod.apply_sets(casemod.load("default"), {"target.grading": "graded", "target.spacing_mm": 0.05})
    n = setup(c).state.x.shape[1]
    assert n < 32_000 / 2  # the fine zone and its coarser levels, not the whole block at 0.05 mm
    assert f"nodes: {n:,} (graded; 32,000 on a uniform block at the surface spacing)" in out


def test_sweep_size_is_guarded(tmp_path, capsys):
    from erosion.study import sweep

    out = tmp_path / "s"
    refused(capsys, ["--vary", "impact.speed=1:1e11:1", "--out", str(out)], "a range of 99,999,999,999 values",
            main=sweep.main)
    refused(capsys, ["--vary", "impact.speed=1:101:1", "--orientation", "0:360:1", "--out", str(out)],
            "the study has 36,000 cases, more than --max-cases 10,000", main=sweep.main)
    assert not out.exists()


# ---------------------------------------------------------------- physical sanity
@pytest.mark.parametrize("sets, fragment", [
    (["impact.speed=1e30"], "impact.speed = 1e+30: beyond the model's range; at most 788 m/s"),
    (["impact.omega=1e6"], "impact.omega = 1000000.0: the particle's corners would move at"),
    (["target.fixed_layers=100"], "target.fixed_layers = 100: leaves 0 free node layers of 50"),
    (["particle.side_mm=50"], "particle: 86.6 mm across, larger than the target"),
    (["target.spacing_mm=50"], "target.spacing_mm = 50.0: 0.1 nodes across the target's depth"),
    (["impact.gap_mm=100"], "impact.gap_mm = 100.0: the particle needs"),
    (["impact.x_mm=7.9", "impact.gap_mm=3"], "would reach the surface at x = 10.417 mm, beyond the target"),
    (["impact.x_mm=9"], "impact.x_mm = 9.0: the impacting vertex must start above the target"),
    (["particle.n_sides=5"], "particle.n_sides = 5 is ignored with particle.shape = 'rhombus'"),
    (["particle.shape=square", "particle.acute_angle_deg=45"], "particle.acute_angle_deg = 45.0 is ignored"),
    (["numerics.xsph_eps=0.3"], "numerics.xsph_eps = 0.3 is ignored with numerics.xsph = false"),
    (["particle.vertices_file=v.csv"], "particle.vertices_file = 'v.csv' is ignored with particle.shape"),
])
def test_meaningless_cases_are_refused(tmp_path, capsys, sets, fragment):
    argv = ["default", "--out", str(tmp_path / "o"), "--quiet", *UNIFORM] + [a for s in sets for a in ("--set", s)]
    refused(capsys, argv, fragment, out=tmp_path / "o")


def test_vertices_without_polygon_is_refused_in_a_case_file(tmp_path, capsys):
    f = tmp_path / "c.toml"
    f.write_text("[particle]\nvertices_mm = [[0, 0], [1, 0], [0, 1]]\n")
    refused(capsys, [str(f), "--out", str(tmp_path / "o")],
            "particle.vertices_mm = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]] is ignored with particle.shape = 'rhombus'")
    f.write_text("[particle]\nshape = 'polygon'\nvertices_mm = [[0, 0], [1, 0], [0, 1]]\nvertices_file = 'v.csv'\n")
    refused(capsys, [str(f), "--out", str(tmp_path / "o")], "both given")


def test_set_order_does_not_matter():
    c = case.apply_sets(case.load("default"), {"particle.n_sides": 5, "particle.shape": "regular_polygon"})
    assert c["particle"]["n_sides"] == 5


def test_legitimate_cases_still_load_and_pass_the_checks():
    from erosion.impact import guards

    for name in case.builtin():
        guards.check_case(case.load(name))
    guards.check_case(tiny_case())
    guards.check_case(case.apply_set(case.load("study"), "target.spacing_mm", 0.05))
    guards.check_case(case.apply_set(case.load("default"), "target.spacing_mm", 0.2))
    guards.check_case(case.apply_sets(case.load("default"), {"target.fixed_layers": 24, "target.fixed_sides": False}))


# ---------------------------------------------------------------- output paths
def test_output_paths_are_checked_before_any_work(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    refused(capsys, ["default", "--out", str(f)], "a file is in the way")
    refused(capsys, ["default", "--out", str(f / "below")], "is a file, not a directory")
    refused(capsys, ["default", "--deck", str(f)], "--deck")
    refused(capsys, ["default", "--out", "/proc/erosion-test/out"], "cannot write in '/proc'")
    refused(capsys, ["--post", str(tmp_path), "--out", str(f)], "a file is in the way")
    if os.geteuid() != 0:  # root may write anywhere
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        refused(capsys, ["default", "--out", str(ro / "o")], "cannot write in")
    assert f.read_text() == "x"


# ---------------------------------------------------------------- the sweep
def test_sweep_validates_everything_before_writing(tmp_path, capsys):
    from erosion.study import sweep

    out = tmp_path / "s"
    for argv, fragment in ((["--scheduler", "nonsense"], "--scheduler 'nonsense': not a scheduler address; allowed:"),
                           (["--scheduler", "local:0"], "N of local:N must be a whole number >= 1"),
                           (["--scheduler", "tcp://127.0.0.1:1"], "no scheduler answers at 127.0.0.1:1"),
                           (["--vary", "impact.x_mm=0,9"], "case 001_x_mm9: impact.x_mm = 9.0"),
                           (["--set", "impact.speed=5000"], "beyond the model's range"),
                           (["--figures-only"], "run the study first")):
        if argv[0] == "--scheduler":
            pytest.importorskip("distributed")
        refused(capsys, [*argv, "--out", str(out)], fragment, main=sweep.main)
        assert not out.exists() or argv[0] == "--figures-only", argv
    f = tmp_path / "file"
    f.write_text("x")
    refused(capsys, ["--out", str(f)], "a file is in the way", main=sweep.main)
    assert sweep.main(["--dry-run", "--out", str(out), "--particle", "A,B"]) == 0
    assert "24 cases (nothing is run)" in capsys.readouterr().out and not out.exists()


# ---------------------------------------------------------------- erosion-sph
@pytest.mark.parametrize("key, value, fragment", [
    ("t_end", "-1.0", "run: t_end = -1.0000000: must be > 0 (numerics.t_end)"),
    ("n_frames", "0", "run: n_frames = 0: must be >= 2 (output.frames)"),
    ("chunk", "0", "run: chunk = 0: must be >= 1"),
    ("max_steps", "-5", "run: max_steps = -5: must be >= 0"),
    ("cfl", "0.0", "solid: cfl = 0.0000000: must be in (0, 1]"),
    ("chi", "1.0", "body: chi = 1.0000000: must be in [0, 1)"),
    ("mass_b", "-1.0", "body: mass_b = -1.0000000: must be > 0"),
    ("model", "7", "body: model = 7: must be 1 (radial) or 2 (paper)"),
])
def test_erosion_sph_checks_every_namelist_value(deck_run, tmp_path, erosion_sph, key, value, fragment):
    import re

    d = _copy(deck_run, tmp_path / "deck")
    (d / "frames.dat").unlink()
    nml = d / "deck.nml"
    text, n = re.subn(rf"(?m)^  {key} = .*$", f"  {key} = {value}", nml.read_text())
    assert n == 1, key
    nml.write_text(text)
    r = subprocess.run([str(erosion_sph), str(nml)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1, (r.stdout, r.stderr)
    assert fragment in r.stderr, r.stderr
    assert not (d / "frames.dat").exists()  # refused before any output


# ---------------------------------------------------------------- messages
def test_unknown_case_lists_every_built_in_case(tmp_path, capsys):
    from erosion.book.cases import CASES

    err = refused(capsys, ["nosuchcase", "--out", str(tmp_path / "o")], "unknown case 'nosuchcase'")
    for name in (*case.builtin(), *CASES, *runmod.VERIFICATION):
        assert name in err, name
    assert "default" in err and "study" in err and "elastic-wave" in err


def test_string_keys_take_any_string():
    c = case.apply_set(case.load("default"), "name", 2024)
    assert c["name"] == "2024"
    assert runmod._parse_sets(["name=2024"]) == {"name": 2024}
    assert case.apply_set(c, "description", True)["description"] == "true"
    with pytest.raises(case.CaseError, match="particle.material = '3': allowed values are"):
        case.apply_set(c, "particle.material", 3)  # a string key, then checked against the library


# ---------------------------------------------------------------- fuzz: the case loader
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as hs  # noqa: E402

_ANY = hs.recursive(hs.none() | hs.booleans() | hs.integers() | hs.integers(-10**30, 10**30)
                    | hs.floats(allow_nan=True, allow_infinity=True) | hs.text(max_size=12)
                    | hs.datetimes(), lambda inner: hs.lists(inner, max_size=4)
                    | hs.dictionaries(hs.text(max_size=6), inner, max_size=3), max_leaves=8)


def _typed(spec):
    """Mostly plausible values of a key's type (so that many documents load), sometimes anything."""
    typ = spec[0]
    plausible = {float: hs.floats(-1e3, 1e3) | hs.sampled_from([spec[1]] if isinstance(spec[1], float) else [1.0]),
                 int: hs.integers(-3, 200), bool: hs.booleans(),
                 str: hs.sampled_from(["rhombus", "square", "polygon", "regular_polygon", "particle_B", "steel",
                                       "ofhc-copper", "cubic", "paper", "elastic", ""]) | hs.text(max_size=8),
                 "vertices": hs.lists(hs.lists(hs.floats(-3, 3), min_size=2, max_size=2), max_size=6)}[typ]
    return plausible | _ANY


_TABLES = hs.fixed_dictionaries({}, optional={
    **{t: hs.fixed_dictionaries({}, optional={k: _typed(spec) for k, spec in keys.items()}) | _ANY
       for t, keys in case.SCHEMA.items()},
    "name": _ANY, "description": hs.text(max_size=10), "bogus": _ANY})


def _loads_or_case_error(fn, *args):
    try:
        return fn(*args)
    except case.CaseError as exc:
        assert str(exc)
        return None


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(_TABLES)
def test_any_case_document_loads_or_is_a_case_error(data):
    from erosion.impact import guards

    c = _loads_or_case_error(case.resolve, data)
    if c is not None:  # a case that loads is then checked as a run would check it
        _loads_or_case_error(guards.check_case, c)


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(hs.text(max_size=200) | hs.binary(max_size=200).map(lambda b: b.decode("latin-1")))
def test_any_toml_text_loads_or_is_a_case_error(tmp_path_factory, text):
    f = tmp_path_factory.mktemp("fuzz") / "c.toml"
    f.write_text(text, encoding="utf-8", errors="surrogateescape")
    _loads_or_case_error(case.load, f)


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(hs.sampled_from(["name", "description", "bogus", "impact", "impact.nokey"]
                       + [f"{t}.{k}" for t, keys in case.SCHEMA.items() for k in keys]),
       hs.text(max_size=20) | hs.sampled_from(["1e400", "-0", "nan", "inf", "true", "2024", "[1, 2]", "0x10"]))
def test_any_set_loads_or_is_a_case_error(key, text):
    base = case.load("default")
    _loads_or_case_error(case.apply_set, base, key, runmod._parse_sets([f"{key}={text}"])[key])


# ---------------------------------------------------------------- sharing the machine
@pytest.mark.parametrize("env, want", [({}, "None"), ({"GOMP_SPINCOUNT": "7"}, "7"),
                                       ({"OMP_WAIT_POLICY": "active"}, "None")])
def test_the_wait_policy_is_left_as_the_user_has_it(env, want):
    """erosion shares the cores by the size of its team (erosion.core.sharing), not by libgomp's spin count."""
    base = {k: v for k, v in os.environ.items()
            if k not in ("GOMP_SPINCOUNT", "OMP_WAIT_POLICY", "EROSION_OMP_DEFAULTS")}
    r = subprocess.run([sys.executable, "-c", "import os, erosion; print(os.environ.get('GOMP_SPINCOUNT'))"],
                       env={**base, **env}, capture_output=True, text=True, check=True)
    assert r.stdout.strip() == want
