"""Executors: the same files from serial, a process pool and Dask; resume across them; lost workers.

Pools and the Dask cluster (2 worker processes) are started once per module: worker start-up
(spawn, imports, numba cache load) is most of the time here.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import signal

import numpy as np
import pytest
import yaml

import anchorplan as ap
from anchorplan.pipeline import DaskExecutor, ProcessExecutor
from anchorplan.pipeline._executors_work import merge_pieces, plan_submissions, run_submission, task_cost
from anchorplan.pipeline._tasks import run_task

distributed = pytest.importorskip("distributed")

FILES = ("combinations.csv", "errors.parquet")


def _files(result, folder) -> dict[str, bytes]:
    ap.write_results(result, folder, figures=False)
    return {name: (folder / name).read_bytes() for name in FILES}


@pytest.fixture
def data(tiny_data) -> dict:
    tiny_data["tag_region"]["counts"] = [4, 3, 2]  # 24 tags: pieces split at uneven boundaries
    return tiny_data


@pytest.fixture
def scenario(data):
    return ap.Scenario.model_validate(data)


@pytest.fixture
def reference(scenario, tmp_path):
    return _files(ap.design(scenario), tmp_path / "serial")


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                  silence_logs=40) as cluster, distributed.Client(cluster, set_as_default=False) as c:
        yield c


@pytest.fixture(scope="module")
def pool():
    with ProcessExecutor(2) as executor:
        yield executor


@pytest.mark.parametrize("workers, target", [(2, None), (16, None), (1, 1), (2, 300), (3, 10**9)])
def test_pieces_and_batches_give_the_whole_tasks_outcomes(scenario, workers, target):
    tasks = ap.DesignChain().plan(scenario).tasks
    submissions = plan_submissions(tasks, workers, target)
    parts: dict[int, list] = {}
    for submission in reversed(submissions):  # completion order must not matter
        for piece in run_submission(submission):
            parts.setdefault(piece.task, []).append((piece.first_tag, piece.outcome))
    pieces = [piece for submission in submissions for piece in submission.pieces]
    assert sorted({piece.task for piece in pieces}) == list(range(len(tasks)))
    for position, task in enumerate(tasks):
        whole, merged = run_task(task), merge_pieces(task, parts[position])
        for key in whole.positions:
            np.testing.assert_array_equal(merged.positions[key], whole.positions[key])
            assert merged.n_solves[key] == whole.n_solves[key]
            assert merged.n_nonconverged[key] == whole.n_nonconverged[key]
        assert merged.beyond_sigma_fraction == whole.beyond_sigma_fraction
        covered = sorted((p.first_tag, p.first_tag + len(p.work.tag_positions)) for p in pieces if p.task == position)
        assert covered[0][0] == 0 and covered[-1][1] == len(task.tag_positions)
        assert all(a[1] == b[0] for a, b in zip(covered, covered[1:]))  # contiguous, no overlap


def test_submission_sizes_follow_the_target(scenario):
    tasks = ap.DesignChain().plan(scenario).tasks
    cost = task_cost(tasks[0])  # 24 tags × (10 solves + 10 draws) × 4 anchors
    assert cost == 24 * 20 * 4
    assert len(plan_submissions(tasks, 2, 10**9)) == 1  # everything in one batch
    four = [task for task in tasks if len(task.anchor_positions) == 4]
    split = plan_submissions(four, 2, cost // 4)
    assert len(split) == 4 * len(four) and all(len(s.pieces) == 1 and len(s.pieces[0].work.tag_positions) == 6 for s in split)
    assert sum(s.n_solves for s in split) == sum(t.n_solves for t in four)


def test_beyond_sigma_fraction_of_pieces_adds_up(scenario):
    """A device whose σ table stops at 4 m flags many ranges; the split run counts them alike."""
    tasks = ap.DesignChain().plan(scenario).tasks
    short = ap.DeviceModel(**{**tasks[0].device.model_dump(), "sigma_bin_edges": (0.0, 2.0, 4.0), "sigma": (0.05, 0.08)})
    task = dataclasses.replace(tasks[0], device=short)
    whole = run_task(task)
    assert 0 < whole.beyond_sigma_fraction < 1
    parts = [(p.first_tag, p.outcome) for s in plan_submissions([task], 2, 300) for p in run_submission(s)]
    assert len(parts) > 1 and merge_pieces(task, parts).beyond_sigma_fraction == whole.beyond_sigma_fraction


@pytest.mark.parametrize("batch", [None, 300])
def test_every_executor_writes_the_same_files(scenario, reference, client, pool, tmp_path, batch):
    pool.batch_solves = batch
    assert _files(ap.design(scenario, executor=pool), tmp_path / "processes") == reference
    assert pool.stats.pieces >= (len(ap.DesignChain().plan(scenario).tasks) if batch is None else 16)
    dask = DaskExecutor(client=client, batch_solves=batch)
    assert _files(ap.design(scenario, executor=dask), tmp_path / "dask") == reference
    assert dask.stats.slots == 2 and dask.stats.compute_seconds > 0


class Interrupt:
    """A progress callback that presses Ctrl-C once ``after`` tasks' worth of solves is done."""

    def __init__(self, after_solves: int) -> None:
        self.after = after_solves

    def __call__(self, done: int, total: int) -> None:
        if done >= self.after:
            raise KeyboardInterrupt


