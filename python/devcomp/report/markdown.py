"""The text of a study's report.md: one template (`REPORT`, the standard library's `string.Template`)
filled from the study's tables, and a small function for each part that depends on the study (the
paper's table, the tests, the figures, the best runs). Its Markdown tables serve `compare` too.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from string import Template

from .. import tasks
from ..analysis import (
    PAPER_CLAIM,
    PAPER_PAIRS,
    POWER_TRIALS,
    RUNS,
    SPECIALISATION,
    BestRun,
    Results,
    Table,
    paper_shift,
)
from ..analysis.columns import listed
from ..analysis.cost import paper_envs
from ..analysis.format import missing, number, p_value
from ..analysis.results import OTHER_TASK as RUN_OF_OTHER_TASK
from ..sim import SimConfig
from ..study import presets
from ..study.model import Variant
from ..tasks.mujoco import MujocoTask, settings as mujoco_settings

# A backslash at a line's end joins it to the next: each paragraph is one line of Markdown.
REPORT = Template("""\
# Study report: `${name}`${on_task}

## Settings

${task_line}- Treatments: ${treatments}.
- E = ${envs}; seeds ${first_seed}..${last_seed} (${seeds} per cell).${left_out}
- Population P = ${population}, control-equivalent budget G = ${generations} generations \
(${generations_text}); every run spends G x P x E nominal simulations.
- Simulations of ${steps} steps${simulator}
- The paper: P = ${paper_population}, G = ${paper_generations}, ${paper_seeds} runs per cell. This \
study's budget per run is ${budget_share} of the paper's.
- Runs: **${finished} of ${total} finished** (${partial} partial, ${new} not started${other_task}). Only finished runs \
are analysed.

${departures}${problems}## ${table_heading}

Median over runs of the run champion's non-developmental fitness in its worst environment, with a \
95% percentile-bootstrap interval (${resamples} resamples, seed ${seed}); `std` is the standard \
deviation over runs${table_paper} scores ${stand_still} here${baseline_detail}.

${paper_table}

Full table with the maximum: [table.csv](table.csv), [table.md](table.md).

## Mann-Whitney U on the run champions' minimum fitness

Two-sided, at each E, in families Bonferroni-corrected on their own: `paper`, the paper's 3 pairs \
(DC-control, DC-random, control-random); `dc-reverse`, DC against reverse DC, a planned test of its \
own; `other`, every other pair, one exploratory family. p is exact (scipy's exact distribution \
without ties, the distribution conditional on the ties counted in full while C(n_a + n_b, n_a) <= \
10^6) or a seeded permutation test of 10^5 resamples past that; `method` says which. \
Common-language effect size CL = U / (n_a n_b), the chance that a run of `a` beats one of `b` \
(ties count half), with its 95% percentile-bootstrap interval, except at complete separation (CL 0 or \
1), where no resample can break it and the interval would collapse to the point; rank-biserial \
r = 2 CL - 1. ${power_text}

${tests}

## When champions forget

A generational champion is a *specialist* when its worst-environment static fitness is below \
standing still (${specialist_line}): it does worse in some world than not moving at all. Per \
treatment: ${specialisation_words}. See the `specialisation` figure for every run, and \
[runs.md](runs.md) ([CSV](runs.csv)) for its numbers: per run, ${runs_words}.

${specialisation_table}

## Faults

${faults_text} Evaluations count reused results too.

${faults_table}

## Figures

${figures}${best_runs}## Cost

