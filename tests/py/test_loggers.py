"""Loggers (devcomp.loggers): a run sent to a real MLflow, a local file store read back through
MLflow's own client and an `mlflow server` on 127.0.0.1 read back through its REST API; the run's
files byte-identical with and without; a resumed run continuing its tracker's run; a tracker that
is not there, or that fails, one warning while the run goes on."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
import urllib.parse
import urllib.request
import warnings
from pathlib import Path

import numpy as np
import pytest

import devcomp
from devcomp import evolution, loggers, runio
from devcomp.study import Study, run_study

mlflow = pytest.importorskip("mlflow", reason="the mlflow logger's tests need pip install 'devcomp[track]'")

TINY = dict(treatment="dc", envs=2, seed=3, population=4, generations=8, config=devcomp.SimConfig(steps=20))
STUDY = Study(("dc", "control"), (2,), (0, 1), population=4, generations=6, sim=devcomp.SimConfig(steps=20))


def _store(tmp_path: Path) -> str:
    return (tmp_path / "mlruns").resolve().as_uri()


def _client(uri: str):
    os.environ.setdefault("MLFLOW_ALLOW_FILE_STORE", "true")
    return mlflow.MlflowClient(uri)


def _runs(uri: str, experiment: str):
    client = _client(uri)
    found = client.get_experiment_by_name(experiment)
    assert found is not None, f"no experiment {experiment!r} in {uri}"
    return client, client.search_runs([found.experiment_id])


def _history(client, run_id: str, key: str) -> list[tuple[int, float]]:
    return sorted((m.step, m.value) for m in client.get_metric_history(run_id, key))


def _table_history(table: np.ndarray, key: str) -> list[tuple[int, float]]:
    return [(int(g), float(v)) for g, v in zip(table["generation"], table[key])]


def test_a_run_in_a_local_store_reads_back_through_mlflow_and_its_files_are_unchanged(tmp_path, tree):
    plain = evolution.run(**TINY, out=tmp_path / "plain")
    uri = _store(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning of any kind from a tracker that works
        logged = evolution.run(**TINY, out=tmp_path / "logged", log=("mlflow", uri))
    assert tree(tmp_path / "plain") == tree(tmp_path / "logged")
    assert (tmp_path / "logged" / loggers.TRACKING).exists() and not (tmp_path / "plain" / loggers.TRACKING).exists()
    client, runs = _runs(uri, "devcomp")
    assert len(runs) == 1
    run = runs[0]
    assert run.info.status == "FINISHED"
    assert json.loads((tmp_path / "logged" / loggers.TRACKING).read_text())["runs"] == {
        f"mlflow {uri}": run.info.run_id
    }
    for key in ("fitness_min", "score", "evaluations", "compression"):
        assert _history(client, run.info.run_id, key) == _table_history(logged.table, key), key
    assert run.data.params["treatment"] == "dc" and run.data.params["sim.steps"] == "20"
    assert run.data.tags["devcomp.treatment"] == "dc" and run.data.tags["devcomp.seed"] == "3"
    assert run.data.metrics["champion_fitness_min"] == pytest.approx(logged.champion.min_fitness, abs=0)
    artifacts = {a.path for a in client.list_artifacts(run.info.run_id)}
    assert artifacts == {runio.CONFIG, *runio.RESULT_FILES}
    local = Path(client.download_artifacts(run.info.run_id, runio.CHAMPION, str(tmp_path / "down")))
    assert local.read_bytes() == (tmp_path / "logged" / runio.CHAMPION).read_bytes()
    np.testing.assert_array_equal(plain.table, logged.table)


def test_a_resumed_run_continues_its_mlflow_run(tmp_path, tree):
    import shutil

    uri = _store(tmp_path)
    whole = evolution.run(**TINY, out=tmp_path / "whole", checkpoint_every=1)
    log = ("mlflow", uri)
    first = evolution.run(**TINY, out=tmp_path / "run", checkpoint_every=1, stop_after=2, log=log)
    assert not first.complete
    client, runs = _runs(uri, "devcomp")
    assert [r.info.status for r in runs] == ["KILLED"]
    # a process killed after its tracker got generation 2 but before it was saved: the directory
    # holds generations 0-1 and the resume replays generation 2
    shutil.copytree(tmp_path / "run", tmp_path / "saved")
    evolution.resume(tmp_path / "run", stop_after=3, log=log)
    shutil.rmtree(tmp_path / "run")
    shutil.copytree(tmp_path / "saved", tmp_path / "run")
    evolution.resume(tmp_path / "run", log=log)
    assert tree(tmp_path / "run") == tree(tmp_path / "whole")
    client, runs = _runs(uri, "devcomp")
    assert len(runs) == 1 and runs[0].info.status == "FINISHED"
    # every generation once, as the uninterrupted run's table has it
    assert _history(client, runs[0].info.run_id, "fitness_min") == _table_history(whole.table, "fitness_min")


def test_a_study_on_a_pool_groups_its_runs_and_its_directory_is_unchanged(tmp_path, tree):
    uri = _store(tmp_path)
    run_study(STUDY, tmp_path / "plain", workers=2)
    summary = run_study(STUDY, tmp_path / "tiny-study", workers=2, log=("mlflow", uri))
    assert not summary.failed
    assert tree(tmp_path / "plain" / "runs") == tree(tmp_path / "tiny-study" / "runs")  # log.jsonl: timings
    client, runs = _runs(uri, "tiny-study")
    assert sorted(r.info.run_name for r in runs) == sorted(c.name for c in STUDY.cells())
    for r in runs:
        assert r.info.status == "FINISHED" and r.data.tags["devcomp.study"] == "tiny-study"
        table = runio.read_table(tmp_path / "tiny-study" / "runs" / r.info.run_name)
        assert _history(client, r.info.run_id, "fitness_min") == _table_history(table, "fitness_min")


def test_a_study_on_dask_is_logged_as_on_a_pool(tmp_path, tree):
    uri = _store(tmp_path)
    small = Study(("dc",), (2,), (0,), population=4, generations=6, sim=devcomp.SimConfig(steps=20))
    run_study(small, tmp_path / "plain", workers=1)
    summary = run_study(small, tmp_path / "on-dask", workers=1, dask="local", log=("mlflow", uri))
    assert not summary.failed
    assert tree(tmp_path / "plain" / "runs") == tree(tmp_path / "on-dask" / "runs")
    client, runs = _runs(uri, "on-dask")
    assert [r.info.run_name for r in runs] == ["dc-E2-seed0"] and runs[0].info.status == "FINISHED"
    assert len(client.get_metric_history(runs[0].info.run_id, "score")) == 3


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """An `mlflow server` on 127.0.0.1 (a SQLite store), up for the module's tests."""
    root = tmp_path_factory.mktemp("mlflow-server")
    port = _free_port()
    command = [sys.executable, "-m", "mlflow", "server", "--host", "127.0.0.1", "--port", str(port)]
    command += ["--backend-store-uri", f"sqlite:///{root}/db.sqlite", "--default-artifact-root", str(root / "art")]
    command += ["--workers", "1"]
    log = open(root / "server.log", "wb")
    process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 120
    try:
        while True:
            try:
                urllib.request.urlopen(url + "/health", timeout=2).close()
                break
            except OSError:
                if process.poll() is not None or time.monotonic() > deadline:
                    pytest.fail(f"mlflow server did not start: {(root / 'server.log').read_text()[-2000:]}")
                time.sleep(0.5)
        yield url
    finally:
        os.killpg(process.pid, 15)
        process.wait(30)
        log.close()


