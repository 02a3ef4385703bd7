"""The report's figures: each drawn from a study's `Results` into PNG and SVG files that the same study
writes byte for byte again, with robust axes that say what they leave out.

Colours, labels and order come from the treatment registry; see docs/study.md.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from .. import replay, stats, tasks, viz
from ..analysis import BestRun, Results, best_runs, curve, drift_band
from ..runio import atomic_write
from ..study.model import Variant


def pyplot():
    import matplotlib

    matplotlib.use("Agg")  # files only, never a display
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, out: Path, name: str) -> list[str]:
    """`out/name.png` and `.svg`, byte-reproducible; closes the figure. Returns the file names."""
    plt = pyplot()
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


def evaluations_axis(ax) -> None:
    """Label an x axis of evaluations in thousands past 1000 ("600k"): a paper-sized budget's plain
    numbers ("600000") are so wide that neighbouring tick labels run together. Whole numbers only
    (an empty panel's axis runs 0 to 1, and evaluations have no fractions)."""
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator("auto", steps=[1, 2, 2.5, 5, 10], integer=True))  # AutoLocator, whole
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v / 1000:g}k" if abs(v) >= 1000 else f"{v:g}"))


#: inches: champions.png at most this wide, so that its text reads at a page's width
CHAMPIONS_WIDTH = 13.0


