"""The reader fuzzer on the solid formats: every mutated file is read or refused with one
MeshError line, within a time limit, in a worker process."""

from __future__ import annotations

import json
import random
import selectors
import subprocess
import sys
import time
from pathlib import Path

from experiments.fuzz_reader import SOLID_SEEDS, fuzz, mutate, seed_files
from tests.test_solid_readers import FORMATS, _solid, _write

ROOT = Path(__file__).resolve().parents[2]

# fuzzing: mutated files in a worker subprocess, which must answer each within a time limit
# --------------------------------------------------------------------------------------------

_WORKER = """
import json, sys
from descriptors.mesh.errors import MeshError
from descriptors.mesh.isolated import run_limited
from descriptors.mesh.solid_readers import read_solid
from descriptors.mesh.solid_validate import validate_solid
for line in sys.stdin:
    try:
        validate_solid(*read_solid(line.strip()))
        status = "read"
    except MeshError as exc:
        status = "refused" if "\\n" not in str(exc) else "bug: multi-line message"
    except Exception as exc:
        status = f"bug: {type(exc).__name__}: {exc}"
    print(json.dumps({"status": status}), flush=True)
"""


def _run_worker(paths: list[Path], timeout: float) -> dict:
    """Status of every input ('read', 'refused', 'bug: …', 'crash', 'hang')."""
    proc = subprocess.Popen(
        [sys.executable, "-c", _WORKER],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        cwd=ROOT,
    )
    out = {}
    try:
        for p in paths:
            proc.stdin.write(f"{p}\n")
            proc.stdin.flush()
            sel = selectors.DefaultSelector()
            sel.register(proc.stdout, selectors.EVENT_READ)
            ready = sel.select(timeout)
            sel.close()
            if not ready:
                out[p] = "hang"
                break
            line = proc.stdout.readline()
            if not line:
                out[p] = f"crash: {proc.wait()}"
                break
            out[p] = json.loads(line)["status"]
    finally:
        proc.kill()
        proc.wait()
    return out


def test_short_bounded_fuzz(tmp_path):
    """Mutations of every format (truncations, flipped bytes, nasty numbers and header counts,
    deleted lines, splices): each input is read or refused with one line, within 20 s."""
    V, T = _solid()
    seeds = []
    for name, fmt, binary in FORMATS:
        seeds.append((name, _write(tmp_path / name, fmt, binary, V, T).read_bytes()))
    ele = (tmp_path / "tetgen.ele").read_bytes()
    rng = random.Random(2026)
    inputs = []
    for i in range(300):
        name, data = seeds[i % len(seeds)]
        other = seeds[rng.randrange(len(seeds))][1]
        ops = [
            (rng.randrange(9), rng.random(), rng.random(), rng.randrange(64))
            for _ in range(rng.randint(1, 3))
        ]
        folder = tmp_path / f"in{i}"
        folder.mkdir()
        target = folder / name
        target.write_bytes(mutate(data, other, ops))
        if name.endswith(".node"):  # mutate the pair's other half now and then
            (folder / "tetgen.ele").write_bytes(mutate(ele, ele, ops) if i % 3 == 0 else ele)
        inputs.append(target)
    t0 = time.perf_counter()
    statuses = _run_worker(inputs, timeout=20.0)
    seconds = time.perf_counter() - t0
    bad = {str(p): s for p, s in statuses.items() if s not in ("read", "refused")}
    assert not bad, bad
    assert len(statuses) == len(inputs)
    assert sum(s == "refused" for s in statuses.values()) > 60
    assert seconds < 30


def test_fuzzer_solid_target(tmp_path):
    """``python -m experiments.fuzz_reader --target solid`` for a few seconds: the seed files
    of every solid format are there, the worker answers, nothing is found."""
    seeds = {
        p.name for p in seed_files(SOLID_SEEDS, (".msh", ".mesh", ".vtk", ".vtu", ".node", ".ele"))
    }
    assert {"ascii22.msh", "binary41.msh", "medit.mesh", "binary.vtu", "tetgen.node"} <= seeds
    report = fuzz(6.0, target="solid", out=tmp_path / "findings", batch=20)
    assert not report.findings, report.findings
    assert report.inputs >= 40
    assert report.statuses.get("refused", 0) > 0
