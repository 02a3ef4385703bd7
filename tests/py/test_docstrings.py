"""The public API's docstrings have numpydoc sections, and their parameters are the signature's.

Each function listed in API has a Parameters section (when it takes any), a Returns section and a
Raises section; a class has Parameters naming its constructor's arguments, or Attributes when the
constructor takes none. The names under Parameters are the signature's, in its order, and each
exception under Raises is a real exception class. The numpydoc blocks are parsed here: a section is
a title line underlined with dashes, an entry a line at the section's indentation
(``name : type``, or ``a, b : type`` for several).
"""

from __future__ import annotations

import builtins
import importlib
import inspect

import pytest

import devcomp.registry
import devcomp.report
import devcomp.sim
import devcomp.study.run
import devcomp.study.status
import devcomp.tasks
import devcomp.treatments
from devcomp import evolution

#: (label, object): the public API whose docstrings must carry the sections
API = [
    ("evolution.run", evolution.run),
    ("evolution.resume", evolution.resume),
    ("sim.evaluate", devcomp.sim.evaluate),
    ("sim.evaluate_batch", devcomp.sim.evaluate_batch),
    ("tasks.Task", devcomp.tasks.Task),
    ("tasks.Task.shape", devcomp.tasks.Task.shape),
    ("tasks.Task.evaluate_batch", devcomp.tasks.Task.evaluate_batch),
    ("tasks.Task.replay", devcomp.tasks.Task.replay),
    ("treatments.Treatment", devcomp.treatments.Treatment),
    ("treatments.make_treatment", devcomp.treatments.make_treatment),
    ("registry.Registry.register", devcomp.registry.Registry.register),
    ("registry.Registry.get", devcomp.registry.Registry.get),
    ("study.run_study", devcomp.study.run.run_study),
    ("study.read_progress", devcomp.study.status.read_progress),
    ("report.analyze", devcomp.report.analyze),
]


def sections(doc: str) -> dict[str, list[str]]:
    """A numpydoc docstring's sections: title -> the entry names under it (the lines at the
    section's own indentation, up to their ' : ')."""
    lines = inspect.cleandoc(doc).splitlines()
    found: dict[str, list[str]] = {}
    title = None
    for k, line in enumerate(lines):
        below = lines[k + 1] if k + 1 < len(lines) else ""
        if line.strip() and below.strip() and set(below.strip()) == {"-"} and len(below.strip()) == len(line.strip()):
            title = line.strip()
            found[title] = []
            continue
        if title is None or not line.strip() or set(line.strip()) == {"-"}:
            continue
        if line == line.lstrip():  # an entry; its description is indented under it
            head = line.split(" : ")[0].strip()
            found[title] += [name.strip() for name in head.split(",")]
    return found


def signature_names(obj) -> list[str]:
    """The parameters a caller names, in order: `self` left out, *args and **kwargs as written."""
    names = []
    for p in inspect.signature(obj).parameters.values():
        if p.name in ("self", "cls"):
            continue
        prefix = {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "")
        names.append(prefix + p.name)
    return names


def exception_class(name: str):
    """The class a Raises entry names: a builtin, or a dotted path from a module."""
    if "." not in name:
        return getattr(builtins, name, None)
    parts = name.split(".")
    for cut in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attribute in parts[cut:]:
            obj = getattr(obj, attribute, None)
        return obj
    return None


def problems(obj) -> list[str]:
    """What is wrong with `obj`'s docstring: missing sections, parameters that are not the
    signature's, exceptions that are not exception classes."""
    doc = obj.__doc__ or ""
    found = sections(doc)
    wrong = []
    expected = signature_names(obj)
    if inspect.isclass(obj) and not expected:
        if not found.get("Attributes"):
            wrong.append("no Attributes section (its constructor takes no parameters)")
    elif expected or "Parameters" in found:
        if found.get("Parameters") != expected:
            wrong.append(f"Parameters {found.get('Parameters')} are not the signature's {expected}")
    if not inspect.isclass(obj):
        for title in ("Returns", "Raises"):
            if not found.get(title):
                wrong.append(f"no {title} section")
    for name in found.get("Raises", []):
        cls = exception_class(name)
        if not (inspect.isclass(cls) and issubclass(cls, BaseException)):
            wrong.append(f"Raises names {name!r}, which is not an exception class")
    return wrong


@pytest.mark.parametrize("label, obj", API, ids=[label for label, _ in API])
def test_the_public_api_has_numpydoc_sections_that_match_its_signature(label, obj):
    assert problems(obj) == [], label


def _sample(a, b=1, *, c=None):
    """A sample.

    Parameters
    ----------
    a : int
        First.
    b, c : int
        Second and third.

    Returns
    -------
    int
        A number.

    Raises
    ------
    ValueError
        Sometimes.
    """


def test_the_parser_reads_entries_and_the_check_catches_each_kind_of_mismatch():
    assert sections(_sample.__doc__) == {"Parameters": ["a", "b", "c"], "Returns": ["int"], "Raises": ["ValueError"]}
    assert problems(_sample) == []

    def renamed(a, bee=1, *, c=None):
        pass

    def missing_one(a, b=1, *, c=None, d=None):
        pass

    def reordered(b, a=1, *, c=None):
        pass

    for twin in (renamed, missing_one, reordered):
        twin.__doc__ = _sample.__doc__
        assert [p for p in problems(twin) if p.startswith("Parameters")], twin.__name__

    def bare(a):
        """Only prose about `a`."""

    assert set(problems(bare)) == {
        "Parameters None are not the signature's ['a']",
        "no Returns section",
        "no Raises section",
    }

    def not_an_exception(a, b=1, *, c=None):
        pass

    not_an_exception.__doc__ = _sample.__doc__.replace("ValueError", "devcomp.sim.SimConfig")
    assert problems(not_an_exception) == ["Raises names 'devcomp.sim.SimConfig', which is not an exception class"]
