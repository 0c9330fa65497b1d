"""Where independent tasks run: serially, on local processes (joblib) or on a Dask cluster.

An :class:`Executor` runs one function over a list of argument tuples and yields each result
with its index as it finishes, so a caller can store finished work at once and assemble its
tables in task order afterwards (the same results, bit for bit, whatever the backend and the
order of completion).  Its backend follows from its fields:

* ``Executor(n_jobs=1)``: serially in this process;
* ``Executor(n_jobs=N)``: N local worker processes (joblib's loky backend; -1: all cores);
* ``Executor(scheduler="local")``: a ``dask.distributed.LocalCluster`` of ``n_jobs`` worker
  processes, started and closed around the run;
* ``Executor(scheduler="tcp://host:8786")``: an existing Dask cluster by its scheduler address.

:func:`task_key` names a task by a hash of its inputs and :class:`ProgressLine` reports
progress with an estimate of the time left.
"""

from __future__ import annotations

import hashlib
import json
import sys
import time
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import IO, Any

from shipid.errors import InputError

Task = tuple[Any, ...]
"""The arguments of one call, after the shared ones."""


@dataclass(frozen=True)
class Executor:
    """How to run independent tasks (see the module docstring).

    Attributes
    ----------
    n_jobs : int
        Local processes (joblib semantics: 1 serial, -1 all cores), or the number of workers of
        a Dask ``LocalCluster`` when ``scheduler == "local"``; not 0.
    scheduler : str, optional
        ``"local"`` or the address of a running Dask scheduler; ``None`` for no Dask.
    """

    n_jobs: int = 2
    scheduler: str | None = None

    def __post_init__(self) -> None:
        if isinstance(self.n_jobs, bool) or not isinstance(self.n_jobs, int) or self.n_jobs == 0:
            raise InputError(f"n_jobs must be a non-zero integer, got {self.n_jobs!r}")
        if self.scheduler is not None and not self.scheduler.strip():
            raise InputError("scheduler: give 'local' or a Dask scheduler address")

    @property
    def backend(self) -> str:
        """``"serial"``, ``"processes"`` or ``"dask"``."""
        if self.scheduler is not None:
            return "dask"
        return "serial" if self.n_jobs == 1 else "processes"

    def run(
        self, function: Callable[..., Any], tasks: Sequence[Task], shared: Task = ()
    ) -> Iterator[tuple[int, Any]]:
        """Yield ``(i, function(*shared, *tasks[i]))`` for every task, in order of completion.

        ``shared`` arguments are sent to each worker once where the backend allows it (Dask).
        ``function`` must be importable by name for the process and Dask backends.
        """
        if not tasks:
            return iter(())
        runner = {"serial": _serial, "processes": _processes, "dask": _dask}[self.backend]
        return runner(self, function, tasks, shared)


def _call(function: Callable[..., Any], index: int, args: Task) -> tuple[int, Any]:
    return index, function(*args)


def _serial(
    executor: Executor, function: Callable[..., Any], tasks: Sequence[Task], shared: Task
) -> Iterator[tuple[int, Any]]:
    for index, task in enumerate(tasks):
        yield index, function(*shared, *task)


def _processes(
    executor: Executor, function: Callable[..., Any], tasks: Sequence[Task], shared: Task
) -> Iterator[tuple[int, Any]]:
    from joblib import Parallel, delayed

    # loky recycles a worker whose memory has grown past its leak guard, between two tasks,
    # and warns although nothing is lost (joblib/joblib#869): the user has nothing to act on
    warnings.filterwarnings(
        "ignore", message="A worker stopped while some jobs were given", category=UserWarning
    )
    parallel = Parallel(n_jobs=executor.n_jobs, return_as="generator_unordered")
    yield from parallel(
        delayed(_call)(function, index, (*shared, *task)) for index, task in enumerate(tasks)
    )


def _dask(
    executor: Executor, function: Callable[..., Any], tasks: Sequence[Task], shared: Task
) -> Iterator[tuple[int, Any]]:
    with _dask_client(executor) as client:
        from distributed import as_completed

        scattered = client.scatter(list(shared), broadcast=True) if shared else []
        futures = {
            client.submit(function, *scattered, *task, pure=False): index
            for index, task in enumerate(tasks)
        }
        for future in as_completed(futures):
            yield futures[future], future.result()


@contextmanager
def _dask_client(executor: Executor) -> Iterator[Any]:
    """A client of the executor's scheduler; a ``LocalCluster`` started (and closed) for
    ``"local"``.  An unreachable address, or Dask not installed, is an :class:`InputError`."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError(
            "a Dask scheduler needs dask.distributed: pip install 'shipid[dask]'"
        ) from None

    if executor.scheduler == "local":
        from joblib import effective_n_jobs

        workers = effective_n_jobs(executor.n_jobs)
        with (
            LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=None) as c,
            Client(c) as client,
        ):
            yield client
        return
    try:
        client = Client(executor.scheduler, timeout="10s")
    except OSError as err:
        raise InputError(f"scheduler {executor.scheduler!r}: cannot connect ({err})") from None
    with client:
        yield client


def task_key(inputs: Mapping[str, Any]) -> str:
    """A hex SHA-256 of ``inputs`` as canonical JSON (sorted keys; floats written exactly),
    first 24 characters: equal inputs give equal keys, any change gives another."""
    text = json.dumps(inputs, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


class ProgressLine:
    """Reports ``label: done/total cells, elapsed, about T left`` on one line per call.

    The estimate extrapolates the mean time per task finished since the first call (tasks
    already done then, e.g. resumed ones, do not count).  Lines go to ``stream`` (stderr by
    default) whether or not it is a terminal.
    """

    def __init__(
        self,
        label: str,
        stream: IO[str] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.label = label
        self.stream = stream
        self.clock = clock
        self._start: tuple[float, int] | None = None

    def __call__(self, done: int, total: int) -> None:
        now = self.clock()
        if self._start is None:
            self._start = (now, done)
        started, done_before = self._start
        elapsed = now - started
        line = f"{self.label}: {done}/{total} cells done, {_clock(elapsed)} elapsed"
        if done > done_before and done < total:
            left = elapsed / (done - done_before) * (total - done)
            line += f", about {_clock(left)} left"
        print(line, file=self.stream or sys.stderr, flush=True)


def _clock(seconds: float) -> str:
    """``m:ss`` (or ``h:mm:ss``) of a duration in seconds."""
    minutes, secs = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"
