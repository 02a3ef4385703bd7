"""`python -m devcomp.study analyze`: a study's runs into the paper's table, tests and figures.

    report.analyze("studies/repro-e2")   # writes studies/repro-e2/report/

Only finished runs are analysed (a partial run would pull the curves and the
champions toward an earlier generation); the report says how many there are
of how many. Reported fitness is the non-developmental (static) fitness per
environment, as in the paper. See docs/study.md.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import evolution, replay, stats, study as study_mod, viz
from .runio import RunDirError, atomic_write
from .sim import SimConfig, evaluate
from .study import TREATMENT_ORDER, Cell, Study
from .treatments import make_treatment

#: Section 4 of the evolution spec: the paper's median minimum fitness of the run champions (+/- spread),
#: 100 runs per cell. The paper does not say what the spread is; it reads like a standard deviation.
PAPER_MIN = {
    ("random", 2): (0.0826, 0.0186), ("control", 2): (0.0781, 0.0372), ("dc", 2): (0.1103, 0.0240),
    ("random", 3): (0.0870, 0.0188), ("control", 3): (0.0847, 0.0229), ("dc", 3): (0.1094, 0.0188),
    ("random", 4): (0.0823, 0.0142), ("control", 4): (0.0704, 0.023), ("dc", 4): (0.1016, 0.014),
}
#: The paper's max-fitness figure, DC at E = 2: median 0.19, std 0.202 (of the final generational champions).
PAPER_MAX = {("dc", 2): (0.19, 0.202)}
PAPER_CLAIM = "DC beats control and random on the run champions' minimum fitness, P < 0.0001 (E = 2, Bonferroni)"

COLOURS = {"dc": "#1b6ac9", "reverse-dc": "#8a3ab9", "control": "#d9541e", "random": "#6f6f6f"}
LABELS = {"dc": "DC", "reverse-dc": "reverse DC", "control": "control", "random": "random"}
CURVE_POINTS = 300  # per curve: enough for the eye, and it bounds the bootstrap's cost


# ---------------------------------------------------------------- what a study holds

@dataclass
class Group:
    """The finished runs of one treatment at one E."""

    treatment: str
    envs: int
    env_names: tuple
    seeds: List[int] = field(default_factory=list)
    champion_fitness: List[np.ndarray] = field(default_factory=list)  # (E,) static, per run
    champion_faulted: List[bool] = field(default_factory=list)
    tables: List[np.ndarray] = field(default_factory=list)            # generations.csv per run

    @property
    def runs(self) -> int:
        return len(self.seeds)

    @property
    def min_fitness(self) -> np.ndarray:
        return np.array([f.min() for f in self.champion_fitness])

    @property
    def max_fitness(self) -> np.ndarray:
        return np.array([f.max() for f in self.champion_fitness])

    def column(self, name: str) -> np.ndarray:
        """(runs, generations) of one generations.csv column (finished runs all have the same length)."""
        return np.array([t[name] for t in self.tables], dtype=float)


@dataclass
class Results:
    study: Study
    study_dir: Path
    groups: Dict[Tuple[str, int], Group]
    states: Dict[str, int]            # finished / partial / new: counts over the grid
    log: List[dict]
    problems: List[str] = field(default_factory=list)  # runs that could not be read, and why

    @property
    def treatments(self) -> List[str]:
        return [t for t in TREATMENT_ORDER if t in self.study.treatments]


def collect(study_dir) -> Results:
    """Read a study: its definition, every finished run's champion and table, the run log."""
    study_dir = Path(study_dir)
    s = study_mod.load_study(study_dir)
    groups, states, problems = {}, {"finished": 0, "partial": 0, "new": 0}, []
    for t in s.treatments:
        for e in s.envs:
            groups[(t, e)] = Group(t, e, make_treatment(t, e).env_names)
    for cell in s.cells():
        d = study_mod.run_dir(study_dir, cell)
        try:
            status = study_mod.run_status(s, study_dir, cell)
            if status.state == "finished":
                champion, table = evolution.load_champion(d), evolution.load_table(d)
        except RunDirError as exc:
            # one damaged run must not hide the others; the report names it
            states["partial"] += 1
            problems.append(str(exc))
            continue
        states[status.state] += 1
        if status.state != "finished":
            continue
        g = groups[(cell.treatment, cell.envs)]
        g.seeds.append(cell.seed)
        g.champion_fitness.append(np.asarray(champion.env_fitness, float))
        g.champion_faulted.append(bool(np.any(champion.faults)))
        g.tables.append(table)
    return Results(s, study_dir, groups, states, study_mod.read_log(study_dir), problems)


