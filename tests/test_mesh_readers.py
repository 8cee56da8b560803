"""The fast block readers of the text formats agree with their line-by-line readers.

Each fast path may only decline a file (the line-by-line reader then reads it); whenever it
answers, the arrays must be those of the line-by-line reader, and every file must be refused
with the same message either way.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from descriptors.mesh import obj, off, ply
from descriptors.mesh.errors import MeshError
from descriptors.mesh.readers import read_mesh
from descriptors.surfaces.sphere import fibonacci_sphere

SEED_FOLDER = Path(__file__).resolve().parent / "robustness" / "seeds"
SEEDS = sorted(p for p in SEED_FOLDER.glob("*") if p.suffix in (".off", ".obj", ".ply", ".stl"))
FAST = ((off, "_read_off_fast"), (obj, "_read_obj_fast"), (ply, "_read_ply_ascii_fast"))


def _outcome(path: Path):
    try:
        V, F = read_mesh(path)
    except MeshError as exc:
        return "error", str(exc)
    return "mesh", (V.tobytes(), V.shape, F.tobytes(), F.shape)


def both_readers(path: Path, monkeypatch) -> tuple:
    """Outcome of reading ``path`` with the fast block readers, then with the line-by-line ones."""
    fast = _outcome(path)
    with monkeypatch.context() as m:
        for module, fn in FAST:
            m.setattr(module, fn, lambda *args: None)
        slow = _outcome(path)
    return fast, slow


def _used_fast(path: Path, monkeypatch) -> bool:
    calls = []
    for module, fn in FAST:
        real = getattr(module, fn)

        def spy(*args, _real=real):
            out = _real(*args)
            calls.append(out is not None)
            return out

        monkeypatch.setattr(module, fn, spy)
    read_mesh(path)
    monkeypatch.undo()
    return any(calls)


def _write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    p = tmp_path / name
    p.write_bytes(text.encode() if isinstance(text, str) else text)
    return p


TET = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
TF = "3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2\n"
TV = "1 0 0\n0 1 0\n0 0 1\n"
CASES = {
    "plain.off": "OFF\n4 4 0\n" + TET + "3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2\n",
    "inline-counts.off": "OFF 4 4 0\n" + TET + "3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2\n",
    "crlf.off": ("OFF\n4 4 0\n" + TET + "3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2\n").replace(
        "\n", "\r\n"
    ),
    "comments.off": "# c\nOFF\n4 4 0 # counts\n"
    + TET.replace("\n", " # v\n", 1)
    + "3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2 # last\n",
    "coff.off": "COFF\n4 4 0\n"
    + "".join(r + " 255 0 0 255\n" for r in TET.splitlines())
    + "3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2\n",
    "face-colour.off": "OFF\n4 4 0\n" + TET + "3 0 1 2 1\n3 0 3 1 1\n3 0 2 3 1\n3 1 3 2 1\n",
    "quads.off": "OFF\n8 6 0\n"
    + "".join(f"{x} {y} {z}\n" for x in (0, 1) for y in (0, 1) for z in (0, 1))
    + "4 0 1 3 2\n4 4 6 7 5\n4 0 4 5 1\n4 2 3 7 6\n4 0 2 6 4\n4 1 5 7 3\n",
    "leading-zeros.off": "OFF\n4 4 0\n" + TET + "3 00 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 002\n",
    "huge-index.off": "OFF\n4 4 0\n" + TET + "3 0 1 99999999999999999999\n" + TF[8:],
    "big-index.off": "OFF\n4 4 0\n" + TET + "3 0 1 9223372036854775807\n" + TF[8:],
    "float-index.off": "OFF\n4 4 0\n" + TET + "3 0 1 2.0\n3 0 3 1\n3 0 2 3\n3 1 3 2\n",
    "glued.off": "OFF\n4 4 0\n" + TET + "3 0 1 2 3\n0 3 1\n3 0 2 3\n3 1 3 2\n",
    "short-vertex.off": "OFF\n4 4 0\n0 0\n" + TV + TF,
    "nan.off": "OFF\n4 4 0\nnan 0 0\n" + TV + TF,
    "dot.off": "OFF\n4 4 0\n1.2.3 0 0\n" + TV + TF,
    "control.off": "OFF\n4 4 0\n0\x01 0 0\n" + TV + TF,
    "tab-sep.off": "OFF\n4\t4\t0\n" + TET.replace(" ", "\t") + "3\t" + TF[2:],
    "vt.off": "OFF\n4 4 0\n" + TET + "\x0b3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2\n\n\n",
    "plain.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    "slashes.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvn 0 0 1\n"
    "f 1/1/1 3/1/1 2/1/1\nf 1//1 2//1 4//1\nf 1/1 4/1 3/1\nf 2/1/1 3/1/1 4/1/1\n",
    "empty-first.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf /1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    "interleaved.obj": "# x\nv 0 0 0\nvn 0 0 1\nv 1 0 0\nv 0 1 0\ng a\nv 0 0 1\n"
    "f 1 3 2\nusemtl m\nf 1 2 4\nf 1 4 3\ns off\nf 2 3 4\n",
    "colours.obj": "v 0 0 0 1 0 0\nv 1 0 0 1 0 0\nv 0 1 0 1 0 0\nv 0 0 1 1 0 0\n"
    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    "negative.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf -4 -2 -3\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    "zero.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 0 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    "lone-v.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    "f-in-token.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2f\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    "indented.obj": "v 0 0 0\n v 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    "quads.obj": "".join(f"v {x} {y} {z}\n" for x in (0, 1) for y in (0, 1) for z in (0, 1))
    + "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n",
    "mixed.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2 4\nf 1 2 4\nf 1 4 3\nf 2 3 4\n",
    "ascii.ply": "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
    + TET
    + "3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2\n",
    "ascii-extra.ply": "ply\nformat ascii 1.0\nelement vertex 4\nproperty float y\n"
    "property float x\nproperty float z\nproperty uchar red\nelement face 4\n"
    "property list uchar int vertex_indices\n"
    "element edge 1\nproperty int a\nproperty int b\nend_header\n"
    + "".join(r + " 7\n" for r in TET.splitlines())
    + "3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2\n0 1\n",
    "ascii-short.ply": "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
    "property float y\nproperty float z\nelement face 4\n"
    "property list uchar int vertex_indices\nend_header\n"
    + TET
    + "3 0 1 2\n3 0 3 1\n3 0 2\n3 1 3 2 0\n",
}


def test_file_errors(tmp_path):
    with pytest.raises(MeshError, match="no such file"):
        read_mesh(tmp_path / "missing.off")
    with pytest.raises(MeshError, match="directory"):
        read_mesh(tmp_path)
    (tmp_path / "e.off").write_text("")
    with pytest.raises(MeshError, match="empty"):
        read_mesh(tmp_path / "e.off")
    (tmp_path / "huge.off").write_text("OFF\n999999999 1 0\n0 0 0\n")
    with pytest.raises(MeshError, match="truncated"):
        read_mesh(tmp_path / "huge.off")
    (tmp_path / "x.xyz").write_text("1 2 3\n")
    with pytest.raises(MeshError, match="unsupported format"):
        read_mesh(tmp_path / "x.xyz")


@pytest.mark.parametrize("name", sorted(CASES))
def test_crafted_files_agree(tmp_path, monkeypatch, name):
    fast, slow = both_readers(_write(tmp_path, name, CASES[name]), monkeypatch)
    assert fast == slow


@pytest.mark.parametrize(
    "name", ["plain.off", "crlf.off", "coff.off", "plain.obj", "slashes.obj", "ascii.ply"]
)
def test_common_layouts_take_the_fast_path(tmp_path, monkeypatch, name):
    assert _used_fast(_write(tmp_path, name, CASES[name]), monkeypatch)


@pytest.mark.parametrize("seed", SEEDS, ids=lambda p: p.name)
def test_seeds_agree(seed, monkeypatch):
    fast, slow = both_readers(seed, monkeypatch)
    assert fast == slow and fast[0] == "mesh"


def test_large_mesh_round_trip(tmp_path, monkeypatch):
    """A 20k-vertex sphere written as OFF and OBJ with 17 significant digits reads back exactly."""
    V, F = fibonacci_sphere(20000)
    rows = "\n".join(" ".join(repr(float(x)) for x in r) for r in V)
    off = _write(tmp_path, "s.off", f"OFF\n{len(V)} {len(F)} 0\n{rows}\n")
    with open(off, "a") as fh:
        np.savetxt(fh, np.column_stack([np.full(len(F), 3), F]), fmt="%d")
    obj = _write(tmp_path, "s.obj", "\n".join("v " + ln for ln in rows.splitlines()) + "\n")
    with open(obj, "a") as fh:
        np.savetxt(fh, F + 1, fmt="f %d %d %d")
    for p in (off, obj):
        assert _used_fast(p, monkeypatch)
        V2, F2 = read_mesh(p)
        assert np.array_equal(V2, V) and np.array_equal(F2, F)
        fast, slow = both_readers(p, monkeypatch)
        assert fast == slow


def test_decimal_columns_match_python_floats():
    """numpy's block parser gives the numbers ``float`` gives, to the last bit, whatever the
    whitespace between them, or declines."""
    from descriptors.mesh import tokens

    rng = np.random.default_rng(7)
    x = rng.standard_normal((2000, 4)) * 10.0 ** rng.integers(-300, 300, (2000, 4))
    x[::3] = rng.uniform(-1.0, 1.0, x[::3].shape)
    formats = ("{:.17g}", "{!r}", "{:.6e}", "{:.20f}", "{:.3g}")
    texts = [
        [formats[(i + j) % 5].format(float(v)) for j, v in enumerate(r)] for i, r in enumerate(x)
    ]
    texts[0][0], texts[1][1], texts[2][2] = "1e5", "-0.0", "+.5E-3"
    texts[3][0], texts[4][1], texts[5][2] = "1e400", "4.9e-324", "00012."
    seps = (" ", "  ", "\t", " \t ")
    lines = [seps[i % 4].join(r) for i, r in enumerate(texts)]
    block = "\n".join(ln if i % 7 else " " + ln + " \r" for i, ln in enumerate(lines)).encode()
    got = tokens.decimal_columns(block, 2000, 4, [0, 1, 2])
    want = np.array([[float(t) for t in r[:3]] for r in texts])
    assert got is not None and np.array_equal(got.view(np.uint64), want.view(np.uint64))
    # what it does not judge goes back to the token-by-token path, which has the error
    bad_blocks = (b"1 2 nan", b"1 2 0x1p3", b"1 2 1_0", b"1 2 3.4.5", b"1 2 -", b"1 2 e5")
    malformed = (b"1 2 1.5e", b"1 2 --1", b"1 2 1-2", b"1 2 +-1", b"1 2 .", b"1 2 1e5.5")
    for bad in (*bad_blocks, *malformed, b"1 2 3 4", b"1 2"):
        assert tokens.decimal_columns(bad, 1, 3, [0, 1, 2]) is None, bad
