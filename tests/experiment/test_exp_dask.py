"""The same grid on a real Dask distributed cluster (two worker processes, loopback)."""

from __future__ import annotations

from pathlib import Path

import pytest
from exp_testkit import write_tiny

from sim.experiment import ResultStore, load_spec, run_experiment

distributed = pytest.importorskip("distributed")


def test_grid_on_a_local_dask_cluster_equals_the_local_run(
    finished_run: Path, tmp_path: Path
) -> None:
    spec = load_spec(write_tiny(tmp_path))
    with distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=40,
    ) as cluster:
        summary = run_experiment(
            spec, tmp_path / "dask", scheduler=cluster.scheduler_address, show_progress=False
        )
    assert summary.ran == summary.total == 4 and not summary.failed
    with (
        ResultStore(tmp_path / "dask" / "results.sqlite") as on_dask,
        ResultStore(finished_run / "results.sqlite") as local,
    ):
        assert list(on_dask.iter_dump()) == list(local.iter_dump())