Measured over this study's run log: ${simulations} simulations in ${core_hours} core-hours, \
${ms_per_simulation} ms per ${published_steps}-step simulation on one core. At the measured shares of \
simulations actually run (reuse), the paper preset (`--preset paper`: ${paper_seeds} seeds x \
${paper_treatments} x E = ${paper_envs}, P = ${paper_population}, G = ${paper_generations}) would take \
about **${paper_core_hours} core-hours**. Shares for an E this study did not run are the expected ones \
(docs/evolution.md) scaled by what was measured at another E${paper_cache}; see [cost.md](cost.md).
""")

# The parts of the report that differ on a task other than the published quadruped; the paper's
# numbers, its claim and the power to see its effect belong beside its own robot only.
PUBLISHED = {
    "table_heading": "The paper's table: run champions' minimum (and maximum) fitness",
    "table_paper": ", what the paper's +/- appears to be. The paper's value is beside ours. A robot that stands still",
    "faults_text": "Simulations the core stopped because a body left the arena or went non-finite; each scores 0 "
    "(docs/simulation.md).",
}
POWER_TEXT = Template(
    "The paper: ${paper_claim}. `power`: the chance that the test, at its sample sizes and its family's "
    "Bonferroni level, finds the paper's own effect for that pair (normal samples shifted by the paper's "
    "difference over its pooled spread, ${effects}; ${power_trials} Monte-Carlo trials of the exact test); none "
    "where the paper gives no numbers for the pair. Below 0.8, a non-significant result says little."
)
POWER_OTHER_TASK = "No `power`: the paper's effect sizes are its quadruped's, so they are not a yardstick here."
OTHER_TASK = {
    "table_heading": "Run champions' minimum (and maximum) fitness",
    "table_paper": ". The paper's numbers are its quadruped's and are not set beside another task. A zero "
    "controller (every weight 0: the body makes no move)",
    "faults_text": "Simulations the task counted as faults (for a MuJoCo body: an increase of MuJoCo's bad "
    "position, velocity or acceleration warnings; docs/tasks.md).",
}

CAPTIONS = {
    "fitness": "Median max (top) and min (bottom) static fitness of the generational champions, "
    "95% bootstrap bands, over the nominal-simulation budget; dotted: standing still.",
    "compression": "Compression: the champion's mean distance between base and targets (DC: W0 "
    "to each We; reverse DC: each Be to T), mean over runs with a 95% band; hatched: drift with no "
    "selection from each run's generation-0 champion, between its champion changes and one mutation "
    "a generation (devcomp.drift), mean over runs.",
    "dc-vs-reverse-dc": "DC against reverse DC at each E: median min fitness with 95% bands.",
    "champions": "Run champions' static fitness in each environment, log scale; points are runs.",
    "specialisation": "Every run's generational champion over the budget: worst environment solid (thick "
    "for a run that ends as a specialist), best environment dashed; dotted: standing still.",
}


def report_markdown(
    results: Results,
    tables: dict[str, Table],
    cost: dict,
    figures: Sequence[str],
    notes: Sequence[str],
    resamples: int,
    seed: int,
    best_runs: Sequence[BestRun] = (),
    linear: Collection[str] = (),
) -> str:
    """report.md: `figures` are the names drawn, `notes` what their axes clipped, `best_runs` the
    best runs replayed and drawn, `linear` the figures whose fitness axis is linear rather than
    log (fitness at or below zero)."""
    s = results.study
    task = results.task
    quadruped = task.name == tasks.DEFAULT
    paper = presets.PRESETS["paper"]
    labels = {v.name: v.label for v in results.variants}
    if quadruped:
        simulator = " (the published robot)." if s.sim == SimConfig() else f"; simulator settings {s.sim.to_dict()}."
    else:
        taken = {k: v for k, v in s.sim.to_dict().items() if k in task.accepts and k != "steps"}
        simulator = f"; the settings the task takes: {taken}."
    return REPORT.substitute(
        **(PUBLISHED if task.published else OTHER_TASK),
        power_text=_power_text(s.envs) if task.published else POWER_OTHER_TASK,
        on_task="" if quadruped else f" on task `{task.name}`",
        task_line=""
        if quadruped
        else f"- Task: `{task.name}`, {task.label}; environments {', '.join(task.env_names[: max(s.envs)])}.\n",
        baseline_detail="" if quadruped else _baseline_text(results),
        departures=_departures_text(task, s.sim, max(s.envs)),
        name=results.study_dir.name,
        # a variant's label has commas of its own ("DC, lexicase"): semicolons between labels
        treatments="; ".join(v.label for v in results.variants),
        envs=", ".join(map(str, s.envs)),
        first_seed=min(s.seeds),
        last_seed=max(s.seeds),
        seeds=len(s.seeds),
        left_out=_left_out_text(results.left_out_seeds),
        population=s.population,
        generations=s.generations,
        generations_text=_generations_text(results),
        steps=s.sim.steps,
        simulator=simulator,
        paper_population=paper.population,
        paper_generations=paper.generations,
        paper_seeds=paper.seeds,
        budget_share=f"{results.budget_share:.2%}",
        finished=results.states["finished"],
        total=sum(results.states.values()),
        partial=results.states["partial"],
        new=results.states["new"],
        other_task=f", {n} {RUN_OF_OTHER_TASK}" if (n := results.states.get(RUN_OF_OTHER_TASK, 0)) else "",
        problems=_problems_text(results.problems),
        resamples=resamples,
        seed=seed,
        stand_still=f"{results.stand_still:.4f}",
        specialist_line=_specialist_line(results.specialist_line, results.stand_still),
        paper_table=paper_table(tables["table"], labels, task.published),
        tests=tests_text(tables["tests"], labels, task.published),
        specialisation_words=listed(SPECIALISATION.phrases()),
        runs_words=listed(RUNS.phrases()),
        specialisation_table=tables["specialisation"].markdown(),
        faults_table=tables["faults"].markdown() + faulted_champions_text(results),
        figures=_figures_text(figures, notes, linear),
        best_runs=_best_runs_text(best_runs, quadruped),
        simulations=f"{cost['measured_simulations']:,}",
        core_hours=f"{cost['measured_core_seconds'] / 3600:.2f}",
        ms_per_simulation=f"{cost['overall_core_ms_per_simulation']:.1f}",
        published_steps=SimConfig().steps,
        paper_treatments=", ".join(paper.treatments),
        paper_envs=", ".join(map(str, paper_envs(results))),
        paper_core_hours=f"{cost['paper_core_hours']:,.0f}",
        paper_cache="; random search below the preset's largest E simulates only the hits it checks, its "
        "simulations being those of its seed's run at the largest E (the simulation cache, docs/study.md)"
        if cost["paper_covered"]
        else "",
    )


def _power_text(envs: Sequence[int]) -> str:
    """The power paragraph, with the paper's effect for each of its pairs at each E of the study
    (the paper's table has E = 2, 3 and 4; at another E it gives none)."""

    def pair(e: int, a: str, b: str) -> str:
        return f"{Variant(a).label} over {Variant(b).label} {paper_shift(e, a, b):.2f}"

    at = [e for e in envs if not math.isnan(paper_shift(e))]
    effects = "; ".join(f"at E = {e}: " + ", ".join(pair(e, a, b) for a, b in PAPER_PAIRS) for e in at)
    return POWER_TEXT.substitute(
        paper_claim=PAPER_CLAIM, power_trials=POWER_TRIALS, effects=effects or "the paper gives none at this E"
    )


def _departures_text(task: tasks.Task, config: SimConfig, envs: int) -> str:
    """On a MuJoCo task, the departures from the paper's network that remain in this study's runs
    (docs/tasks.md): its motor model and observations as its config reads, the body's sensors and
    cue for the paper's touch and light, Gymnasium's reward, and termination where the body has it."""
    if not isinstance(task, MujocoTask):
        return ""
    motor, observations = mujoco_settings(config)
    body = task.body
    if motor == "torque":
        motor_text = (
            "the torque model (each motor value m is the actuator's control itself), not the joint-angle "
            "target that the paper's motor neuron sets and a servo reaches"
        )
    else:
        motor_text = (
            f"a servo to a joint-angle target on each joint's own range at a rate of {1 / body.servo_damping:.1f}/s "
            "with a finite gain, capped at the actuator's control range, not ODE's velocity motor at 1.0/s on "
            "+-45 degrees"
        )
    if observations == "raw":
        observations_text = "raw, as Gymnasium returns them, not in the paper's [0, 1]"
    else:
        observations_text = (
            "centred and scaled into [-1, 1] by the task's fixed calibration (the width of the paper's [0, 1], "
            "not its range)"
        )
    cue = len(task.cue(envs, 0))
    termination = (
        "; an episode ends when the body is unhealthy (fallen), where every published simulation runs all its steps"
        if body.terminate_when_unhealthy
        else ""
    )
    return (
        f"**Departures from the paper's network** in these runs (motor `{motor}`, observations `{observations}`; "
        f"docs/tasks.md): the motor is {motor_text}; the sensors are the body's {body.observations} observations, "
        f"{observations_text}, and a direction cue of {cue} input{'s' if cue > 1 else ''}, not the paper's four "
        f"touch sensors and a light; fitness is Gymnasium's reward, not the mean 1/d^2 of the light{termination}. "
        "The network itself (no hidden layer, no bias, tau, the initial weights, the developmental schedule) is "
        "the paper's.\n\n"
    )


def _baseline_text(results: Results) -> str:
    """What the zero controller scores in each environment of the largest E (the median is the line)."""
    each = ", ".join(f"{name} {value:.4f}" for name, value in results.zero_controller.items())
    return f" (the median over the environments at E = {max(results.study.envs)}: {each})"


def _left_out_text(left_out: Sequence[int]) -> str:
    if not left_out:
        return ""
    seeds = ", ".join(map(str, left_out))
    # --seeds at the lowest seed left out selects the same seeds, contiguous or not
    return f" The study's seeds {seeds} are left out of this report (`analyze --seeds {min(left_out)}`)."


def _specialist_line(line: float, stand_still: float) -> str:
    """The specialists' line as the report shows it: where it is not the standing still the report
    names (a task whose zero controller scores differently across worlds), it says what it is."""
    if f"{line:.4f}" == f"{stand_still:.4f}":
        return f"{line:.4f}"
    return f"{line:.4f}, the zero controller's score in its worst environment"


def _problems_text(problems: Sequence[str]) -> str:
    if not problems:
        return ""
    return (
        "Runs that could not be read (counted as partial, or as runs of another task):\n\n"
        + "".join(f"- {p}\n" for p in problems)
        + "\n"
    )


def _caption(name: str, linear: Collection[str]) -> str:
    if name not in linear:
        return CAPTIONS[name]
    return (
        CAPTIONS[name].replace(", log scale", "")
        + " Fitness on a linear axis: some values are at or below zero, which a log axis cannot show."
    )


def _figures_text(figures: Sequence[str], notes: Sequence[str], linear: Collection[str] = ()) -> str:
    """Each figure with its caption, then what the axes clipped (or that nothing was)."""
    text = "".join(f"![{name}]({name}.png)\n\n{_caption(name, linear)} ([SVG]({name}.svg))\n\n" for name in figures)
    if "dc-vs-reverse-dc" not in figures:
        text += "(No DC against reverse DC figure: the study lacks DC or reverse DC.)\n\n"
    if notes:
        text += (
            "Axes are set from the data robustly, so that one blown-up run cannot flatten a panel; "
            "what was clipped:\n\n"
        )
        text += "".join(f"- {n}\n" for n in notes) + "\n"
    else:
        text += "No axis was clipped: every median and band is inside its panel.\n\n"
    return text


def _best_runs_text(best_runs: Sequence[BestRun], quadruped: bool = True) -> str:
    if not best_runs:
        return ""
    drawn = "drawn top down" if quadruped else "drawn from the per-step arrays its replay records"
    text = (
        "## What the best runs do\n\n"
        "Per treatment and E, the run whose champion has the highest worst-environment fitness, "
        f"re-simulated from its run directory (every fitness equal to the recorded one) and {drawn}: "
        "static simulations solid, developing ones dashed. `python -m devcomp.replay RUN_DIR` "
        "draws any run, with time series and an animation.\n\n"
    )
    return text + "".join(f"![{b.variant.label}, E = {b.envs}, seed {b.seed}]({b.name}.png)\n\n" for b in best_runs)


def _generations_text(results: Results) -> str:
    """What each variant's budget rule makes of G, e.g. "DC and reverse DC run 60, control 120"."""
    by_count: dict[int, list[str]] = {}
    for v, g in results.generations.items():
        by_count.setdefault(g, []).append(v.label)
    return "; ".join(
        f"{' and '.join(names)} run{'s' if len(names) == 1 else ''} {g} generations" for g, names in by_count.items()
    )


def _markdown(header: Sequence[str], rows: Sequence[Sequence[str]], drop: Collection[str] = ()) -> str:
    """A Markdown table of already written cells, leaving out the columns `drop` names."""
    keep = [k for k, h in enumerate(header) if h not in drop]
    lines = ["| " + " | ".join(header[k] for k in keep) + " |", "|" + "---|" * len(keep)]
    return "\n".join(lines + ["| " + " | ".join(row[k] for k in keep) + " |" for row in rows])


#: the columns of the paper's numbers, left out beside a task other than the published quadruped
PAPER_COLUMNS = (
    "paper: median min +/- spread",
    "runs below the paper's median (sign test p)",
    "paper: median max +/- std",
)


def paper_table(t: Table, labels: dict[str, str], published: bool = True) -> str:
    """The paper's table in Markdown: our medians with their intervals beside the paper's values
    (`published`: the study's task is the paper's quadruped; otherwise without the paper's columns)."""
    i = {c: k for k, c in enumerate(t.columns)}
    header = [
        "E",
        "treatment",
        "runs",
        "median min fitness [95% CI]",
        "std",
        PAPER_COLUMNS[0],
        PAPER_COLUMNS[1],
        "median max fitness [95% CI]",
        PAPER_COLUMNS[2],
    ]
    rows = []
    for r in t.rows:

        def ci(prefix, r=r):
            v, lo, hi = r[i[f"median_{prefix}"]], r[i[f"{prefix}_ci_low"]], r[i[f"{prefix}_ci_high"]]
            if missing(v):
                return "-"
            return f"{v:.4f} [{lo:.4f}, {hi:.4f}]" if not missing(lo) else f"{v:.4f}"

        paper = (
            "-"
            if missing(r[i["paper_median_min"]])
            else f"{r[i['paper_median_min']]:.4f} +/- {r[i['paper_spread_min']]:.4f}"
        )
        std = "-" if missing(r[i["std_min"]]) else f"{r[i['std_min']]:.4f}"
        paper_max = (
            "-"
            if missing(r[i["paper_median_max"]])
            else f"{r[i['paper_median_max']]:.2f} +/- {r[i['paper_spread_max']]:.3f}"
        )
        below = (
            "-"
            if missing(r[i["below_paper_min"]])
            else f"{r[i['below_paper_min']]} of {r[i['runs']]} ({p_value(r[i['sign_test_p']])})"
        )
        rows.append(
            [
                str(r[i["E"]]),
                labels[r[i["treatment"]]],
                str(r[i["runs"]]),
                ci("min"),
                std,
                paper,
                below,
                ci("max"),
                paper_max,
            ]
        )
    return _markdown(header, rows, () if published else PAPER_COLUMNS)


def _interval(low: float, high: float) -> str:
    return "" if missing(low) else f"[{low:.2f}, {high:.2f}]"


def common_language_text(cl: float, low: float, high: float) -> str:
    """CL with its bootstrap interval; at complete separation (CL 0 or 1) no resample can break it,
    so the interval collapses to the point and is named for what it is instead of printed."""
    if cl in (0.0, 1.0):
        return f"{cl:.2f} (complete separation)"
    return f"{cl:.2f} {_interval(low, high)}"


def tests_text(t: Table, labels: dict[str, str], published: bool = True) -> str:
    """The Mann-Whitney tests in Markdown, or why there are none; the power to see the paper's
    effect only where the study's task is the paper's quadruped (`published`)."""
    if not t.rows:
        return "(No test: fewer than two treatments with at least two finished runs.)"
    i = {c: k for k, c in enumerate(t.columns)}
    header = ["E", "family", "a vs b", "n", "median min a, b", "U", "p (method)", "p Bonferroni (pairs)"]
    header += ["CL [95% CI]", "r", "power"]
    rows = []
    for r in t.rows:
        power = r[i["power_at_paper_effect"]]
        rows.append(
            [
                str(r[i["E"]]),
                str(r[i["family"]]),
                f"{labels[r[i['a']]]} vs {labels[r[i['b']]]}",
                f"{r[i['n_a']]}, {r[i['n_b']]}",
                f"{r[i['median_min_a']]:.4f}, {r[i['median_min_b']]:.4f}",
                f"{r[i['U']]:g}",
                f"{p_value(r[i['p']])} ({r[i['method']]})",
                f"{p_value(r[i['p_bonferroni']])} ({r[i['pairs']]})",
                common_language_text(r[i["common_language"]], r[i["cl_low"]], r[i["cl_high"]]),
                f"{r[i['rank_biserial']]:+.2f}",
                "-" if missing(power) else number(power, 2),
            ]
        )
    return _markdown(header, rows, () if published else ("power",))


def faulted_champions_text(results: Results) -> str:
    """The runs whose champion has a faulted simulation, named after the faults table; nothing when
    there are none (a faulted simulation's score and rank: docs/tasks.md, "Faults")."""
    named = [
        f"`{v.name}` E={e} seed {seed}"
        for (v, e), g in sorted(results.groups.items(), key=lambda item: (item[0][1], item[0][0].sort_key()))
        for seed, faulted in zip(g.seeds, g.champion_faulted)
        if faulted
    ]
    if not named:
        return ""
    return (
        f"\n\nRun champions with a faulted simulation ({len(named)}): {', '.join(named)} (what a faulted "
        'simulation scores, and how its genome ranks: docs/tasks.md, "Faults").'
    )