@pytest.mark.parametrize("first, then", [("processes", "dask"), ("dask", "serial")])
def test_an_interrupted_run_resumes_on_another_executor(scenario, reference, client, pool, tmp_path, first, then):
    tasks = ap.DesignChain().plan(scenario).tasks
    executors = {"processes": lambda: pool, "dask": lambda: DaskExecutor(client=client), "serial": ap.SerialExecutor}
    children = set(multiprocessing.active_children())
    interrupted = executors[first]()
    interrupted.batch_solves = task_cost(tasks[0])  # one task per submission
    with pytest.raises(KeyboardInterrupt):  # Ctrl-C as the second task comes back
        ap.design(scenario, executor=interrupted, checkpoint_dir=tmp_path / "partial",
                  progress=Interrupt(2 * tasks[0].n_solves), chunk_size=10**6)
    assert set(multiprocessing.active_children()) <= children  # the pool's workers are gone
    saved = list((tmp_path / "partial").rglob("group-*.npz"))
    assert 1 <= len(saved) < len(tasks)
    resumed = executors[then]()
    result = ap.design(scenario, executor=resumed, checkpoint_dir=tmp_path / "partial")
    assert _files(result, tmp_path / "out") == reference
    if then == "dask":  # only the tasks the checkpoint lacked were shipped
        assert resumed.stats.pieces == len(tasks) - len(saved)


def test_a_killed_dask_worker_is_replaced_and_the_files_are_the_same(scenario, reference, client, tmp_path):
    pids = client.run(os.getpid)
    killed = []

    def kill_one_worker(done: int, total: int) -> None:
        if not killed:  # first piece back: the others are queued or running on both workers
            address, pid = sorted(pids.items())[0]
            os.kill(pid, signal.SIGKILL)
            killed.append(address)

    dask = DaskExecutor(client=client, batch_solves=50)  # ≈ 80 submissions
    result = ap.design(scenario, executor=dask, progress=kill_one_worker)
    assert killed and _files(result, tmp_path / "dask") == reference
    with pytest.raises(ProcessLookupError):
        os.kill(pids[killed[0]], 0)  # it really is gone (its nanny reaped it and starts another)


def test_a_killed_pool_worker_is_one_error_and_finished_tasks_stay_in_the_checkpoint(scenario, reference, tmp_path):
    killed = []

    with ProcessExecutor(2, batch_solves=50) as executor:
        def kill_one_worker(done: int, total: int) -> None:
            if not killed:  # the first piece is back: the others are queued or running
                process = sorted(executor._pool._processes.values(), key=lambda p: p.pid)[0]
                os.kill(process.pid, signal.SIGKILL)
                killed.append(process.pid)

        with pytest.raises(ap.RunError, match="SIGKILL.*out-of-memory") as caught:
            ap.design(scenario, executor=executor, progress=kill_one_worker, checkpoint_dir=tmp_path / "partial")
    assert killed and "tasks had finished" in caught.value.message and "\n" not in caught.value.message
    # whatever had finished is kept: the rerun computes only the rest and gives the same files
    result = ap.design(scenario, checkpoint_dir=tmp_path / "partial")
    assert _files(result, tmp_path / "out") == reference


def test_processes_refuse_steps_that_cannot_be_pickled(scenario):
    with pytest.raises(ap.InputError, match="cannot be sent to worker processes"):
        ap.design(scenario, executor="processes", workers=1, perturbation=lambda *a: None)


@pytest.mark.parametrize("options, field", [
    ({"executor": "threads"}, "executor"),
    ({"executor": "serial", "workers": 2}, "workers"),
    ({"executor": "processes", "workers": 0}, "workers"),
    ({"executor": "processes", "scheduler": "tcp://127.0.0.1:8786"}, "scheduler"),
    ({"executor": "dask", "scheduler": "tcp://127.0.0.1:8786", "workers": 2}, "workers"),
    ({"executor": ap.SerialExecutor(), "workers": 2}, "workers"),
])
def test_executor_options_are_checked(scenario, options, field):
    with pytest.raises(ap.InputError) as caught:
        ap.design(scenario, **options)
    assert caught.value.field == field


def test_dask_missing_is_one_line_saying_what_to_install(monkeypatch, tmp_path):
    from typer.testing import CliRunner

    from anchorplan.frontends.cli import app

    monkeypatch.setitem(__import__("sys").modules, "distributed", None)  # import distributed → ImportError
    outcome = CliRunner().invoke(app, ["design", "paper-case-study", "--executor", "dask", "--out", str(tmp_path / "o")])
    assert outcome.exit_code == 2
    lines = [line for line in outcome.output.splitlines() if line.strip()]
    assert len(lines) == 1 and 'pip install "anchorplan[dask]"' in lines[0]
    assert not (tmp_path / "o").exists()


def test_cli_runs_on_an_embedded_dask_cluster(data, reference, tmp_path):
    from typer.testing import CliRunner

    from anchorplan.frontends.cli import app

    source = tmp_path / "tiny.yaml"
    source.write_text(yaml.safe_dump(data))
    outcome = CliRunner().invoke(app, ["design", str(source), "--out", str(tmp_path / "o"), "--no-figures",
                                       "--executor", "dask", "--workers", "2"])
    assert outcome.exit_code == 0, outcome.output
    assert {name: (tmp_path / "o" / name).read_bytes() for name in FILES} == reference
