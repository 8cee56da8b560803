"""Fuzz the mesh readers: mutated OBJ/OFF/PLY/STL files must give a mesh or a MeshError.

    python -m experiments.fuzz_reader --seconds 300               # fuzz read_mesh
    python -m experiments.fuzz_reader --seconds 30 --target igl   # show libigl's own failures
    python -m experiments.fuzz_reader --seconds 300 --target solid  # the tetrahedral readers
    python -m experiments.fuzz_reader --make-seeds                # (re)write the seed files
    python -m experiments.fuzz_reader --make-seeds --target solid  # the solid seed files

Hypothesis draws the mutations (a seed file, then a list of edits: truncation, byte flips and
insertions, random bytes, header counts made huge or negative, numbers replaced by NaN/Inf/
overflowing tokens, non-UTF-8 bytes, deleted/duplicated lines, splices of two seeds, a wrong
extension). Each input is written to a temporary file and handed to a *worker subprocess*
(:mod:`experiments.fuzz_worker`, address space limited by RLIMIT_AS) that runs ``read_mesh``
and ``validate_mesh`` (``read_solid`` and ``validate_solid`` for the ``solid`` target, whose
seeds are the Gmsh 2.2/4.1 ASCII/binary, Medit, VTK/VTU ASCII/binary and TetGen files in
``seeds/solids``; a TetGen ``.node`` goes with its ``.ele``, unmutated or mutated by the same
edits); the parent waits with a timeout, so a crash (the worker dies on a
signal), a hang (timeout), a memory blow-up (MemoryError or death under the limit) or any
exception other than MeshError is recorded as a finding, the input is saved under ``--out``
and the worker restarted. Exit status 1 when anything was found.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import random
import re
import selectors
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import igl
import numpy as np

from descriptors.surfaces.solids import solid_torus
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution

SEEDS = Path(__file__).resolve().parents[1] / "tests" / "robustness" / "seeds"
EXTENSIONS = (".off", ".obj", ".ply", ".stl")
SOLID_SEEDS = SEEDS / "solids"
SOLID_EXTENSIONS = (".msh", ".mesh", ".vtk", ".vtu", ".node", ".ele")

# (file name, meshio format, binary) of the solid seeds
_SOLID_FORMATS = (
    ("ascii22.msh", "gmsh22", False),
    ("binary22.msh", "gmsh22", True),
    ("ascii41.msh", "gmsh", False),
    ("binary41.msh", "gmsh", True),
    ("medit.mesh", "medit", None),
    ("ascii.vtk", "vtk", False),
    ("binary.vtk", "vtk", True),
    ("ascii.vtu", "vtu", False),
    ("binary.vtu", "vtu", True),
    ("tetgen.node", "tetgen", None),
)
TIMEOUT = 10.0  # seconds per input; the largest seed reads in milliseconds

_TOKENS = (
    b"nan",
    b"NaN",
    b"-inf",
    b"inf",
    b"1e400",
    b"-1e400",
    b"999999999",
    b"-999999999",
    b"99999999999999999999999",
    b"-1",
    b"0",
    b"-0",
    b"3",
    b"4",
    b"1.5",
    b"0x10",
    b"",
    b"1e-320",
    b"\xff\xfe",
    b"\x00",
    b"#",
    b"\n",
    b"/",
    b"//",
    b"3 0 0 0",
    b"end_header",
    b"element face 9",
)


# --------------------------------------------------------------------------------------------
# the worker process (experiments.fuzz_worker), restarted after a crash or a hang
# --------------------------------------------------------------------------------------------


class _Worker:
    def __init__(self, target: str):
        self.target = target
        self.proc = None
        self.start()

    def start(self) -> None:
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONFAULTHANDLER="")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "experiments.fuzz_worker", self.target],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            errors="replace",
            cwd=Path(__file__).resolve().parents[1],
            env=env,
        )

    def run(self, path: str, timeout: float = TIMEOUT) -> str:
        """Status of one input: 'read', 'refused', 'bug: …', 'crash: …' or 'hang'."""
        assert self.proc is not None and self.proc.stdin and self.proc.stdout
        try:
            self.proc.stdin.write(path + "\n")
            self.proc.stdin.flush()
        except BrokenPipeError:
            return self._died()
        sel = selectors.DefaultSelector()
        sel.register(self.proc.stdout, selectors.EVENT_READ)
        ready = sel.select(timeout)
        sel.close()
        if not ready:
            self.proc.kill()
            self.proc.wait()
            self.start()
            return "hang"
        line = self.proc.stdout.readline()
        if not line:
            return self._died()
        try:
            return json.loads(line)["status"]
        except (ValueError, KeyError):
            return f"bug: garbled worker answer {line[:80]!r}"

    def _died(self) -> str:
        assert self.proc is not None
        rc = self.proc.wait()
        self.start()
        return f"crash: worker exited with {rc}" + (" (killed by a signal)" if rc < 0 else "")

    def close(self) -> None:
        if self.proc is not None:
            self.proc.stdin.close()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


# --------------------------------------------------------------------------------------------
# seeds and mutations
# --------------------------------------------------------------------------------------------


def make_seeds(folder: Path = SEEDS) -> list[Path]:
    """Write small valid meshes in every format (generated shapes) into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    tet_v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    tet_f = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    shapes = {
        "tet": (tet_v, tet_f),
        "torus": torus_of_revolution(1.0, 0.4, 6, 4),
        "sphere": sphere(1),
    }
    written = []
    for name, (V, F) in shapes.items():
        V = np.ascontiguousarray(V, float)
        F = np.ascontiguousarray(F, np.int64)
        for ext in (".off", ".obj"):
            p = folder / f"{name}{ext}"
            igl.write_triangle_mesh(str(p), V, F, encoding=igl.FileEncoding.Ascii)
            written.append(p)
        for enc, tag in ((igl.FileEncoding.Ascii, "ascii"), (igl.FileEncoding.Binary, "bin")):
            p = folder / f"{name}-{tag}.ply"
            igl.write_triangle_mesh(str(p), V, F, encoding=enc)
            written.append(p)
    p = folder / "tet-bin.stl"
    igl.write_triangle_mesh(str(p), tet_v, tet_f, encoding=igl.FileEncoding.Binary)
    written.append(p)
    p = folder / "tet-ascii.stl"
    igl.write_triangle_mesh(str(p), tet_v, tet_f, encoding=igl.FileEncoding.Ascii)
    written.append(p)
    # an OBJ with slashes, negative indices and a quad
    p = folder / "quad-slashes.obj"
    p.write_bytes(
        b"# hand-written\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\n"
        b"vt 0 0\nf 1/1 2/1 3/1 4/1\nf -5//1 -4//1 -1//1\nf 2 3 5\nf 3 4 5\nf 4 1 5\n"
    )
    written.append(p)
    return written


