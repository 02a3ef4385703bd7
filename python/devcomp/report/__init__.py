"""`python -m devcomp.study analyze` and `compare`: a study's tables (devcomp.analysis) drawn as the
paper's figures and written up as report.md.

    report.analyze("studies/repro-e2")   # writes studies/repro-e2/report/

Modules, one idea each: `figures` (the figures, byte-reproducible files), `markdown` (report.md's
text: a template and the parts that depend on the study), `write` (one study's report directory)
and `compare` (studies side by side). Every statistic they show, in the tables and the figures, is
computed by devcomp.analysis; this package draws and words them, and sets its axes.
Colours, labels and order come from the treatment registry; see docs/study.md.
"""

from .compare import compare
from .figures import Figures, save_figure
from .markdown import report_markdown
from .write import analyze, write_report

__all__ = ["Figures", "analyze", "compare", "report_markdown", "save_figure", "write_report"]
