"""Bad files (docs/robustness.md, "Files"): each refused with a one-line MeshError, API and CLI."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from descriptors.mesh.errors import MeshError
from descriptors.mesh.readers import read_mesh
from tests.robustness.helpers import SEEDS, cli_error, cli_ok

SPHERE_OFF = SEEDS / "sphere.off"
SPHERE_OBJ = SEEDS / "sphere.obj"
ROOT = Path(__file__).resolve().parents[2]


def refused(path, match: str) -> str:
    with pytest.raises(MeshError, match=match) as info:
        read_mesh(path)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


def test_missing(tmp_path, capsys):
    refused(tmp_path / "missing.off", "no such file")
    assert "no such file" in cli_error(["spectrum", tmp_path / "missing.off"], capsys)


def test_empty(tmp_path, capsys):
    for ext in (".off", ".obj", ".ply", ".stl"):
        p = tmp_path / f"e{ext}"
        p.write_bytes(b"")
        refused(p, "file is empty")
    assert "empty" in cli_error(["spectrum", tmp_path / "e.obj"], capsys)


@pytest.mark.parametrize(
    "seed",
    [
        "sphere.off",
        "sphere.obj",
        "sphere-ascii.ply",
        "sphere-bin.ply",
        "tet-bin.stl",
        "tet-ascii.stl",
    ],
)
def test_truncated(tmp_path, seed, capsys):
    data = (SEEDS / seed).read_bytes()
    p = tmp_path / f"t{Path(seed).suffix}"
    p.write_bytes(data[: len(data) // 2])
    # a cut through the middle of a line can leave a shorter valid prefix for OBJ (which has
    # no counts): then the mesh is read but fails validation; either way a MeshError
    with pytest.raises(MeshError) as info:
        from descriptors.mesh.validate import validate_mesh

        validate_mesh(*read_mesh(p))
    assert "\n" not in str(info.value)
    if seed != "sphere.obj":
        assert "truncated" in str(info.value)
        assert "truncated" in cli_error(["spectrum", p], capsys)


@pytest.mark.parametrize(
    "ext, match",
    [
        (".obj", "binary data"),
        (".off", "binary data"),
        (".ply", "not a PLY file"),
        (".stl", "corrupt binary STL"),
    ],
)
def test_binary_garbage(tmp_path, ext, match, capsys):
    p = tmp_path / f"garbage{ext}"
    p.write_bytes(np.random.default_rng(1).bytes(3000))
    refused(p, match)
    assert match in cli_error(["spectrum", p], capsys)


def test_wrong_extension_is_sniffed(tmp_path, caplog, capsys):
    """Decision: a file whose content announces its format is read by its content."""
    V0, F0 = read_mesh(SPHERE_OFF)
    off_as_obj = tmp_path / "sphere.obj"
    off_as_obj.write_bytes(SPHERE_OFF.read_bytes())
    with caplog.at_level(logging.WARNING, logger="descriptors.mesh.readers"):
        V, F = read_mesh(off_as_obj)
    assert "content is OFF, not OBJ" in caplog.text
    assert np.array_equal(V, V0) and np.array_equal(F, F0)
    obj_as_off = tmp_path / "sphere.off"
    obj_as_off.write_bytes(SPHERE_OBJ.read_bytes())
    V, F = read_mesh(obj_as_off)
    assert np.array_equal(V, V0) and np.array_equal(F, F0)
    cli_ok(["spectrum", str(off_as_obj), "--k", "3"], capsys)
    # content matching no format, under a supported extension: refused by the extension's reader
    p = tmp_path / "text.ply"
    p.write_text("hello\n")
    refused(p, "not a PLY file")
    assert "not a PLY file" in cli_error(["spectrum", p], capsys)


def test_unsupported_format(tmp_path, capsys):
    for name in ("mesh.xyz", "mesh", "mesh.off.gz"):
        p = tmp_path / name
        p.write_bytes(SPHERE_OFF.read_bytes())
        refused(p, "unsupported format")
    assert "unsupported format '.xyz'" in cli_error(["spectrum", tmp_path / "mesh.xyz"], capsys)


HUGE = {
    "huge.off": b"OFF\n10 999999999 0\n0 0 0\n",
    "huge-v.off": b"OFF\n999999999 1 0\n0 0 0\n",
    "huge.ply": b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
    b"property float y\nproperty float z\nelement face 999999999\n"
    b"property list uchar int vertex_indices\nend_header\n" + bytes(36),
    "huge.stl": b"x" * 80 + np.array([999999999], "<u4").tobytes() + bytes(50),
}


@pytest.mark.parametrize("name", sorted(HUGE))
def test_huge_count_in_header_does_not_allocate(tmp_path, name):
    """Under RLIMIT_AS = 1 GiB and a 60 s timeout: refused at once, nothing allocated."""
    p = tmp_path / name
    p.write_bytes(HUGE[name])
    code = textwrap.dedent(f"""
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
        from bundledna.cli import main
        from descriptors.mesh.errors import MeshError
        from descriptors.mesh.readers import read_mesh
        try:
            read_mesh({str(p)!r})
        except MeshError as exc:
            print("API", exc)
        sys.exit(main(["spectrum", {str(p)!r}]))
    """)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT, env=env
    )
    assert r.returncode == 1, r.stderr
    assert r.stdout.startswith("API ") and "truncated" in r.stdout
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("error:") and "truncated" in last and "Traceback" not in r.stderr


def test_non_utf8_file_names(tmp_path, capsys):
    raw = os.fsencode(tmp_path) + b"/m\xff\xfe.off"
    with open(raw, "wb") as fh:
        fh.write(SPHERE_OFF.read_bytes())
    V, F = read_mesh(raw)  # bytes path
    assert len(F) == 80
    V2, _ = read_mesh(os.fsdecode(raw))  # str with surrogate escapes
    assert np.array_equal(V, V2)
    missing = os.fsencode(tmp_path) + b"/gone\xff.off"
    msg = refused(missing, "no such file")
    assert "\\xff" in msg
    msg.encode("utf-8")  # printable: no lone surrogates left in the message
    line = cli_error(["spectrum", os.fsdecode(missing)], capsys)
    assert "no such file" in line and "\\xff" in line
    # success path in a real process: sys.stderr escapes what it cannot encode (a captured
    # strict UTF-8 stream would not), and the JSON output is ASCII
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    r = subprocess.run(
        [sys.executable, "-m", "bundledna.cli", "spectrum", raw, "--k", "3"],
        capture_output=True,
        timeout=120,
        cwd=ROOT,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    assert b"\\udcff" in r.stdout  # the path, JSON-escaped


def test_directory(tmp_path, capsys):
    d = tmp_path / "meshes.off"
    d.mkdir()
    refused(d, "is a directory")
    assert "is a directory" in cli_error(["spectrum", d], capsys)
