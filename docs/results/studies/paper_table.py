"""The two tables of docs/results/paper-table.md, from the reports of the studies behind it.

    python docs/results/studies/paper_table.py [STUDY_DIR ...]   (default: table-e2 table-e34)
    python docs/results/studies/paper_table.py --runs STUDY_DIR   (the per-run tables)

Reads each study's `report/table.csv` and `report/tests.csv` (what `python -m devcomp.study analyze`
writes; run it on each study first) and prints, in Markdown, the cells (a row per E, a column per
treatment: median worst-environment fitness [95% CI], runs, the paper's median) and the tests (per
E: the paper's 3 pairs, then DC against reverse DC on its own), and the numbers by which
paper-table.md reads the paper's two statements about E = 3 and 4 (per E: DC's generalists at the
end, from `report/specialisation.csv`, its median worst environment, and the common-language effect
of DC over reverse DC); last, each evolving treatment's E = 2 runs against its E = 3 and E = 4 runs
(exploratory: Mann-Whitney on the worst environments, from `report/runs.csv`, and Fisher's exact
test on the generalists at the end; random search's runs of one seed are one search scored at each
E, not independent samples, so it gets none); per evolving treatment across E = 2, 3 and 4, the trend
test (Jonckheere-Terpstra, a decline with E) and the shape test (E = 3 above the midpoint of E = 2 and
4, `stats.midpoint_test`), and how often DC's E = 2 against E = 3 test misses under a steady decline;
the difference of DC's CL over reverse DC between E = 2 and each later E with its bootstrap interval;
how often 5 runs a side (the reading fixed before the rows filled), and as many as the rows of E = 3
and 4 now hold, would separate completely if the true CL were E = 2's (a normal shift; 200,000
simulated pairs of samples, seed 0); control against random search at E = 4 with the champions of
generation 148; the shape test's rejection rate under steady declines; and the largest z of the
whole-budget plan's look 1 (n = 8 a side) with and without ties. Powers are of POWER_TRIALS trials,
each with its standard error.

With `--runs`, the per-run tables of paper-table.md instead: each finished run's champion, its
static fitness in every environment (from `champion.npz`; the worst in bold), and whether the report
counts it a specialist (below standing still somewhere, from `report/runs.csv`).
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np
from scipy.stats import fisher_exact, norm

from devcomp import runio, stats
from devcomp.report.markdown import common_language_text
from devcomp.study import plan as plan_mod

HERE = Path(__file__).resolve().parent
#: Monte-Carlo trials of each power: a standard error of at most 0.0016, good to two decimals
POWER_TRIALS = 100_000
#: the generation before control's last at E = 4 (its median changed at the last one)
BEFORE_LAST = 148
TREATMENTS = ("random", "control", "dc", "reverse-dc")
LABEL = {"random": "random", "control": "control", "dc": "DC", "reverse-dc": "reverse DC"}


def rows(study: Path, name: str) -> list[dict]:
    with open(study / "report" / name) as f:
        return list(csv.DictReader(f))


def cell(r: dict | None) -> str:
    if r is None:
        return "queued"
    paper = f" (paper {float(r['paper_median_min']):.4f})" if r["paper_median_min"] else ""
    n = int(r["runs"])
    if n == 0:
        return "no run finished" + paper
    if n == 1:
        return f"{float(r['median_min']):.4f}, 1 run" + paper
    low, high = float(r["min_ci_low"]), float(r["min_ci_high"])
    return f"{float(r['median_min']):.4f} [{low:.4f}, {high:.4f}], {n} runs" + paper


def cl_text(r: dict) -> str:
    return common_language_text(float(r["common_language"]), float(r["cl_low"]), float(r["cl_high"]))


def power_text(shift: float, n_a: int, n_b: int, level: float) -> str:
    """Power of the exact two-sided Mann-Whitney test at `level` to see a normal shift of `shift` sd,
    POWER_TRIALS trials (seed 0), with its Monte-Carlo standard error."""
    p = stats.power(shift, n_a, level, np.random.default_rng(0), POWER_TRIALS, n_b=n_b)
    return f"{p:.2f} (SE {stats.power_standard_error(p, POWER_TRIALS):.4f})"


def test_row(r: dict) -> str:
    if r["paper_shift"]:
        level = 0.05 / 3 if r["family"] == "paper" else 0.05
        power = power_text(float(r["paper_shift"]), int(r["n_a"]), int(r["n_b"]), level)
    else:
        power = "-"
    shift = f"{float(r['paper_shift']):.2f} sd" if r["paper_shift"] else "none in the paper"
    corrected = float(r["p_bonferroni"])
    bonferroni = f"{corrected:.4f}" if corrected >= 0.05 else f"**{corrected:.4f}**"
    bonferroni = bonferroni if r["family"] == "paper" else "(its own test)"
    cl = cl_text(r)
    return (
        f"| {r['E']} | {LABEL[r['a']]} vs {LABEL[r['b']]} | {r['n_a']}, {r['n_b']} | {float(r['U']):g} | "
        f"{float(r['p']):.4f} ({r['method']}) | {bonferroni} | {cl} | {shift} | {power} |"
    )


def main(studies: list[Path]) -> None:
    cells: dict[tuple[int, str], dict] = {}
    tests: list[dict] = []
    specialisation: dict[tuple[int, str], dict] = {}
    worst: dict[tuple[int, str], list[float]] = {}
    for study in studies:
        for r in rows(study, "runs.csv"):
            worst.setdefault((int(r["E"]), r["treatment"]), []).append(float(r["champion_min"]))
        for r in rows(study, "table.csv"):
            if r["treatment"] in TREATMENTS:
                cells[(int(r["E"]), r["treatment"])] = r
        tests += [r for r in rows(study, "tests.csv") if r["family"] in ("paper", "dc-reverse")]
        specialisation.update({(int(r["E"]), r["treatment"]): r for r in rows(study, "specialisation.csv")})
    print("| E | " + " | ".join(LABEL[t] for t in TREATMENTS) + " |")
    print("|---" * (len(TREATMENTS) + 1) + "|")
    for e in sorted({e for e, _ in cells}):
        print(f"| {e} | " + " | ".join(cell(cells.get((e, t))) for t in TREATMENTS) + " |")
    print()
    print("| E | pair | n | U | p (method) | Bonferroni (3) | CL [95% CI] | the paper's effect | power |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in sorted(tests, key=lambda r: (int(r["E"]), r["family"] != "paper")):
        print(test_row(r))
    print()
    print("| E | DC's generalists at the end | DC's median worst environment | CL of DC over reverse DC [95% CI] |")
    print("|---|---|---|---|")
    reverse = {int(r["E"]): r for r in tests if r["family"] == "dc-reverse"}
    for e in sorted({e for e, t in cells if t == "dc"}):
        dc, gap = specialisation.get((e, "dc")), reverse.get(e)
        generalists = "-" if dc is None else f"{int(dc['runs']) - int(dc['specialists_at_end'])} of {dc['runs']}"
        cl = "-" if gap is None else cl_text(gap)
        print(f"| {e} | {generalists} | {float(cells[(e, 'dc')]['median_min']):.4f} | {cl} |")

    print()
    print("| treatment | E = 2 against | U | p (method) | generalists at the end | Fisher p |")
    print("|---|---|---|---|---|---|")
    for t in ("control", "dc", "reverse-dc"):
        for e in (3, 4):
            if (2, t) in specialisation and (e, t) in specialisation and len(worst.get((e, t), [])) >= 2:
                print(between_e(t, e, worst, specialisation))
    print()
    print("| treatment | trend: Jonckheere-Terpstra, decline with E | shape: E = 3 above the midpoint of E = 2 and 4 |")
    print("|---|---|---|")
    for t in ("control", "dc", "reverse-dc"):
        if all(len(worst.get((e, t), [])) >= 2 for e in (2, 3, 4)):
            trend = stats.jonckheere([worst[(e, t)] for e in (2, 3, 4)])
            shape = stats.midpoint_test(*(worst[(e, t)] for e in (2, 3, 4)))
            print(
                f"| {LABEL[t]} | J = {trend.statistic:g}, one-sided p = {trend.p:.4f} ({trend.method}) | "
                f"T = {shape.statistic:.2f}, one-sided p = {shape.p:.4f} ({shape.method}) |"
            )
    if all(len(worst.get((e, "dc"), [])) >= 2 for e in (2, 3, 4)):
        a, b = worst[(2, "dc")], worst[(4, "dc")]
        step = stats.normal_shift(stats.compare("a", "b", a, b).common_language) / 2
        n = min(len(worst[(2, "dc")]), len(worst[(3, "dc")]))
        p = stats.power(step, n, 0.05, np.random.default_rng(0), POWER_TRIALS)
        print(
            f"\nUnder a steady decline of half DC's E = 2 to E = 4 shift a step ({step:.2f} sd), the two-sided "
            f"E = 2 against E = 3 test at 0.05 with {n} a side is not significant with chance {1 - p:.2f} "
            f"(SE {stats.power_standard_error(p, POWER_TRIALS):.4f}, {POWER_TRIALS:,} trials)."
        )
    gaps = {e: (worst[(e, "dc")], worst[(e, "reverse-dc")]) for e in (2, 3, 4) if (e, "reverse-dc") in worst}
    if 2 in gaps and len(gaps) > 1:
        print()
        print("| CL of DC over reverse DC | difference [95% bootstrap CI] |")
        print("|---|---|")
        for e in sorted(gaps):
            if e > 2:
                d = stats.common_language_difference(*gaps[2], *gaps[e], np.random.default_rng(0), 10_000)
                print(f"| CL(E = 2) - CL(E = {e}) | {d.value:.2f} [{d.low:.2f}, {d.high:.2f}] |")
    if 2 in reverse:
        cl = float(reverse[2]["common_language"])
        # 5 a side is the reading fixed before the rows filled; the rest are the runs the rows now hold
        sides = {5} | {min(int(r["n_a"]), int(r["n_b"])) for e, r in reverse.items() if e > 2}
        for n in sorted(sides):
            u = separation(cl, n)
            print(
                f"\nIf the true CL of DC over reverse DC were E = 2's {cl:.2f}, {n} runs a side give U = {n * n} "
                f"(complete separation) with chance {np.mean(u == n * n):.3f} and U >= {n * n - 1} with "
                f"{np.mean(u >= n * n - 1):.3f}."
            )


def before_last(study: Path, e: int = 4) -> None:
    """Control against random search at E = `e` with each run's champion at generation BEFORE_LAST
    (generations.csv), Bonferroni over the paper's 3 pairs: how much the test rests on the last one."""
    at = {}
    for t in ("control", "random"):
        at[t] = [
            float(runio.read_table(d)["fitness_min"][BEFORE_LAST])
            for d in sorted((study / "runs").glob(f"{t}-E{e}-seed*"))
        ]
    m = stats.mann_whitney(at["control"], at["random"])
    print(
        f"\nControl against random search at E = {e} with the generation-{BEFORE_LAST} champions: U = {m.u:g}, "
        f"p = {m.p:.4f} ({m.method}), Bonferroni (3) {min(1.0, 3 * m.p):.4f}; control's median "
        f"{np.median(at['control']):.4f}."
    )