def legend_below(fig, *axes) -> None:
    """One legend for the figure, below its panels, where it covers no data: the entries of `axes`
    (each label once), and the panels laid out above it."""
    handles, labels = [], []
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            if label not in labels:
                handles.append(handle)
                labels.append(label)
    if not labels:
        fig.tight_layout()
        return
    # as many columns (at most 3) as the figure's width holds at about 0.075 inch a character
    fits = int(fig.get_figwidth() // (0.075 * max(map(len, labels)) + 0.6))
    columns = max(1, min(len(labels), 3, fits))
    rows = -(-len(labels) // columns)
    height = fig.get_figheight()
    bottom = (0.15 + 0.2 * rows) / height  # inches: the legend's rows and a margin, as a fraction
    fig.legend(handles, labels, loc="lower center", ncol=columns, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, bottom, 1, 1))


class Figures:
    """Draws into `out`; every clipped axis is recorded in `notes` (and written on the panel)."""

    def __init__(self, results: Results, out: Path, rng: np.random.Generator, resamples: int):
        self.results, self.out, self.rng, self.resamples = results, out, rng, resamples
        self.plt = pyplot()
        self.notes: list[str] = []
        self.files: list[str] = []
        self.linear: list[str] = []  # figures whose fitness axis is linear (`fitness_log`)
        self.stand_still = results.stand_still
        # the study's task in every title, unless it is the published quadruped
        quadruped = results.task.name == tasks.DEFAULT
        self.on_task = "" if quadruped else f" ({results.task.name})"
        self.task_line = "" if quadruped else f"\ntask {results.task.name}: {results.task.label}"  # under a title

    def save(self, fig, name: str) -> None:
        self.files += save_figure(fig, self.out, name)

    def _limits(self, ax, values, where: str, log: bool = True, fitness: bool = True, keep=()) -> None:
        # `values` are what is drawn from the runs; references (`keep`, and a fitness axis's
        # standing-still line) are kept in view and never counted as clipped
        keep = [*keep, self.stand_still] if fitness else list(keep)
        clipped = set_limits(ax, values, log, keep)
        if clipped:
            self.notes.append(f"{where}: {clipped}")

    def _scale(self, figure: str, values) -> bool:
        """Whether `figure`'s fitness axis, with the runs' `values` and its standing-still line, is a
        log one (`fitness_log`); a linear one is recorded."""
        log = fitness_log(self.results.task, [*values, [self.stand_still]])
        if not log and figure not in self.linear:
            self.linear.append(figure)
        return log

    def _log(self, ax, values, figure: str) -> bool:
        """Put `ax` on a log axis where fitness suits one, and say whether it did."""
        log = self._scale(figure, values)
        if log:
            ax.set_yscale("log")
        return log

    def _curves(self, ax, groups, column: str, statistic: str = "median") -> list:
        """One line and band per group over the evaluation budget; returns every value drawn."""
        evaluations_axis(ax)
        drawn = []
        for g in groups:
            if g.runs == 0:
                continue
            b = curve(g, column, self.rng, self.resamples, statistic)
            colour = self.results.colours[g.variant]
            ax.plot(b.evaluations, b.centre, color=colour, lw=1.5, label=f"{g.variant.label} (n={g.runs})")
            ax.fill_between(b.evaluations, b.low, b.high, color=colour, alpha=0.2, lw=0)
            drawn += [b.centre, b.low, b.high]
        if not drawn:
            ax.text(0.5, 0.62, "no finished runs yet", transform=ax.transAxes, ha="center", color="0.4")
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
                log = self._log(ax, drawn, "fitness")
                ax.axhline(self.stand_still, color="0.4", ls=":", lw=1, label="standing still")
                self._limits(ax, drawn, f"fitness figure, E={e}, {what} environment", log)
                ax.set_title(f"E = {e}: {what} environment")
                ax.set_ylabel(f"{'max' if i == 0 else 'min'} fitness (static), median, 95% CI")
                ax.grid(alpha=0.3, which="both")
                if i == 1:
                    ax.set_xlabel("evaluations (nominal simulations)")
        fig.suptitle(f"Generational champions' static fitness (median over runs, 95% CI){self.task_line}")
        legend_below(fig, axes[0, 0])
        self.save(fig, "fitness")
        return "fitness"

    def compression(self) -> str | None:
        r = self.results
        developmental = r.developmental
        if not developmental:
            return None
        envs = r.study.envs
        fig, axes = self.plt.subplots(1, len(envs), figsize=(1.5 + 4.6 * len(envs), 4.2), squeeze=False)
        for j, e in enumerate(envs):
            ax = axes[0, j]
            groups = [r.groups[(v, e)] for v in developmental]
            drawn = self._curves(ax, groups, "compression", "mean")
            references = []
            for g in groups:
                band = drift_band(g, r.study.task)
                if band is not None:
                    low, high = band
                    ax.fill_between(
                        g.tables[0]["evaluations"].astype(float),
                        low,
                        high,
                        color=r.colours[g.variant],
                        alpha=0.12,
                        hatch="//",
                        lw=0,
                        label=f"{g.variant.label}: drift from each run's first champion, no selection",
                    )
                    references += [*low, *high]
            self._limits(ax, drawn, f"compression figure, E={e}", log=False, fitness=False, keep=references)
            ax.set_title(f"E = {e}")
            ax.set_xlabel("evaluations (nominal simulations)")
            ax.set_ylabel("distance base to targets, mean, 95% CI")
            ax.grid(alpha=0.3)
        fig.suptitle(f"Compression of the generational champion (mean over runs, 95% CI){self.task_line}")
        legend_below(fig, *axes[0])
        self.save(fig, "compression")
        return "compression"

    def dc_vs_reverse(self) -> str | None:
        r = self.results
        # the paper's own comparison of its two developmental treatments
        dc, reverse = Variant("dc"), Variant("reverse-dc")
        if not {dc, reverse} <= set(r.variants):
            return None
        envs = r.study.envs  # one panel per E: the paper makes this comparison at E = 2, 3 and 4
        fig, axes = self.plt.subplots(1, len(envs), figsize=(1.4 + 4.6 * len(envs), 4.2), squeeze=False)
        for ax, e in zip(axes[0], envs):
            drawn = self._curves(ax, [r.groups[(dc, e)], r.groups[(reverse, e)]], "fitness_min")
            log = self._log(ax, drawn, "dc-vs-reverse-dc")
            ax.axhline(self.stand_still, color="0.4", ls=":", lw=1, label="standing still")
            self._limits(ax, drawn, f"DC vs reverse DC figure, E={e}", log)
            ax.set_title(f"DC against reverse DC{self.on_task}, E = {e}: worst environment")
            ax.set_xlabel("evaluations (nominal simulations)")
            ax.set_ylabel("min fitness (static), median, 95% CI")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=8)
        fig.tight_layout()
        self.save(fig, "dc-vs-reverse-dc")
        return "dc-vs-reverse-dc"

    def best_runs(self) -> list[BestRun]:
        """Each variant's best run at each E (`analysis.best_runs`), replayed from its run directory
        (checked against what the run recorded) and drawn top down. Returns those drawn."""
        drawn = []
        for best in best_runs(self.results):
            v, e, seed = best.variant, best.envs, best.seed
            if not best.run_dir.is_dir():
                continue  # results assembled in memory: nothing to replay
            replayed = replay.replay_champion(replay.run_champion(best.run_dir))
            labels = [f"{r.env_name}, {r.label}" for r in replayed]
            if self.results.task.name == tasks.DEFAULT:
                fig = viz.trajectory_plot(
                    [r.evaluation for r in replayed],
                    labels=labels,
                    title=f"{v.label}, E = {e}: the best run's champion (seed {seed}), torso paths, top down",
                )
            else:
                fig = viz.task_replay_plot(
                    [r.record for r in replayed if r.record is not None],
                    labels,
                    [r.env for r in replayed],
                    title=f"{v.label}, E = {e}{self.on_task}: the best run's champion (seed {seed})",
                )
            self.save(fig, best.name)
            drawn.append(best)
        return drawn

    def champions(self) -> str:
        r = self.results
        envs = r.study.envs
        width = min(CHAMPIONS_WIDTH, 1.0 + sum(1.0 + 0.3 * len(r.variants) * (e + 1) for e in envs))
        boxes = sum(len(r.variants) * e for e in envs)  # tick labels turn upright below half an inch a box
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
            # on a log axis, boxes of the positive values; every run is also drawn as a point
            log = self._scale("champions", data)
            shown = [d[d > 0] if log else d[np.isfinite(d)] for d in data]
            boxed = [(d, pos, c) for d, pos, c in zip(shown, positions, colours) if len(d)]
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
            if log:
                ax.set_yscale("log")
            ax.axhline(self.stand_still, color="0.4", ls=":", lw=1)
            self._limits(ax, data, f"champion boxplots, E={e}", log)
            ax.set_xticks(ticks, labels, fontsize=7, rotation=90 if width < 0.5 * boxes else 0)
            ax.set_title(f"E = {e}: run champions per environment" + (f"\ntask {r.task.name}" if self.on_task else ""))
            ax.set_ylabel("static fitness (log)" if log else "static fitness")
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
        everything = [tab[c] for g in r.groups.values() for tab in g.tables for c in ("fitness_min", "fitness_max")]
        log = self._scale("specialisation", everything)  # one scale: the y axis is shared
        for i, e in enumerate(envs):
            for j, v in enumerate(variants):
                ax, g = axes[i, j], r.groups[(v, e)]
                evaluations_axis(ax)
                colour = r.colours[v]
                for tab in g.tables:
                    x = tab["evaluations"].astype(float)
                    ax.plot(x, tab["fitness_max"], color=colour, lw=0.7, alpha=0.35, ls="--")
                    specialist = tab["fitness_min"][-1] < self.results.specialist_line
                    ax.plot(x, tab["fitness_min"], color=colour, lw=1.4 if specialist else 0.8, alpha=0.9)
                if not g.runs:
                    ax.text(0.5, 0.62, "no finished runs yet", transform=ax.transAxes, ha="center", color="0.4")
                ax.axhline(self.stand_still, color="0.4", ls=":", lw=1)
                if log:
                    ax.set_yscale("log")
                ax.set_title(f"{v.label}, E = {e} (n={g.runs})", fontsize=9)
                ax.grid(alpha=0.3, which="both")
                if i == len(envs) - 1:
                    ax.set_xlabel("evaluations (nominal simulations)")
                if j == 0:
                    ax.set_ylabel("champion's static fitness")
        self._limits(axes[0, 0], everything, "specialisation figure", log)  # the y axis is shared
        fig.suptitle(
            "Every run's generational champion: worst environment (solid; thick if a specialist at "
            f"the end), best (dashed){self.task_line}",
            fontsize=10,
        )
        fig.tight_layout()
        self.save(fig, "specialisation")
        return "specialisation"


