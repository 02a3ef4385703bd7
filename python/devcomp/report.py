"""`python -m devcomp.study analyze` and `compare`: a study's tables (devcomp.analysis) drawn as the
paper's figures and written up as report.md.

    report.analyze("studies/repro-e2")   # writes studies/repro-e2/report/

Colours, labels and order come from the treatment registry; see docs/study.md.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from . import analysis, replay, stats, viz
from .analysis import (
    PAPER_CLAIM,
    PAPER_MAX,
    PAPER_MIN,
    Group,
    Results,
    Table,
    _missing,
    _number,
    _p,
    collect,
    cost_table,
    faults_table,
    fitness_table,
    neutral_compression,
    runs_table,
    specialisation_table,
    stand_still_fitness,
    tests_table,
)
from .runio import atomic_write
from .sim import SimConfig
from .study import model
from .study.model import Cell, Variant
from .treatments import make_treatment

# the analysis names report offered before the split, still reachable here
__all__ = [
    "PAPER_CLAIM",
    "PAPER_MAX",
    "PAPER_MIN",
    "Figures",
    "Group",
    "Results",
    "Table",
    "analyze",
    "collect",
    "compare",
    "save_figure",
    "stand_still_fitness",
    "write_report",
]

CURVE_POINTS = 300  # per curve: enough for the eye, and it bounds the bootstrap's cost

# ---------------------------------------------------------------- figures


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")  # files only, never a display
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, out: Path, name: str) -> list[str]:
    """`out/name.png` and `.svg`, byte-reproducible; closes the figure. Returns the file names."""
    plt = _pyplot()
    files = []
    for ext in ("png", "svg"):
        path = out / f"{name}.{ext}"
        buffer = io.BytesIO()
        # fixed metadata: the same study gives the same files
        metadata = {"Software": None} if ext == "png" else {"Date": None, "Creator": None}
        # fixed SVG ids rather than random ones; text as text, so an SVG can be searched
        with plt.rc_context({"svg.hashsalt": "devcomp", "svg.fonttype": "none"}):
            fig.savefig(buffer, format=ext, dpi=120, metadata=metadata)
        atomic_write(path, buffer.getvalue())
        files.append(path.name)
    plt.close(fig)
    return files


def _thin(n: int) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, min(n, CURVE_POINTS)).round().astype(int))


class Figures:
    """Draws into `out`; every clipped axis is recorded in `notes` (and written on the panel)."""

    def __init__(self, results: Results, out: Path, rng: np.random.Generator, resamples: int):
        self.results, self.out, self.rng, self.resamples = results, out, rng, resamples
        self.plt = _pyplot()
        self.notes: list[str] = []
        self.files: list[str] = []
        self.stand_still = stand_still_fitness(results.study.sim, max(results.study.envs))

    def save(self, fig, name: str) -> None:
        self.files += save_figure(fig, self.out, name)

    def _limits(self, ax, values, where: str, log: bool = True) -> None:
        clipped = _set_limits(ax, values, log)
        if clipped:
            self.notes.append(f"{where}: {clipped}")

    def _curves(self, ax, groups, column: str, statistic: str = "median") -> list:
        """One line and band per group over the evaluation budget; returns every value drawn."""
        drawn = []
        for g in groups:
            if g.runs == 0:
                continue
            x = g.tables[0]["evaluations"].astype(float)
            keep = _thin(len(x))
            b = stats.band(g.column(column)[:, keep], self.rng, statistic, min(self.resamples, 2000))
            colour = self.results.colours[g.variant]
            ax.plot(x[keep], b.centre, color=colour, lw=1.5, label=f"{g.variant.label} (n={g.runs})")
            ax.fill_between(x[keep], b.low, b.high, color=colour, alpha=0.2, lw=0)
            drawn += [b.centre, b.low, b.high]
        if not drawn:
            ax.text(0.5, 0.5, "no finished runs yet", transform=ax.transAxes, ha="center", color="0.4")
        return [np.concatenate(drawn)] if drawn else []

    def fitness(self) -> str:
        r = self.results
        envs = r.study.envs
        fig, axes = self.plt.subplots(2, len(envs), figsize=(1.5 + 4.6 * len(envs), 7.5), squeeze=False, sharex="col")
        for j, e in enumerate(envs):
            groups = [r.groups[(v, e)] for v in r.variants]
            for i, (column, what) in enumerate((("fitness_max", "best"), ("fitness_min", "worst"))):
                ax = axes[i, j]
                drawn = self._curves(ax, groups, column)
                ax.set_yscale("log")
                ax.axhline(self.stand_still, color="0.4", ls=":", lw=1, label="standing still")
                self._limits(ax, drawn + [[self.stand_still]], f"fitness figure, E={e}, {what} environment")
                ax.set_title(f"E = {e}: {what} environment")
                ax.set_ylabel(f"{'max' if i == 0 else 'min'} fitness (static), median, 95% CI")
                ax.grid(alpha=0.3, which="both")
                if i == 1:
                    ax.set_xlabel("evaluations (nominal simulations)")
                ax.legend(fontsize=8, loc="upper left")
        fig.suptitle("Generational champions' static fitness (median over runs, 95% CI)")
        fig.tight_layout()
        self.save(fig, "fitness")
        return "fitness"

    def compression(self) -> str | None:
        r = self.results
        developmental = [v for v in r.variants if make_treatment(v.treatment, 1).developmental]
        if not developmental:
            return None
        envs = r.study.envs
        fig, axes = self.plt.subplots(1, len(envs), figsize=(1.5 + 4.6 * len(envs), 4.2), squeeze=False)
        for j, e in enumerate(envs):
            ax = axes[0, j]
            groups = [r.groups[(v, e)] for v in developmental]
            drawn = self._curves(ax, groups, "compression", "mean")
            for g in groups:
                if g.runs:  # the reference: the same operator, no selection, generation g's champion g mutations
                    x = g.tables[0]["evaluations"].astype(float)
                    neutral = neutral_compression(g.variant.treatment, e, len(x) - 1, g.variant.mutation)
                    ax.plot(
                        x,
                        neutral,
                        color=r.colours[g.variant],
                        lw=1,
                        ls="--",
                        label=f"{g.variant.label}: mutation alone, no selection",
                    )
                    drawn.append(neutral)
            self._limits(ax, drawn, f"compression figure, E={e}", log=False)
            ax.set_title(f"E = {e}")
            ax.set_xlabel("evaluations (nominal simulations)")
            ax.set_ylabel("distance base to targets, mean, 95% CI")
            ax.grid(alpha=0.3)
            if drawn:
                ax.legend(fontsize=8)
        fig.suptitle("Compression of the generational champion (mean over runs, 95% CI)")
        fig.tight_layout()
        self.save(fig, "compression")
        return "compression"

    def dc_vs_reverse(self) -> str | None:
        r = self.results
        # the paper's own comparison of its two developmental treatments
        dc, reverse = Variant("dc"), Variant("reverse-dc")
        if not {dc, reverse} <= set(r.variants) or 2 not in r.study.envs:
            return None
        fig, ax = self.plt.subplots(figsize=(6, 4.2))
        drawn = self._curves(ax, [r.groups[(dc, 2)], r.groups[(reverse, 2)]], "fitness_min")
        ax.set_yscale("log")
        ax.axhline(self.stand_still, color="0.4", ls=":", lw=1, label="standing still")
        self._limits(ax, drawn + [[self.stand_still]], "DC vs reverse DC figure")
        ax.set_title("DC against reverse DC, E = 2: worst environment")
        ax.set_xlabel("evaluations (nominal simulations)")
        ax.set_ylabel("min fitness (static), median, 95% CI")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
        fig.tight_layout()
        self.save(fig, "dc-vs-reverse-dc")
        return "dc-vs-reverse-dc"

    def best_runs(self) -> list[tuple[str, str, int, int]]:
        """Each treatment's best run at each E (highest worst-environment fitness of its champion),
        replayed from its run directory (checked against what the run recorded) and drawn top down.
        Returns (figure name, treatment, E, seed) of each."""
        drawn = []
        for (v, e), g in self.results.groups.items():
            if not g.runs:
                continue
            best = int(np.argmax([f.min() for f in g.champion_fitness]))
            seed = g.seeds[best]
            run_dir = model.run_dir(self.results.study_dir, Cell(v.treatment, e, seed, v.selection, v.mutation))
            if not run_dir.is_dir():
                continue  # results assembled in memory: nothing to replay
            replayed = replay.replay_champion(replay.run_champion(run_dir))
            fig = viz.trajectory_plot(
                [r.evaluation for r in replayed],
                labels=[f"{r.env_name}, {r.label}" for r in replayed],
                title=f"{v.label}, E = {e}: the best run's champion (seed {seed}), torso paths, top down",
            )
            name = f"best-{v.name}-E{e}"
            self.save(fig, name)
            drawn.append((name, v.name, e, seed))
        return drawn

    def champions(self) -> str:
        r = self.results
        envs = r.study.envs
        width = 1.0 + sum(1.2 + 0.45 * len(r.variants) * (e + 1) for e in envs)
        fig, axes = self.plt.subplots(
            1, len(envs), figsize=(width, 4.4), squeeze=False, gridspec_kw={"width_ratios": [e + 1 for e in envs]}
        )
        for j, e in enumerate(envs):
            ax = axes[0, j]
            data, positions, colours, ticks, labels = [], [], [], [], []
            for k, v in enumerate(r.variants):
                g = r.groups[(v, e)]
                for i, name in enumerate(g.env_names):
                    pos = k * (e + 1) + i
                    values = np.array([f[i] for f in g.champion_fitness])
                    data.append(values)
                    positions.append(pos)
                    colours.append(r.colours[v])
                    ticks.append(pos)
                    labels.append(f"{v.label}\n{name}" if i == 0 else name)
            # boxes of the positive values (a log axis); every run is also drawn as a point
            boxed = [(d[d > 0], pos, c) for d, pos, c in zip(data, positions, colours) if np.any(d > 0)]
            if boxed:
                box = ax.boxplot(
                    [b[0] for b in boxed],
                    positions=[b[1] for b in boxed],
                    widths=0.7,
                    patch_artist=True,
                    showfliers=False,
                    medianprops={"color": "black"},
                )
                for patch, (_, _, c) in zip(box["boxes"], boxed):
                    patch.set_facecolor(c)
                    patch.set_alpha(0.35)
            for d, pos, c in zip(data, positions, colours):
                jitter = np.linspace(-0.18, 0.18, len(d)) if len(d) > 1 else np.zeros(len(d))
                ax.plot(pos + jitter, d, "o", ms=3, color=c, alpha=0.8)
            ax.set_yscale("log")
            ax.axhline(self.stand_still, color="0.4", ls=":", lw=1)
            self._limits(ax, data, f"champion boxplots, E={e}")
            ax.set_xticks(ticks, labels, fontsize=7)
            ax.set_title(f"E = {e}: run champions per environment")
            ax.set_ylabel("static fitness (log)")
            ax.grid(alpha=0.3, axis="y", which="both")
        fig.tight_layout()
        self.save(fig, "champions")
        return "champions"

    def specialisation(self) -> str:
        """Every run's generational champion, worst and best environment, over the budget: when a run
        forgets, and whether it stays that way (the medians of the fitness figure hide both)."""
        r = self.results
        envs, variants = r.study.envs, r.variants
        fig, axes = self.plt.subplots(
            len(envs),
            len(variants),
            figsize=(1.0 + 3.6 * len(variants), 0.6 + 3.4 * len(envs)),
            squeeze=False,
            sharey=True,
        )
        everything: list = [[self.stand_still]]
        for i, e in enumerate(envs):
            for j, v in enumerate(variants):
                ax, g = axes[i, j], r.groups[(v, e)]
                colour = r.colours[v]
                for tab in g.tables:
                    x = tab["evaluations"].astype(float)
                    ax.plot(x, tab["fitness_max"], color=colour, lw=0.7, alpha=0.35, ls="--")
                    specialist = tab["fitness_min"][-1] < self.stand_still
                    ax.plot(x, tab["fitness_min"], color=colour, lw=1.4 if specialist else 0.8, alpha=0.9)
                    everything += [tab["fitness_min"], tab["fitness_max"]]
                if not g.runs:
                    ax.text(0.5, 0.5, "no finished runs yet", transform=ax.transAxes, ha="center", color="0.4")
                ax.axhline(self.stand_still, color="0.4", ls=":", lw=1)
                ax.set_yscale("log")
                ax.set_title(f"{v.label}, E = {e} (n={g.runs})", fontsize=9)
                ax.grid(alpha=0.3, which="both")
                if i == len(envs) - 1:
                    ax.set_xlabel("evaluations (nominal simulations)")
                if j == 0:
                    ax.set_ylabel("champion's static fitness")
        self._limits(axes[0, 0], everything, "specialisation figure")  # the y axis is shared
        fig.suptitle(
            "Every run's generational champion: worst environment (solid; thick if a specialist at "
            "the end), best (dashed)",
            fontsize=10,
        )
        fig.tight_layout()
        self.save(fig, "specialisation")
        return "specialisation"


def _set_limits(ax, values, log: bool = True) -> str | None:
    """Robust y limits for `ax`; what they leave out is written on the axis and returned."""
    values = np.concatenate([np.ravel(np.asarray(v, float)) for v in values]) if len(values) else np.array([])
    lim = stats.robust_limits(values, log=log)
    if math.isnan(lim.low):
        return None
    ax.set_ylim(lim.low, lim.high)
    if log:
        _plain_log_ticks(ax)
    said = []
    if lim.above:
        said.append(f"{lim.above} value(s) above the axis (largest {lim.largest:.3g})")
    if lim.below:
        said.append(f"{lim.below} value(s) below it" + (" (incl. faulted, scored 0)" if log else ""))
    if not said:
        return None
    text = "clipped: " + "; ".join(said)
    ax.text(0.01, 0.01, text, transform=ax.transAxes, fontsize=7, va="bottom", color="0.3")
    return text


def _plain_log_ticks(ax) -> None:
    """Fitness often spans less than a decade, where a log axis gets one tick or none:
    put evenly spaced plain ticks (0.105, not 1.05 x 10^-1) on such a narrow log axis."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, MaxNLocator, NullLocator

    plain = FuncFormatter(lambda v, _: f"{v:.3g}")
    low, high = ax.get_ylim()
    if high / low < 20:
        ticks = _log_ticks(low, high)
        # a very narrow axis is nearly linear: plain evenly spaced ticks suit it
        ax.yaxis.set_major_locator(FixedLocator(ticks) if len(ticks) >= 3 else MaxNLocator(7))
        ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_major_formatter(plain)


