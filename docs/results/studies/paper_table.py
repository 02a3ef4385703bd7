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
E, not independent samples, so it gets none); and how often 5 runs a side (the reading fixed before
the rows filled), and as many as the rows of E = 3 and 4 now hold, would separate completely if the
true CL were E = 2's (a normal shift; 200,000 simulated pairs of samples, seed 0).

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

import devcomp
from devcomp import stats
from devcomp.report.markdown import common_language_text

HERE = Path(__file__).resolve().parent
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


def test_row(r: dict) -> str:
    power = f"{float(r['power_at_paper_effect']):.2f}" if r["power_at_paper_effect"] else "-"
    shift = f"{float(r['paper_shift']):.2f} sd" if r["paper_shift"] else "none in the paper"
    bonferroni = f"{float(r['p_bonferroni']):.4f}" if r["family"] == "paper" else "(its own test)"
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
        fitness = devcomp.load_champion(study / "runs" / name).env_fitness
        shown = " / ".join(f"**{f:.4f}**" if f == min(fitness) else f"{f:.4f}" for f in fitness)
        specialist = "yes" if r["specialist_at_end"] == "True" else "no"
        print(
            f"| {LABEL[r['treatment']]}, E = {r['E']}, seed {r['seed']} | {shown} | {min(fitness):.4f} | {specialist} |"
        )


if __name__ == "__main__":
    if sys.argv[1:2] == ["--runs"] and len(sys.argv) == 3:
        runs(Path(sys.argv[2]))
    else:
        main([Path(a) for a in sys.argv[1:]] or [HERE / "table-e2", HERE / "table-e34"])
