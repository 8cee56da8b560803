"""The mesh readers under fuzzing (docs/robustness.md, "Reader fuzzing"): seeds and kept
regressions replayed, a short bounded fuzz, and the fuzzer's mutations read alike by the fast and
the line-by-line readers. Replayed and fuzzed inputs run in a worker subprocess, so a crash or
hang is a failure, not fatal."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from descriptors.mesh.errors import MeshError
from descriptors.mesh.readers import read_mesh
from descriptors.mesh.validate import validate_mesh
from experiments.fuzz_reader import fuzz, mutate, replay, seed_files
from tests.test_mesh_readers import both_readers

SEEDS = Path(__file__).resolve().parent / "seeds"
REGRESSIONS = sorted((SEEDS / "regressions").glob("*"))


def test_seeds_are_valid_meshes():
    seeds = [p for p in seed_files() if p.parent == SEEDS]
    assert len(seeds) >= 15 and {p.suffix for p in seeds} == {".off", ".obj", ".ply", ".stl"}
    for p in seeds:
        validate_mesh(*read_mesh(p))


def test_regressions_replayed_in_a_subprocess():
    """Inputs that crashed (SIGSEGV/SIGABRT), hung or exhausted memory in libigl's reader +
    cotmatrix: the reader refuses each with a MeshError, in a worker that survives."""
    assert len(REGRESSIONS) >= 10
    statuses = dict(replay(REGRESSIONS))
    assert all(s in ("read", "refused") for s in statuses.values()), statuses


@pytest.mark.parametrize("path", REGRESSIONS, ids=lambda p: p.name)
def test_regression_message_is_one_line(path):
    try:
        validate_mesh(*read_mesh(path))
    except MeshError as exc:
        assert "\n" not in str(exc) and str(exc).startswith(str(path))


def test_harness_detects_a_crash(tmp_path):
    """The worker really isolates crashes: libigl's cotmatrix segfaults on out-of-range faces."""
    p = tmp_path / "oob.off"
    p.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 200000000\n")
    ((_, status),) = replay([p], target="igl")
    assert status.startswith("crash") or status == "hang", status
    ((_, status),) = replay([p])
    assert status == "refused"


def test_mutations_change_the_input():
    data = (SEEDS / "tet.off").read_bytes()
    assert mutate(data, data, [(0, 0.5, 0.0, 0)]) == data[: len(data) // 2]
    assert b"nan" in mutate(data, data, [(3, 0.0, 0.9, 0)])


def test_mutated_seeds_agree(tmp_path, monkeypatch):
    """The fuzzer's mutations of the text seeds: same mesh or same message, either reader."""
    rnd = random.Random(20261215)
    seeds = [p for p in seed_files() if p.parent == SEEDS]
    text = [p for p in seeds if p.suffix in (".off", ".obj") or "ascii" in p.name]
    for i in range(600):
        src = rnd.choice(text)
        other = rnd.choice(text).read_bytes()
        ops = [
            (rnd.randrange(9), rnd.random(), rnd.random(), rnd.randrange(64))
            for _ in range(rnd.randint(1, 3))
        ]
        p = tmp_path / f"m{i}{src.suffix}"
        p.write_bytes(mutate(src.read_bytes(), other, ops))
        fast, slow = both_readers(p, monkeypatch)
        assert fast == slow, (src.name, ops)


def test_short_bounded_fuzz():
    rep = fuzz(8.0, seed=12345)
    assert rep.inputs > 100
    assert not rep.findings, rep.findings
    assert rep.seconds < 20