# ---------------------------------------------------------------- tables

@dataclass
class Table:
    """Rows of plain values: written as CSV and as Markdown."""

    columns: List[str]
    rows: List[list]

    def csv(self) -> bytes:
        out = io.StringIO()
        w = csv.writer(out, lineterminator="\n")
        w.writerow(self.columns)
        for row in self.rows:
            w.writerow(["" if _missing(v) else (repr(float(v)) if isinstance(v, float) else v) for v in row])
        return out.getvalue().encode()

    def markdown(self, digits: int = 4) -> str:
        def cell(v):
            if _missing(v):
                return "-"
            if isinstance(v, float):
                return _number(v, digits)
            return str(v)
        lines = ["| " + " | ".join(self.columns) + " |", "|" + "---|" * len(self.columns)]
        lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in self.rows]
        return "\n".join(lines) + "\n"


def _missing(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def _number(v: float, digits: int = 4) -> str:
    if v != 0 and (abs(v) < 10 ** -(digits - 1) or abs(v) >= 1e4):
        return f"{v:.{digits - 1}e}"
    return f"{v:.{digits}f}"


def _p(p: float) -> str:
    return "< 0.0001" if p < 1e-4 else f"{p:.4f}"


def fitness_table(results: Results, rng: np.random.Generator, resamples: int) -> Table:
    """The paper's table: per treatment and E, the median over runs of the run champion's worst- (and
    best-) environment static fitness, each with a 95% bootstrap interval; the paper's numbers beside."""
    columns = ["E", "treatment", "runs", "median_min", "min_ci_low", "min_ci_high", "std_min",
               "paper_median_min", "paper_spread_min", "median_max", "max_ci_low", "max_ci_high", "std_max",
               "paper_median_max", "paper_spread_max"]
    rows = []
    for e in results.study.envs:
        for t in results.treatments:
            g = results.groups[(t, e)]
            lo = stats.median_ci(g.min_fitness, rng, resamples)
            hi = stats.median_ci(g.max_fitness, rng, resamples)
            paper_min = PAPER_MIN.get((t, e), (math.nan, math.nan))
            paper_max = PAPER_MAX.get((t, e), (math.nan, math.nan))
            rows.append([e, t, g.runs, lo.value, lo.low, lo.high, _std(g.min_fitness), *paper_min,
                         hi.value, hi.low, hi.high, _std(g.max_fitness), *paper_max])
    return Table(columns, rows)


def _std(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1)) if len(x) >= 2 else math.nan


def tests_table(results: Results) -> Table:
    """Mann-Whitney U on the run champions' minimum fitness, every pair of treatments at each E,
    Bonferroni over the pairs at that E."""
    columns = ["E", "a", "b", "n_a", "n_b", "median_min_a", "median_min_b", "U", "p", "p_bonferroni",
               "pairs", "common_language", "rank_biserial"]
    rows = []
    for e in results.study.envs:
        samples = {t: results.groups[(t, e)].min_fitness for t in results.treatments}
        comparisons = stats.pairwise(samples, results.treatments)
        for c in comparisons:
            rows.append([e, c.a, c.b, c.n_a, c.n_b, c.median_a, c.median_b, c.u, c.p, c.p_bonferroni,
                         len(comparisons), c.common_language, c.rank_biserial])
    return Table(columns, rows)


