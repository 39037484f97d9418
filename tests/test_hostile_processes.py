"""Issue 16, kinds 2, 3, 4 and 14, with real processes: Ctrl-C stops the work, records nothing
false and exits 130; a resume after a crash mid-write loses nothing; results do not depend on
which worker ran what; workers die with their parent; one sweep writes a results file at a
time; an unreachable scheduler is one clear error."""

import fcntl
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from gaitopt import cli, errors, models
from gaitopt.planner import Planner
from gaitopt.sweeps import read_results, sweep, tasks, load_sweep

from hostile import run_cli, write

ROOT = Path(__file__).resolve().parents[1]  # `python -m gaitopt` from here imports this tree's gaitopt
SWEEP = """
model = "purcell"
[axes]
x = [0.01, 0.015, 0.02, 0.025]
y = [0.0, 0.004, 0.008]
[discretisation]
intervals = 16
starts = 1
chunk = 2
compile = false
"""
SLOW_PLAN = 'model = "nlink"\n[parameters]\nn = 6\n[target]\nx = 0.05\ny = 0.02\ntheta = 0.1\n[discretisation]\nintervals = 120\nstarts = 4\n'


# `python -m gaitopt`, with Ctrl-C given back: a test run from a shell's background job inherits SIGINT ignored
WITH_CTRL_C = "import runpy, signal; signal.signal(signal.SIGINT, signal.default_int_handler); runpy.run_module('gaitopt', run_name='__main__', alter_sys=True)"


class Proc:
    """``python -m gaitopt ARGS`` in its own session (so a signal can go to its whole group, as Ctrl-C does)."""

    def __init__(self, *args):
        self.p = subprocess.Popen([sys.executable, "-c", WITH_CTRL_C, *map(str, args)], cwd=ROOT, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True, start_new_session=True)
        self.out, self.err = [], []
        self._threads = [threading.Thread(target=self._drain, args=(s, b), daemon=True)
                         for s, b in ((self.p.stdout, self.out), (self.p.stderr, self.err))]
        for t in self._threads:
            t.start()

    @staticmethod
    def _drain(stream, buf):
        while True:
            chunk = stream.read(1)
            if not chunk:
                return
            buf.append(chunk)

    def stderr(self):
        return "".join(self.err)

    def stdout(self):
        return "".join(self.out)

    def ctrl_c(self):
        os.killpg(self.p.pid, signal.SIGINT)

    def wait(self, timeout=120):
        code = self.p.wait(timeout)
        for t in self._threads:
            t.join(5)
        return code

    def kill(self):
        if self.p.poll() is None:
            os.killpg(self.p.pid, signal.SIGKILL)
            self.p.wait()


