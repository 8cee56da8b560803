"""The mesh manifests resolve (relative paths, labels by genus bucket)."""

import csv
from pathlib import Path

from experiments.data import DEFAULT_MESHES
from retrieval.dataset import load_dataset

ROOT = Path(__file__).resolve().parents[1]
MANIFESTS = ROOT / "data" / "manifests"
SHARED = ROOT.parent / "shared" / "data" / "meshes"


def _rows(name: str) -> dict[str, dict]:
    with open(MANIFESTS / name, newline="", encoding="utf-8") as fh:
        return {r["id"]: r for r in csv.DictReader(fh)}


def test_repository_manifest_lists_every_mesh_with_a_genus_label():
    ds = load_dataset(MANIFESTS / "meshes.csv")
    on_disk = sorted(p.name for p in DEFAULT_MESHES.iterdir() if p.suffix in (".obj", ".off"))
    assert sorted(Path(p).name for p in ds["path"]) == on_disk
    assert all(Path(p).is_file() for p in ds["path"])
    assert set(ds["label"]) == {"genus0", "genus1", "genus2", "genus3", "genus4+"}
    by_id = ds.set_index("id")["label"]
    assert by_id["kitten"] == "genus1" and by_id["wallplate"] == "genus4+"
    assert by_id["train-station"] == "genus0"  # an annulus: genus 0 with 2 boundary loops
    assert (ds["label"].value_counts() >= 2).all()  # every class can be evaluated


def test_repository_meshes_are_the_collections_files_with_the_same_labels():
    # data/meshes is a subset of the collection that shared-meshes.csv lists (25 meshes,
    # paths into a shared/ folder beside the checkout); labels agree on the common meshes
    shared, ours = _rows("shared-meshes.csv"), _rows("meshes.csv")
    assert len(shared) == 25 and set(ours) <= set(shared)
    for sid, row in ours.items():
        assert row["label"] == shared[sid]["label"], sid
        assert Path(shared[sid]["path"]).name == Path(row["path"]).name
        assert shared[sid]["path"].startswith("../../../shared/data/meshes/")
    assert (shared["plane-holes"]["label"]) == "genus0"  # genus 0 with 27 boundary loops
    if SHARED.is_dir():  # the full collection beside the checkout: the manifest lists it all
        ds = load_dataset(MANIFESTS / "shared-meshes.csv")
        on_disk = sorted(p.name for p in SHARED.iterdir() if p.suffix in (".obj", ".off"))
        assert sorted(Path(p).name for p in ds["path"]) == on_disk
