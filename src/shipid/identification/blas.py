"""One BLAS thread for the identification's small dense factorisations.

Thin QRs, SVDs and solves of a few dozen columns gain nothing from BLAS threads and run many
times slower when those threads compete with other work on a busy machine; one thread also keeps
results bit-for-bit reproducible.  threadpoolctl's ``threadpool_limits`` scans every loaded
shared library at each call, and a reproduction makes many, so the scan is done once, by one
:class:`threadpoolctl.ThreadpoolController`, after numpy's and scipy's BLAS libraries are both
loaded (``benchmarks/bench_blas_limit.py``: 1.7 ms against 0.02 ms per limit, idle machine).
"""

from __future__ import annotations

from contextlib import AbstractContextManager
from functools import cache
from typing import Any


@cache
def _controller() -> Any:
    import scipy.linalg  # noqa: F401  (loads scipy's BLAS, so the controller finds it)
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def one_blas_thread() -> AbstractContextManager[Any]:
    """A context manager limiting numpy's and scipy's BLAS to one thread inside it."""
    return _controller().limit(limits=1, user_api="blas")
