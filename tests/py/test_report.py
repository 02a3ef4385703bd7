"""devcomp.report (`study analyze` and `compare`): report.md, the figures and the comparison of
studies, on a synthetic study with known answers and end to end on a real tiny study."""

import numpy as np

import devcomp
from devcomp import report, study
from devcomp.cli import study as study_cli
from synthetic_study import rows, svg_text, synthetic


def test_compare_gives_each_study_the_intervals_of_its_own_report(tmp_path):
    # 40 runs a treatment, so an interval depends on the bootstrap stream (with 5 it is the data's ends)
    rng = np.random.default_rng(3)
    worst = {t: list(rng.uniform(0.05, 0.15, 40)) for t in ("dc", "control", "random")}
    a, b = synthetic(tmp_path, name="a"), synthetic(tmp_path, worst=worst, name="b")
    side = rows(report.compare([a, b], tmp_path / "side", resamples=500) / "table.csv")
    own = rows(report.write_report(b, tmp_path / "b-report", resamples=500) / "table.csv")
    assert [{k: v for k, v in r.items() if k not in ("study", "settings")} for r in side if r["study"] == "b"] == own
    # and the stream matters here: another seed moves some interval
    other = rows(report.write_report(b, tmp_path / "b-other", resamples=500, seed=1) / "table.csv")
    assert [r["min_ci_low"] for r in other] != [r["min_ci_low"] for r in own] or [r["min_ci_high"] for r in other] != [
        r["min_ci_high"] for r in own
    ]


def test_report_says_how_many_runs_and_compares_with_the_paper(tmp_path):
    out = report.write_report(synthetic(tmp_path), tmp_path / "report", resamples=1000)
    text = (out / "report.md").read_text()
    assert "**15 of 18 finished** (1 partial, 2 not started)" in text
    assert "| 2 | DC | 5 | 0.1300 [" in text and "0.1103 +/- 0.0240 | 1 of 5 (0.3750) |" in text
    assert (
        "| 2 | paper | DC vs control | 5, 5 | 0.1300, 0.0700 | 25 | 0.0079 (exact) | 0.0238 (3) | "
        "1.00 (complete separation) | +1.00 |" in text
    )
    for figure in ("fitness", "compression", "champions"):
        assert f"![{figure}]({figure}.png)" in text
    assert "No DC against reverse DC figure" in text
    assert "No axis was clipped" in text
    assert "core-hours" in text


def test_one_blown_up_run_is_clipped_and_named(tmp_path):
    out = report.write_report(synthetic(tmp_path, blow_up=True), tmp_path / "report", resamples=1000)
    text = (out / "report.md").read_text()
    assert "champion boxplots, E=2: clipped: 1 value(s) above the axis (largest 1e+04)" in text
    svg = (out / "champions.svg").read_text()
    assert "clipped: 1 value(s) above the axis" in svg
    # the median is robust: the table does not move
    table = {r["treatment"]: r for r in rows(out / "table.csv")}
    assert float(table["control"]["median_max"]) == 0.22


