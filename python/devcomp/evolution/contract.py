"""What the engine demands of its plug-ins: the checks of a task's, a selection method's and a
mutation operator's output.

A task's answers are checked where they enter the engine: its controller shape (two positive
integers), `check_available` (TaskUnavailable or nothing), and every batch of simulations it
evaluates (one real, finite fitness and one bool fault per simulation).

A selection method and a mutation operator may come from outside devcomp, so what they return is
checked every generation before the engine uses it: a wrong answer is a one-line ValueError naming
the plug-in and what it returned, never a traceback deep in the engine or a run quietly wrong. The
checks draw nothing and change nothing, so a good plug-in's run is what it was; they are written
for any genome shape (parents.shape[1:]), so the tasks' genomes get them too.
"""

from __future__ import annotations

import reprlib

import numpy as np

from .. import mutation as mutation_mod
from ..tasks import TaskUnavailable


def _show(value) -> str:
    """A short one-line picture of what a plug-in returned."""
    if isinstance(value, np.ndarray):
        text = np.array2string(value.ravel(), separator=", ", threshold=8, edgeitems=3, max_line_width=10**9)
        return f"{' '.join(text.split())} ({value.dtype})"
    return reprlib.repr(value)


def _integers(value) -> np.ndarray | None:
    """`value` as an integer array, or None when it holds anything else (floats, NaN, bools, text)."""
    try:
        array = np.asarray(value)
    except Exception:  # a ragged list: not an index array either
        return None
    return array if array.dtype.kind in "iu" else None


def readonly(array: np.ndarray) -> np.ndarray:
    """A view a plug-in cannot write into: the engine's state is passed, not copied."""
    view = array.view()
    view.flags.writeable = False
    return view


def call_plugin(plugin, kind: str, method: str, *args):
    """`plugin.method(*args)`, an exception inside it reported naming the plug-in (the original
    is chained, for whoever debugs it). Running out of memory stays a MemoryError."""
    try:
        return getattr(plugin, method)(*args)
    except (MemoryError, mutation_mod.StepError):
        raise
    except Exception as exc:
        raise plugin_raised(kind, repr(plugin.name), method, exc) from exc


def _task_name(task) -> str:
    return repr(getattr(task, "name", type(task).__name__))


def checked_available(task) -> None:
    """`task.check_available()`: its TaskUnavailable (naming the install) as it is, anything else
    it raises as a one-line ValueError naming the task."""
    try:
        task.check_available()
    except (TaskUnavailable, MemoryError):
        raise
    except Exception as exc:
        raise plugin_raised("task", _task_name(task), "check_available", exc) from exc


def checked_shape(task, envs: int) -> tuple[int, int]:
    """The task's controller shape at E = `envs`, if it is two positive integers; else a ValueError."""
    try:
        shape = task.shape(envs)
    except MemoryError:
        raise
    except Exception as exc:
        raise plugin_raised("task", _task_name(task), "shape", exc) from exc
    integers = (
        isinstance(shape, tuple)
        and len(shape) == 2
        and all(isinstance(n, (int, np.integer)) and not isinstance(n, (bool, np.bool_)) for n in shape)
    )
    if not integers or min(shape) < 1:
        raise ValueError(
            f"task {_task_name(task)} declares a controller shape {_show(shape)} at E={envs}; it must be "
            f"(inputs, outputs), two positive integers"
        )
    return int(shape[0]), int(shape[1])