def _log_ticks(low: float, high: float, most: int = 8) -> list[float]:
    """Round values between low and high, evenly spread on a log scale (a linear spread would leave
    the low end, where worst-environment fitness lives, without a tick)."""
    mantissas = (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8)
    decades = range(math.floor(math.log10(low)) - 1, math.ceil(math.log10(high)) + 1)
    candidates = [round(m * 10.0**d, 12) for d in decades for m in mantissas if low <= m * 10.0**d <= high]
    if len(candidates) <= most:
        return candidates
    # pick those nearest to `most` evenly log-spaced points
    targets = np.geomspace(candidates[0], candidates[-1], most)
    logs = np.log(candidates)
    return sorted({candidates[int(np.argmin(abs(logs - np.log(t))))] for t in targets})


# ---------------------------------------------------------------- the report


def analyze(study_dir, out=None, resamples: int = 10000, seed: int = 0) -> Path:
    """Write the report of the study in `study_dir` into `out` (default STUDY_DIR/report)."""
    out = Path(out) if out is not None else Path(study_dir) / model.REPORT
    return write_report(collect(study_dir), out, resamples, seed)


def _rngs(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The bootstrap streams of one study's report: its table's, and its figures'."""
    table, figures = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(table), np.random.default_rng(figures)


def write_report(results: Results, out: Path, resamples: int = 10000, seed: int = 0) -> Path:
    """Tables, figures and report.md of `results` into `out`; the same results give the same bytes."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    # one stream per purpose, so adding a figure does not move the table's intervals
    table_rng, figure_rng = _rngs(seed)
    figures = Figures(results, out, figure_rng, resamples)
    tables = {
        "table": fitness_table(results, table_rng, resamples),
        "tests": tests_table(results),
        "specialisation": specialisation_table(results, figures.stand_still),
        "runs": runs_table(results, figures.stand_still),
        "faults": faults_table(results),
    }
    cost, cost_summary = cost_table(results)
    tables["cost"] = cost
    for name, t in tables.items():
        atomic_write(out / f"{name}.csv", t.csv())
        atomic_write(out / f"{name}.md", t.markdown().encode())
    drawn = [
        figures.fitness(),
        figures.specialisation(),
        figures.compression(),
        figures.dc_vs_reverse(),
        figures.champions(),
    ]
    text = report_markdown(
        results, tables, cost_summary, [d for d in drawn if d], figures, resamples, seed, figures.best_runs()
    )
    atomic_write(out / "report.md", text.encode())
    return out


def report_markdown(
    results: Results,
    tables: dict[str, Table],
    cost: dict,
    figures: Sequence[str],
    drawn: Figures,
    resamples: int,
    seed: int,
    best_runs: Sequence[tuple[str, str, int, int]] = (),
) -> str:
    s = results.study
    paper = model.PRESETS["paper"]
    labels = {v.name: v.label for v in results.variants}
    total = sum(results.states.values())
    lines = [f"# Study report: `{results.study_dir.name}`", ""]
    lines += [
        "## Settings",
        "",
        f"- Treatments: {', '.join(v.label for v in results.variants)}; E = "
        f"{', '.join(map(str, s.envs))}; seeds {min(s.seeds)}..{max(s.seeds)} ({len(s.seeds)} per cell).",
        f"- Population P = {s.population}, control-equivalent budget G = {s.generations} generations "
        f"({_generations_text(results)}); every run spends G x P x E nominal simulations.",
        f"- Simulations of {s.sim.steps} steps"
        + (" (the published robot)." if s.sim == SimConfig() else f"; simulator settings {s.sim.to_dict()}."),
        f"- The paper: P = {paper.population}, G = {paper.generations}, {paper.seeds} runs per cell. This "
        f"study's budget per run is {s.population * s.generations / (paper.population * paper.generations):.2%}"
        f" of the paper's.",
        f"- Runs: **{results.states['finished']} of {total} finished** ({results.states['partial']} partial, "
        f"{results.states['new']} not started). Only finished runs are analysed.",
        "",
    ]
    if results.problems:
        lines += ["Runs that could not be read (counted as partial):", ""]
        lines += [f"- {p}" for p in results.problems] + [""]
    lines += [
        "## The paper's table: run champions' minimum (and maximum) fitness",
        "",
        "Median over runs of the run champion's non-developmental fitness in its worst environment, with a "
        f"95% percentile-bootstrap interval ({resamples} resamples, seed {seed}); `std` is the standard "
        "deviation over runs, what the paper's +/- appears to be. The paper's value is beside ours. A robot "
        f"that stands still scores {drawn.stand_still:.4f} here.",
        "",
    ]
    lines += [_paper_table(tables["table"], labels), ""]
    lines += ["Full table with the maximum: [table.csv](table.csv), [table.md](table.md).", ""]
    lines += [
        "## Mann-Whitney U on the run champions' minimum fitness",
        "",
        "Two-sided, every pair of treatments at each E, Bonferroni-corrected over the pairs at that E. "
        "Common-language effect size CL = U / (n_a n_b), the chance that a run of `a` beats one of `b` "
        f"(ties count half); rank-biserial r = 2 CL - 1. The paper: {PAPER_CLAIM}. `power`: the chance "
        "that the test, at its sample sizes and Bonferroni level, finds an effect as large as the paper's DC "
        "over control (normal samples shifted by the paper's difference over its pooled spread, 1.03 at "
        f"E = 2; {analysis.POWER_TRIALS} Monte-Carlo trials): below 0.8, a non-significant result says little.",
        "",
    ]
    lines += [_tests_text(tables["tests"], labels), ""]
    lines += [
        "## When champions forget",
        "",
        "A generational champion is a *specialist* when its worst-environment static fitness is below "
        f"standing still ({drawn.stand_still:.4f}): it does worse in some world than not moving at all. Per "
        "treatment: runs whose champion is one at the end, runs whose champion ever was one, runs that were "
        "and are no longer (`recovered`), the median first generation of those that were (the treatment's "
        "own generations), the median share of a run's generations spent as one, and the median lowest "
        "worst-environment fitness a champion reached. See the `specialisation` figure for every run, and "
        "[runs.md](runs.md) ([CSV](runs.csv)) for its numbers: per run, the generation-0 and final champions' "
        "worst and best environment, the lowest worst environment and its generation, the generations spent "
        "as a specialist, and the compression at the start and the end.",
        "",
        tables["specialisation"].markdown(),
        "",
    ]
    lines += [
        "## Faults",
        "",
        "Simulations the core stopped because a body left the arena or went "
        "non-finite; each scores 0 (docs/simulation.md). Evaluations count reused results too.",
        "",
        tables["faults"].markdown(),
        "",
    ]
    lines += ["## Figures", ""]
    captions = {
        "fitness": "Median max (top) and min (bottom) static fitness of the generational champions, "
        "95% bootstrap bands, over the nominal-simulation budget; dotted: standing still.",
        "compression": "Compression: the champion's mean distance between base and targets (DC: W0 "
        "to each We; reverse DC: each Be to T), mean over runs with a 95% band.",
        "dc-vs-reverse-dc": "DC against reverse DC at E = 2: median min fitness with 95% bands.",
        "champions": "Run champions' static fitness in each environment, log scale; points are runs.",
        "specialisation": "Every run's generational champion over the budget: worst environment solid (thick "
        "for a run that ends as a specialist), best environment dashed; dotted: standing still.",
    }
    for name in figures:
        lines += [f"![{name}]({name}.png)", "", captions[name] + f" ([SVG]({name}.svg))", ""]
    if "dc-vs-reverse-dc" not in figures:
        lines += ["(No DC against reverse DC figure: the study lacks reverse DC or E = 2.)", ""]
    if drawn.notes:
        lines += (
            [
                "Axes are set from the data robustly, so that one blown-up run cannot flatten a panel; "
                "what was clipped:",
                "",
            ]
            + [f"- {n}" for n in drawn.notes]
            + [""]
        )
    else:
        lines += ["No axis was clipped: every median and band is inside its panel.", ""]
    if best_runs:
        lines += [
            "## What the best runs do",
            "",
            "Per treatment and E, the run whose champion has the highest worst-environment fitness, "
            "re-simulated from its run directory (every fitness equal to the recorded one) and drawn top "
            "down: static simulations solid, developing ones dashed. `python -m devcomp.replay RUN_DIR` "
            "draws any run, with time series and an animation.",
            "",
        ]
        for name, t, e, seed in best_runs:
            lines += [f"![{labels[t]}, E = {e}, seed {seed}]({name}.png)", ""]
    lines += [
        "## Cost",
        "",
        f"Measured over this study's run log: {cost['measured_simulations']:,} simulations in "
        f"{cost['measured_core_seconds'] / 3600:.2f} core-hours, "
        f"{cost['overall_core_ms_per_simulation']:.1f} ms per {SimConfig().steps}-step simulation on one core. "
        f"At the measured shares of simulations actually run (reuse), the paper preset "
        f"(`--preset paper`: {paper.seeds} seeds x {', '.join(paper.treatments)} x E = "
        f"{', '.join(map(str, paper.envs))}, P = {paper.population}, G = {paper.generations}) would take "
        f"about **{cost['paper_core_hours']:,.0f} core-hours**. Shares for an E this study did not run are "
        "the expected ones (docs/evolution.md) scaled by what was measured at another E; see "
        "[cost.md](cost.md).",
        "",
    ]
    return "\n".join(lines)


def _generations_text(results: Results) -> str:
    """What each variant's budget rule makes of G, e.g. "DC and reverse DC run 60, control 120"."""
    by_count: dict[int, list[str]] = {}
    for v in results.variants:
        g = make_treatment(v.treatment, 1).generations(results.study.generations)
        by_count.setdefault(g, []).append(v.label)
    return "; ".join(
        f"{' and '.join(names)} run{'s' if len(names) == 1 else ''} {g} generations" for g, names in by_count.items()
    )


def _paper_table(t: Table, labels: dict[str, str]) -> str:
    i = {c: k for k, c in enumerate(t.columns)}
    rows = [
        "| E | treatment | runs | median min fitness [95% CI] | std | paper: median min +/- spread |"
        " runs below the paper's median (sign test p) | median max fitness [95% CI] | paper: median max +/- std |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in t.rows:

        def ci(prefix, r=r):
            v, lo, hi = r[i[f"median_{prefix}"]], r[i[f"{prefix}_ci_low"]], r[i[f"{prefix}_ci_high"]]
            if _missing(v):
                return "-"
            return f"{v:.4f} [{lo:.4f}, {hi:.4f}]" if not _missing(lo) else f"{v:.4f}"

        paper = (
            "-"
            if _missing(r[i["paper_median_min"]])
            else f"{r[i['paper_median_min']]:.4f} +/- {r[i['paper_spread_min']]:.4f}"
        )
        std = "-" if _missing(r[i["std_min"]]) else f"{r[i['std_min']]:.4f}"
        paper_max = (
            "-"
            if _missing(r[i["paper_median_max"]])
            else f"{r[i['paper_median_max']]:.2f} +/- {r[i['paper_spread_max']]:.3f}"
        )
        below = (
            "-"
            if _missing(r[i["below_paper_min"]])
            else f"{r[i['below_paper_min']]} of {r[i['runs']]} ({_p(r[i['sign_test_p']])})"
        )
        rows.append(
            f"| {r[i['E']]} | {labels[r[i['treatment']]]} | {r[i['runs']]} | {ci('min')} | {std} | "
            f"{paper} | {below} | {ci('max')} | {paper_max} |"
        )
    return "\n".join(rows)


def _interval(low: float, high: float) -> str:
    return "" if _missing(low) else f"[{low:.2f}, {high:.2f}]"


def _tests_text(t: Table, labels: dict[str, str]) -> str:
    if not t.rows:
        return "(No test: fewer than two treatments with at least two finished runs.)"
    i = {c: k for k, c in enumerate(t.columns)}
    rows = [
        "| E | a vs b | n | median min a, b | U | p | p Bonferroni | CL [95% CI] | r | power |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in t.rows:
        rows.append(
            f"| {r[i['E']]} | {labels[r[i['a']]]} vs {labels[r[i['b']]]} | {r[i['n_a']]}, {r[i['n_b']]} | "
            f"{r[i['median_min_a']]:.4f}, {r[i['median_min_b']]:.4f} | {r[i['U']]:g} | {_p(r[i['p']])} | "
            f"{_p(r[i['p_bonferroni']])} | {r[i['common_language']]:.2f} "
            f"{_interval(r[i['cl_low']], r[i['cl_high']])} | {r[i['rank_biserial']]:+.2f} | "
            f"{'-' if _missing(r[i['power_at_paper_effect']]) else _number(r[i['power_at_paper_effect']], 2)} |"
        )
    return "\n".join(rows)


# ---------------------------------------------------------------- several studies side by side


def compare(study_dirs: Sequence, out, resamples: int = 10000, seed: int = 0) -> Path:
    """Studies of the same E side by side (another P, G or simulator): the paper's table and the tests
    of each, every row labelled with its study's settings, and one figure of the run champions' worst-
    and best-environment fitness per variant, study by study. Writes into `out`."""
    if len(study_dirs) < 1:
        raise ValueError("compare needs at least one study directory")
    studies = [d if isinstance(d, Results) else collect(d) for d in study_dirs]
    envs = {r.study_dir.name: tuple(r.study.envs) for r in studies}
    if len(set(envs.values())) > 1:
        raise ValueError(
            "the studies have different E, so their rows would not compare: "
            + "; ".join(f"{name}: E = {', '.join(map(str, e))}" for name, e in envs.items())
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    combined: dict[str, Table] = {}
    stand_still = {r.study_dir.name: stand_still_fitness(r.study.sim, max(r.study.envs)) for r in studies}
    for r in studies:
        label = [r.study_dir.name, r.study.describe()]
        for name, t in (
            ("table", fitness_table(r, _rngs(seed)[0], resamples)),  # the same intervals as its own report
            ("tests", tests_table(r)),
            ("specialisation", specialisation_table(r, stand_still[r.study_dir.name])),
        ):
            c = combined.setdefault(name, Table(["study", "settings"] + t.columns, []))
            c.rows += [label + row for row in t.rows]
    for name, t in combined.items():
        atomic_write(out / f"{name}.csv", t.csv())
        atomic_write(out / f"{name}.md", t.markdown().encode())
    figure, clipped = _compare_figure(studies, out)
    lines = [
        "# Studies side by side",
        "",
        "Each study's run champions (finished runs only), with its population P, control-equivalent "
        "budget G and simulator settings. Median of the worst- (min) and best-environment (max) static "
        f"fitness with 95% percentile-bootstrap intervals ({resamples} resamples, seed {seed}); Mann-Whitney "
        "U on the minimum fitness, every pair of variants within a study, Bonferroni over that study's "
        "pairs.",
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
            _paper_table(Table(combined["table"].columns[2:], rows), labels),
            "",
            _tests_text(Table(combined["tests"].columns[2:], tests), labels),
            "",
            f"Specialists (worst environment below standing still, {stand_still[r.study_dir.name]:.4f}) among "
            "the generational champions:",
            "",
            Table(combined["specialisation"].columns[2:], forgetting).markdown(),
            "",
        ]
    lines += [
        f"![run champions]({figure}.png)",
        "",
        "Run champions' worst (left box of each pair) and best environment, study by study, log scale; points "
        f"are runs; dotted: standing still. {f'The axis {clipped}.' if clipped else 'No value was clipped.'}",
        "",
    ]
    atomic_write(out / "report.md", "\n".join(lines).encode())
    return out


def _compare_figure(studies: Sequence[Results], out: Path) -> tuple[str, str | None]:
    fig, axes = _pyplot().subplots(1, len(studies), figsize=(1.5 + 3.2 * len(studies), 4.6), squeeze=False, sharey=True)
    stand_still = stand_still_fitness(studies[0].study.sim, max(studies[0].study.envs))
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
    axes[0, 0].set_ylabel("run champion's static fitness (log scale)")
    # a log axis, as the study report's champions figure: walkers score several times standing still
    axes[0, 0].set_yscale("log")
    clipped = _set_limits(axes[0, 0], [*everything, [stand_still]])
    fig.tight_layout()
    save_figure(fig, out, "champions-by-study")
    return "champions-by-study", clipped
