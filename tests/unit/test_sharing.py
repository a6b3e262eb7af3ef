"""Sharing the cores: the spin count chosen at start (erosion.core.ompenv) and the team of threads
that follows the load of the machine during a run (erosion.core.sharing)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from erosion import case, core
from erosion.impact import driver as impact
from erosion.core import ompenv, sharing
from erosion.model import solid


class FakeMachine:
    """A clock, this process's CPU time and the machine's busy time, advanced by hand."""

    def __init__(self):
        self.t = 0.0
        self.own = 0.0
        self.busy = 0.0

    def run(self, wall, own_cores, other_cores):
        self.t += wall
        self.own += wall * own_cores
        self.busy += wall * (own_cores + other_cores)

    def governor(self, ncores=2):
        return sharing.Governor(ncores=ncores, window_s=0.5, busy=lambda: self.busy, clock=lambda: self.t,
                                cpu=lambda: self.own)


@pytest.mark.parametrize("asked, ncores, others, want", [
    (2, 2, 0.0, 2), (2, 2, 0.3, 2), (2, 2, 0.67, 1), (2, 2, 1.0, 1), (2, 2, 2.0, 1),
    (4, 16, 3.0, 4), (8, 8, 2.2, 6), (1, 2, 0.0, 1), (2, 2, -0.1, 2)])
def test_team_size(asked, ncores, others, want):
    assert ompenv.team_size(asked, ncores, others) == want


def test_the_load_of_the_others_is_measured_while_sleeping():
    m = FakeMachine()
    got = ompenv.others_load(0.1, busy=lambda: m.busy, clock=lambda: m.t, cpu=lambda: m.own,
                             sleep=lambda dt: m.run(dt, 0.0, 1.5))
    assert got == pytest.approx(1.5)
    assert ompenv.others_load(0.1, busy=lambda: None) is None


@pytest.mark.parametrize("env, others, want, spin", [
    ({"OMP_NUM_THREADS": "2"}, 0.1, "long", None),
    ({"OMP_NUM_THREADS": "2"}, 1.0, "short", "1000"),
    ({"OMP_NUM_THREADS": "2"}, None, "unknown", None),
    ({"OMP_NUM_THREADS": "1"}, 2.0, "one-thread", None),
    ({"OMP_NUM_THREADS": "2", "GOMP_SPINCOUNT": "7"}, 2.0, "user", "7"),
    ({"OMP_NUM_THREADS": "2", "OMP_WAIT_POLICY": "active"}, 2.0, "user", None),
])
def test_the_spin_count_is_chosen_from_the_load_at_start(monkeypatch, env, others, want, spin):
    for k in ("OMP_NUM_THREADS", "GOMP_SPINCOUNT", "OMP_WAIT_POLICY", "EROSION_OMP_DEFAULTS"):
        monkeypatch.delenv(k, raising=False)
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    monkeypatch.setattr(ompenv, "cores", lambda: 2)
    monkeypatch.setattr(ompenv, "choice", None)
    environ = dict(env)
    assert ompenv.choose(environ, probe=lambda s: others) == want
    assert environ.get("GOMP_SPINCOUNT") == spin


def test_switched_off_the_spin_count_is_libgomps(monkeypatch):
    monkeypatch.setenv("EROSION_OMP_DEFAULTS", "0")
    monkeypatch.setattr(ompenv, "choice", None)
    environ = {"OMP_NUM_THREADS": "2"}
    assert ompenv.choose(environ, probe=lambda s: 2.0) == "user"
    assert "GOMP_SPINCOUNT" not in environ


#: imports erosion's public modules, then calls the core once, watching files opened (an audit hook) and
#: os.environ; prints what it saw after the imports and after the call
_WATCH = """
import json, os, sys
opened, at_load = [], []
def hook(event, args):
    if event == "open" and isinstance(args[0], str) and args[0].startswith("/proc"):
        opened.append(args[0])
    elif event == "import" and args[0] == "erosion._core":  # libgomp's variables as the extension loads
        at_load.append([sys.modules["erosion.core.ompenv"].choice, os.environ.get("GOMP_SPINCOUNT")])
sys.addaudithook(hook)
env0 = dict(os.environ)
import erosion, erosion.core, erosion.api, erosion.run, erosion.sweep, erosion.curve
from erosion.core import ompenv
seen = {"imports": {"opened": list(opened), "env_same": dict(os.environ) == env0, "choice": ompenv.choice,
                    "loaded": "erosion._core" in sys.modules}}
erosion.core.threads()
seen["call"] = {"opened": list(opened), "choice": ompenv.choice, "loaded": "erosion._core" in sys.modules,
                "at_load": at_load}