def checked_batch(task, result, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A task's `evaluate_batch` answer for `n` simulations as (fitness, faults), if it is a pair of
    n real finite fitnesses and n bool faults; else a one-line ValueError naming the task and what
    it returned. A run never holds a fitness its own checkpoint check would refuse."""
    said = f"task {_task_name(task)} returned"
    must = f"it must return a devcomp.sim.BatchResult of {n} real, finite fitnesses and {n} bool faults"
    if result is None or isinstance(result, (str, bytes)):
        raise ValueError(f"{said} {_show(result)} from evaluate_batch(); {must}")
    try:
        fitness, faults = result
    except (TypeError, ValueError):
        raise ValueError(f"{said} {_show(result)} from evaluate_batch(); {must}") from None
    fitness, faults = np.asarray(fitness), np.asarray(faults)
    if fitness.dtype.kind not in "fiu":
        raise ValueError(f"{said} fitness of dtype {fitness.dtype}; it must be real numbers (float64)")
    if fitness.shape != (n,):
        raise ValueError(f"{said} fitness of shape {fitness.shape} for {n} simulations; {must}")
    bad = np.flatnonzero(~np.isfinite(fitness))
    if len(bad):
        raise ValueError(
            f"{said} fitness {fitness[bad[0]]} (simulation {bad[0]} of {n}); a fitness must be finite "
            f"(a faulted simulation scores the task's fault fitness and reports its fault)"
        )
    if faults.dtype != bool:
        raise ValueError(f"{said} faults of dtype {faults.dtype}; they must be bool, one per simulation")
    if faults.shape != (n,):
        raise ValueError(f"{said} faults of shape {faults.shape} for {n} simulations; {must}")
    return fitness, faults


def plugin_raised(kind: str, name: str, method: str, exc: BaseException) -> ValueError:
    """What a plug-in's exception in `method` becomes: one line naming the plug-in (`name`, quoted)."""
    message = " ".join(str(exc).split())
    return ValueError(f"{kind} {name} raised {type(exc).__name__} in {method}(): {message}")


def checked_survivors(selection, keep, mu: int, pool: int) -> np.ndarray:
    """`keep` as an index array, if it is `mu` distinct integer indices of a pool of `pool`
    (distinct survivors are the engine's contract: docs/extending.md); else a ValueError."""
    said = f"selection {selection.name!r} returned"
    must = f"it must return {mu} distinct integer indices of the pool (0-{pool - 1})"
    indices = _integers(keep)
    if indices is None:
        raise ValueError(f"{said} {_show(keep)}, not integer indices; {must}")
    if indices.ndim != 1:
        raise ValueError(f"{said} an array of shape {indices.shape}; {must}")
    if len(indices) != mu:
        raise ValueError(f"{said} {len(indices)} indices for a population of {mu}; {must}")
    outside = indices[(indices < 0) | (indices >= pool)]
    if len(outside):
        raise ValueError(f"{said} index {outside[0]}, outside the pool; {must}")
    ordered = np.sort(indices)
    again = ordered[1:][ordered[1:] == ordered[:-1]]
    if len(again):
        raise ValueError(f"{said} index {again[0]} more than once; {must}")
    return indices


def checked_champion(selection, best, pool: int) -> int:
    """`best` as an int, if it is an integer index of a pool of `pool`; else a ValueError."""
    integer = isinstance(best, (int, np.integer)) and not isinstance(best, (bool, np.bool_))
    if not integer or not 0 <= best < pool:
        raise ValueError(
            f"selection {selection.name!r} named {_show(best)} as the champion; "
            f"it must name one integer index of the population (0-{pool - 1})"
        )
    return int(best)


def checked_mutation(
    operator, m, parents: np.ndarray, traits: dict, count: int, sheet_names=None
) -> mutation_mod.Mutation:
    """`m`, with its parent indices as an array, if it is `count` children that the engine can use:
    of the parents' dtype and shape, every weight finite and in [-1, 1], parent indices of the
    parents, each changed sheet reported (one reported but unchanged only costs its re-runs), and
    traits among the run's, one value per child of the run's dtype. Else a ValueError. `traits` are
    the parents'; `sheet_names`, if given, name the sheets in the error."""
    said = f"mutation {operator.name!r} returned"
    if not isinstance(m, mutation_mod.Mutation):
        raise ValueError(f"{said} a {type(m).__name__}; it must return a devcomp.mutation.Mutation")
    children, genome = m.children, parents.shape[1:]
    if not isinstance(children, np.ndarray) or children.dtype != parents.dtype:
        what = f"of dtype {children.dtype}" if isinstance(children, np.ndarray) else _show(children)
        raise ValueError(f"{said} children {what}; they must be {parents.dtype}, as the parents are")
    if children.shape != (count, *genome):
        raise ValueError(f"{said} children of shape {children.shape}; it must return {count} of shape {genome}")
    # NaN and infinities fail these comparisons too (a NaN minimum or maximum compares False)
    if count and not (children.min() >= -1.0 and children.max() <= 1.0):
        k = np.flatnonzero(~(np.abs(children) <= 1.0).reshape(-1))[0]
        index = np.unravel_index(k, children.shape)
        raise ValueError(
            f"{said} a weight of {children[index]} (child {index[0]}, sheet {index[1]}); "
            f"every weight must be finite and within [-1, 1]"
        )
    parent = _integers(m.parent)
    must = f"it must return {count} integer indices of the parents (0-{len(parents) - 1})"
    if parent is None or parent.shape != (count,):
        raise ValueError(f"{said} parent indices {_show(m.parent)}; {must}")
    if ((parent < 0) | (parent >= len(parents))).any():
        raise ValueError(f"{said} parent index {parent[(parent < 0) | (parent >= len(parents))][0]}; {must}")
    changed = m.changed
    if not isinstance(changed, np.ndarray) or changed.dtype != bool or changed.shape != (count, genome[0]):
        raise ValueError(
            f"{said} a changed-sheet report {_show(changed)}; it must be a bool array of shape {(count, genome[0])}"
        )
    # an unreported change would leave the child with its parent's fitness for that sheet's simulations
    really = (children != parents[parent]).reshape(count, genome[0], -1).any(axis=2)
    if (really & ~changed).any():
        unreported = np.argwhere(really & ~changed)
        child, sheet = unreported[0]
        name = f" ({sheet_names[sheet]})" if sheet_names is not None else ""
        raise ValueError(
            f"{said} child {child} with sheet {sheet}{name} changed from its parent's but not reported "
            f"in `changed` ({len(unreported)} such sheets); every changed sheet must be reported, or "
            f"the child keeps its parent's fitness for the simulations that read it"
        )
    if not isinstance(m.traits, dict):
        raise ValueError(f"{said} traits {_show(m.traits)}; they must be a dict of the run's traits")
    for name, value in m.traits.items():
        if name not in traits:
            carried = ", ".join(map(repr, traits)) or "none"
            raise ValueError(
                f"{said} a trait {name!r} the run does not carry (it carries {carried}); "
                f"the operator's initial_traits() names its traits"
            )
        if not isinstance(value, np.ndarray) or value.shape != (count,) or value.dtype != traits[name].dtype:
            raise ValueError(
                f"{said} trait {name!r} as {_show(value)}; it must hold one {traits[name].dtype} per child ({count})"
            )
    return m._replace(parent=parent)


def checked_traits(operator, traits, count: int) -> dict:
    """The traits of `count` fresh individuals (`initial_traits`), if they are a dict of arrays of
    one value each; else a ValueError naming the operator."""
    said = f"mutation {operator.name!r} returned"
    if not isinstance(traits, dict):
        raise ValueError(f"{said} initial traits {_show(traits)}; they must be a dict of arrays")
    for name, value in traits.items():
        if not isinstance(value, np.ndarray) or value.shape != (count,):
            raise ValueError(
                f"{said} initial trait {name!r} as {_show(value)}; it must hold one value for each of {count}"
            )
    return dict(traits)
