"""The query script of the README's Retrieval section runs on a small generated index."""

import re
import subprocess
import sys
from pathlib import Path

import igl

from descriptors.surfaces.perturbations import rigid_motion
from descriptors.surfaces.sphere import sphere
from descriptors.surfaces.torus_of_revolution import torus_of_revolution
from retrieval.indexing import build_index
from retrieval.store import IndexParams

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_script() -> str:
    text = README.read_text(encoding="utf-8")
    section = text.split("## Retrieval", 1)[1]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    scripts = [b for b in blocks if "load_index" in b]
    assert scripts, "no query script in the README's Retrieval section"
    return scripts[0]


def test_readme_query_script_runs(tmp_path):
    script = readme_script()
    assert len(script.strip().splitlines()) <= 10
    ds = tmp_path / "ds"
    for name, r in (("a", 0.3), ("b", 0.45)):
        (ds / "torus").mkdir(parents=True, exist_ok=True)
        igl.write_triangle_mesh(
            str(ds / "torus" / f"{name}.obj"), *torus_of_revolution(1.0, r, 18, 8)
        )
    (ds / "sphere").mkdir()
    igl.write_triangle_mesh(str(ds / "sphere" / "a.obj"), *sphere(1))
    build_index(ds, tmp_path / "shapes.idx", IndexParams(descriptor="multi", k=6))
    V, F = torus_of_revolution(1.0, 0.3, 18, 8)
    igl.write_triangle_mesh(str(tmp_path / "query.obj"), rigid_motion(V, seed=0), F)
    (tmp_path / "script.py").write_text(script)
    proc = subprocess.run(
        [sys.executable, "script.py"], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert "best match: torus/a.obj (torus)" in proc.stdout
    assert "query: beta = 2" in proc.stdout
