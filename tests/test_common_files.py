"""Atomic files, JSON-ready values and package versions shared by every writer."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from descriptors.common.files import (
    atomic_write,
    json_text,
    plain,
    temporary_pattern,
    write_npz_atomic,
    write_text_atomic,
)
from descriptors.common.provenance import package_versions


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "out.json"
    write_text_atomic(target, "old\n")

    def broken(tmp):
        tmp.write_text("half")
        raise RuntimeError("killed")

    with pytest.raises(RuntimeError):
        atomic_write(target, broken, durable=True)
    assert target.read_text() == "old\n"
    assert not list(tmp_path.glob(temporary_pattern("out.json")))


def test_text_npz_and_json_round_trip(tmp_path):
    write_text_atomic(tmp_path / "sub" / "a.txt", "x")
    assert (tmp_path / "sub" / "a.txt").read_text() == "x"
    write_npz_atomic(tmp_path / "a.npz", lam=np.arange(3.0))
    with np.load(tmp_path / "a.npz", allow_pickle=False) as z:
        assert z["lam"].tolist() == [0.0, 1.0, 2.0]
    doc = plain({"a": np.float64(np.nan), "b": np.arange(2), 3: (np.int32(4),)})
    assert json.loads(json_text(doc)) == {"a": None, "b": [0, 1], "3": [4]}
    with pytest.raises(ValueError):
        json_text({"x": float("nan")})


def test_devices_are_written_in_place():
    write_text_atomic("/dev/null", "discarded")


def test_versions_name_numpy_and_python():
    v = package_versions()
    assert v["numpy"] == np.__version__ and v["python"].count(".") == 2
    assert package_versions(("no-such-package-xyz",))["no-such-package-xyz"] is None


def test_a_new_file_gets_the_umask_permissions_and_a_rewrite_keeps_them(tmp_path):
    old = os.umask(0o027)
    try:
        fresh = write_text_atomic(tmp_path / "a.json", "{}\n")
        assert fresh.stat().st_mode & 0o777 == 0o640  # not mkstemp's 0o600
    finally:
        os.umask(old)
    fresh.chmod(0o604)
    write_text_atomic(fresh, "[]\n")
    assert fresh.stat().st_mode & 0o777 == 0o604
