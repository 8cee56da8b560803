"""Workspace arrays mapped up front (descriptors.pages)."""

from __future__ import annotations

import resource
import sys

import numpy as np
import pytest

from descriptors import pages


@pytest.mark.parametrize("order", ["C", "F"])
def test_mapped_empty_is_an_empty_array(order):
    X = pages.mapped_empty((1000, 3000), np.float32, order=order)  # 12 MB: mapped
    assert X.shape == (1000, 3000) and X.dtype == np.float32
    assert X.flags.c_contiguous if order == "C" else X.flags.f_contiguous
    X[:] = 1.5
    assert float(X.sum()) == 1.5 * X.size
    small = pages.mapped_empty((10, 3), np.complex128)
    assert small.shape == (10, 3) and small.dtype == np.complex128


def _faults_writing(X: np.ndarray) -> int:
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    X[:] = 1.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before


@pytest.fixture
def small_pages():
    """numpy's huge-page advice off for the test, as the command line has it."""
    switch = getattr(getattr(np, "_core", np.core).multiarray, "_set_madvise_hugepage", None)
    if switch is None:
        pytest.skip("this numpy has no huge-page switch")
    was = switch(False)
    yield
    switch(was)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="madvise is Linux's")
def test_mapped_pages_do_not_fault_on_first_write(small_pages):
    n = (64 << 20) // 8  # past glibc's largest mmap threshold: fresh pages either way
    plain = _faults_writing(np.empty(n))
    if plain < n // 512 // 2:
        pytest.skip("the first write did not fault page by page here (huge pages?)")
    mapped = _faults_writing(pages.mapped_empty((n,), np.float64))
    assert mapped < plain / 20, (mapped, plain)