def test_figures_have_their_panels_and_labels(tmp_path):
    out = report.write_report(synthetic(tmp_path), tmp_path / "report", resamples=1000)
    for name in ("fitness", "compression", "champions"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    fitness = svg_text(out / "fitness.svg")
    for label in (
        "E = 2: best environment",
        "E = 2: worst environment",
        "evaluations (nominal simulations)",
        "DC (n=5)",
        "control (n=5)",
        "random (n=5)",
        "standing still",
        "min fitness (static), median, 95% CI",
        "max fitness (static), median, 95% CI",
    ):
        assert label in fitness, label
    compression = svg_text(out / "compression.svg")
    assert "DC (n=5)" in compression and "control (n=5)" not in compression
    assert "DC: drift from each run's first champion" in compression and "control: drift" not in compression
    champions = svg_text(out / "champions.svg")
    assert "E = 2: run champions per environment" in champions and "front" in champions


# a real study: conftest's tiny study of all four treatments at E = 2, 3 seeds, 20-step simulations


def test_analyze_a_real_study_end_to_end_and_deterministically(tiny_study_every_treatment, tmp_path, capsys):
    _, real_study = tiny_study_every_treatment
    assert study_cli.main(["analyze", str(real_study), "--resamples", "500"]) == 0
    assert "report in" in capsys.readouterr().out
    out = real_study / "report"
    names = sorted(p.name for p in out.iterdir())
    expected = [
        f"{n}.{x}"
        for n in ("champions", "compression", "dc-vs-reverse-dc", "fitness", "specialisation")
        for x in ("png", "svg")
    ]
    expected += [
        f"{n}.{x}" for n in ("cost", "faults", "runs", "specialisation", "table", "tests") for x in ("csv", "md")
    ] + ["report.md"]
    expected += [f"best-{t}-E2.{x}" for t in ("dc", "reverse-dc", "control", "random") for x in ("png", "svg")]
    assert names == sorted(expected)
    table = rows(out / "table.csv")
    assert [(r["E"], r["treatment"], r["runs"]) for r in table] == [
        ("2", "dc", "3"),
        ("2", "reverse-dc", "3"),
        ("2", "control", "3"),
        ("2", "random", "3"),
    ]
    # C(4, 2) pairs: the paper's 3, Bonferroni over 3; DC against reverse DC alone; the other 2
    tests = rows(out / "tests.csv")
    assert len(tests) == 6
    assert [(r["family"], r["pairs"]) for r in tests] == [("paper", "3")] * 3 + [("dc-reverse", "1")] + [
        ("other", "2")
    ] * 2
    text = (out / "report.md").read_text()
    assert "**12 of 12 finished**" in text and "![dc-vs-reverse-dc](dc-vs-reverse-dc.png)" in text
    assert "## What the best runs do" in text and "(best-control-E2.png)" in text
    # the best DC run is the one whose champion's worst environment is highest, drawn with its fitness
    best = max(
        range(3), key=lambda seed: devcomp.runio.read_champion(real_study / "runs" / f"dc-E2-seed{seed}").min_fitness
    )
    assert f"DC, E = 2, seed {best}]" in text
    champion = devcomp.runio.read_champion(real_study / "runs" / f"dc-E2-seed{best}")
    assert f"fitness {champion.env_fitness[0]:.6f}" in svg_text(out / "best-dc-E2.svg")
    dvr = svg_text(out / "dc-vs-reverse-dc.svg")
    assert "DC against reverse DC, E = 2: worst environment" in dvr and "reverse DC (n=3)" in dvr
    # each run's final population, counted from its checkpoint: random search's are fresh draws
    for r in rows(out / "runs.csv"):
        population = np.load(real_study / "runs" / f"{r['treatment']}-E2-seed{r['seed']}" / "checkpoint.npz")["genomes"]
        assert int(r["distinct_genomes"]) == len({g.tobytes() for g in population})
        assert r["treatment"] != "random" or int(r["distinct_genomes"]) == len(population)
    per_run = {}
    for r in rows(out / "runs.csv"):
        per_run.setdefault(r["treatment"], []).append(int(r["distinct_genomes"]))
    for r in rows(out / "specialisation.csv"):
        mine = per_run[r["treatment"]]
        assert int(r["collapsed_at_end"]) == mine.count(1)
        assert float(r["median_distinct_genomes"]) == np.median(mine)
    # the same study and seed give the same bytes, figures included
    again = tmp_path / "again"
    study_cli.main(["analyze", str(real_study), "--resamples", "500", "--out", str(again)])
    for name in names:
        assert (again / name).read_bytes() == (out / name).read_bytes(), name


def test_report_has_the_specialisation_table_and_figure(tmp_path):
    out = report.write_report(synthetic(tmp_path), tmp_path / "report", resamples=500)
    assert "## When champions forget" in (out / "report.md").read_text()
    assert "![specialisation](specialisation.png)" in (out / "report.md").read_text()
    assert rows(out / "specialisation.csv")[0]["treatment"] == "dc"
    assert "control, E = 2 (n=5)" in svg_text(out / "specialisation.svg")


def test_log_ticks_cover_the_low_end_of_a_narrow_log_axis():
    from devcomp.report.figures import _log_ticks

    ticks = _log_ticks(0.06, 0.75)
    assert 3 <= len(ticks) <= 8 and all(0.06 <= t <= 0.75 for t in ticks)
    assert sum(t < 0.12 for t in ticks) >= 2  # a linear spread would give the bottom third none
    ratios = np.diff(np.log(ticks))
    assert ratios.max() < 3 * ratios.min()  # roughly even in log
    assert len(_log_ticks(0.105, 0.112)) < 3  # too narrow for round values: the caller goes linear


def test_the_treatments_line_keeps_labels_with_commas_apart(tmp_path):
    r = synthetic(tmp_path)
    # random's runs relabelled as control with lexicase selection, whose label has a comma of its own
    lexicase = study.Variant("control", "lexicase")
    g = r.groups.pop((study.Variant("random"), 2))
    g.variant = lexicase
    r.groups[(lexicase, 2)] = g
    assert lexicase.label == "control, lexicase"
    text = (report.write_report(r, tmp_path / "report", resamples=200) / "report.md").read_text()
    assert "- Treatments: DC; control; control, lexicase.\n- E = 2; seeds 0..4 (5 per cell).\n" in text


def test_an_evaluations_axis_is_labelled_in_thousands(tmp_path):
    import matplotlib.pyplot as plt

    from devcomp.report.figures import evaluations_axis

    fig, ax = plt.subplots(figsize=(4.6, 3))
    try:
        ax.plot([0, 600_000], [0.1, 0.2])
        evaluations_axis(ax)
        fig.canvas.draw()
        labels = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
        assert "600k" in labels and max(map(len, labels)) <= 5, labels
    finally:
        plt.close(fig)
    # every report figure over the budget: the paper's 600,000 evaluations at E = 2, nothing written out
    out = report.write_report(synthetic(tmp_path, evaluations_scale=3750), tmp_path / "report", resamples=200)
    for name in ("fitness", "specialisation", "compression"):
        svg = svg_text(out / f"{name}.svg")
        assert ">600k</text>" in svg and "00000<" not in svg, name


def test_figure_limits_say_what_they_leave_out():
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2)
    try:
        ordinary = np.linspace(0.08, 0.3, 30)
        said = report.figures.set_limits(ax, [ordinary, [50.0]])
        assert said == "clipped: 1 value(s) above the axis (largest 50)" and 0.3 < ax.get_ylim()[1] < 50
        assert report.figures.set_limits(bx, [ordinary]) is None
        low, high = bx.get_ylim()
        assert low < 0.08 and high > 0.3
    finally:
        plt.close(fig)


