"""`python -m devcomp.study compare`: studies of the same E and task side by side (another P, G or
simulator), each with the paper's table, the tests and specialisation of its own report, and one
figure of the run champions study by study. Studies of different tasks are refused: their fitness
is on different scales and their baselines differ, so their rows would not compare."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .. import tasks
from ..analysis import Results, Table, collect, fitness_table, specialisation_table, tests_table
from ..runio import atomic_write, output_dir
from .figures import fitness_log, pyplot, save_figure, set_limits
from .markdown import paper_table, tests_text
from .write import rngs


def compare(
    study_dirs: Sequence,
    out,
    resamples: int = 10000,
    seed: int = 0,
    seeds: int | None = None,
    on_problem: Callable[[str], None] | None = None,
    require_finished: bool = False,
) -> Path:
    """Studies of the same E and task side by side (another P, G or simulator): the paper's table and
    the tests of each, every row labelled with its study's settings, and one figure of the run
    champions' worst- and best-environment fitness per variant, study by study. Writes into `out`
    and returns it. A directory is read as `analysis.collect` reads it, with `seeds`, `on_problem`
    and `require_finished`, one after the other; `Results` are taken as they are."""
    if len(study_dirs) < 1:
        raise ValueError("compare needs at least one study directory")
    studies = [d if isinstance(d, Results) else collect(d, seeds, on_problem, require_finished) for d in study_dirs]
    envs = {r.study_dir.name: tuple(r.study.envs) for r in studies}
    if len(set(envs.values())) > 1:
        raise ValueError(
            "the studies have different E, so their rows would not compare: "
            + "; ".join(f"{name}: E = {', '.join(map(str, e))}" for name, e in envs.items())
        )
    on = {r.study_dir.name: r.study.task for r in studies}
    if len(set(on.values())) > 1:
        raise ValueError(
            "the studies are of different tasks, whose fitness and baselines differ, so their rows would not "
            "compare: " + "; ".join(f"{name}: task {task}" for name, task in on.items())
        )
    with output_dir(out) as written:  # a comparison that fails half-way is taken back
        return _write_comparison(studies, studies[0].task, written, resamples, seed)


def _write_comparison(studies: Sequence[Results], task, out: Path, resamples: int, seed: int) -> Path:
    combined: dict[str, Table] = {}
    for r in studies:
        label = [r.study_dir.name, r.study.describe()]
        for name, t in (
            ("table", fitness_table(r, rngs(seed)[0], resamples)),  # the same intervals as its own report
            ("tests", tests_table(r)),
            ("specialisation", specialisation_table(r)),
        ):
            c = combined.setdefault(name, Table(["study", "settings"] + t.columns, []))
            c.rows += [label + row for row in t.rows]
    for name, t in combined.items():
        atomic_write(out / f"{name}.csv", t.csv())
        atomic_write(out / f"{name}.md", t.markdown().encode())
    figure, clipped, log = _compare_figure(studies, out)
    lines = [
        "# Studies side by side" + ("" if task.name == tasks.DEFAULT else f" on task `{task.name}`: {task.label}"),
        "",
        "Each study's run champions (finished runs only), with its population P, control-equivalent "
        "budget G and simulator settings. Median of the worst- (min) and best-environment (max) static "
        f"fitness with 95% percentile-bootstrap intervals ({resamples} resamples, seed {seed}); Mann-Whitney "
        "U on the minimum fitness within a study, exact p, Bonferroni within each family of tests "
        "(the paper's 3 pairs; DC against reverse DC; every other pair), as in each study's report.",
        "",
    ]
    for r in studies:
        labels = {v.name: v.label for v in r.variants}
        rows = [row[2:] for row in combined["table"].rows if row[0] == r.study_dir.name]
        tests = [row[2:] for row in combined["tests"].rows if row[0] == r.study_dir.name]
        forgetting = [row[2:] for row in combined["specialisation"].rows if row[0] == r.study_dir.name]
        finished, total = r.states["finished"], sum(r.states.values())
        lines += [
            f"## `{r.study_dir.name}`: {r.study.describe()}",
            "",
            f"{finished} of {total} runs finished.",
            "",
            paper_table(Table(combined["table"].columns[2:], rows), labels, task.published),
            "",
            tests_text(Table(combined["tests"].columns[2:], tests), labels, task.published),
            "",
            f"Specialists (worst environment below standing still, {r.specialist_line:.4f}) among "
            "the generational champions:",
            "",
            Table(combined["specialisation"].columns[2:], forgetting).markdown(),
            "",
        ]
    lines += [
        f"![run champions]({figure}.png)",
        "",
        "Run champions' worst (left box of each pair) and best environment, study by study, "
        f"{'log scale' if log else 'linear scale (values at or below zero)'}; points "
        f"are runs; dotted: standing still. {f'The axis {clipped}.' if clipped else 'No value was clipped.'}",
        "",
    ]
    atomic_write(out / "report.md", "\n".join(lines).encode())
    return out


def _compare_figure(studies: Sequence[Results], out: Path) -> tuple[str, str | None, bool]:
    """The champions figure; returns its name, what its axis clipped, and whether the axis is a log one."""
    fig, axes = pyplot().subplots(1, len(studies), figsize=(1.5 + 3.2 * len(studies), 4.6), squeeze=False, sharey=True)
    stand_still = studies[0].stand_still
    everything = []
    for ax, r in zip(axes[0], studies):
        ticks, labels = [], []
        for k, v in enumerate(r.variants):
            values = [
                np.concatenate([r.groups[(v, e)].min_fitness for e in r.study.envs]),
                np.concatenate([r.groups[(v, e)].max_fitness for e in r.study.envs]),
            ]
            for j, d in enumerate(values):
                pos = 3 * k + j
                if len(d):
                    box = ax.boxplot(
                        [d],
                        positions=[pos],
                        widths=0.7,
                        patch_artist=True,
                        showfliers=False,
                        medianprops={"color": "black"},
                    )
                    box["boxes"][0].set_facecolor(r.colours[v])
                    box["boxes"][0].set_alpha(0.6 if j == 0 else 0.25)
                    ax.plot(pos + np.linspace(-0.15, 0.15, len(d)), d, "o", ms=3, color=r.colours[v])
                everything.append(d)
            ticks.append(3 * k + 0.5)
            labels.append(f"{v.label}\nworst | best")
        ax.axhline(stand_still, color="0.4", ls=":", lw=1)
        ax.set_xticks(ticks, labels, fontsize=7)
        ax.set_title(f"{r.study_dir.name}\n{r.study.describe()}", fontsize=8)
        ax.grid(alpha=0.3, axis="y")
    # a log axis, as the study report's champions figure: walkers score several times standing still
    log = fitness_log(studies[0].task, [*everything, [stand_still]])
    axes[0, 0].set_ylabel("run champion's static fitness" + (" (log scale)" if log else ""))
    if log:
        axes[0, 0].set_yscale("log")
    clipped = set_limits(axes[0, 0], everything, log, keep=[stand_still])  # its line in view, never "clipped"
    fig.tight_layout()
    save_figure(fig, out, "champions-by-study")
    return "champions-by-study", clipped, log