def _rest(url: str, endpoint: str, body: dict | None = None, **query) -> dict:
    address = f"{url}/api/2.0/mlflow/{endpoint}"
    if query:
        address += "?" + urllib.parse.urlencode(query)
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(address, data=data, headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=30) as answer:
        return json.loads(answer.read())


def test_a_run_logged_to_a_server_over_http_reads_back_through_the_rest_api(server, tmp_path, tree):
    evolution.run(**TINY, out=tmp_path / "plain")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        logged = evolution.run(**TINY, out=tmp_path / "logged", log=("mlflow", server), log_group="over-http")
    assert tree(tmp_path / "plain") == tree(tmp_path / "logged")
    experiment = _rest(server, "experiments/get-by-name", experiment_name="over-http")["experiment"]
    runs = _rest(server, "runs/search", {"experiment_ids": [experiment["experiment_id"]]})["runs"]
    assert len(runs) == 1 and runs[0]["info"]["status"] == "FINISHED"
    run_id = runs[0]["info"]["run_id"]
    history = _rest(server, "metrics/get-history", run_id=run_id, metric_key="fitness_min")["metrics"]
    assert sorted((int(m["step"]), m["value"]) for m in history) == _table_history(logged.table, "fitness_min")
    params = {p["key"]: p["value"] for p in runs[0]["data"]["params"]}
    assert params["treatment"] == "dc" and params["population"] == "4"
    files = {f["path"] for f in _rest(server, "artifacts/list", run_id=run_id).get("files", [])}
    assert files == {runio.CONFIG, *runio.RESULT_FILES}