print(json.dumps(seen))
"""


def _env(**kw):
    env = {k: v for k, v in os.environ.items() if k not in ("GOMP_SPINCOUNT", "OMP_WAIT_POLICY",
                                                            "EROSION_OMP_DEFAULTS", "OMP_DISPLAY_ENV")}
    env.update(kw)
    return env


def test_importing_erosion_measures_nothing_and_the_first_call_chooses_before_the_core_loads():
    if ompenv.machine_busy_s() is None:
        pytest.skip("no /proc/stat")
    r = subprocess.run([sys.executable, "-c", _WATCH], env=_env(OMP_NUM_THREADS="2"), capture_output=True,
                       text=True, check=True, timeout=120)
    seen = json.loads(r.stdout)
    # the imports: /proc/stat not read, os.environ as it was, nothing chosen, the extension not loaded
    assert seen["imports"] == {"opened": [], "env_same": True, "choice": None, "loaded": False}
    # the first call into the core: the load measured (/proc/stat read), then the extension loaded, once
    call = seen["call"]
    assert "/proc/stat" in call["opened"] and call["loaded"]
    assert call["choice"] in ("long", "short")
    assert call["at_load"] == [[call["choice"], "1000" if call["choice"] == "short" else None]]


def _spin_seen_by_libgomp(stderr: str) -> str:
    """GOMP_SPINCOUNT as libgomp printed it at its start (OMP_DISPLAY_ENV=verbose)."""
    (line,) = [ln for ln in stderr.splitlines() if ln.strip().startswith("GOMP_SPINCOUNT")]
    return line.split("=", 1)[1].strip().strip("'")


def test_a_busy_machine_at_start_gives_the_short_spin_in_the_core():
    """In a fresh process beside busy loops, libgomp starts with GOMP_SPINCOUNT=1000 (as it prints it
    itself), unless the user set the variable or switched the defaults off."""
    if ompenv.machine_busy_s() is None:
        pytest.skip("no /proc/stat")
    n = str(ompenv.cores() if ompenv.cores() > 1 else 2)
    code = "import os\nfrom erosion import core\ncore.threads()\nprint(core.ompenv.choice, os.environ.get('GOMP_SPINCOUNT'))"
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(ompenv.cores())]
    try:
        r = {name: subprocess.run([sys.executable, "-c", code], env=_env(OMP_NUM_THREADS=n, OMP_DISPLAY_ENV="verbose",
                                                                         **extra),
                                  capture_output=True, text=True, check=True, timeout=120)
             for name, extra in [("busy", {}), ("user", {"GOMP_SPINCOUNT": "7"}),
                                 ("off", {"EROSION_OMP_DEFAULTS": "0"})]}
    finally:
        for p in hogs:
            p.kill()
            p.wait()
    assert r["busy"].stdout.split() == ["short", "1000"] and _spin_seen_by_libgomp(r["busy"].stderr) == "1000"
    assert r["user"].stdout.split() == ["user", "7"] and _spin_seen_by_libgomp(r["user"].stderr) == "7"
    assert r["off"].stdout.split() == ["user", "None"] and _spin_seen_by_libgomp(r["off"].stderr) != "1000"


def test_the_team_follows_the_load_both_ways():
    m = FakeMachine()
    g = m.governor()
    teams = []
    # quiet; then one other job (our 2 spinning threads got 4/3 of the cores); then alone again
    for own, other in [(2.0, 0.0)] * 6 + [(4 / 3, 2 / 3)] * 6 + [(1.0, 1.0)] * 6 + [(1.0, 0.0)] * 6 + [(2.0, 0.0)] * 6:
        with g.call(2) as team:
            teams.append(team)
            m.run(0.1, min(own, team), other)
    assert teams[:6] == [2] * 6
    assert 1 in teams[6:12] and teams[12:18] == [1] * 6  # shrunk within a window, and stays
    assert teams[-1] == 2                                # grown back once the other job stopped
    assert g.changes == 2


def test_one_thread_asked_is_never_measured():
    m = FakeMachine()
    g = m.governor()
    with g.call(1) as team:
        m.run(1.0, 1.0, 5.0)
        assert team == 1
    assert g.team is None and g.others is None


@pytest.mark.parametrize("env", [{"EROSION_ADAPT_THREADS": "0"}, {"EROSION_OMP_DEFAULTS": "0"}])
def test_no_governor_when_switched_off(monkeypatch, env):
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    assert sharing.governor() is None


def test_no_governor_without_proc_stat(monkeypatch):
    monkeypatch.setattr(ompenv, "_STAT", "/nonexistent/stat")
    assert sharing.governor() is None


@pytest.mark.parametrize("others, want", [(None, None), (0.2, 2), (1.0, 1), (3.0, 1)])
def test_the_first_team_comes_from_the_load_at_start(others, want):
    m = FakeMachine()
    g = sharing.Governor(ncores=2, busy=lambda: m.busy, clock=lambda: m.t, cpu=lambda: m.own, others=others)
    assert g.team == want
    with g.call(2) as team:
        assert team == (2 if want is None else want)


def test_a_smaller_team_gives_the_same_steps_and_the_asked_count_stays(monkeypatch):
    """The core's calls under a governor that has seen the machine full run on one thread,
    give the same state to the last bit as two threads, and core.threads() still says 2."""
    monkeypatch.delenv("EROSION_ADAPT_THREADS", raising=False)
    monkeypatch.delenv("EROSION_OMP_DEFAULTS", raising=False)
    old = core.threads()
    c = case.apply_set(case.load("default"), "target.spacing_mm", 0.2)
    out = []
    real = core.set_threads
    try:
        real(2)
        for full in (False, True):
            g = FakeMachine().governor()
            if full:
                g.team = 1
            monkeypatch.setattr(sharing._local, "g", g, raising=False)
            seen = []
            monkeypatch.setattr(core, "set_threads", lambda n: (seen.append(n), real(n)))
            s = impact.setup(c)
            for _ in range(3):
                solid.advance(s.cfg, s.state, 100, body=s.body, box=s.box)
            monkeypatch.setattr(core, "set_threads", real)
            assert core.threads() == 2
            assert seen == ([1, 2] * 3 if full else [])
            out.append((s.state.x.copy(), s.state.v.copy(), s.state.tau.copy(), s.body.state.copy()))
    finally:
        real(old)
    for a, b in zip(*out):
        np.testing.assert_array_equal(a, b)
