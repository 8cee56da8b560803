"""Process-wide tuning only through configure_process: none on import, on use or on --help."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Run in a fresh process: records every C function looked up through ctypes (mallopt, madvise,
# ...), then runs ACTION and reports what the process looks like.
_PROBE = r"""
import ctypes, json, os, sys
looked_up = []
_getitem = ctypes.CDLL.__getitem__
def _recording(self, name):
    looked_up.append(name if isinstance(name, str) else repr(name))
    return _getitem(self, name)
ctypes.CDLL.__getitem__ = _recording

import numpy as np
_mod = getattr(np, "_core", None) or np.core
advice = _mod.multiarray._get_madvise_hugepage
advice_before = advice()

def kept_after_free():
    # MiB still resident after freeing 128 MiB: about 0 when glibc unmaps it (its default
    # for blocks this large), about 128 when freed memory is retained (mallopt)
    def rss():
        return int(open("/proc/self/statm").read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    r0 = rss()
    a = np.ones(2**24)
    del a
    return (rss() - r0) / 2**20

ACTION

from descriptors.linalg.runtime import blas_library
maps = open("/proc/self/maps").read()
libs = sorted({l.split()[-1] for l in maps.splitlines() if "/" in l.split()[-1]})
print(json.dumps({
    "mallopt": "mallopt" in looked_up,
    "madvise": "madvise" in looked_up,
    "advice_before": advice_before,
    "advice_after": advice(),
    "kept_mib": kept_after_free(),
    "cvxopt_mapped": any("cvxopt" in p for p in libs),
    "openblas": [p for p in libs if "openblas" in os.path.basename(p).lower()],
    "global_blas": blas_library(),
    "cholespy": "cholespy" in sys.modules,
}))
"""

_PUBLIC_API = """
import descriptors.spectra, descriptors.holonomy, descriptors.shape_dna, descriptors.heat
import descriptors.nodal, retrieval
"""

_USE = """
from descriptors.spectra import prepare, solve_bundles
from descriptors.surfaces.sphere import sphere
s = solve_bundles(prepare(*sphere(3)), 8, "trivial", workers=1)  # 642 unknowns: CHOLMOD
assert s.bundles[0].solver.factorization == "cholmod"
"""

_CONFIGURE = """
from descriptors.linalg.runtime import configure_process
settings = configure_process()
"""

_HELP = """
import contextlib, io
from bundledna.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    assert main(["--help"]) == 0
"""


def probe(action: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", _PROBE.replace("ACTION", action)],
        capture_output=True, text=True, cwd=ROOT, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def assert_untuned(state: dict) -> None:
    assert not state["mallopt"], "mallopt was called"
    assert state["kept_mib"] < 16, state  # glibc still returns large freed blocks
    assert state["advice_after"] == state["advice_before"], "numpy's huge-page advice changed"
    assert not state["cvxopt_mapped"], "cvxopt's libraries were loaded"
    # numpy's and scipy's own OpenBLAS (prefixed symbols), nothing else
    assert all(Path(p).parent.name in ("numpy.libs", "scipy.libs") for p in state["openblas"])
    assert state["global_blas"] is None  # CHOLMOD's BLAS calls are not redirected


pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc and /proc")


def test_importing_the_public_api_tunes_nothing():
    assert_untuned(probe(_PUBLIC_API))


def test_using_the_api_tunes_nothing():
    state = probe(_PUBLIC_API + _USE)
    assert state["cholespy"]  # the solve went through CHOLMOD
    assert_untuned(state)


def test_help_tunes_nothing_and_loads_no_cvxopt():
    state = probe(_HELP)
    assert_untuned(state)
    assert not state["cholespy"]


def test_configure_process_applies_every_setting():
    state = probe(_CONFIGURE)
    assert state["mallopt"] and state["kept_mib"] > 120, state
    assert state["advice_after"] is False
    if importlib.util.find_spec("cvxopt") is not None:
        assert state["cvxopt_mapped"]
        assert state["global_blas"] is not None and "cvxopt.libs" in state["global_blas"]
    else:  # the reference BLAS, said with -v only
        assert state["global_blas"] is None


def test_the_probe_can_fail():
    # the recorder sees a mallopt made through ctypes, and the freed block stays resident
    state = probe(
        "from descriptors.linalg.runtime import retain_freed_memory; retain_freed_memory()"
    )
    assert state["mallopt"] and state["kept_mib"] > 120
    with pytest.raises(AssertionError):
        assert_untuned(state)


_NO_CVXOPT = """
import importlib.util as u, logging, sys
find = u.find_spec
u.find_spec = lambda name, *a: None if name == "cvxopt" else find(name, *a)
logging.basicConfig(level=getattr(logging, sys.argv[1]), format="%(levelname)s: %(message)s")
from descriptors.linalg.runtime import configure_process
assert configure_process().blas is None
assert configure_process().blas is None
"""


@pytest.mark.parametrize("level", ["INFO", "WARNING"])
def test_without_cvxopt_the_reference_blas_is_said_only_when_verbose(level):
    out = subprocess.run(
        [sys.executable, "-c", _NO_CVXOPT, level], capture_output=True, text=True, cwd=ROOT
    )
    assert out.returncode == 0, out.stderr
    said = out.stderr.count("cvxopt is not installed")
    assert said == (1 if level == "INFO" else 0), out.stderr  # once, though called twice