def wait_for(condition, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    raise AssertionError("timed out waiting")


def lines(path):
    return path.read_bytes().splitlines() if path.exists() else []


def children(pid):
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def alive(pid):
    try:
        state = Path(f"/proc/{pid}/status").read_text().split("State:")[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The uninterrupted serial run: the reference every other run must equal."""
    d = tmp_path_factory.mktemp("ref")
    spec = write(d, SWEEP, "s.toml")
    res = sweep(spec, out=d / "serial.jsonl", workers=1, progress=False)
    assert len(res.rows) == 12 and res.failed == 0
    return {r["id"]: r for r in res.rows}


def same_as(reference, path):
    rows = read_results(path)
    ids = [r["id"] for r in rows]
    assert len(ids) == len(set(ids)), "a task was recorded twice"
    assert set(ids) == set(reference)
    for r in rows:
        assert r["status"] == reference[r["id"]]["status"]
        assert r["energy"] == pytest.approx(reference[r["id"]]["energy"], rel=1e-9, abs=0)
    for raw in lines(path):
        assert isinstance(json.loads(raw), dict)  # every line is a whole row


# ------------------------------------------------------------------ kind 2: Ctrl-C
def test_ctrl_c_stops_a_plan_exits_130_and_writes_nothing(tmp_path):
    problem = write(tmp_path, SLOW_PLAN)
    out = tmp_path / "g.json"
    proc = Proc("plan", problem, "--json", out)
    try:
        wait_for(lambda: "IPOPT iteration" in proc.stderr())
        proc.ctrl_c()
        code = proc.wait()
    finally:
        proc.kill()
    err = proc.stderr()
    last = err.replace("\r", "\n").strip().splitlines()[-1]
    assert code == 130 and last == "gaitopt: interrupted"
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert "converged" not in proc.stdout() and not out.exists()


def test_ctrl_c_stops_a_plan_whose_starts_run_in_threads(tmp_path):
    """SIGINT reaches the main thread only: it stops the runs in the other threads at their next iteration."""
    problem = write(tmp_path, SLOW_PLAN)
    out = tmp_path / "g.json"
    proc = Proc("plan", problem, "--json", out, "--threads", 2)
    try:
        wait_for(lambda: "planning" in proc.stdout())
        time.sleep(1.0)  # most likely into the search (a smoke test: the stopping itself is tested in test_planner.py)
        proc.ctrl_c()
        code = proc.wait()
    finally:
        proc.kill()
    err = proc.stderr()
    assert code == 130 and err.strip().splitlines()[-1] == "gaitopt: interrupted", (code, err)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err and not out.exists()


def test_an_interrupt_casadi_swallows_outside_a_solve_is_raised_by_the_next_solve_of_a_cli_command():
    """CasADi swallows a KeyboardInterrupt raised while it converts a NumPy argument (SWIG's
    DM_from_array) and carries on: a sweep interrupted there finished with exit code 0. Within a
    CLI command (interrupt.sticky) the next solve raises it instead, without running; outside
    one, each solve starts afresh (a notebook's handled interrupt is not raised again)."""
    from gaitopt import _interrupt as interrupt

    def swallowed():  # what CasADi's argument conversion does with Ctrl-C
        try:
            interrupt._handler(signal.SIGINT, None)
        except KeyboardInterrupt:
            pass

    ran = []
    with interrupt.sticky():
        swallowed()
        assert interrupt.interrupted()
        with pytest.raises(KeyboardInterrupt):
            interrupt.call(ran.append, 1)
        assert not interrupt.interrupted()
        interrupt.call(ran.append, 2)  # raised once: the next solve runs
    swallowed()
    interrupt.call(ran.append, 3)  # a library caller
    assert ran == [2, 3] and not interrupt.interrupted()
    swallowed()
    with interrupt.sticky():  # an interrupt from before the command is not this command's
        interrupt.call(ran.append, 4)
    assert ran == [2, 3, 4]


# slow for the default suite's time (10.5 s each); test_ctrl_c_stops_a_plan_exits_130_and_writes_nothing is in it
@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_ctrl_c_stops_a_sweep_records_nothing_false_and_resume_completes(serial, tmp_path, workers):
    spec = write(tmp_path, SWEEP, "s.toml")
    out = tmp_path / "r.jsonl"
    proc = Proc("sweep", spec, "--out", out, "--workers", workers, "--quiet")
    try:
        wait_for(lambda: len(lines(out)) >= 2)
        proc.ctrl_c()
        code = proc.wait()
    finally:
        proc.kill()
    assert code == 130 and proc.stderr().strip() == "gaitopt: interrupted", (code, proc.stderr())
    kept = read_results(out)
    if workers == 1:
        assert 2 <= len(kept) < 12
    assert all(r["status"] == "optimal" for r in kept)  # no false not_converged rows
    for r in kept:
        assert r["energy"] == pytest.approx(serial[r["id"]]["energy"], rel=1e-9, abs=0)
    resumed = Proc("sweep", spec, "--out", out, "--workers", 1, "--quiet")
    assert resumed.wait() == 0, resumed.stderr()
    assert f"{len(kept)} already in" in resumed.stdout()
    same_as(serial, out)


# ------------------------------------------------------------------ kind 3: partial last line
@pytest.mark.parametrize(
    "tail",
    # all slow: the default suite's time (the first, through the command, 6.9 s and the shared serial sweep 9.5 s);
    # the last three are NULs alone, NULs after a partial line and around a newline: the same reader, other bytes
    [pytest.param(b'{"id": "abc", "sta', marks=pytest.mark.slow), pytest.param(b"\0" * 4096, marks=pytest.mark.slow), pytest.param(b'{"id": "ab' + b"\0" * 100, marks=pytest.mark.slow),
     pytest.param(b"\0\0\n\0\0", marks=pytest.mark.slow)],
    ids=["partial line", "NUL bytes", "partial line and NULs", "NULs around a newline"],
)
def test_resume_after_a_crash_mid_write_loses_no_row(serial, tmp_path, tail):
    spec = write(tmp_path, SWEEP, "s.toml")
    out = tmp_path / "r.jsonl"
    first = [serial[t["id"]] for t in tasks(load_sweep(spec))[:4]]
    out.write_bytes(b"".join(json.dumps(r).encode() + b"\n" for r in first) + tail)
    if tail.startswith(b'{"id": "abc"'):  # one case through the command, in its own process
        proc = Proc("sweep", spec, "--out", out, "--workers", 1, "--quiet")
        assert proc.wait() == 0, proc.stderr()
        assert "4 already in" in proc.stdout()
    else:
        assert sweep(spec, out=out, workers=1, progress=False).skipped == 4
    same_as(serial, out)


@pytest.mark.slow
def test_a_last_row_without_its_newline_is_kept(serial, tmp_path):
    spec = write(tmp_path, SWEEP, "s.toml")
    out = tmp_path / "r.jsonl"
    first = [serial[t["id"]] for t in tasks(load_sweep(spec))[:2]]
    out.write_text(json.dumps(first[0]) + "\n" + json.dumps(first[1]))
    res = sweep(spec, out=out, workers=1, progress=False)
    assert res.skipped == 2 and len(res.rows) == 10
    same_as(serial, out)


# ------------------------------------------------------------------ kind 4: no dependence on history
@pytest.mark.slow
def test_a_refined_mesh_is_not_kept_by_reset():
    sw = models.sliding()
    L = sw.length_scale
    planner = Planner(sw, starts=1)
    first = planner.solve((0.05 * L, 0.0, 0.0))
    assert first.solver.refined_from == 40  # the base mesh failed: refined around this gait's errors
    planner.reset()
    after = planner.solve((0.03 * L, 0.0, 0.0))
    fresh = Planner(sw, starts=1).solve((0.03 * L, 0.0, 0.0))
    assert after.intervals == fresh.intervals
    assert after.mesh.tolist() == fresh.mesh.tolist()
    assert after.energy == pytest.approx(fresh.energy, rel=1e-9, abs=0)


@pytest.mark.slow
def test_pool_and_serial_sweeps_agree_when_meshes_are_refined(tmp_path):
    text = ('model = "sliding"\n[axes]\nx = [0.05, 0.03, 0.04]\n[discretisation]\nstarts = 1\nchunk = 1\ncompile = false\n')
    spec = write(tmp_path, text, "s.toml")
    ref = {r["id"]: r for r in sweep(spec, out=tmp_path / "serial.jsonl", workers=1, progress=False).rows}
    assert all(r["status"] == "optimal" for r in ref.values())
    proc = Proc("sweep", spec, "--out", tmp_path / "pool.jsonl", "--workers", 2, "--quiet")
    assert proc.wait(300) == 0, proc.stderr()
    same_as(ref, tmp_path / "pool.jsonl")


# ------------------------------------------------------------------ kind 14: processes and files
def test_workers_die_with_a_killed_parent(tmp_path):
    spec = write(tmp_path, SWEEP.replace("chunk = 2", "chunk = 1"), "s.toml")
    proc = Proc("sweep", spec, "--out", tmp_path / "r.jsonl", "--workers", 2, "--quiet")
    try:
        wait_for(lambda: len(children(proc.p.pid)) >= 2)
        workers = children(proc.p.pid)
        os.kill(proc.p.pid, signal.SIGKILL)  # the parent only, as `kill -9`
        proc.p.wait()
        wait_for(lambda: not any(alive(w) for w in workers), timeout=20)
    finally:
        proc.kill()


def test_a_results_file_is_locked_by_the_sweep_writing_it(tmp_path, capsys):
    spec = write(tmp_path, SWEEP, "s.toml")
    out = tmp_path / "r.jsonl"
    with out.open("a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)  # another sweep holds it
        err = run_cli(["sweep", spec, "--out", out, "--workers", 1, "--quiet"], capsys, 2)
        with pytest.raises(errors.ResultsFileError, match="is being written by another sweep"):
            sweep(spec, out=out, workers=1, progress=False)
    assert "is being written by another sweep" in err and out.read_text() == ""


@pytest.mark.slow  # 5-8 s; the default suite's 5-minute budget (session 11)
def test_two_concurrent_sweeps_on_one_file_run_everything_once(serial, tmp_path):
    spec = write(tmp_path, SWEEP, "s.toml")
    out = tmp_path / "r.jsonl"
    first = Proc("sweep", spec, "--out", out, "--workers", 1, "--quiet")
    try:
        wait_for(lambda: out.exists())
        second = Proc("sweep", spec, "--out", out, "--workers", 1, "--quiet")
        assert second.wait() == 2
        assert "being written by another sweep" in second.stderr() and len(second.stderr().strip().splitlines()) == 1
        assert first.wait() == 0
    finally:
        first.kill()
    same_as(serial, out)


def test_an_unreachable_scheduler_is_one_clear_error(tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr(cli, "SCHEDULER_TIMEOUT", "1s")
    spec = write(tmp_path, SWEEP, "s.toml")
    out = tmp_path / "r.jsonl"
    err = run_cli(["sweep", spec, "--out", out, "--scheduler", "tcp://127.0.0.1:9", "--quiet"], capsys, 2)
    assert "--scheduler 'tcp://127.0.0.1:9': cannot connect" in err and not out.exists()
