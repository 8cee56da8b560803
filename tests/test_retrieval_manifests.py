"""The mesh manifest resolves (relative paths, labels by genus bucket)."""

from pathlib import Path

from descriptors.mesh.readers import read_mesh
from descriptors.mesh.validate import mesh_info, validate_and_measure
from retrieval.dataset import load_dataset
from tests.conftest import DEFAULT_MESHES, shared_mesh

MANIFEST = Path(__file__).resolve().parents[1] / "data" / "manifests" / "meshes.csv"


def test_repository_manifest_lists_every_mesh_with_a_genus_label():
    ds = load_dataset(MANIFEST)
    on_disk = sorted(p.name for p in DEFAULT_MESHES.iterdir() if p.suffix in (".obj", ".off"))
    assert sorted(Path(p).name for p in ds["path"]) == on_disk
    assert all(Path(p).is_file() for p in ds["path"])
    assert set(ds["label"]) == {"genus0", "genus1", "genus2", "genus3", "genus4+"}
    by_id = ds.set_index("id")["label"]
    assert by_id["kitten"] == "genus1" and by_id["wallplate"] == "genus4+"
    assert by_id["train-station"] == "genus0"  # an annulus: genus 0 with 2 boundary loops
    assert (ds["label"].value_counts() >= 2).all()  # every class can be evaluated


def test_labels_are_the_genus_buckets_of_the_meshes():
    # read from the folder the tests use, so that a full collection in $BUNDLEDNA_MESHES is
    # checked against the same labels; every mesh is connected and orientable
    ds = load_dataset(MANIFEST)
    for path, label in zip(ds["path"], ds["label"], strict=True):
        V, F, L, topo, area = validate_and_measure(*read_mesh(shared_mesh(Path(path).name)))
        genus = mesh_info(F, L, topo, 1, area=area).genus
        assert label == (f"genus{genus}" if genus < 4 else "genus4+"), path