def make_solid_seeds(folder: Path = SOLID_SEEDS) -> list[Path]:
    """Write a small solid torus (36 cells) in every solid format into ``folder`` (meshio)."""
    import meshio

    folder.mkdir(parents=True, exist_ok=True)
    V, T = solid_torus(1.0, 0.4, 6, 1)
    written = []
    for name, fmt, binary in _SOLID_FORMATS:
        p = folder / name
        kwargs = {} if binary is None else {"binary": binary}
        meshio.write(str(p), meshio.Mesh(V, [("tetra", T)]), file_format=fmt, **kwargs)
        written.append(p)
    written.append(folder / "tetgen.ele")
    return written


def seed_files(folder: Path = SEEDS, extensions: tuple[str, ...] = EXTENSIONS) -> list[Path]:
    """The seed meshes plus kept regression inputs (``folder/regressions``)."""
    files = [p for p in sorted(folder.glob("*")) if p.suffix in extensions]
    files += [p for p in sorted((folder / "regressions").glob("*")) if p.suffix in extensions]
    return files


def _companion(path: Path) -> Path | None:
    """The other half of a TetGen pair (``.node`` <-> ``.ele``), or None."""
    other = {".node": ".ele", ".ele": ".node"}.get(path.suffix)
    return path.with_suffix(other) if other else None


def _number_spans(data: bytes) -> list[tuple[int, int]]:
    return [m.span() for m in re.finditer(rb"-?\d+(\.\d+)?(e-?\d+)?", data[:20000])]


def mutate(data: bytes, other: bytes, ops: list[tuple[int, float, float, int]]) -> bytes:
    """Apply edits ``(kind, where, amount, pick)`` (where/amount in [0, 1]) to ``data``."""
    for kind, where, amount, pick in ops:
        n = len(data)
        pos = int(where * n)
        if kind == 0:  # truncate
            data = data[:pos]
        elif kind == 1:  # flip bytes
            b = bytearray(data)
            for j in range(1 + int(amount * 8)):
                if b:
                    b[(pos + 7 * j) % len(b)] ^= 1 << (pick + j) % 8
            data = bytes(b)
        elif kind == 2:  # insert random bytes
            rnd = random.Random(pick).randbytes(1 + int(amount * 64))
            data = data[:pos] + rnd + data[pos:]
        elif kind == 3:  # replace a number (header counts come first) by a nasty token
            spans = _number_spans(data)
            if spans:
                i = int(amount * amount * (len(spans) - 1))  # biased toward the header
                s, e = spans[i]
                data = data[:s] + _TOKENS[pick % len(_TOKENS)] + data[e:]
        elif kind == 4:  # insert a nasty token
            data = data[:pos] + b" " + _TOKENS[pick % len(_TOKENS)] + b" " + data[pos:]
        elif kind == 5:  # delete or duplicate a line
            lines = data.split(b"\n")
            i = int(where * (len(lines) - 1))
            if amount < 0.5:
                del lines[i]
            else:
                lines.insert(i, lines[i])
            data = b"\n".join(lines)
        elif kind == 6:  # splice with another seed
            data = data[:pos] + other[int(amount * len(other)) :]
        elif kind == 7:  # delete a range
            data = data[:pos] + data[pos + 1 + int(amount * 200) :]
        elif kind == 8:  # multiply a header count
            spans = _number_spans(data)
            if spans:
                s, e = spans[pick % min(len(spans), 4)]
                data = data[:s] + str(10 ** (1 + int(amount * 12))).encode() + data[e:]
    return data