def faults_table(results: Results) -> Table:
    """Faulted simulations (the simulator stopped a blown-up world and scored it 0) per treatment and E."""
    columns = ["E", "treatment", "runs", "evaluations", "faulted_evaluations", "runs_with_faults",
               "champions_with_faults"]
    rows = []
    for e in results.study.envs:
        for t in results.treatments:
            g = results.groups[(t, e)]
            faults = [int(tab["faults"].sum()) for tab in g.tables]
            evaluations = sum(int(tab["evaluations"][-1]) for tab in g.tables)
            rows.append([e, t, g.runs, evaluations, sum(faults), sum(f > 0 for f in faults),
                         sum(g.champion_faulted)])
    return Table(columns, rows)


# ---------------------------------------------------------------- cost

def cost_table(results: Results) -> Tuple[Table, dict]:
    """Measured cost per treatment (from the run log), and what the paper preset would cost.

    core ms per simulation = sum(seconds x simulator threads) / simulations run, over the
    attempts that ran something; simulated share = simulations run / nominal ones (reuse).
    """
    attempts: Dict[str, List[dict]] = {}
    for r in results.log:
        if r.get("simulations", 0) > 0 and r.get("seconds", 0) > 0:
            attempts.setdefault(r["run"], []).append(r)
    columns = ["grid", "E", "treatment", "runs", "simulated_share", "core_ms_per_simulation", "core_hours"]
    rows, measured = [], {}
    total_seconds, total_sims = 0.0, 0
    for e in results.study.envs:
        for t in results.treatments:
            g = results.groups[(t, e)]
            share = float(np.median([tab["simulations"][-1] / tab["evaluations"][-1] for tab in g.tables])) \
                if g.tables else math.nan
            seconds = sims = 0
            for seed in g.seeds:
                for r in attempts.get(Cell(t, e, seed).name, []):
                    seconds += r["seconds"] * r.get("threads", 1)
                    sims += r["simulations"]
            total_seconds, total_sims = total_seconds + seconds, total_sims + sims
            ms = 1000 * seconds / sims if sims else math.nan
            measured[(t, e)] = (share, ms)
            rows.append(["this study", e, t, g.runs, share, ms, seconds / 3600])
    overall_ms = 1000 * total_seconds / total_sims if total_sims else math.nan
    # simulation time scales with its steps; the paper preset runs the published 1000
    steps_ratio = SimConfig().steps / results.study.sim.steps
    paper, paper_total = study_mod.PRESETS["paper"], 0.0
    for e in paper.envs:
        for t in paper.treatments:
            share, ms = _share_and_ms(measured, t, e, overall_ms)
            ms *= steps_ratio
            hours = paper.seeds * paper.generations * paper.population * e * share * ms / 3.6e6
            paper_total += hours
            rows.append(["paper preset (estimate)", e, t, paper.seeds, share, ms, hours])
    summary = {"overall_core_ms_per_simulation": overall_ms * steps_ratio, "paper_core_hours": paper_total,
               "measured_simulations": total_sims, "measured_core_seconds": total_seconds}
    return Table(columns, rows), summary


def _share_and_ms(measured, t, e, overall_ms):
    """Share of simulations run and ms per simulation for (t, e): measured if we have it, otherwise the
    expected share scaled by what we measured for that treatment at another E, and the overall rate."""
    if (t, e) in measured and not math.isnan(measured[(t, e)][0]):
        share, ms = measured[(t, e)]
        return share, ms if not math.isnan(ms) else overall_ms
    same = [(k[1], v) for k, v in measured.items() if k[0] == t and not math.isnan(v[0])]
    if same:
        e0, (share0, ms0) = same[0]
        ratio = share0 / study_mod.expected_share(t, e0)
        return study_mod.expected_share(t, e) * ratio, ms0 if not math.isnan(ms0) else overall_ms
    return study_mod.expected_share(t, e), overall_ms


# ---------------------------------------------------------------- figures

def _pyplot():
    import matplotlib
    matplotlib.use("Agg")  # files only, never a display
    import matplotlib.pyplot as plt
    return plt


def _thin(n: int) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, min(n, CURVE_POINTS)).round().astype(int))


