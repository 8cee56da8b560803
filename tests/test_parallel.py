"""Bundles solved in forked worker processes: same results as serial, errors surface."""

from __future__ import annotations

import os
import signal
from dataclasses import replace

import igl
import numpy as np
import pytest

import descriptors.bundles.solve as spectra_mod
import descriptors.bundles.workers as workers_mod
from bundledna.cli import main
from descriptors.bundles.problem import prepare
from descriptors.bundles.solve import solve_bundles
from descriptors.bundles.workers import BundleWorkerError, check_workers
from descriptors.surfaces.genus_surface import genus_surface
from tests.conftest import default_sigint, torus_mesh_file

K = 6


@pytest.fixture(scope="module")
def genus2():
    V, F = genus_surface(2, 12, seed=0)
    return prepare(V, F)


@pytest.fixture(scope="module")
def serial(genus2):
    return solve_bundles(genus2, K, "all", workers=1)


def test_parallel_equals_serial_exactly(genus2, serial):
    calls = []
    par = solve_bundles(
        genus2, K, "all", workers=2, progress=lambda i, n, chi: calls.append((i, n, chi))
    )
    assert genus2.beta == 4 and len(par.bundles) == 16
    for a, b in zip(serial.bundles, par.bundles, strict=True):
        assert a.chi == b.chi  # the order of the selection
        assert np.array_equal(a.eigenvalues, b.eigenvalues)
        assert np.array_equal(a.residuals, b.residuals)
        assert np.array_equal(a.eigenvectors, b.eigenvectors)
        assert np.array_equal(a.transition, b.transition)
        assert (a.solver.factorization, a.solver.shift, a.solver.solves) == (
            b.solver.factorization,
            b.solver.shift,
            b.solver.solves,
        )
    # once per bundle, in the parent, numbered in the order the bundles finished
    assert sorted(c for _, _, c in calls) == sorted(b.chi for b in serial.bundles)
    assert [i for i, _, _ in calls] == list(range(16)) and {n for _, n, _ in calls} == {16}


def test_keep_eigenvectors_false_returns_none(genus2, serial):
    lean = solve_bundles(genus2, K, "all", workers=2, keep_eigenvectors=False)
    for a, b in zip(serial.bundles, lean.bundles, strict=True):
        assert b.eigenvectors is None and b.solver.eigenvectors is None
        assert np.array_equal(a.eigenvalues, b.eigenvalues)


def test_warm_start_goes_to_its_bundle(genus2, serial):
    seen = {}
    real = spectra_mod.solve_bundle

    def spy(problem, chi, *args, **kw):
        b = real(problem, chi, *args, **kw)
        # which start block this bundle got, sent back in a field the test does not need
        return replace(b, transition=np.asarray(kw["X0"]))

    spectra_mod.solve_bundle = spy
    try:
        warm = solve_bundles(genus2, K, "all", workers=2, warm_start=serial)
    finally:
        spectra_mod.solve_bundle = real
    for a, b in zip(serial.bundles, warm.bundles, strict=True):
        seen[b.chi] = np.array_equal(b.transition, a.eigenvectors)
        assert np.allclose(a.eigenvalues, b.eigenvalues, rtol=1e-8)
    assert all(seen.values())


def test_workers_run_in_other_processes_with_one_blas_thread(genus2, monkeypatch):
    from threadpoolctl import threadpool_info, threadpool_limits

    real = spectra_mod.solve_bundle

    def spy(problem, chi, *args, **kw):
        b = real(problem, chi, *args, **kw)
        threads = max([p["num_threads"] for p in threadpool_info()] or [1])
        return replace(b, transition=np.array([os.getpid(), threads]))

    monkeypatch.setattr(spectra_mod, "solve_bundle", spy)
    with threadpool_limits(2):  # the workers limit themselves whatever the parent has
        par = solve_bundles(genus2, K, ["0000", "1000", "0100", "1100"], workers=2)
    pids = {int(b.transition[0]) for b in par.bundles}
    assert os.getpid() not in pids and 1 <= len(pids) <= 2
    assert all(int(b.transition[1]) == 1 for b in par.bundles)


def test_worker_exception_is_raised_in_the_parent(genus2, monkeypatch):
    real = spectra_mod.solve_bundle

    def failing(problem, chi, *args, **kw):
        if chi == "0110":
            raise ValueError(f"cannot solve bundle {chi}")
        return real(problem, chi, *args, **kw)

    monkeypatch.setattr(spectra_mod, "solve_bundle", failing)
    with pytest.raises(ValueError, match="cannot solve bundle 0110"):
        solve_bundles(genus2, K, "all", workers=2)