def look_one_with_ties(n: int = 8) -> None:
    """The largest z of the plan's tie-corrected statistic at n a side: every DC run above every
    control run, with k control runs tied (faulted to one score), and with both arms all tied."""
    dc = np.arange(n) + 100.0
    print(
        f"\nz at {n} a side with every DC run above every control run: {plan_mod.z_score(dc, np.arange(n)):.3f}", end=""
    )
    for k in (2, 4, 6, 7, 8):
        control = np.concatenate([np.zeros(k), np.arange(1, n - k + 1)])
        print(f"; {k} control runs tied, {plan_mod.z_score(dc, control):.3f}", end="")
    print(f"; both arms' {n} runs tied within each, {plan_mod.z_score(np.ones(n), np.zeros(n)):.3f}.")


def shape_size(n: int = 10, trials: int = 2000) -> None:
    """How often the shape test rejects at 0.05 under a steady decline (normal samples of n, shifted
    by `step` sd from one E to the next): its size where its null is a slope, not three equal samples."""
    rng = np.random.default_rng(0)
    sizes = []
    for step in (0.5, 0.75, 1.0):
        samples = rng.standard_normal((trials, 3, n)) - step * np.arange(3)[:, None]
        rejected = np.mean([stats.midpoint_test(*s).p < 0.05 for s in samples])
        sizes.append(f"{rejected:.3f} at {step} sd a step")
    print(
        f"\nThe shape test under a steady decline ({trials:,} trials of {n} a side): rejects at 0.05 "
        + ", ".join(sizes)
        + "."
    )


