"""Study workers compute on one thread, numpy's BLAS included (N workers share N cores)."""

from __future__ import annotations

import multiprocessing


def _thread_counts(_: int) -> dict[str, int]:
    import torch
    from threadpoolctl import threadpool_info

    counts = {info["internal_api"]: info["num_threads"] for info in threadpool_info()}
    counts["torch"] = torch.get_num_threads()
    return counts


def _numpy_first_then_worker_setup() -> None:
    # A worker started from a script that imports numpy at its top (paper_figs/, a user's
    # driver) has numpy's BLAS loaded, with its thread pool sized, before the initializer runs.
    import numpy  # noqa: F401

    from morl.study.backends import _init_local_worker

    _init_local_worker()


def test_a_local_worker_runs_blas_and_torch_on_one_thread():
    context = multiprocessing.get_context("spawn")  # as the local backend starts its workers
    with context.Pool(1, initializer=_numpy_first_then_worker_setup) as pool:
        counts = pool.map(_thread_counts, [0])[0]
    assert counts["torch"] == 1
    blas = {api: n for api, n in counts.items() if api in ("openblas", "mkl", "blis")}
    assert blas, f"no BLAS library found in the worker: {counts}"
    assert set(blas.values()) == {1}, counts