@pytest.mark.timeout(60)
def test_killed_worker_is_a_clear_error_not_a_hang(genus2, monkeypatch):
    import multiprocessing as mp

    real = spectra_mod.solve_bundle

    def killed(problem, chi, *args, **kw):
        if chi == "0110":
            os.kill(os.getpid(), signal.SIGKILL)  # as the out-of-memory killer would
        return real(problem, chi, *args, **kw)

    monkeypatch.setattr(spectra_mod, "solve_bundle", killed)
    before = set(mp.active_children())  # e.g. joblib's workers kept by earlier tests
    with pytest.raises(BundleWorkerError, match=r"worker process died \(SIGKILL\).*0110"):
        solve_bundles(genus2, K, "all", workers=2)
    for proc in set(mp.active_children()) - before:  # none of ours left running
        proc.join(timeout=10)
        assert not proc.is_alive()


@pytest.mark.timeout(60)
def test_ctrl_c_while_the_pool_starts_leaves_no_worker(genus2, monkeypatch, sigint_raises):
    # a Ctrl-C between the fork of the workers and the start of the pool's manager thread left
    # workers that nobody stopped, and the exit waited for them forever (found by the SIGINT
    # test of ``index``): it is held back until the pool is complete, then the workers stop
    import multiprocessing as mp
    from concurrent.futures import process

    launch = process.ProcessPoolExecutor._launch_processes

    def interrupted(self):
        launch(self)
        signal.raise_signal(signal.SIGINT)

    monkeypatch.setattr(process.ProcessPoolExecutor, "_launch_processes", interrupted)
    before = set(mp.active_children())
    with pytest.raises(KeyboardInterrupt):
        solve_bundles(genus2, K, "all", workers=2)
    started = set(mp.active_children()) - before
    for proc in started:
        proc.join(timeout=10)
    assert not [proc for proc in started if proc.is_alive()]


def test_no_fork_falls_back_to_serial(genus2, serial, monkeypatch, caplog):
    monkeypatch.setattr(workers_mod, "fork_context", lambda: (None, "no fork here"))
    with caplog.at_level("WARNING", logger="descriptors.bundles.solve"):
        s = solve_bundles(genus2, K, ["0000", "1000"], workers=2)
    assert "serially: no fork here" in caplog.text
    assert np.array_equal(s.bundles[1].eigenvalues, serial.bundle("1000").eigenvalues)


def test_check_workers():
    assert check_workers(None, 1) == 1
    assert check_workers(None, 16) == min(16, len(os.sched_getaffinity(0)))
    assert check_workers(8, 3) == 3 and check_workers(2, 16) == 2
    for bad in (0, -1, 1.5, "2", True):
        with pytest.raises(ValueError, match="workers must be a positive integer"):
            check_workers(bad, 4)


def test_solve_bundles_rejects_bad_workers(genus2):
    with pytest.raises(ValueError, match="workers must be a positive integer or None, got 0"):
        solve_bundles(genus2, K, "trivial", workers=0)


@pytest.fixture(scope="module")
def torus_file(tmp_path_factory):
    return torus_mesh_file(tmp_path_factory.mktemp("mesh"), 16, 8)


