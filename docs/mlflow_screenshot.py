"""Make docs/mlflow-compare.png: the MLflow UI's plot of a tiny study's four runs' fitness.

    python docs/mlflow_screenshot.py [OUT.png]      # default: docs/mlflow-compare.png

Needs MLflow (pip install 'devcomp[track]') and Chromium (Debian's `chromium`). In a temporary
directory it runs a tiny study (dc and control at E = 2, seeds 0 and 1, P = 8, G = 30, 200-step
simulations, one run at a time) logged to a local MLflow store (`--log mlflow`), starts
`mlflow server` over that store on a free port of 127.0.0.1, and screenshots, in headless
Chromium, the UI's metric page of the four runs: `fitness_min` (the generational champion's
worst-environment fitness) against the step, which is the generation. Then it stops the server
and checks the picture: the page's plot has a legend entry for each run (a second load, its DOM)
and the PNG has the window's size and is not blank. Exits 1 naming what failed.

The UI opens its "MLflow Assistant" panel by itself on a server it takes for a local one, which it
decides by the page's host name (localhost, 127.0.0.1, ::1): the browser asks for the name
`mlflow.test`, mapped to 127.0.0.1 (`--host-resolver-rules`; the server is told to accept the
name with `--allowed-hosts`), and the panel stays closed. Plotly's tool bar, shown all the time
to a browser without a mouse, is hidden by telling Chromium it has one (`--blink-settings`).
About a minute on two busy cores: the study 15-30 s, the server's start 10-20 s.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from pathlib import Path

DOCS = Path(__file__).resolve().parent
STUDY = "demo-study"  # the study's directory, so the MLflow experiment's name
METRIC = "fitness_min"
HOST = "mlflow.test"  # what the browser calls 127.0.0.1 (not a "local" name: no Assistant panel)
WINDOW = (1400, 900)
SERVER_START = 180.0  # seconds the server has to answer /health
BROWSER_TIMEOUT = 180.0
VIRTUAL_TIME_MS = 20000  # the page's time to fetch and draw before the screenshot


class Failed(Exception):
    pass


def run_study(tmp: Path, store: str) -> None:
    command = [
        sys.executable, "-m", "devcomp.study", "run", "--out", str(tmp / STUDY),
        "--treatments", "dc", "control", "--envs", "2", "--seeds", "2",
        "--population", "8", "--generations", "30", "--steps", "200",
        "--workers", "1", "--threads", "1", "--quiet", "--log", "mlflow", "--log-uri", store,
    ]  # fmt: skip
    done = subprocess.run(command, cwd=tmp, capture_output=True, text=True)
    if done.returncode != 0 or "warning: logger" in done.stderr:
        raise Failed(f"the study failed (exit {done.returncode}):\n{done.stderr[-2000:]}")


def logged_runs(store: str) -> tuple[str, list[tuple[str, str]]]:
    """The experiment's id and its runs' (name, id), each checked to hold METRIC's history."""
    os.environ["MLFLOW_ALLOW_FILE_STORE"] = "true"
    from mlflow import MlflowClient

    client = MlflowClient(tracking_uri=store)
    experiment = client.get_experiment_by_name(STUDY)
    if experiment is None:
        raise Failed(f"no experiment {STUDY!r} in {store}")
    runs = sorted((r.info.run_name, r.info.run_id) for r in client.search_runs([experiment.experiment_id]))
    if len(runs) != 4:
        raise Failed(f"{len(runs)} runs in the experiment, not 4: {[name for name, _ in runs]}")
    for name, run_id in runs:
        if len(client.get_metric_history(run_id, METRIC)) < 2:
            raise Failed(f"run {name} has no history of {METRIC}")
    return experiment.experiment_id, runs


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(tmp: Path, store: str, port: int) -> subprocess.Popen:
    command = [
        sys.executable, "-m", "mlflow", "server", "--host", "127.0.0.1", "--port", str(port),
        "--backend-store-uri", store, "--default-artifact-root", str(tmp / "artifacts"),
        "--workers", "1", "--allowed-hosts", f"{HOST}:{port},127.0.0.1:{port},localhost:{port}",
    ]  # fmt: skip
    log = open(tmp / "server.log", "wb")
    env = dict(os.environ, MLFLOW_ALLOW_FILE_STORE="true")
    # a session of its own: stopping it stops its uvicorn worker too
    return subprocess.Popen(command, cwd=tmp, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)


