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

from erosion import case, checkpoint, impact
from erosion import run as runmod

RESULTS = ("results.h5", "results.xdmf", "summary.json", "crater_profile.png", "study.json", "sweep.csv",
           "deck.nml", "target.dat")


def tiny_case(**sets):
    """A 1 mm square on a 4 mm x 1.5 mm block at 0.1 mm (about 600 nodes)."""
    c = case.load("default")
    base = {"particle.shape": "square", "particle.side_mm": 1.0, "target.length_mm": 4.0,
            "target.depth_mm": 1.5, "target.spacing_mm": 0.1, "impact.x_mm": 0.0, "output.gif": False,
            "numerics.t_end": 2.0e-5}
    for k, v in {**base, **sets}.items():
        c = case.apply_set(c, k, v)
    return c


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
    import h5py

    c = tiny_case(**{"numerics.t_end": 1.0, "numerics.max_steps": 1500, "output.frames": 6,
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
    time.sleep(0.5)
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert ck.exists() and not (tmp_path / "cut" / "results.h5").exists(), "the run ended before the kill"
    step = checkpoint.read(ck)[1]["state.clock"][0]
    assert 0 < step < 1500
    r = subprocess.run([*cmd, "--out", str(tmp_path / "cut"), "--resume"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "full" / "results.h5") as a, h5py.File(tmp_path / "cut" / "results.h5") as b:
        assert list(a["frames"]) == list(b["frames"])
        for g in a["frames"]:
            for k in a["frames"][g]:
                np.testing.assert_array_equal(a["frames"][g][k][()], b["frames"][g][k][()], err_msg=f"{g}/{k}")
        for k in a["body"]:
            np.testing.assert_array_equal(a["body"][k][()], b["body"][k][()], err_msg=k)
    print(f"killed at step {int(step)} of 1500, resumed bitwise")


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


# ---------------------------------------------------------------- messages
def test_unknown_case_lists_every_built_in_case(tmp_path, capsys):
    from erosion.bookcases import CASES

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