def test_a_server_that_is_not_there_is_one_warning_and_the_run_goes_on(tmp_path, tree):
    evolution.run(**TINY, out=tmp_path / "plain")
    nowhere = f"http://127.0.0.1:{_free_port()}"
    started = time.monotonic()
    with pytest.warns(loggers.TrackingWarning) as caught:
        result = evolution.run(**TINY, out=tmp_path / "logged", log=("mlflow", nowhere))
    assert time.monotonic() - started < 30
    assert len(caught) == 1, [str(w.message) for w in caught]
    assert nowhere in str(caught[0].message) and "cannot reach" in str(caught[0].message)
    assert result.complete
    assert tree(tmp_path / "plain") == tree(tmp_path / "logged")
    assert not (tmp_path / "logged" / loggers.TRACKING).exists()


class Failing(loggers.Logger):
    """A tracker that takes the start and fails at the first generation."""

    name = "failing-tracker"
    calls: list[str] = []

    def open(self, uri, config, *, group, name, resume):
        Failing.calls.append("open")
        return FailingRun()


class FailingRun(loggers.Tracked):
    id = "failing-1"

    def generations(self, rows):
        Failing.calls.append("generations")
        raise RuntimeError("the tracker broke")

    def finish(self, champion, files, complete):
        Failing.calls.append("finish")


def test_a_tracker_that_fails_is_warned_once_and_told_nothing_more(tmp_path, tree):
    loggers.LOGGERS.register(Failing())
    Failing.calls.clear()
    try:
        evolution.run(**TINY, out=tmp_path / "plain")
        with pytest.warns(loggers.TrackingWarning) as caught:
            result = evolution.run(**TINY, out=tmp_path / "logged", log=("failing-tracker", None))
    finally:
        loggers.LOGGERS.unregister("failing-tracker")
    assert len(caught) == 1 and "RuntimeError: the tracker broke" in str(caught[0].message)
    assert Failing.calls == ["open", "generations"]
    assert result.complete and tree(tmp_path / "plain") == tree(tmp_path / "logged")


def test_the_command_lines_take_log_and_log_uri(tmp_path):
    uri = _store(tmp_path)
    out = tmp_path / "run"
    command = [sys.executable, "-m", "devcomp.experiment", "--treatment", "control", "--envs", "1"]
    command += ["--population", "3", "--generations", "3", "--steps", "20", "--threads", "1", "--quiet"]
    done = subprocess.run([*command, "--out", str(out), "--log", "mlflow", "--log-uri", uri], capture_output=True)
    assert done.returncode == 0, done.stderr.decode()
    client, runs = _runs(uri, "devcomp")
    assert len(runs) == 1 and runs[0].info.status == "FINISHED"
    refused = subprocess.run([*command, "--out", str(tmp_path / "b"), "--log-uri", uri], capture_output=True, text=True)
    assert refused.returncode == 2 and "--log-uri needs --log" in refused.stderr
    nowhere = f"http://127.0.0.1:{_free_port()}"
    warned = subprocess.run([*command, "--out", str(tmp_path / "c"), "--log", "mlflow", "--log-uri", nowhere],
                            capture_output=True, text=True)  # fmt: skip
    assert warned.returncode == 0
    lines = [line for line in warned.stderr.splitlines() if "warning" in line]
    assert len(lines) == 1 and lines[0].startswith("python -m devcomp.experiment: warning: logger 'mlflow'"), lines


def test_the_logger_registry_holds_mlflow_and_the_default_store_is_a_directory(tmp_path, monkeypatch):
    assert "mlflow" in loggers.names()
    monkeypatch.chdir(tmp_path)
    assert loggers.get("mlflow").resolve(None) == (tmp_path / "mlruns").resolve().as_uri()
    assert loggers.get("mlflow").resolve("http://127.0.0.1:5000") == "http://127.0.0.1:5000"
    with pytest.raises(ValueError, match="logger must be one of"):
        loggers.get("wandb")


def test_a_study_refuses_a_logger_that_is_not_registered_before_anything(tmp_path):
    with pytest.raises(ValueError, match="logger must be one of"):
        run_study(STUDY, tmp_path / "refused", workers=1, log=("nope", None))
    assert not (tmp_path / "refused").exists()
