"""The one-BLAS-thread limit of the identification's dense solves."""

import numpy as np
from threadpoolctl import threadpool_info

from shipid.identification.blas import one_blas_thread


def _blas_threads() -> list[int]:
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


def test_one_thread_inside_and_the_previous_counts_restored_after():
    before = _blas_threads()
    assert before  # numpy's (and scipy's) BLAS are loaded
    for _ in range(2):  # the controller is reused
        with one_blas_thread():
            assert _blas_threads() == [1] * len(before)
            np.linalg.svd(np.ones((50, 5)))
        assert _blas_threads() == before
