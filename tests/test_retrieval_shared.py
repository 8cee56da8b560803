"""The manifest of the shared meshes resolves (relative paths, labels by genus bucket)."""

from pathlib import Path

import pytest

from retrieval.dataset import load_dataset

ROOT = Path(__file__).resolve().parents[1]
MESHES = ROOT.parent / "shared" / "data" / "meshes"
MANIFEST = ROOT / "data" / "manifests" / "shared-meshes.csv"


@pytest.mark.skipif(not MESHES.exists(), reason="shared meshes not present")
def test_shared_manifest_lists_every_mesh_with_a_genus_label():
    ds = load_dataset(MANIFEST)
    on_disk = sorted(p.name for p in MESHES.iterdir() if p.suffix in (".obj", ".off"))
    assert sorted(Path(p).name for p in ds["path"]) == on_disk
    assert set(ds["label"]) == {"genus0", "genus1", "genus2", "genus3", "genus4+"}
    by_id = ds.set_index("id")["label"]
    assert by_id["kitten"] == "genus1" and by_id["wallplate"] == "genus4+"
    assert by_id["plane-holes"] == "genus0"  # genus 0 with 27 boundary loops
    assert (ds["label"].value_counts() >= 2).all()  # every class can be evaluated