def fitness_log(task: tasks.Task, values) -> bool:
    """Whether fitness goes on a log axis: always for the published quadruped (its walkers score
    several times standing still, and a faulted simulation's 0 is said as clipped), and for another
    task only where every value drawn is above zero; a linear axis shows fitness at or below zero
    (a zero cheetah controller scores about -0.25, a random Ant hundreds below zero)."""
    if task.published:
        return True
    v = np.concatenate([np.ravel(np.asarray(x, float)) for x in values]) if len(values) else np.array([])
    v = v[np.isfinite(v)]
    return bool(len(v)) and bool(np.all(v > 0))


def _shown(keep, log: bool) -> np.ndarray:
    """The reference values an axis can show: finite, and above zero on a log axis."""
    k = np.asarray(keep, float).ravel()
    return k[np.isfinite(k) & ((k > 0) if log else True)]


def _keep_in_view(lim: stats.Limits, values: np.ndarray, k: np.ndarray, log: bool) -> stats.Limits:
    """`lim` widened to hold the reference values `k` (`_shown`), with what it leaves out counted again."""
    to = np.log10 if log else (lambda x: x)
    back = (lambda x: 10.0**x) if log else (lambda x: x)
    low, high = to(lim.low), to(lim.high)
    lo, hi = min(low, to(k.min())), max(high, to(k.max()))
    pad = 0.05 * (hi - lo)
    low, high = (lo - pad if lo < low else low), (hi + pad if hi > high else high)
    low, high = float(back(low)), float(back(high))
    v = values[np.isfinite(values)]
    below = int(np.sum(v <= 0)) + int(np.sum((v > 0) & (v < low))) if log else int(np.sum(v < low))
    return stats.Limits(low, high, below, int(np.sum(v > high)), lim.largest)


