"""The Dask path (``--scheduler``) builds the same index as the serial one."""

import importlib.util
from pathlib import Path

import pytest

from retrieval.indexing import build_index

distributed = pytest.importorskip("distributed")

# reuse the dataset maker and comparison of the indexing tests (same folder, not a package)
_spec = importlib.util.spec_from_file_location(
    "_retrieval_index_tests", Path(__file__).with_name("test_retrieval_index.py")
)
_mod = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_mod)


@pytest.mark.timeout(300)
def test_local_cluster_index_equals_serial(tmp_path):
    dataset = _mod.make_dataset(tmp_path / "ds")
    serial, dask_out = tmp_path / "serial", tmp_path / "dask"
    build_index(dataset, serial, _mod.PARAMS)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        s = build_index(
            dataset, dask_out, _mod.PARAMS, scheduler=cluster.scheduler_address, batch_size=2
        )
    assert s.computed == 5 and s.indexed == 4 and s.failed == 1
    _mod.assert_same_index(serial, dask_out)
