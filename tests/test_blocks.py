"""Panel sizes of the block kernels, derived from the caches the machine reports."""

from __future__ import annotations

from descriptors.common.machine import cache_bytes
from descriptors.linalg.blocks import PanelSizes, panel_sizes, panel_sizes_for

# The values measured best on the benchmark machine (L2 512 KiB per core, L3 32 MiB):
# docs/benchmarks.md, "Products over panels of rows".
MEASURED = PanelSizes(
    panel_bytes=1 << 20,
    subtract_rows=2048,
    gemv_bytes=12 << 20,
    rotate_rows=512,
    residual_rows=2048,
)


def test_the_benchmark_machine_gets_the_measured_sizes():
    assert panel_sizes_for(512 << 10, 32 << 20) == MEASURED


def test_unreported_caches_fall_back_to_the_measured_sizes():
    assert panel_sizes_for(None, None) == MEASURED
    assert panel_sizes_for(0, None) == MEASURED


def test_the_sizes_follow_the_caches():
    big = panel_sizes_for(2 << 20, 64 << 20)
    assert big.panel_bytes == 4 << 20 and big.gemv_bytes == 24 << 20
    assert (big.subtract_rows, big.rotate_rows, big.residual_rows) == (8192, 2048, 8192)
    tiny = panel_sizes_for(16 << 10, 1 << 20)
    assert min(tiny.subtract_rows, tiny.rotate_rows, tiny.residual_rows) >= 64


def test_this_machine_uses_what_it_reports():
    assert panel_sizes() == panel_sizes_for(cache_bytes(2), cache_bytes(3))
