"""The `mlflow` logger: a run is an MLflow run, a study an MLflow experiment (`pip install
'devcomp[track]'`).

The run's config is its params (nested keys joined with dots) and its task, treatment, E, seed,
selection and mutation its tags; each generation's row is one `log_batch` of metrics at step
= generation; at the end the run champion's fitness is logged as `champion_*` metrics and the run's
files (config.json, the tables, the champions, the checkpoint) are attached as artifacts, and the
run is marked FINISHED, or KILLED when stopped to be resumed. A lone run goes to the experiment
"devcomp". `uri` is a tracking URI: a server ("http://127.0.0.1:5000") or a local store (a
directory: "./mlruns", the default).
"""

from __future__ import annotations

import json
import os
import time
import urllib.error
import urllib.request
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..runio import Champion
from .base import LOGGERS, Logger, Tracked

#: the experiment of a run that is not a study's
LONE_RUN_EXPERIMENT = "devcomp"
#: MLflow's limits on one log_batch
_METRICS_PER_BATCH, _PARAMS_PER_BATCH = 1000, 100
#: a param value longer than this is cut (older MLflow servers keep 500 characters)
_PARAM_LENGTH = 500
#: config keys that are tags too (searchable, shown in the run list)
_TAGS = ("task", "treatment", "envs", "seed", "population", "selection", "mutation")
#: seconds a server has to answer the first request before it counts as not there
_REACH_TIMEOUT = 5.0


def _client(uri: str):
    # a server's client prints the run's address to stdout at its end: the run's console is devcomp's
    os.environ.setdefault("MLFLOW_SUPPRESS_PRINTING_URL_TO_STDOUT", "true")
    if uri.startswith("file:"):
        # MLflow keeps its file store (in maintenance) behind this switch; the user chose the store
        os.environ.setdefault("MLFLOW_ALLOW_FILE_STORE", "true")
    try:
        from mlflow import MlflowClient
    except ImportError:
        raise ValueError("the mlflow logger needs MLflow: pip install 'devcomp[track]'") from None
    return MlflowClient(tracking_uri=uri)


def params(config: dict) -> dict[str, str]:
    """A run's config as MLflow params: nested keys joined with dots, lists as JSON."""
    flat: dict[str, str] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for key, item in value.items():
                walk(f"{prefix}.{key}" if prefix else str(key), item)
        else:
            text = value if isinstance(value, str) else json.dumps(value)
            flat[prefix] = text[:_PARAM_LENGTH]

    walk("", config)
    return flat


def _reach(uri: str) -> None:
    """For a server, one quick request: MLflow's client retries a refused connection for minutes."""
    if not uri.startswith(("http://", "https://")):
        return
    try:
        urllib.request.urlopen(uri.rstrip("/") + "/health", timeout=_REACH_TIMEOUT).close()
    except (urllib.error.URLError, OSError) as exc:
        reason = getattr(exc, "reason", exc)
        raise ConnectionError(f"cannot reach the MLflow server: {reason}") from None


def _experiment(client, name: str) -> str:
    """The id of experiment `name`, made if missing (a study's runs in other workers may race to)."""
    found = client.get_experiment_by_name(name)
    if found is not None:
        return found.experiment_id
    try:
        return client.create_experiment(name)
    except Exception:
        found = client.get_experiment_by_name(name)  # another worker made it first
        if found is None:
            raise
        return found.experiment_id


class MlflowRun(Tracked):
    def __init__(self, client, run_id: str, logged: int, environments: Sequence[str]):
        self.client, self.id, self.logged, self.environments = client, run_id, logged, list(environments)

    def generations(self, rows: Sequence[dict[str, float]]) -> None:
        from mlflow.entities import Metric

        now = int(time.time() * 1000)
        metrics = [Metric(k, float(v), now, int(row["generation"])) for row in rows for k, v in row.items()]
        for i in range(0, len(metrics), _METRICS_PER_BATCH):
            self.client.log_batch(self.id, metrics=metrics[i : i + _METRICS_PER_BATCH], synchronous=True)
        self.logged = int(rows[-1]["generation"]) + 1

    def finish(self, champion: Champion, files: Sequence[Path], complete: bool) -> None:
        from mlflow.entities import Metric

        now, step = int(time.time() * 1000), int(champion.generation)
        values = {"champion_score": champion.score, "champion_generation": champion.generation}
        names = self.environments or [str(i) for i in range(len(champion.env_fitness))]
        values.update({f"champion_fitness_{e}": float(f) for e, f in zip(names, champion.env_fitness)})
        values["champion_fitness_min"] = float(min(champion.env_fitness))
        self.client.log_batch(self.id, metrics=[Metric(k, float(v), now, step) for k, v in values.items()])
        for path in files:
            self.client.log_artifact(self.id, str(path))
        self.client.set_terminated(self.id, "FINISHED" if complete else "KILLED")


class MlflowLogger(Logger):
    name = "mlflow"
    default_uri = "./mlruns"

    def check(self) -> None:
        try:
            import mlflow  # noqa: F401
        except ImportError:
            raise ValueError("--log mlflow needs MLflow: pip install 'devcomp[track]'") from None

    def resolve(self, uri: str | None) -> str | None:
        uri = self.default_uri if uri is None else uri
        if "://" in uri or uri.startswith("file:"):
            return uri
        return Path(uri).resolve().as_uri()  # a directory: a local store, the same from any cwd

    def open(
        self, uri: str | None, config: dict, *, group: str | None, name: str | None, resume: str | None
    ) -> Tracked:
        assert uri is not None
        _reach(uri)
        client = _client(uri)
        if resume is not None:
            try:
                run = client.get_run(resume)
            except Exception:  # the tracker lost it (another store): a new run
                run = None
            if run is not None:
                client.update_run(resume, status="RUNNING")
                last = run.data.metrics.get("generation")
                logged = 0 if last is None else int(last) + 1
                return MlflowRun(client, resume, logged, config.get("environments", ()))
        experiment_id = _experiment(client, group or LONE_RUN_EXPERIMENT)
        tags = {f"devcomp.{k}": str(config[k]) for k in _TAGS if config.get(k) is not None}
        if group is not None:
            tags["devcomp.study"] = group
        run = client.create_run(experiment_id, run_name=name, tags=tags)
        from mlflow.entities import Param

        given = [Param(k, v) for k, v in params(config).items()]
        for i in range(0, len(given), _PARAMS_PER_BATCH):
            client.log_batch(run.info.run_id, params=given[i : i + _PARAMS_PER_BATCH])
        return MlflowRun(client, run.info.run_id, 0, config.get("environments", ()))


LOGGERS.register(MlflowLogger())
