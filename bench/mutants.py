"""Mutation testing of the modules that hold devcomp's guarantees (docs/testing.md).

    nice -n 10 .venv/bin/python bench/mutants.py [--python] [--only TEXT] [--tests-from REF]
                                                  [--ref REF | --worktree] [--copy DIR] [--json FILE] [--list]

Each mutant is one small plausible bug (an operator swapped, a bound moved, a statement dropped)
on a chosen line of stats, runio, evolution's driver and contract, the simulation cache,
mutation, selection, or the C++ development and episode code. The script copies the tree
(`git archive` of `--ref`, default HEAD, or `--worktree`: the working tree's tracked and new
files) to a scratch directory, never touching this one, and gives the copy its own virtual
environment over this one's installed packages. For every mutant it plants the change in the
copy, runs the tests related to that module (C++ mutants: rebuilds the core and the Python
extension in the copy, then runs the GoogleTest binary and the simulator's Python tests), and
takes the change out again. A mutant is killed when a test fails, survives when all pass.
Printed: each mutant's fate, the survivors with their change, and the score killed / mutants.

`--tests-from REF` runs the tests of another commit against the same mutants (the score of an
older suite); test files missing there are left out. `--python` skips the C++ mutants (no build:
the copy uses the installed extension). It is not part of the test suite or CI: a developer runs
it when changing these modules, and records what survives in docs/testing.md. On 2 cores
shared with a study (load average about 10) everything took 43 minutes, the Python mutants 14 of
them (docs/testing.md).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import site
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CPP = "cpp"  # the tests of a C++ mutant: the GoogleTest binary, then the pytest selection


@dataclass(frozen=True)
class Mutant:
    name: str
    path: str  # relative to the tree
    old: str  # occurs exactly once in the file
    new: str
    tests: tuple[str, ...]  # pytest arguments; CPP first for a C++ mutant


G = "tests/py/test_guarantees.py::"
STATS = (
    "tests/py/test_stats.py",
    G + "test_ties_only_across_the_samples_take_the_exact_conditional_test",
    G + "test_the_exact_p_equals_the_enumeration_on_random_small_tied_samples",
    G + "test_the_permutation_fallback_never_reports_p_zero",
)
RUNIO = ("tests/py/test_runio.py", G + "test_a_checkpoint_of_the_right_shapes_but_wrong_content_is_refused")
DRIVER = (
    G + "test_an_interrupt_saves_the_last_completed_generation_not_the_last_checkpoint",
    "tests/py/test_failures.py::test_an_interrupt_during_generation_0_does_not_claim_a_kept_generation",
    "tests/py/test_failures.py::test_resume_keeps_checkpoint_every_unless_told_otherwise",
    "tests/py/test_evolution.py::test_stop_and_resume_equals_uninterrupted",
    "tests/py/test_runio.py",
)
CONTRACT = ("tests/py/test_plugin_checks.py",)
SIMCACHE = (
    "tests/py/test_simcache.py",
    G + "test_the_cache_key_holds_a_timed_schedules_onsets",
    G + "test_a_cached_fault_is_believed_only_as_the_simulation_gave_it",
)
MUTATION = (
    "tests/py/test_mutation.py",
    "tests/py/test_evolution.py::test_mutation_changes_exactly_one_weight_and_stays_in_range",
    "tests/py/test_golden.py::test_truncation_run_directories_equal_those_of_version_0_1",
    "-k",
    "not neutral",
)
SELECTION = (
    "tests/py/test_selection.py",
    "tests/py/test_evolution.py::test_selection_keeps_the_best_and_ties_keep_the_parent",
    "tests/py/test_evolution.py::test_selection_property",
)
SIMULATOR = (
    CPP,
    "tests/py/test_golden.py",
    "tests/py/test_sim.py",
    "tests/py/test_schedules.py",
    "tests/py/test_api_inputs.py",
)

STATS_PY = "python/devcomp/stats.py"
CHECKPOINT_PY = "python/devcomp/runio/checkpoint.py"
DRIVER_PY = "python/devcomp/evolution/driver.py"
CONTRACT_PY = "python/devcomp/evolution/contract.py"
SIMCACHE_PY = "python/devcomp/study/simcache.py"
MUTATION_PY = "python/devcomp/mutation.py"
SELECTION_PY = "python/devcomp/selection.py"
DEVELOPMENT = "cpp/devcomp/development.hpp"
SIMULATE = "cpp/devcomp/simulate.cpp"

MUTANTS = [
    # stats
    Mutant(
        "stats: ties looked for within each sample only",
        STATS_PY,
        "if len(np.unique(pooled)) == len(pooled):",
        "if len(np.unique(x)) == len(x) and len(np.unique(y)) == len(y):",
        STATS,
    ),
    Mutant(
        "stats: upper tail without the observed sum",
        STATS_PY,
        "upper = counts[sums >= observed].sum() / total",
        "upper = counts[sums > observed].sum() / total",
        STATS,
    ),
    Mutant(
        "stats: one tail, not two",
        STATS_PY,
        "float(min(1.0, 2 * min(upper, lower)))",
        "float(min(1.0, min(upper, lower)))",
        STATS,
    ),
    Mutant(
        "stats: U's offset off by n_a",
        STATS_PY,
        "offset = len(x) * (len(x) + 1)",
        "offset = len(x) * (len(x) - 1)",
        STATS,
    ),
    Mutant(
        "stats: enumeration limit exclusive",
        STATS_PY,
        "math.comb(len(pooled), len(x)) <= ENUMERATION_LIMIT",
        "math.comb(len(pooled), len(x)) < ENUMERATION_LIMIT",
        STATS,
    ),
    Mutant(
        "stats: permutation p without the +1",
        STATS_PY,
        "upper = (1 + np.sum(drawn >= observed)) / (PERMUTATIONS + 1)",
        "upper = np.sum(drawn >= observed) / PERMUTATIONS",
        STATS,
    ),
    Mutant("stats: Bonferroni not capped at 1", STATS_PY, "min(1.0, test.p * family)", "test.p * family", STATS),
    Mutant(
        "stats: sign test counts ties as below",
        STATS_PY,
        "below, n = int(np.sum(x < median)), int(np.sum(x != median))",
        "below, n = int(np.sum(x <= median)), int(np.sum(x != median))",
        STATS,
    ),
    # runio: what a checkpoint must hold
    Mutant(
        "runio: weights checked against +1 only",
        CHECKPOINT_PY,
        'np.all(np.abs(a["genomes"]) <= 1.0)',
        'np.all(a["genomes"] <= 1.0)',
        RUNIO,
    ),
    Mutant(
        "runio: scores not checked against the fitness",
        CHECKPOINT_PY,
        'and np.array_equal(a["scores"], a["fitness"].mean(axis=1))',
        "",
        RUNIO,
    ),
    Mutant(
        "runio: evaluations counted from generation 1",
        CHECKPOINT_PY,
        'if int(a["evaluations"]) != (generation + 1) * p * n:',
        'if int(a["evaluations"]) != generation * p * n:',
        RUNIO,
    ),
    Mutant(
        "runio: the table's length not checked",
        CHECKPOINT_PY,
        "table.dtype != table_dtype or table.shape != (generation + 1,)",
        "table.dtype != table_dtype",
        RUNIO,
    ),
    Mutant(
        "runio: another run's checkpoint accepted", CHECKPOINT_PY, "    if theirs != identity:", "    if False:", RUNIO
    ),
    Mutant(
        "runio: shapes not checked",
        CHECKPOINT_PY,
        "if a[name].shape != shape or a[name].dtype != np.dtype(kind):",
        "if a[name].dtype != np.dtype(kind):",
        RUNIO,
    ),
    # evolution's driver
    Mutant(
        "driver: no save on Ctrl-C",
        DRIVER_PY,
        "if run_dir is not None and evo.state is not None and saved != evo.completed:",
        "if False:",
        DRIVER,
    ),
    Mutant(
        "driver: checkpoints one generation late",
        DRIVER_PY,
        "evo.current.generation % checkpoint_every == 0",
        "(evo.current.generation + 1) % checkpoint_every == 0",
        DRIVER,
    ),
    Mutant(
        "driver: no final save",
        DRIVER_PY,
        "    if run_dir is not None and saved != evo.completed:\n        _save(run_dir, evo, on_save)\n",
        "",
        DRIVER,
    ),
    Mutant(
        "driver: a run at its budget refused on resume",
        DRIVER_PY,
        "if evo.completed > target:",
        "if evo.completed >= target:",
        DRIVER,
    ),
    Mutant("driver: resume ignores the saved checkpoint_every", DRIVER_PY, "saved.checkpoint_every or ", "", DRIVER),
    # evolution's contract with plug-ins
    Mutant(
        "contract: no lower bound on children",
        CONTRACT_PY,
        "children.min() >= -1.0 and children.max() <= 1.0",
        "children.max() <= 1.0",
        CONTRACT,
    ),
    Mutant(
        "contract: a trait's dtype not checked", CONTRACT_PY, " or value.dtype != traits[name].dtype:", ":", CONTRACT
    ),
    Mutant(
        "contract: an unreported change accepted", CONTRACT_PY, "if (really & ~changed).any():", "if False:", CONTRACT
    ),
    Mutant("contract: repeated survivors accepted", CONTRACT_PY, "    if len(again):", "    if False:", CONTRACT),
    Mutant(
        "contract: champion index past the pool accepted",
        CONTRACT_PY,
        "not 0 <= best < pool",
        "not 0 <= best <= pool",
        CONTRACT,
    ),
    Mutant(
        "contract: negative survivor indices accepted",
        CONTRACT_PY,
        "outside = indices[(indices < 0) | (indices >= pool)]",
        "outside = indices[indices >= pool]",
        CONTRACT,
    ),
    # the simulation cache
    Mutant(
        "simcache: onsets left out of the key",
        SIMCACHE_PY,
        "                h.update(t[i].tobytes())",
        "                pass",
        SIMCACHE,
    ),
    Mutant(
        "simcache: environment left out of the key",
        SIMCACHE_PY,
        "            h.update(env[i].tobytes())\n",
        "",
        SIMCACHE,
    ),
    Mutant(
        "simcache: a verified hit's fault not compared",
        SIMCACHE_PY,
        ") & (\n                    got_faults[checked] == faults[rows[checked]]\n                )",
        ")",
        SIMCACHE,
    ),
    Mutant(
        "simcache: the record check leaves out the fitness",
        SIMCACHE_PY,
        "key + fitness.tobytes() + fault.tobytes()",
        "key + fault.tobytes()",
        SIMCACHE,
    ),
    Mutant("simcache: a fault byte past 1 believed", SIMCACHE_PY, " or fault > 1:", ":", SIMCACHE),
    Mutant(
        "simcache: a torn record not trimmed",
        SIMCACHE_PY,
        "            if size % RECORD.itemsize:",
        "            if False:",
        SIMCACHE,
    ),
    # mutation
    Mutant(
        "mutation: every chosen weight reported changed",
        MUTATION_PY,
        "changed[child, sheet] = new != old",
        "changed[child, sheet] = True",
        MUTATION,
    ),
    Mutant(
        "mutation: adaptive sigma not bounded",
        MUTATION_PY,
        "np.exp(tau * rng.standard_normal(len(old))), *self.sigma_bounds)",
        "np.exp(tau * rng.standard_normal(len(old))), 0.0, np.inf)",
        MUTATION,
    ),
    Mutant("mutation: tau = 1 / weights", MUTATION_PY, "tau = 1.0 / np.sqrt(weights)", "tau = 1.0 / weights", MUTATION),
    Mutant(
        "mutation: base-only mutates sheet 1",
        MUTATION_PY,
        "return np.zeros(count, dtype=np.int64)",
        "return np.ones(count, dtype=np.int64)",
        MUTATION,
    ),
    Mutant(
        "mutation: adaptive step unclipped",
        MUTATION_PY,
        "return np.clip(old + sigma * rng.standard_normal(len(old)), -1.0, 1.0), {",
        "return old + sigma * rng.standard_normal(len(old)), {",
        MUTATION,
    ),
    Mutant(
        "mutation: row and column drawn in the other order",
        MUTATION_PY,
        "row = rng.integers(rows, size=count)\n        col = rng.integers(cols, size=count)",
        "col = rng.integers(cols, size=count)\n        row = rng.integers(rows, size=count)",
        MUTATION,
    ),
    # selection
    Mutant(
        "selection: unstable sort",
        SELECTION_PY,
        'return np.argsort(-values, kind="stable")',
        "return np.argsort(-values)",
        SELECTION,
    ),
    Mutant(
        "selection: lexicase keeps only the strictly best",
        SELECTION_PY,
        "candidates = candidates[values >= values.max() - epsilon[case]]",
        "candidates = candidates[values > values.max() - epsilon[case]]",
        SELECTION,
    ),
    Mutant(
        "selection: afpo takes a front that does not fit",
        SELECTION_PY,
        "if len(order) + len(front) <= mu:",
        "if len(order) + len(front) <= mu + 1:",
        SELECTION,
    ),
    Mutant(
        "selection: dominance without strictness",
        SELECTION_PY,
        "dominates = older_or_equal & not_worse & strictly",
        "dominates = older_or_equal & not_worse",
        SELECTION,
    ),
    Mutant(
        "selection: worst-env takes the best environment",
        SELECTION_PY,
        "return pool.env_scores.min(axis=1)",
        "return pool.env_scores.max(axis=1)",
        SELECTION,
    ),
    Mutant(
        "selection: lexicase epsilon zero",
        SELECTION_PY,
        "epsilon = np.nan_to_num(epsilon)",
        "epsilon = np.zeros_like(epsilon)",
        SELECTION,
    ),
    # C++ development
    Mutant(
        "development: linear over T steps, not T-1",
        DEVELOPMENT,
        "  const double last = steps - 1;",
        "  const double last = steps;",
        SIMULATOR,
    ),
    Mutant(
        "development: b = t/(T-1), algebraically equal, not the published rounding",
        DEVELOPMENT,
        "return {1.0 - t / last, 1.0 - (last - t) / last};",
        "return {1.0 - t / last, t / last};",
        SIMULATOR,
    ),
    Mutant(
        "development: a step switches one step late",
        DEVELOPMENT,
        "w[k] = t < switch_[k] ? w0_[k] : we_[k];",
        "w[k] = t <= switch_[k] ? w0_[k] : we_[k];",
        SIMULATOR,
    ),
    Mutant(
        "development: sigmoid and power not clamped to their ends",
        DEVELOPMENT,
        "w[k] = std::min(std::max(w0_[k] + s * span_[k], low_[k]), high_[k]);",
        "w[k] = w0_[k] + s * span_[k];",
        SIMULATOR,
    ),
    # C++ episode
    Mutant(
        "episode: fitness over T-1 steps",
        SIMULATE,
        "return {light_sum / config.steps, {}};",
        "return {light_sum / (config.steps - 1), {}};",
        SIMULATOR,
    ),
    Mutant(
        "episode: light not clipped",
        SIMULATE,
        "const double light = std::min(robot.light(), config.light_clip);",
        "const double light = robot.light();",
        SIMULATOR,
    ),
    Mutant(
        "episode: signed touch reads +1 when off",
        SIMULATE,
        "config.signed_touch ? -1.0 : 0.0",
        "config.signed_touch ? 1.0 : 0.0",
        SIMULATOR,
    ),
    Mutant(
        "episode: weights of -1 refused",
        SIMULATE,
        "if (w >= low && w <= high) continue;",
        "if (w > low && w <= high) continue;",
        SIMULATOR,
    ),
    Mutant(
        "episode: a batch's fault flag inverted",
        SIMULATE,
        "faults[k] = !outcome.fault.empty();",
        "faults[k] = outcome.fault.empty();",
        SIMULATOR,
    ),
]


# ---------------------------------------------------------------- the copy


def _extract(ref: str, dest: Path, paths: tuple[str, ...] = (".",)) -> None:
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", ref, "--", *paths, ":!docs/results"],
        check=True,
        capture_output=True,
    ).stdout
    with tempfile.TemporaryFile() as f:
        f.write(archive)
        f.seek(0)
        with tarfile.open(fileobj=f) as tar:
            tar.extractall(dest, filter="data")


def make_copy(dest: Path, ref: str | None, tests_from: str | None) -> None:
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    if ref is None:  # the working tree: tracked and new files, not ignored ones
        listed = subprocess.run(
            ["git", "-C", str(ROOT), "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            check=True,
            capture_output=True,
        ).stdout.decode()
        for name in filter(None, listed.split("\0")):
            source = ROOT / name
            if name.startswith("docs/results/") or not source.is_file():
                continue
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, dest / name)
    else:
        _extract(ref, dest)
    if tests_from is not None:
        shutil.rmtree(dest / "tests")
        _extract(tests_from, dest, ("tests",))
    # a virtual environment of its own over this one's packages (a plain path in a .pth file, so
    # the editable install's finder, which would import this tree, is not run)
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(dest / ".venv")], check=True)
    (purelib,) = Path(dest / ".venv").glob("lib/python*/site-packages")
    paths = [str(dest / "python"), *site.getsitepackages()]
    (purelib / "devcomp-mutants.pth").write_text("\n".join(paths) + "\n")


def python_of(copy: Path) -> Path:
    return copy / ".venv" / "bin" / "python"


def build(copy: Path, configure: bool) -> bool:
    """The core, its tests and the Python extension, built in the copy; the extension put in its package."""
    out = copy / "build" / "mutants"
    if configure:
        pybind = subprocess.run(
            [sys.executable, "-m", "pybind11", "--cmakedir"], check=True, capture_output=True, text=True
        ).stdout.strip()
        subprocess.run(
            [
                "cmake",
                "-S",
                str(copy),
                "-B",
                str(out),
                "-DCMAKE_BUILD_TYPE=Release",
                "-DDEVCOMP_BUILD_PYTHON=ON",
                "-DDEVCOMP_BUILD_TESTS=ON",
                f"-Dpybind11_DIR={pybind}",
                f"-DPython_EXECUTABLE={sys.executable}",
            ],
            check=True,
            capture_output=True,
        )
    done = subprocess.run(
        ["cmake", "--build", str(out), "-j2", "--target", "_core", "devcomp_tests"], capture_output=True
    )
    if done.returncode != 0:
        return False
    for old in (copy / "python" / "devcomp").glob("_core*.so"):
        old.unlink()
    (module,) = out.glob("_core*.so")
    shutil.copy2(module, copy / "python" / "devcomp" / module.name)
    return True


def installed_extension(copy: Path) -> None:
    import devcomp._core

    shutil.copy2(devcomp._core.__file__, copy / "python" / "devcomp")


# ---------------------------------------------------------------- running the tests


def run_tests(copy: Path, tests: tuple[str, ...], timeout: float) -> tuple[bool, str]:
    """(passed, what failed) for one selection; a test file the copy lacks is left out."""
    if tests and tests[0] == CPP:
        done = subprocess.run(
            [str(copy / "build" / "mutants" / "devcomp_tests"), "--gtest_brief=1"],
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        if done.returncode != 0:
            failed = [line for line in done.stdout.splitlines() if line.startswith("[  FAILED  ]")]
            return False, failed[0] if failed else "ctest failed"
        tests = tests[1:]
    args: list[str] = []
    rest = list(tests)
    while rest:
        arg = rest.pop(0)
        if arg == "-k":
            args += [arg, rest.pop(0)]
        elif (copy / arg.split("::")[0]).exists():
            args.append(arg)
    if not any(a.startswith("tests/") for a in args):
        return True, ""
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    command = [str(python_of(copy)), "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-m", "not slow", *args]
    done = subprocess.run(command, cwd=copy, capture_output=True, text=True, timeout=timeout, env=env)
    if done.returncode == 5:  # nothing selected
        return True, ""
    if done.returncode != 0:
        failed = [line for line in done.stdout.splitlines() if line.startswith(("FAILED", "ERROR"))]
        return False, failed[0] if failed else done.stdout.strip().splitlines()[-1]
    return True, ""


def plant(copy: Path, m: Mutant) -> str:
    path = copy / m.path
    text = path.read_text()
    if text.count(m.old) != 1:
        raise SystemExit(f"mutant {m.name!r}: its line occurs {text.count(m.old)} times in {m.path}; update the list")
    path.write_text(text.replace(m.old, m.new))
    return text


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--ref", default="HEAD", help="the commit to mutate (default HEAD)")
    where.add_argument("--worktree", action="store_true", help="mutate the working tree's files instead")
    parser.add_argument("--tests-from", metavar="REF", help="run the tests of this commit instead")
    parser.add_argument("--python", action="store_true", help="only the Python mutants (no C++ build)")
    parser.add_argument(
        "--only", metavar="TEXT", action="append", help="only mutants whose name or file contains TEXT (repeatable)"
    )
    parser.add_argument("--copy", type=Path, default=Path(tempfile.gettempdir()) / "devcomp-mutants")
    parser.add_argument("--json", type=Path, help="also write the results here")
    parser.add_argument("--list", action="store_true", help="list the mutants and stop")
    args = parser.parse_args(argv)

    mutants = [m for m in MUTANTS if not (args.python and m.tests[:1] == (CPP,))]
    if args.only:
        mutants = [m for m in mutants if any(text in m.name or text in m.path for text in args.only)]
    if args.list:
        for m in mutants:
            print(f"{m.name}  ({m.path})")
        return 0
    cpp = any(m.tests[:1] == (CPP,) for m in mutants)
    copy = args.copy.resolve()
    if copy == ROOT or ROOT in copy.parents:
        raise SystemExit("--copy must be outside the tree")
    make_copy(copy, None if args.worktree else args.ref, args.tests_from)
    for m in mutants:  # every line still where the list says, before anything is run
        count = (copy / m.path).read_text().count(m.old)
        if count != 1:
            raise SystemExit(f"mutant {m.name!r}: its line occurs {count} times in {m.path}; update the list")
    if cpp:
        print("building the copy's core and extension ...", flush=True)
        if not build(copy, configure=True):
            raise SystemExit("the unmutated copy does not build")
    else:
        installed_extension(copy)

    # every selection passes on the unmutated copy, and how long it takes bounds each mutant's run
    baseline: dict[tuple[str, ...], float] = {}
    for tests in dict.fromkeys(m.tests for m in mutants):
        start = time.perf_counter()
        passed, failed = run_tests(copy, tests, timeout=1800)
        if not passed:
            raise SystemExit(f"the unmutated copy fails {' '.join(tests)}: {failed}")
        baseline[tests] = time.perf_counter() - start
        print(f"baseline {time.perf_counter() - start:6.1f} s  {' '.join(tests)}", flush=True)

    results = []
    for m in mutants:
        start = time.perf_counter()
        original = plant(copy, m)
        try:
            if m.tests[:1] == (CPP,) and not build(copy, configure=False):
                fate, why = "no-build", "does not compile"
            else:
                try:
                    passed, why = run_tests(copy, m.tests, timeout=max(60.0, 4 * baseline[m.tests]))
                    fate = "survived" if passed else "killed"
                except subprocess.TimeoutExpired:
                    fate, why = "killed", "timed out"
        finally:
            (copy / m.path).write_text(original)
        seconds = time.perf_counter() - start
        results.append({"name": m.name, "path": m.path, "fate": fate, "by": why, "seconds": round(seconds, 1)})
        print(f"{fate:9} {seconds:6.1f} s  {m.name}  {why}", flush=True)
    if cpp:
        build(copy, configure=False)  # the copy's extension unmutated again

    counted = [r for r in results if r["fate"] != "no-build"]
    killed = sum(r["fate"] == "killed" for r in counted)
    survivors = [r for r in counted if r["fate"] == "survived"]
    print(f"\nmutation score: {killed} of {len(counted)} killed ({100 * killed / max(1, len(counted)):.0f}%)")
    for r in survivors:
        m = next(x for x in mutants if x.name == r["name"])
        print(f"survived: {m.name} ({m.path}): {m.old.strip()!r} -> {m.new.strip()!r}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