def _around(k: np.ndarray, log: bool) -> stats.Limits:
    """Limits for a panel with nothing drawn but its reference values `k` (`_shown`, not empty): a
    factor 2 either side on a log axis, half the largest magnitude (at least 1) on a linear one."""
    if log:
        return stats.Limits(float(k.min() / 2), float(k.max() * 2), 0, 0, np.nan)
    half = max(1.0, 0.5 * float(np.abs(k).max()))
    return stats.Limits(float(k.min() - half), float(k.max() + half), 0, 0, np.nan)


def set_limits(ax, values, log: bool = True, keep=()) -> str | None:
    """Robust y limits for `ax`, widened to hold the values `keep` (a reference line that must be
    seen, never counted as clipped); what they leave out of `values` is written on the axis and
    returned."""
    values = np.concatenate([np.ravel(np.asarray(v, float)) for v in values]) if len(values) else np.array([])
    lim, k = stats.robust_limits(values, log=log), _shown(keep, log)
    if math.isnan(lim.low):
        if not len(k):
            return None
        lim = _around(k, log)
    elif len(k):
        lim = _keep_in_view(lim, values, k, log)
    ax.set_ylim(lim.low, lim.high)
    if log:
        _plain_log_ticks(ax)
    said = []
    if lim.above:
        said.append(f"{lim.above} value(s) above the axis (largest {lim.largest:.3g})")
    if lim.below:
        faulted = int(np.sum(values <= 0)) if log else 0  # a log axis cannot show a faulted run's 0
        said.append(f"{lim.below} value(s) below it" + (f" ({faulted} of them 0 or less: faulted)" if faulted else ""))
    if not said:
        return None
    text = "clipped: " + "; ".join(said)
    ax.text(0.01, 0.01, text, transform=ax.transAxes, fontsize=7, va="bottom", color="0.3")
    return text


def _plain_log_ticks(ax) -> None:
    """Fitness often spans less than a decade, where a log axis gets one tick or none:
    put evenly spaced plain ticks (0.105, not 1.05 x 10^-1) on such a narrow log axis."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, MaxNLocator, NullLocator

    low, high = ax.get_ylim()
    digits = 3
    if high / low < 20:
        ticks = _log_ticks(low, high)
        if len(ticks) < 3:  # a very narrow axis is nearly linear: plain evenly spaced ticks suit it
            ticks = [t for t in MaxNLocator(7).tick_values(low, high) if low <= t <= high]
        ax.yaxis.set_major_locator(FixedLocator(ticks))
        ax.yaxis.set_minor_locator(NullLocator())
        # as many digits as it takes for neighbouring ticks to read differently
        digits = next((d for d in range(3, 10) if len({f"{t:.{d}g}" for t in ticks}) == len(ticks)), 10)
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.{digits}g}"))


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
