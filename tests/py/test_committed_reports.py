"""A committed study's report is what `study analyze` writes today: its text files (report.md and
every table, CSV and Markdown) regenerate byte for byte from the committed runs.

A change to the analysis or the report's words that is not carried into the committed reports
fails here. One small study of each kind is read (the quadruped, a MuJoCo body); the figures are
left out, since their bytes follow the installed matplotlib and fonts rather than devcomp. To carry
a deliberate change into the committed reports, run `python -m devcomp.study analyze` on each study
of docs/results/studies/README.md.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from devcomp import report

STUDIES = Path(__file__).resolve().parents[2] / "docs" / "results" / "studies"
TEXT = (".md", ".csv")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["base-mutation", "ant-dir-full-e4"])
def test_a_committed_report_regenerates_byte_for_byte(name, tmp_path):
    if name.startswith("ant"):
        pytest.importorskip("mujoco", reason="the MuJoCo tasks' extra (devcomp[tasks]) is not installed")
    study = tmp_path / name
    shutil.copytree(STUDIES / name, study, ignore=shutil.ignore_patterns("report"))
    out = report.analyze(study, out=tmp_path / "report")
    committed = sorted(p.name for p in (STUDIES / name / "report").iterdir() if p.suffix in TEXT)
    written = sorted(p.name for p in out.iterdir() if p.suffix in TEXT)
    assert written == committed
    for file in committed:
        assert (out / file).read_bytes() == (STUDIES / name / "report" / file).read_bytes(), file