@dataclass
class Report:
    seconds: float = 0.0
    inputs: int = 0
    statuses: dict = field(default_factory=dict)
    findings: list = field(default_factory=list)


def _draw(strategy, n: int, seed: int) -> list:
    """``n`` examples of a hypothesis strategy (generation only: nothing can fail here)."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import seed as hseed

    out: list = []

    @hseed(seed)
    @settings(max_examples=n, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(strategy)
    def collect(c):
        out.append(c)

    collect()
    return out


def fuzz(
    seconds: float,
    target: str = "reader",
    out: Path | None = None,
    seed: int = 0,
    batch: int = 50,
    log=None,
) -> Report:
    """Fuzz for ``seconds``; findings (status, saved path) in the returned report."""
    from hypothesis import strategies as st

    solid = target == "solid"
    folder, extensions = (SOLID_SEEDS, SOLID_EXTENSIONS) if solid else (SEEDS, EXTENSIONS)
    files = seed_files(folder, extensions)
    seeds = [p.read_bytes() for p in files]
    seed_ext = [p.suffix for p in files]
    # a TetGen seed's other half, written beside the input (mutated now and then)
    partner = {}
    for i, p in enumerate(files):
        c = _companion(p)
        if c is not None and c.exists():
            partner[i] = c.read_bytes()
    if not seeds:
        raise SystemExit(f"no seed files in {folder}: run with --make-seeds")
    op = st.tuples(st.integers(0, 8), st.floats(0, 1), st.floats(0, 1), st.integers(0, 1 << 16))
    case = st.tuples(
        st.integers(0, len(seeds) - 1),
        st.integers(0, len(seeds) - 1),
        st.lists(op, min_size=1, max_size=4),
        st.sampled_from([None, *extensions]),
    )
    report = Report()
    worker = _Worker(target)
    tmp = Path(tempfile.mkdtemp(prefix="fuzz-reader-"))
    t0 = time.monotonic()
    rnd = random.Random(seed)
    try:
        while time.monotonic() - t0 < seconds:
            # hypothesis draws the cases; a fresh random seed per batch keeps them new
            cases = _draw(case, batch, rnd.getrandbits(64))
            for i, j, ops, ext in cases:
                data = mutate(seeds[i], seeds[j], ops)
                path = tmp / f"input{ext or seed_ext[i]}"
                path.write_bytes(data)
                pair = _companion(path)
                if pair is not None:
                    half = partner.get(i, seeds[i])
                    pair.write_bytes(mutate(half, half, ops) if ops[0][3] % 3 == 0 else half)
                status = worker.run(str(path))
                report.inputs += 1
                key = status.split(":")[0]
                report.statuses[key] = report.statuses.get(key, 0) + 1
                if key not in ("read", "refused"):
                    digest = hashlib.sha1(data).hexdigest()[:12]
                    saved = None
                    if out is not None:
                        out.mkdir(parents=True, exist_ok=True)
                        saved = out / f"{key}-{digest}{path.suffix}"
                        shutil.copyfile(path, saved)
                        if pair is not None:
                            shutil.copyfile(pair, saved.with_suffix(pair.suffix))
                    report.findings.append((status, str(saved)))
                    if log:
                        log(f"FOUND {status} -> {saved}")
                for p in (path, pair):
                    if p is not None:
                        p.unlink(missing_ok=True)
                if time.monotonic() - t0 >= seconds:
                    break
    finally:
        worker.close()
        shutil.rmtree(tmp, ignore_errors=True)
    report.seconds = time.monotonic() - t0
    return report


def replay(paths: list[Path], target: str = "reader") -> list[tuple[Path, str]]:
    """Status of each file, read by a worker subprocess."""
    worker = _Worker(target)
    try:
        return [(p, worker.run(str(p))) for p in paths]
    finally:
        worker.close()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m experiments.fuzz_reader",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--seconds", type=float, default=60.0, help="time budget (default 60)")
    ap.add_argument(
        "--target",
        choices=("reader", "igl", "solid"),
        default="reader",
        help="reader: descriptors.mesh.readers (default); igl: libigl read + cotmatrix; "
        "solid: descriptors.mesh.solid_readers + validate_solid",
    )
    ap.add_argument(
        "--out",
        type=Path,
        default=Path("fuzz-findings"),
        help="folder for inputs that crashed/hung (default ./fuzz-findings)",
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--make-seeds", action="store_true", help="write the seed files and exit")
    args = ap.parse_args(argv)
    if args.make_seeds:
        for p in make_solid_seeds() if args.target == "solid" else make_seeds():
            print(p, file=sys.stderr)
        return 0

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    rep = fuzz(args.seconds, args.target, args.out, args.seed, log=log)
    print(
        json.dumps(
            {
                "seconds": round(rep.seconds, 1),
                "inputs": rep.inputs,
                "statuses": rep.statuses,
                "findings": len(rep.findings),
            }
        ),
        flush=True,
    )
    return 1 if rep.findings else 0


if __name__ == "__main__":
    sys.exit(main())