@pytest.mark.parametrize("command", ["spectrum", "hks", "cycles"])
@pytest.mark.parametrize("value", ["0", "-1", "x"])
def test_bad_jobs_is_a_one_line_error(command, value, torus_file, tmp_path, capsys):
    extra = ["--out", str(tmp_path / "h.csv")] if command == "hks" else []
    assert main([command, str(torus_file), *extra, "--jobs", value]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "--jobs" in err[0], err
    assert "positive integer" in err[0]


def test_spectrum_jobs_2_equals_jobs_1(torus_file, tmp_path):
    import json

    docs = []
    for jobs in ("1", "2"):
        out = tmp_path / f"s{jobs}.json"
        args = ["spectrum", str(torus_file), "--k", "5", "--jobs", jobs, "--json", str(out)]
        assert main(args) == 0
        docs.append(json.loads(out.read_text()))
    assert docs[0]["bundles"] == docs[1]["bundles"]


@pytest.mark.timeout(120)
def test_ctrl_c_stops_the_workers_quietly(tmp_path):
    import subprocess
    import sys
    import time

    V, F = genus_surface(2, 30, seed=0)
    mesh = tmp_path / "g2.off"
    igl.write_triangle_mesh(str(mesh), V, F)
    cmd = [sys.executable, "-m", "bundledna.cli", "spectrum", str(mesh), "--k", "30"]
    cmd += ["--jobs", "2", "--json", str(tmp_path / "out.json")]
    # a session of its own: Ctrl-C in a terminal signals the whole process group
    proc = subprocess.Popen(
        cmd, stderr=subprocess.PIPE, text=True, start_new_session=True, preexec_fn=default_sigint
    )
    lines = []
    for line in proc.stderr:  # wait until the workers are solving
        lines.append(line)
        if line.strip().startswith("bundle "):
            break
    time.sleep(0.3)
    os.killpg(proc.pid, signal.SIGINT)
    err = "".join(lines) + proc.stderr.read()
    assert proc.wait(timeout=60) == 130, err
    assert err.strip().splitlines()[-1] == "error: interrupted"
    assert "Traceback" not in err
    time.sleep(0.5)
    with pytest.raises(ProcessLookupError):  # no worker of the group is left
        os.killpg(proc.pid, 0)


@pytest.mark.timeout(120)
def test_workers_die_with_a_parent_killed_outright(tmp_path):
    # a parent killed by SIGKILL (or the out-of-memory killer) cannot stop its workers: the
    # kernel must, or they wait for work forever and hold the parent's output pipes open
    import subprocess
    import sys
    import time

    pids = tmp_path / "pids"
    script = f"""
import threading, time, multiprocessing as mp
from descriptors.spectra import prepare, solve_bundles
from descriptors.surfaces.genus_surface import genus_surface
p = prepare(*genus_surface(2, 14, seed=0))
def report():
    # the pool is made anew for every call: wait for an instant when both workers run
    kids = []
    while len(kids) != 2:
        time.sleep(0.05)
        kids = mp.active_children()
    open({str(pids)!r}, "w").write(" ".join(str(c.pid) for c in kids))
threading.Thread(target=report, daemon=True).start()
for _ in range(20):
    solve_bundles(p, 40, "all", workers=2, keep_eigenvectors=False)
"""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    proc = subprocess.Popen([sys.executable, "-c", script], env=env, stdout=subprocess.PIPE)
    t_end = time.monotonic() + 60
    while not (pids.is_file() and pids.read_text().strip()) and time.monotonic() < t_end:
        time.sleep(0.1)
    workers = [int(x) for x in pids.read_text().split()]
    assert len(workers) == 2
    proc.kill()
    proc.communicate(timeout=30)  # EOF: no worker keeps the pipe open

    def alive(pid: int) -> bool:
        try:
            with open(f"/proc/{pid}/stat") as f:
                return f.read().split(") ")[1][0] not in "ZX"
        except OSError:
            return False

    t_end = time.monotonic() + 10
    while any(alive(w) for w in workers) and time.monotonic() < t_end:
        time.sleep(0.1)
    assert not any(alive(w) for w in workers)


def test_freed_memory_is_retained_for_reuse():
    # freed blocks above glibc's mmap threshold go back to the system, and the next one
    # faults in (and zeroes) every page again; retained, they stay resident for reuse
    import subprocess
    import sys

    script = """
import os, sys
import numpy as np
from descriptors.linalg.runtime import retain_freed_memory
if sys.argv[1] == "retain":
    assert retain_freed_memory()
def rss():
    return int(open("/proc/self/statm").read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
r0 = rss(); a = np.ones(2**24); del a  # 128 MiB
print((rss() - r0) / 2**20)
"""
    kept = {}
    for mode in ("default", "retain"):
        out = subprocess.run(
            [sys.executable, "-c", script, mode], capture_output=True, text=True, check=True
        )
        kept[mode] = float(out.stdout.split()[-1])
    assert kept["default"] < 16, kept
    assert kept["retain"] > 120, kept


def test_hugepage_advice_is_switched_off_in_a_fresh_process():
    import subprocess
    import sys

    script = """
import numpy as np
from descriptors.linalg.runtime import skip_hugepage_advice
mod = getattr(np, "_core", None) or np.core
get = mod.multiarray._get_madvise_hugepage
assert skip_hugepage_advice()
assert get() is False
print("ok")
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
