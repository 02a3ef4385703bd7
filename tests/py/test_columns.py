"""Each table column is declared once (devcomp.analysis.columns): the CSV header, every row, the row of
a group without runs, report.md's words for the columns and docs/study.md's description of the
tables all come from the declarations, or are checked against them here."""

import csv
import math
import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from devcomp import analysis, report, study
from devcomp.analysis.columns import ENVS, OWN, VARIANT, WORDED_ABOVE, Column, Columns, listed
from synthetic_study import synthetic

DOCS = Path(__file__).parents[2] / "docs" / "study.md"


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("columns")
    r = synthetic(tmp)
    return r, report.write_report(r, tmp / "report", resamples=200)


def test_every_table_a_report_writes_has_its_declared_header_and_rows(written):
    _, out = written
    assert sorted(p.stem for p in out.glob("*.csv")) == sorted(t.file for t in analysis.TABLES)
    for t in analysis.TABLES:
        with open(out / f"{t.file}.csv") as f:
            header, *rows = list(csv.reader(f))
        assert header == t.names, t.file
        assert rows and all(len(row) == len(t.columns) for row in rows), t.file
        assert (out / f"{t.file}.md").read_text().splitlines()[0] == "| " + " | ".join(t.names) + " |"


def test_a_group_without_runs_gets_the_declared_empty_row(tmp_path):
    r = synthetic(tmp_path)
    r.groups[(study.Variant("random"), 2)] = analysis.Group("random", 2, ("front", "back"))
    row = next(x for x in analysis.specialisation_table(r, stand_still=0.1).rows if x[1] == "random")
    expected = [2, "random", 0] + [c.empty for c in analysis.SPECIALISATION.columns[3:]]
    assert [c.empty for c in analysis.SPECIALISATION.columns[:3]] == [OWN] * 3
    assert len(row) == len(expected)
    for got, want in zip(row, expected):
        assert got == want or (math.isnan(got) and math.isnan(want))


def test_a_new_column_is_one_declaration():
    """A declared column reaches the header, the row, the empty row, report.md's words and the docs."""
    extra = Column("twice_e", "two times E", lambda r: 2 * r.e, 0, "twice the environments")
    t = Columns("toy", "a toy table", (ENVS, VARIANT, extra))
    r = SimpleNamespace(e=3, v=study.Variant("dc"), g=None)
    assert t.names == ["E", "treatment", "twice_e"]
    assert t.row(r) == [3, "dc", 6] and t.empty_row(r) == [3, "dc", 0]
    assert t.phrases() == ["twice the environments"]
    assert "| `twice_e` | two times E |" in t.reference()
    assert t.table([t.row(r)]).csv() == b"E,treatment,twice_e\n3,dc,6\n"
    with pytest.raises(ValueError, match="a column name repeats"):
        Columns("toy", "a toy table", (ENVS, extra, extra))


def test_report_md_words_the_columns_as_declared(written):
    _, out = written
    text = (out / "report.md").read_text()
    for t in (analysis.SPECIALISATION, analysis.RUNS):
        assert t.phrases(), t.file
        assert listed(t.phrases()) + "." in text, t.file
    # a phrase stands for its column and the columns worded with it just after
    assert analysis.RUNS.columns[5].words == WORDED_ABOVE and analysis.RUNS.columns[4].words
    assert listed(["a"]) == "a" and listed(["a", "b"]) == "a and b" and listed(["a", "b", "c"]) == "a, b, and c"


def test_every_column_has_a_meaning_and_a_unique_name():
    for t in analysis.TABLES:
        assert len(set(t.names)) == len(t.names), t.file
        for c in t.columns:
            assert re.fullmatch(r"[A-Za-z_]+", c.name), c.name
            assert c.meaning and c.meaning == c.meaning.strip() and not c.meaning.endswith("."), (t.file, c.name)


def test_docs_study_md_describes_the_tables_as_declared():
    text = DOCS.read_text()
    block = re.search(r"<!-- begin columns: [^>]*-->\n(.*?)<!-- end columns -->", text, re.S)
    assert block, "docs/study.md has no generated column list"
    assert block.group(1) == analysis.reference(analysis.TABLES), (
        "docs/study.md's column list is not the declarations'; put this between its markers:\n"
        + analysis.reference(analysis.TABLES)
    )
    # the files table: each table's row says what its declaration's summary says
    rows = dict(re.findall(r"^\| `([a-z-]+)\.csv`[^|]* \| (.*) \|$", text, re.M))
    for t in analysis.TABLES:
        assert rows.get(t.file) == t.summary, t.file