def separation(cl: float, n: int, samples: int = 200_000) -> np.ndarray:
    """Mann-Whitney's U of `samples` pairs of n-run samples whose normal shift gives CL `cl`."""
    rng = np.random.default_rng(0)
    a = rng.normal(np.sqrt(2) * norm.ppf(cl), 1, (samples, n))
    b = rng.normal(0, 1, (samples, n))
    return (a[:, :, None] > b[:, None, :]).sum(axis=(1, 2))


def between_e(t: str, e: int, worst: dict, specialisation: dict) -> str:
    """Treatment `t`'s E = 2 runs against its E = `e` runs, one exploratory table row."""
    m = stats.mann_whitney(worst[(2, t)], worst[(e, t)])
    ends = [specialisation[(k, t)] for k in (2, e)]
    table = [[int(r["runs"]) - int(r["specialists_at_end"]), int(r["specialists_at_end"])] for r in ends]
    shares = ", ".join(f"{g} of {g + s}" for g, s in table)
    return f"| {LABEL[t]} | E = {e} | {m.u:g} | {m.p:.4f} ({m.method}) | {shares} | {fisher_exact(table).pvalue:.3f} |"


def runs(study: Path) -> None:
    print("| run | fitness per environment | worst | a specialist? |")
    print("|---|---|---|---|")
    for r in rows(study, "runs.csv"):
        name = f"{r['treatment']}-E{r['E']}-seed{r['seed']}"
        fitness = runio.read_champion(study / "runs" / name).env_fitness
        shown = " / ".join(f"**{f:.4f}**" if f == min(fitness) else f"{f:.4f}" for f in fitness)
        specialist = "yes" if r["specialist_at_end"] == "True" else "no"
        print(
            f"| {LABEL[r['treatment']]}, E = {r['E']}, seed {r['seed']} | {shown} | {min(fitness):.4f} | {specialist} |"
        )


if __name__ == "__main__":
    if sys.argv[1:2] == ["--runs"] and len(sys.argv) == 3:
        runs(Path(sys.argv[2]))
    else:
        studies = [Path(a) for a in sys.argv[1:]] or [HERE / "table-e2", HERE / "table-e34"]
        main(studies)
        if any(s.name == "table-e34" for s in studies):
            before_last(next(s for s in studies if s.name == "table-e34"))
        shape_size()
        look_one_with_ties()