class Figures:
    """Draws into `out`; every clipped axis is recorded in `notes` (and written on the panel)."""

    def __init__(self, results: Results, out: Path, rng: np.random.Generator, resamples: int):
        self.results, self.out, self.rng, self.resamples = results, out, rng, resamples
        self.plt = _pyplot()
        self.notes: List[str] = []
        self.files: List[str] = []
        self.stand_still = stand_still_fitness(results.study.sim, max(results.study.envs))

    def save(self, fig, name: str) -> None:
        for ext in ("png", "svg"):
            path = self.out / f"{name}.{ext}"
            buffer = io.BytesIO()
            # fixed metadata: the same study gives the same files
            metadata = {"Software": None} if ext == "png" else {"Date": None, "Creator": None}
            # fixed SVG ids rather than random ones; text as text, so an SVG can be searched
            with self.plt.rc_context({"svg.hashsalt": "devcomp", "svg.fonttype": "none"}):
                fig.savefig(buffer, format=ext, dpi=120, metadata=metadata)
            atomic_write(path, buffer.getvalue())
            self.files.append(path.name)
        self.plt.close(fig)

    def _limits(self, ax, values, where: str, log: bool = True) -> None:
        values = np.concatenate([np.ravel(np.asarray(v, float)) for v in values]) if values else np.array([])
        lim = stats.robust_limits(values, log=log)
        if math.isnan(lim.low):
            return
        ax.set_ylim(lim.low, lim.high)
        if log:
            _plain_log_ticks(ax)
        said = []
        if lim.above:
            said.append(f"{lim.above} value(s) above the axis (largest {lim.largest:.3g})")
        if lim.below:
            said.append(f"{lim.below} value(s) below it" + (" (incl. faulted, scored 0)" if log else ""))
        if said:
            text = "clipped: " + "; ".join(said)
            ax.text(0.01, 0.01, text, transform=ax.transAxes, fontsize=7, va="bottom", color="0.3")
            self.notes.append(f"{where}: {text}")

    def _curves(self, ax, groups, column: str, statistic: str = "median") -> list:
        """One line and band per group over the evaluation budget; returns every value drawn."""
        drawn = []
        for g in groups:
            if g.runs == 0:
                continue
            x = g.tables[0]["evaluations"].astype(float)
            keep = _thin(len(x))
            b = stats.band(g.column(column)[:, keep], self.rng, statistic, min(self.resamples, 2000))
            colour = COLOURS[g.treatment]
            ax.plot(x[keep], b.centre, color=colour, lw=1.5, label=f"{LABELS[g.treatment]} (n={g.runs})")
            ax.fill_between(x[keep], b.low, b.high, color=colour, alpha=0.2, lw=0)
            drawn += [b.centre, b.low, b.high]
        if not drawn:
            ax.text(0.5, 0.5, "no finished runs yet", transform=ax.transAxes, ha="center", color="0.4")
        return [np.concatenate(drawn)] if drawn else []

    def fitness(self) -> str:
        r = self.results
        envs = r.study.envs
        fig, axes = self.plt.subplots(2, len(envs), figsize=(1.5 + 4.6 * len(envs), 7.5), squeeze=False,
                                      sharex="col")
        for j, e in enumerate(envs):
            groups = [r.groups[(t, e)] for t in r.treatments]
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

    def compression(self) -> Optional[str]:
        r = self.results
        developmental = [t for t in r.treatments if t in ("dc", "reverse-dc")]
        if not developmental:
            return None
        envs = r.study.envs
        fig, axes = self.plt.subplots(1, len(envs), figsize=(1.5 + 4.6 * len(envs), 4.2), squeeze=False)
        for j, e in enumerate(envs):
            ax = axes[0, j]
            drawn = self._curves(ax, [r.groups[(t, e)] for t in developmental], "compression", "mean")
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

    def dc_vs_reverse(self) -> Optional[str]:
        r = self.results
        if not {"dc", "reverse-dc"} <= set(r.treatments) or 2 not in r.study.envs:
            return None
        fig, ax = self.plt.subplots(figsize=(6, 4.2))
        drawn = self._curves(ax, [r.groups[("dc", 2)], r.groups[("reverse-dc", 2)]], "fitness_min")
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

    def best_runs(self) -> List[Tuple[str, str, int, int]]:
        """Each treatment's best run at each E (highest worst-environment fitness of its champion),
        replayed from its run directory (checked against what the run recorded) and drawn top down.
        Returns (figure name, treatment, E, seed) of each."""
        drawn = []
        for (t, e), g in self.results.groups.items():
            if not g.runs:
                continue
            best = int(np.argmax([f.min() for f in g.champion_fitness]))
            seed = g.seeds[best]
            run_dir = study_mod.run_dir(self.results.study_dir, Cell(t, e, seed))
            if not run_dir.is_dir():
                continue  # results assembled in memory: nothing to replay
            replayed = replay.replay_champion(replay.run_champion(run_dir))
            fig = viz.trajectory_plot([r.evaluation for r in replayed],
                                      labels=[f"{r.env_name}, {r.label}" for r in replayed],
                                      title=f"{LABELS[t]}, E = {e}: the best run's champion (seed {seed}), "
                                            f"torso paths, top down")
            name = f"best-{t}-E{e}"
            self.save(fig, name)
            drawn.append((name, t, e, seed))
        return drawn

    def champions(self) -> str:
        r = self.results
        envs = r.study.envs
        width = 1.0 + sum(1.2 + 0.45 * len(r.treatments) * (e + 1) for e in envs)
        fig, axes = self.plt.subplots(1, len(envs), figsize=(width, 4.4), squeeze=False,
                                      gridspec_kw={"width_ratios": [e + 1 for e in envs]})
        for j, e in enumerate(envs):
            ax = axes[0, j]
            data, positions, colours, ticks, labels = [], [], [], [], []
            for k, t in enumerate(r.treatments):
                g = r.groups[(t, e)]
                for i, name in enumerate(g.env_names):
                    pos = k * (e + 1) + i
                    values = np.array([f[i] for f in g.champion_fitness])
                    data.append(values)
                    positions.append(pos)
                    colours.append(COLOURS[t])
                    ticks.append(pos)
                    labels.append(f"{LABELS[t]}\n{name}" if i == 0 else name)
            # boxes of the positive values (a log axis); every run is also drawn as a point
            boxed = [(d[d > 0], pos, c) for d, pos, c in zip(data, positions, colours) if np.any(d > 0)]
            if boxed:
                box = ax.boxplot([b[0] for b in boxed], positions=[b[1] for b in boxed], widths=0.7,
                                 patch_artist=True, showfliers=False, medianprops={"color": "black"})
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


