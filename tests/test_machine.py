"""Machine facts read from sysfs and procfs, with fallbacks where they are missing."""

from __future__ import annotations

from descriptors.common.machine import available_cores, available_memory, cache_bytes


def _cache(root, index, level, kind, size):
    d = root / f"index{index}"
    d.mkdir(parents=True)
    (d / "level").write_text(f"{level}\n")
    (d / "type").write_text(f"{kind}\n")
    (d / "size").write_text(f"{size}\n")


def test_cache_sizes_from_a_sysfs_tree(tmp_path):
    _cache(tmp_path, 0, 1, "Data", "48K")
    _cache(tmp_path, 1, 1, "Instruction", "32K")
    _cache(tmp_path, 2, 2, "Unified", "1024K")
    _cache(tmp_path, 3, 3, "Unified", "32M")
    assert cache_bytes(1, tmp_path) == 48 << 10
    assert cache_bytes(2, tmp_path) == 1 << 20
    assert cache_bytes(3, tmp_path) == 32 << 20
    assert cache_bytes(4, tmp_path) is None


def test_missing_or_garbled_sysfs_gives_none(tmp_path):
    assert cache_bytes(2, tmp_path / "absent") is None
    _cache(tmp_path, 0, 2, "Unified", "lots")
    assert cache_bytes(2, tmp_path) is None


def test_memory_and_cores_are_positive():
    assert available_cores() >= 1
    mem = available_memory()
    assert mem is None or mem > 0
