"""Workspace arrays mapped up front (descriptors.linalg.pages)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from descriptors.linalg import pages

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("order", ["C", "F"])
def test_mapped_empty_is_an_empty_array(order):
    X = pages.mapped_empty((1000, 3000), np.float32, order=order)  # 12 MB: mapped
    assert X.shape == (1000, 3000) and X.dtype == np.float32
    assert X.flags.c_contiguous if order == "C" else X.flags.f_contiguous
    X[:] = 1.5
    assert float(X.sum()) == 1.5 * X.size
    small = pages.mapped_empty((10, 3), np.complex128)
    assert small.shape == (10, 3) and small.dtype == np.complex128


# In a fresh process: in this one a test may have set glibc to serve large arrays from memory
# it already holds (descriptors.linalg.runtime.retain_freed_memory), where nothing faults.
_FAULTS = """
import json, resource
import numpy as np
from descriptors.linalg import pages
switch = getattr((getattr(np, "_core", None) or np.core).multiarray, "_set_madvise_hugepage", None)
if switch is not None:
    switch(False)  # numpy's huge-page advice off, as the command line has it
def faults_writing(X):
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    X[:] = 1.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
n = (64 << 20) // 8  # past glibc's largest mmap threshold: fresh pages either way
plain = faults_writing(np.empty(n))
mapped = faults_writing(pages.mapped_empty((n,), np.float64))
print(json.dumps([n, plain, mapped, switch is not None]))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="madvise is Linux's")
def test_mapped_pages_do_not_fault_on_first_write():
    out = subprocess.run(
        [sys.executable, "-c", _FAULTS], capture_output=True, text=True, check=True, cwd=ROOT
    )
    n, plain, mapped, switched = json.loads(out.stdout.strip().splitlines()[-1])
    if not switched:
        pytest.skip("this numpy has no huge-page switch")
    if plain < n // 512 // 2:
        pytest.skip("the first write did not fault page by page here (huge pages?)")
    assert mapped < plain / 20, (mapped, plain)
