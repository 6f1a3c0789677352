"""compare_models on a Dask cluster gives the local run's results.

Float results only reproduce bit for bit under the same thread counts (the
order of a parallel reduction changes the last bits, and a near-tie can flip
a prediction), so both the local runs and the worker use one thread for
torch and BLAS, as Dask workers do by default.
"""

from contextlib import contextmanager

# distributed comes with the `test` extra: a missing one fails here
import distributed
import joblib
import pandas as pd
import pytest
import threadpoolctl
import torch

from skcross.cli import main
from skcross.model_selection import compare_models

from helpers import crossing_poses, write_poses_csv

GRIDS = {
    "mlp": {"mlp__hidden_layer_sizes": [(8, 8)], "mlp__max_epochs": [5]},
    "svm": {"svm__C": [1.0, 10.0]},
    "logreg": {"logreg__C": [0.1, 1.0]},
}


def _run(**kwargs):
    X, y, groups = crossing_poses(n_pedestrians=12, poses_per_pedestrian=6)
    return compare_models(
        None, X, y, groups=groups, cv=3, inner_cv=2, param_grids=GRIDS, random_state=0, **kwargs
    )


@contextmanager
def _single_threaded():
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with threadpoolctl.threadpool_limits(1):
            yield
    finally:
        torch.set_num_threads(before)


def _one_thread_on_worker():
    import threadpoolctl
    import torch

    torch.set_num_threads(1)
    threadpoolctl.threadpool_limits(1)


def _without_times(result):
    scores = result.scores
    return scores[~scores["metric"].isin(["fit_time", "predict_time"])].reset_index(drop=True)


@pytest.fixture
def client():
    # two threads: with a single slot joblib would run the tasks in the caller
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as client:
            yield client


def test_dask_backend_reproduces_the_local_run(client):
    client.run(_one_thread_on_worker)
    with _single_threaded():
        local = _run()
    with distributed.get_task_stream(client) as stream:
        on_dask = _run(backend="dask", n_jobs=-1)
    assert len(stream.data) >= 9  # the 3 models x 3 folds ran on the cluster
    pd.testing.assert_frame_equal(_without_times(on_dask), _without_times(local))
    pd.testing.assert_frame_equal(on_dask.predictions, local.predictions)
    pd.testing.assert_frame_equal(on_dask.best_params, local.best_params)
    with _single_threaded(), joblib.parallel_config("dask"):
        in_context = _run()
    pd.testing.assert_frame_equal(_without_times(in_context), _without_times(local))


def test_dask_backend_without_a_client_says_how_to_start_one():
    with pytest.raises(ValueError, match="needs a running distributed.Client"):
        _run(backend="dask")


def test_cli_scheduler_option_runs_on_that_cluster(tmp_path, capsys):
    path = write_poses_csv(tmp_path / "poses.csv", n_pedestrians=9, poses_per_pedestrian=4)
    args = ["compare", "--data", str(path), "--models", "logreg,svm", "--quick"]
    with _single_threaded():
        assert main(args) == 0
    local = capsys.readouterr().out
    # a worker process (an in-process worker trips distributed's own state
    # checks now and then), set to one thread like the local run
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as client:
            client.run(_one_thread_on_worker)
        # the command's own client is then the only one in this process; the
        # scheduler (in this process) tells what ran there
        with _single_threaded():
            assert main([*args, "--scheduler", cluster.scheduler_address]) == 0
        ran = {name for name in cluster.scheduler.task_prefixes if "fit_and_score" in name}
    assert ran, "no cross-validation task ran on the cluster"
    tables = [text.split("ComparisonResult")[0] for text in (local, capsys.readouterr().out)]
    assert tables[0] == tables[1] and "Table I - svm" in tables[0]
