"""The executor's backends, and the noise study's keyed cells: Dask equals serial bit for bit,
cells are written as they finish, a resumed study computes only the missing cells."""

import io
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from distributed import LocalCluster

from shipid.errors import InputError
from shipid.executor import Executor, ProgressLine, task_key
from shipid.identification import Pipeline
from shipid.ship import load_ship
from shipid.study import (
    StudySettings,
    cell_key,
    run_noise_study,
    run_study_folder,
)

pytestmark = pytest.mark.slow  # end to end: studies on every executor

SHORT = StudySettings(training_duration=150, turn_duration=400, zigzag_duration=250, n_jobs=1)
CHEAP = ["ols:central4", "lad:central4"]
"""A tiny study: 1 level, 1 seed, 2 cheap methods on short trials (2 cells)."""


def _mariner():
    return load_ship("mariner")


@pytest.fixture(scope="module")
def serial():
    return run_noise_study([0.01], 1, CHEAP, settings=SHORT, executor=Executor(n_jobs=1))


def _assert_same_study(a, b):
    pd.testing.assert_frame_equal(a.runs, b.runs, check_exact=True)
    assert a.results.keys() == b.results.keys()
    for key, result in a.results.items():
        assert np.array_equal(result.vector(), b.results[key].vector())


@pytest.mark.parametrize("n_jobs", [1, 2])
def test_local_backends_yield_every_index_once(n_jobs):
    executor = Executor(n_jobs=n_jobs)
    assert executor.backend == ("serial" if n_jobs == 1 else "processes")
    out = dict(executor.run(pow, [(e,) for e in range(5)], shared=(3,)))  # no import in workers
    assert out == {e: 3**e for e in range(5)}


@pytest.mark.parametrize("kwargs", [{"n_jobs": 0}, {"n_jobs": True}, {"scheduler": " "}])
def test_bad_executor_settings_are_input_errors(kwargs):
    with pytest.raises(InputError):
        Executor(**kwargs)


def test_study_on_a_two_worker_dask_cluster_equals_serial_bit_for_bit(serial):
    # thread workers (processes=False): process workers would each import shipid and load
    # the compiled kernels first, which takes longer than this whole test
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False) as cluster:
        executor = Executor(scheduler=cluster.scheduler_address)
        assert executor.backend == "dask"
        on_dask = run_noise_study([0.01], 1, CHEAP, settings=SHORT, executor=executor)
    _assert_same_study(on_dask, serial)
    assert len(serial.runs) == 2 and on_dask.computed == 2


def test_cells_are_written_as_they_finish_and_a_resume_computes_only_missing_ones(serial, tmp_path):
    files_seen = []

    def progress(done, total):
        files_seen.append((done, total, len(list(tmp_path.glob("*.json")))))

    first = run_noise_study([0.01], 1, CHEAP, settings=SHORT, cells=tmp_path, progress=progress)
    assert files_seen == [(0, 2, 0), (1, 2, 1), (2, 2, 2)]  # each cell on disk when reported
    assert first.computed == 2
    _assert_same_study(first, serial)  # tables assembled from the cell files
    lost = tmp_path / f"{cell_key(_mariner(), 0.01, 0, Pipeline.from_spec(CHEAP[1]), SHORT)}.json"
    lost.unlink()  # as if interrupted before the second cell finished
    resumed = run_noise_study([0.01], 1, CHEAP, settings=SHORT, cells=tmp_path)
    assert resumed.computed == 1 and lost.exists()
    _assert_same_study(resumed, serial)
    wider = run_noise_study([0.01], 1, [*CHEAP, "ols:central"], settings=SHORT, cells=tmp_path)
    assert wider.computed == 1  # a new method adds its cell only


def test_cell_keys_change_with_every_input_and_only_then():
    ship, spec = _mariner(), Pipeline.from_spec("ols:central4")
    key = cell_key(ship, 0.01, 0, spec, SHORT)
    assert key == cell_key(_mariner(), 0.01, 0, Pipeline.from_spec("ols:central4"), SHORT)
    assert key == cell_key(ship, 0.01, 0, spec, replace(SHORT, n_jobs=2))  # not an input
    others = [
        cell_key(ship, 0.02, 0, spec, SHORT),
        cell_key(ship, 0.01, 1, spec, SHORT),
        cell_key(ship, 0.01, 0, Pipeline.from_spec("ols:central"), SHORT),
        cell_key(ship, 0.01, 0, spec, replace(SHORT, rate=4.0)),
        cell_key(
            ship.with_coefficients({"Yv": ship.coefficients["Yv"] * 1.01}), 0.01, 0, spec, SHORT
        ),
    ]
    assert len({key, *others}) == 1 + len(others)
    assert task_key({"a": 0.1, "b": 1}) == task_key({"b": 1, "a": 0.1})


def test_study_folder_needs_resume_or_force_to_reuse(tmp_path):
    out = tmp_path / "study"
    run_study_folder(out, [0.0], 1, ["ols:central4"], settings=SHORT)
    assert (out / "runs.csv").is_file() and len(list((out / "cells").iterdir())) == 1
    with pytest.raises(InputError, match="--resume"):
        run_study_folder(out, [0.0], 1, ["ols:central4"], settings=SHORT)
    assert (
        run_study_folder(out, [0.0], 1, ["ols:central4"], settings=SHORT, force=True).computed == 1
    )
    with pytest.raises(InputError):  # bad input: nothing touched
        run_study_folder(tmp_path / "never", [-1.0], 1, ["ols:central4"], settings=SHORT)
    assert not (tmp_path / "never").exists()


def test_progress_reports_cells_and_the_time_left():
    stream, now = io.StringIO(), [100.0]
    line = ProgressLine("study", stream=stream, clock=lambda: now[0])
    line(2, 10)  # two cells resumed: they do not count in the rate
    now[0] += 30.0
    line(4, 10)  # 15 s per cell, 6 to go
    now[0] += 60.0
    line(10, 10)
    assert stream.getvalue().splitlines() == [
        "study: 2/10 cells done, 0:00 elapsed",
        "study: 4/10 cells done, 0:30 elapsed, about 1:30 left",
        "study: 10/10 cells done, 1:30 elapsed",
    ]
