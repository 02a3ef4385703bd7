"""The docs say what the package is: docs/extending.md's code runs (with small settings for the long
ones), and its tables and docs/evolution.md's list every built-in and every `TreatmentSpec` field."""

import csv
import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

from devcomp import treatments

DOCS = Path(__file__).parents[2] / "docs"

#: docs/extending.md's long settings -> the small ones this test runs instead. Each must occur exactly
#: once in the page's code: edit this table when the page's code changes.
SMALL_SETTINGS = {
    # the toy treatment's run: 20 x 40 at 1000 steps -> 4 x 4 at 10 steps
    "population=20, generations=40": "population=4, generations=4, config=devcomp.SimConfig(steps=10)",
    # a preset of about an hour -> 2 short runs: one seed of one of its selection methods (each report
    # panel of a variant costs a second or two to draw)
    'PRESETS["selection-e2"]': 'PRESETS["selection-e2"]._replace(seeds=1, population=4, generations=4, '
    'sim={"steps": 10}, selections=("lexicase",))',
    'report.analyze("studies/selection-e2")': 'report.analyze("studies/selection-e2", resamples=200)',
}

# runs the blocks in order in one namespace, as one script would (`python -c`: no file for a study's
# spawned workers to import again)
RUNNER = """
import json
namespace = {"__name__": "__main__"}
for k, block in enumerate(json.load(open("blocks.json"))):
    exec(compile(block, f"docs/extending.md, python block {k + 1}", "exec"), namespace)
"""


def python_blocks(page: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", page, flags=re.M | re.S)


def test_the_code_of_extending_md_runs_in_order(tmp_path):
    blocks = python_blocks((DOCS / "extending.md").read_text())
    assert len(blocks) >= 4
    for long, small in SMALL_SETTINGS.items():
        found = sum(b.count(long) for b in blocks)
        assert found == 1, f"docs/extending.md's code has {long!r} {found} times, not once: update SMALL_SETTINGS"
        blocks = [b.replace(long, small) for b in blocks]
    (tmp_path / "blocks.json").write_text(json.dumps(blocks))
    done = subprocess.run([sys.executable, "-c", RUNNER], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    # what the page says it makes
    assert json.loads((tmp_path / "runs" / "toy" / "config.json").read_text())["treatment"] == "toy-shared"
    report = (tmp_path / "studies" / "selection-e2" / "report" / "report.md").read_text()
    assert "DC, lexicase" in report and "control, lexicase" in report


def table_rows(page: str, header: str) -> list[list[str]]:
    """The cells of each row of the markdown table whose header row starts with `header`."""
    table = page.split(header, 1)[1].split("\n\n", 1)[0]
    return [[c.strip() for c in line.strip("|").split("|")] for line in table.splitlines()[2:]]


def ticked(text: str) -> set[str]:
    return set(re.findall(r"`([^`]+)`", text))


def test_extending_md_lists_every_built_in(built_ins):
    rows = {r[0]: r for r in table_rows((DOCS / "extending.md").read_text(), "| registry |")}
    assert list(rows) == ["treatments", "selection", "mutation", "tasks"]
    for kind, names in zip(rows, built_ins.values()):
        assert ticked(rows[kind][3]) == set(names), f"docs/extending.md's table of built-in {kind}"


def test_extending_md_lists_every_treatment_spec_field():
    rows = table_rows((DOCS / "extending.md").read_text(), "| field |")
    assert [ticked(r[0]).pop() for r in rows] == [f.name for f in dataclasses.fields(treatments.TreatmentSpec)]


def test_evolution_md_lists_every_built_in_treatment(built_ins):
    rows = table_rows((DOCS / "evolution.md").read_text(), "| treatment |")
    assert set().union(*(ticked(r[0]) for r in rows)) == set(built_ins["treatment"])


def test_paper_table_py_prints_the_committed_e2_row_and_tests():
    """docs/results/studies/paper_table.py, on the committed table-e2 report: the numbers of its CSVs
    in paper-table.md's layout (a cell missing from every study given says it is queued)."""
    script = DOCS / "results" / "studies" / "paper_table.py"
    study = DOCS / "results" / "studies" / "table-e2"
    out = subprocess.run([sys.executable, str(script), str(study)], capture_output=True, text=True, check=True).stdout
    with open(study / "report" / "table.csv") as f:
        dc = next(r for r in csv.DictReader(f) if r["treatment"] == "dc")
    want = f"{float(dc['median_min']):.4f} [{float(dc['min_ci_low']):.4f}, {float(dc['min_ci_high']):.4f}]"
    assert f"{want}, {dc['runs']} runs (paper 0.1103)" in out
    tests = [line for line in out.splitlines() if line.startswith("| 2 | ") and " vs " in line]
    assert [t.split(" | ")[1] for t in tests] == [
        "DC vs control",
        "DC vs random",
        "control vs random",
        "DC vs reverse DC",
    ]
    assert "(its own test)" in tests[-1] and "none in the paper" in tests[-1]
    # each power with its Monte-Carlo standard error
    assert all(re.search(r"\| 0\.\d\d \(SE 0\.\d{4}\) \|$", t) for t in tests[:3]), tests
    # the numbers the paper's two statements are read by: DC's generalists, median, CL over reverse DC
    with open(study / "report" / "specialisation.csv") as f:
        spec = next(r for r in csv.DictReader(f) if r["treatment"] == "dc")
    generalists = int(spec["runs"]) - int(spec["specialists_at_end"])
    assert f"| 2 | {generalists} of {spec['runs']} | {float(dc['median_min']):.4f} | 0.79 [0.56, 0.95] |" in out