def _plain_log_ticks(ax) -> None:
    """Fitness often spans less than a decade, where a log axis gets one tick or none:
    put evenly spaced plain ticks (0.105, not 1.05 x 10^-1) on such a narrow log axis."""
    from matplotlib.ticker import FuncFormatter, MaxNLocator, NullLocator
    plain = FuncFormatter(lambda v, _: f"{v:.3g}")
    low, high = ax.get_ylim()
    if high / low < 20:
        ax.yaxis.set_major_locator(MaxNLocator(7))
        ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_major_formatter(plain)


def stand_still_fitness(config: SimConfig, envs: int) -> float:
    """Median over the environments of a robot with all weights 0: it holds its pose (paper: ~0.111)."""
    zero = np.zeros((5, 8))
    return float(np.median([evaluate(zero, env=e, config=config).fitness for e in range(envs)]))


# ---------------------------------------------------------------- the report

def analyze(study_dir, out=None, resamples: int = 10000, seed: int = 0) -> Path:
    """Write the report of the study in `study_dir` into `out` (default STUDY_DIR/report)."""
    out = Path(out) if out is not None else Path(study_dir) / study_mod.REPORT
    return write_report(collect(study_dir), out, resamples, seed)


def write_report(results: Results, out: Path, resamples: int = 10000, seed: int = 0) -> Path:
    """Tables, figures and report.md of `results` into `out`; the same results give the same bytes."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    # one stream per purpose, so adding a figure does not move the table's intervals
    table_rng, figure_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    tables = {"table": fitness_table(results, table_rng, resamples), "tests": tests_table(results),
              "faults": faults_table(results)}
    cost, cost_summary = cost_table(results)
    tables["cost"] = cost
    for name, t in tables.items():
        atomic_write(out / f"{name}.csv", t.csv())
        atomic_write(out / f"{name}.md", t.markdown().encode())
    figures = Figures(results, out, figure_rng, resamples)
    drawn = [figures.fitness(), figures.compression(), figures.dc_vs_reverse(), figures.champions()]
    text = report_markdown(results, tables, cost_summary, [d for d in drawn if d], figures, resamples, seed,
                           figures.best_runs())
    atomic_write(out / "report.md", text.encode())
    return out


def report_markdown(results: Results, tables: Dict[str, Table], cost: dict, figures: Sequence[str],
                    drawn: Figures, resamples: int, seed: int,
                    best_runs: Sequence[Tuple[str, str, int, int]] = ()) -> str:
    s = results.study
    paper = study_mod.PRESETS["paper"]
    total = sum(results.states.values())
    lines = [f"# Study report: `{results.study_dir.name}`", ""]
    lines += ["## Settings", "",
              f"- Treatments: {', '.join(LABELS[t] for t in results.treatments)}; E = "
              f"{', '.join(map(str, s.envs))}; seeds {min(s.seeds)}..{max(s.seeds)} ({len(s.seeds)} per cell).",
              f"- Population P = {s.population}, control-equivalent budget G = {s.generations} generations "
              f"(DC and reverse DC run {s.generations // 2}); every run spends G x P x E nominal simulations.",
              f"- Simulations of {s.sim.steps} steps"
              + (" (the published robot)." if s.sim == SimConfig() else f"; simulator settings {s.sim.to_dict()}."),
              f"- The paper: P = {paper.population}, G = {paper.generations}, {paper.seeds} runs per cell. This "
              f"study's budget per run is {s.population * s.generations / (paper.population * paper.generations):.2%}"
              f" of the paper's.",
              f"- Runs: **{results.states['finished']} of {total} finished** ({results.states['partial']} partial, "
              f"{results.states['new']} not started). Only finished runs are analysed.", ""]
    if results.problems:
        lines += ["Runs that could not be read (counted as partial):", ""]
        lines += [f"- {p}" for p in results.problems] + [""]
    lines += ["## The paper's table: run champions' minimum (and maximum) fitness", "",
              "Median over runs of the run champion's non-developmental fitness in its worst environment, with a "
              f"95% percentile-bootstrap interval ({resamples} resamples, seed {seed}); `std` is the standard "
              "deviation over runs, what the paper's +/- appears to be. The paper's value is beside ours. A robot "
              f"that stands still scores {drawn.stand_still:.4f} here.", ""]
    lines += [_paper_table(tables["table"]), ""]
    lines += ["Full table with the maximum: [table.csv](table.csv), [table.md](table.md).", ""]
    lines += ["## Mann-Whitney U on the run champions' minimum fitness", "",
              "Two-sided, every pair of treatments at each E, Bonferroni-corrected over the pairs at that E. "
              "Common-language effect size CL = U / (n_a n_b), the chance that a run of `a` beats one of `b` "
              f"(ties count half); rank-biserial r = 2 CL - 1. The paper: {PAPER_CLAIM}.", ""]
    lines += [_tests_text(tables["tests"]), ""]
    lines += ["## Faults", "", "Simulations the core stopped because a body left the arena or went "
              "non-finite; each scores 0 (docs/simulation.md). Evaluations count reused results too.", "",
              tables["faults"].markdown(), ""]
    lines += ["## Figures", ""]
    captions = {"fitness": "Median max (top) and min (bottom) static fitness of the generational champions, "
                           "95% bootstrap bands, over the nominal-simulation budget; dotted: standing still.",
                "compression": "Compression: the champion's mean distance between base and targets (DC: W0 "
                               "to each We; reverse DC: each Be to T), mean over runs with a 95% band.",
                "dc-vs-reverse-dc": "DC against reverse DC at E = 2: median min fitness with 95% bands.",
                "champions": "Run champions' static fitness in each environment, log scale; points are runs."}
    for name in figures:
        lines += [f"![{name}]({name}.png)", "", captions[name] + f" ([SVG]({name}.svg))", ""]
    if "dc-vs-reverse-dc" not in figures:
        lines += ["(No DC against reverse DC figure: the study lacks reverse DC or E = 2.)", ""]
    if drawn.notes:
        lines += ["Axes are set from the data robustly, so that one blown-up run cannot flatten a panel; "
                  "what was clipped:", ""] + [f"- {n}" for n in drawn.notes] + [""]
    else:
        lines += ["No axis was clipped: every median and band is inside its panel.", ""]
    if best_runs:
        lines += ["## What the best runs do", "",
                  "Per treatment and E, the run whose champion has the highest worst-environment fitness, "
                  "re-simulated from its run directory (every fitness equal to the recorded one) and drawn top "
                  "down: static simulations solid, developing ones dashed. `python -m devcomp.replay RUN_DIR` "
                  "draws any run, with time series and an animation.", ""]
        for name, t, e, seed in best_runs:
            lines += [f"![{LABELS[t]}, E = {e}, seed {seed}]({name}.png)", ""]
    lines += ["## Cost", "",
              f"Measured over this study's run log: {cost['measured_simulations']:,} simulations in "
              f"{cost['measured_core_seconds'] / 3600:.2f} core-hours, "
              f"{cost['overall_core_ms_per_simulation']:.1f} ms per {SimConfig().steps}-step simulation on one core. "
              f"At the measured shares of simulations actually run (reuse), the paper preset "
              f"(`--preset paper`: {paper.seeds} seeds x {', '.join(paper.treatments)} x E = "
              f"{', '.join(map(str, paper.envs))}, P = {paper.population}, G = {paper.generations}) would take "
              f"about **{cost['paper_core_hours']:,.0f} core-hours**. Shares for an E this study did not run are "
              "the expected ones (docs/evolution.md) scaled by what was measured at another E; see "
              "[cost.md](cost.md).", ""]
    return "\n".join(lines)


def _paper_table(t: Table) -> str:
    i = {c: k for k, c in enumerate(t.columns)}
    rows = ["| E | treatment | runs | median min fitness [95% CI] | std | paper: median min +/- spread |"
            " median max fitness [95% CI] | paper: median max +/- std |", "|---|---|---|---|---|---|---|---|"]
    for r in t.rows:
        def ci(prefix):
            v, lo, hi = r[i[f"median_{prefix}"]], r[i[f"{prefix}_ci_low"]], r[i[f"{prefix}_ci_high"]]
            if _missing(v):
                return "-"
            return f"{v:.4f} [{lo:.4f}, {hi:.4f}]" if not _missing(lo) else f"{v:.4f}"
        paper = "-" if _missing(r[i["paper_median_min"]]) else \
            f"{r[i['paper_median_min']]:.4f} +/- {r[i['paper_spread_min']]:.4f}"
        std = "-" if _missing(r[i["std_min"]]) else f"{r[i['std_min']]:.4f}"
        paper_max = "-" if _missing(r[i["paper_median_max"]]) else \
            f"{r[i['paper_median_max']]:.2f} +/- {r[i['paper_spread_max']]:.3f}"
        rows.append(f"| {r[i['E']]} | {LABELS[r[i['treatment']]]} | {r[i['runs']]} | {ci('min')} | {std} | "
                    f"{paper} | {ci('max')} | {paper_max} |")
    return "\n".join(rows)


def _tests_text(t: Table) -> str:
    if not t.rows:
        return "(No test: fewer than two treatments with at least two finished runs.)"
    i = {c: k for k, c in enumerate(t.columns)}
    rows = ["| E | a vs b | n | median min a, b | U | p | p Bonferroni | CL | r |",
            "|---|---|---|---|---|---|---|---|---|"]
    for r in t.rows:
        rows.append(f"| {r[i['E']]} | {LABELS[r[i['a']]]} vs {LABELS[r[i['b']]]} | {r[i['n_a']]}, {r[i['n_b']]} | "
                    f"{r[i['median_min_a']]:.4f}, {r[i['median_min_b']]:.4f} | {r[i['U']]:g} | {_p(r[i['p']])} | "
                    f"{_p(r[i['p_bonferroni']])} | {r[i['common_language']]:.2f} | {r[i['rank_biserial']]:+.2f} |")
    return "\n".join(rows)
