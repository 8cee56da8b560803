"""The demo's real-mesh section: spectra of every bundle on data/meshes and the weld check."""

from __future__ import annotations

import json

from experiments.real_meshes import TINY_MESHES, run
from experiments.report.sections import real_meshes_section


def test_real_meshes_run_and_section(tmp_path):
    doc = run(tmp_path, names=TINY_MESHES, k=6)
    saved = json.loads((tmp_path / "real_meshes.json").read_text())
    assert saved["params"]["k"] == 6 and (tmp_path / "real_meshes.png").read_bytes()[:4] == (
        b"\x89PNG"
    )
    rows = {r["mesh"]: r for r in doc["meshes"]}
    assert rows["kitten.off"]["beta"] == 2 and rows["kitten.off"]["bundles"] == 4
    assert rows["chipped-torus.obj"]["boundary_loops"] == 1
    assert all(r["max_residual"] < 1e-8 for r in doc["meshes"])
    welds = {w["kind"]: w for w in doc["weld"]}
    assert welds["triangle soup"]["merged"] == 50000 and welds["seam split"]["merged"] > 0
    for w in welds.values():
        assert "connected components" in w["refusal_without_weld"]
        assert w["beta"] == w["beta_original"] == 2 and w["max_relative_difference"] < 1e-10
    html = real_meshes_section(tmp_path, tmp_path, saved)
    assert "real_meshes.png" in html and "merged 50000 vertices" in html
    assert f"{welds['triangle soup']['max_relative_difference']:.1e}" in html