def test_an_empty_evaluations_axis_has_whole_numbers_not_milli(tmp_path):
    """A panel with no finished runs keeps matplotlib's 0-1 axis: no "200m" (milli) ticks there."""
    import matplotlib.pyplot as plt

    from devcomp.report.figures import evaluations_axis

    fig, (ax, bx) = plt.subplots(1, 2)
    try:
        evaluations_axis(ax)
        bx.plot([0, 1500], [0.1, 0.2])
        evaluations_axis(bx)
        fig.canvas.draw()
        empty = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
        assert empty and all(s.isdigit() for s in empty), empty
        assert "1.5k" in [t.get_text() for t in bx.get_xticklabels()]
    finally:
        plt.close(fig)


def test_a_reference_line_is_kept_in_view_and_never_counted_as_clipped():
    import matplotlib.pyplot as plt

    from devcomp.report.figures import set_limits

    fig, (ax, bx, cx) = plt.subplots(1, 3)
    try:
        walkers = np.linspace(0.23, 0.295, 40)  # far above standing still: robust limits fence it out
        ax.set_yscale("log")
        assert set_limits(ax, [walkers], log=True, keep=[0.1111]) is None
        low, high = ax.get_ylim()
        assert low < 0.1111 and high > 0.295
        # nothing drawn but the line: a readable axis around it, every tick label its own
        bx.set_yscale("log")
        assert set_limits(bx, [], log=True, keep=[0.1111]) is None
        low, high = bx.get_ylim()
        assert low < 0.07 and high > 0.2
        fig.canvas.draw()
        labels = [t.get_text() for t in bx.get_yticklabels() if t.get_text()]
        assert len(labels) >= 3 and len(set(labels)) == len(labels), labels
        # a faulted run's 0 cannot be shown on a log axis: said, and counted apart from the low values
        cx.set_yscale("log")
        said = set_limits(cx, [np.r_[np.linspace(0.1, 0.12, 30), 0.0, 0.0]], log=True, keep=[0.1111])
        assert said == "clipped: 2 value(s) below it (2 of them 0 or less: faulted)", said
    finally:
        plt.close(fig)