def wait_for(server: subprocess.Popen, port: int, tmp: Path) -> float:
    start = time.monotonic()
    while time.monotonic() - start < SERVER_START:
        if server.poll() is not None:
            raise Failed(f"mlflow server exited ({server.returncode}):\n{server_log(tmp)}")
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=2) as answer:
                if answer.status == 200:
                    return time.monotonic() - start
        except OSError:
            pass
        time.sleep(0.5)
    raise Failed(f"mlflow server did not answer /health in {SERVER_START:.0f} s:\n{server_log(tmp)}")


def server_log(tmp: Path) -> str:
    return (tmp / "server.log").read_text(errors="replace")[-2000:]


def stop(server: subprocess.Popen) -> None:
    if server.poll() is None:
        os.killpg(server.pid, signal.SIGTERM)
        try:
            server.wait(20)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait()


def page_url(port: int, experiment: str, runs: list[tuple[str, str]]) -> str:
    """The metric page (the UI's route `/metric`, as its run comparison links to it)."""
    query = {
        "runs": json.dumps([run_id for _, run_id in runs]),
        "metric": json.dumps(METRIC),
        "experiments": json.dumps([experiment]),
        "plot_metric_keys": json.dumps([METRIC]),
        "plot_layout": "{}",
        "x_axis": "step",
        "y_axis_scale": "linear",
        "line_smoothness": "1",
        "show_point": "true",
        "deselected_curves": "[]",
        "last_linear_y_axis_range": "[]",
    }
    return f"http://{HOST}:{port}/#/metric?" + urllib.parse.urlencode(query, quote_via=urllib.parse.quote)


def chromium(tmp: Path, url: str, *what: str) -> subprocess.CompletedProcess:
    browser = next((b for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None)
    if browser is None:
        raise Failed("no Chromium found (apt-get install chromium)")
    command = [
        browser, "--headless", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
        f"--user-data-dir={tmp / 'chromium'}", f"--host-resolver-rules=MAP {HOST} 127.0.0.1",
        "--blink-settings=primaryHoverType=2,availableHoverTypes=2,primaryPointerType=4,availablePointerTypes=4",
        f"--window-size={WINDOW[0]},{WINDOW[1]}", f"--virtual-time-budget={VIRTUAL_TIME_MS}", *what, url,
    ]  # fmt: skip
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=BROWSER_TIMEOUT)
    except subprocess.TimeoutExpired:
        raise Failed(f"Chromium took more than {BROWSER_TIMEOUT:.0f} s") from None
    if done.returncode != 0:
        raise Failed(f"Chromium failed (exit {done.returncode}):\n{done.stderr[-2000:]}")
    return done


def check_png(path: Path) -> int:
    from PIL import Image

    if not path.is_file() or path.stat().st_size == 0:
        raise Failed(f"no screenshot at {path}")
    with Image.open(path) as image:
        if image.size != WINDOW:
            raise Failed(f"the screenshot is {image.size}, not {WINDOW}")
        colours = image.convert("RGB").getcolors(maxcolors=1 << 20)
    if colours is None or len(colours) < 200:
        raise Failed(f"the screenshot looks blank: {len(colours or ())} colours")
    return len(colours)


def main(argv: list[str]) -> int:
    if len(argv) > 1 or (argv and argv[0].startswith("-")):
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    out = Path(argv[0]) if argv else DOCS / "mlflow-compare.png"
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="devcomp-mlflow-") as name:
        tmp = Path(name)
        store = (tmp / "mlruns").as_uri()
        try:
            run_study(tmp, store)
            print(f"study run and logged: {time.monotonic() - started:.0f} s")
            experiment, runs = logged_runs(store)
            port = free_port()
            server = start_server(tmp, store, port)
            try:
                print(f"mlflow server on 127.0.0.1:{port} answered after {wait_for(server, port, tmp):.0f} s")
                url = page_url(port, experiment, runs)
                dom = chromium(tmp, url, "--dump-dom").stdout
                missing = [n for n, _ in runs if f"{n} ({METRIC})" not in dom]
                if missing:
                    raise Failed(f"the page's plot has no curve for {missing}: {url}")
                shot = tmp / "shot.png"
                chromium(tmp, url, f"--screenshot={shot}")
            finally:
                stop(server)
            colours = check_png(shot)
        except Failed as failure:
            print(f"mlflow_screenshot: {failure}", file=sys.stderr)
            return 1
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(shot, out)
    print(f"wrote {out}: {WINDOW[0]}x{WINDOW[1]}, {colours} colours, {METRIC} of "
          f"{', '.join(n for n, _ in runs)}; {time.monotonic() - started:.0f} s in all")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