def test_a_narrow_log_axis_gives_each_tick_its_own_label():
    import matplotlib.pyplot as plt

    from devcomp.report.figures import set_limits

    fig, ax = plt.subplots()
    try:
        ax.set_yscale("log")
        set_limits(ax, [np.full(20, 0.1111)], log=True)  # every run the same: a very narrow axis
        fig.canvas.draw()
        labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
        assert len(labels) >= 2 and len(set(labels)) == len(labels), labels
    finally:
        plt.close(fig)


def test_a_study_at_e3_and_e4_has_its_dc_reverse_panels_and_its_paper_effects(tmp_path):
    """The paper compares its two developmental treatments at E = 2, 3 and 4: a study at E = 3 and 4
    gets the figure with one panel each."""
    import copy

    from devcomp.analysis import Results
    from devcomp.study import Study

    base = synthetic(tmp_path)
    groups = {}
    for e in (3, 4):
        for old, new in (("dc", "dc"), ("random", "reverse-dc")):
            g = copy.deepcopy(base.groups[(study.Variant(old), 2)])
            g.variant, g.envs = study.Variant(new), e
            g.lineages = []  # E = 2's genomes have the wrong sheets here; the figure then draws no drift band
            groups[(study.Variant(new), e)] = g
    s = Study(("dc", "reverse-dc"), (3, 4), base.study.seeds, population=4, generations=20, sim=base.study.sim)
    r = Results(s, tmp_path / "e34", groups, base.states, base.log)
    out = report.write_report(r, tmp_path / "report", resamples=200)
    svg = svg_text(out / "dc-vs-reverse-dc.svg")
    for e in (3, 4):
        assert f"DC against reverse DC, E = {e}: worst environment" in svg
    text = (out / "report.md").read_text()
    assert "![dc-vs-reverse-dc](dc-vs-reverse-dc.png)" in text
    # the power paragraph gives the paper's effects at this study's E, not at E = 2
    from devcomp.analysis import paper_shift

    for e in (3, 4):
        assert f"at E = {e}: DC over control {paper_shift(e, 'dc', 'control'):.2f}, " in text
        assert f"control over random {paper_shift(e, 'control', 'random'):.2f}" in text
    assert "at E = 2" not in text and paper_shift(4, "dc", "control") > 1.5  # the paper's largest gap


def test_tests_text_names_a_complete_separation_instead_of_its_collapsed_interval():
    from devcomp.analysis import TESTS
    from devcomp.report.markdown import tests_text

    separated = dict(E=3, family="paper", a="dc", b="control", n_a=5, n_b=5, median_min_a=0.13, median_min_b=0.08)
    separated.update(U=25.0, p=2 / 252, method="exact", p_bonferroni=3 * 2 / 252, pairs=3)
    separated.update(common_language=1.0, cl_low=1.0, cl_high=1.0, rank_biserial=1.0)
    separated.update(paper_shift=1.18, power_at_paper_effect=0.18)
    partial = {**separated, "U": 7.0, "p": 0.31, "p_bonferroni": 0.93, "common_language": 0.28}
    partial.update(cl_low=0.0, cl_high=0.68, rank_biserial=-0.44, power_at_paper_effect=0.36)
    rows = [[r[c] for c in TESTS.names] for r in (separated, partial)]
    text = tests_text(TESTS.table(rows), {"dc": "DC", "control": "control"})
    assert "1.00 (complete separation)" in text and "[1.00, 1.00]" not in text
    assert "0.28 [0.00, 0.68]" in text
