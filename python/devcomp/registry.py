"""Registries of named plug-ins (tasks, treatments, selection methods, mutation operators, loggers),
and the loading of the modules outside devcomp that define them.

A run or study records the modules that define its plug-ins (`plugin_modules`); whoever reads it later
(a study worker, replay, resume, analyze) imports them first (`import_modules`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from typing import Any, Generic, Protocol, TypeVar


class _Named(Protocol):
    # read-only, so that frozen dataclasses match
    @property
    def name(self) -> str: ...


T = TypeVar("T", bound=_Named)

#: every registry made, by the kind it holds ("task", "treatment", "selection", "mutation", "logger")
_REGISTRIES: dict[str, Registry[Any]] = {}


class Registry(Generic[T]):
    """Named objects of one type.

    `what` names the kind in a lookup's error and is the keyword of `plugin_modules` ("selection");
    `noun` names one of them in other messages ("selection method"). `defined_by` gives the object
    that defines an item (its class unless said otherwise): the item comes from that object's module,
    and two items from the same definition are the same item re-registered. `order` sorts `names()`
    (registration order unless given).
    """

    def __init__(
        self,
        what: str,
        kind: type[T],
        noun: str | None = None,
        defined_by: Callable[[T], Any] = type,
        order: Callable[[T], Any] | None = None,
    ):
        self.what, self.kind, self.noun = what, kind, noun or what
        self._defined_by, self._order = defined_by, order
        self._items: dict[str, T] = {}
        _REGISTRIES[what] = self  # a module reloaded replaces its registry

    def register(self, item: T) -> T:
        """Add `item` under `item.name`.

        The same name again is refused unless it is the same definition (same module and qualified
        name of its defining object): a module run again (by `importlib.reload`, a notebook's re-run
        cell) replaces its items silently. A built-in is never replaced.

        Parameters
        ----------
        item : T
            The object to register, an instance of the registry's `kind`, named by its `name`.

        Returns
        -------
        T
            `item` itself, so that a module can write ``X = registry.register(X(...))``.

        Raises
        ------
        ValueError
            If `item` is not of the registry's kind, or another definition (or a built-in) is
            already registered under its name; the message names the module that holds it.
        """
        if not isinstance(item, self.kind):
            raise ValueError(f"a {self.what} registry takes a {self.kind.__name__}, got {type(item).__name__}")
        old = self._items.get(item.name)
        # a built-in is never replaced: an object of a built-in's class is the same definition
        if old is not None and old != item and (self._definition(old) != self._definition(item) or _ours(old, self)):
            raise ValueError(f"a {self.noun} named {item.name!r} is already registered (from {self.home(item.name)})")
        self._items[item.name] = item
        return item

    def unregister(self, name: str) -> None:
        """Remove an item (for tests that register a toy one)."""
        self._items.pop(name, None)

    def get(self, name: str) -> T:
        """The item registered under `name`.

        Parameters
        ----------
        name : str
            The item's name, as registered.

        Returns
        -------
        T
            The registered item.

        Raises
        ------
        ValueError
            If no item has that name; the message lists the names there are.
        """
        try:
            return self._items[name]
        except (KeyError, TypeError):
            raise ValueError(f"{self.what} must be one of {', '.join(self.names())}, got {name!r}") from None

    def names(self) -> tuple[str, ...]:
        items = self._items.values()
        return tuple(item.name for item in (sorted(items, key=self._order) if self._order else items))

    def __contains__(self, name: object) -> bool:
        try:
            return name in self._items
        except TypeError:  # an unhashable name, from a file edited by hand
            return False

    def home(self, name: str) -> str:
        """The module that defines the item `name`."""
        return self._definition(self.get(name))[0]

    def _definition(self, item: T) -> tuple[str, str]:
        defining = self._defined_by(item)
        return defining.__module__, defining.__qualname__


def _ours(item: Any, registry: Registry[Any]) -> bool:
    """Whether `item` is defined inside devcomp (a built-in)."""
    module = registry._definition(item)[0]
    return module == "devcomp" or module.startswith("devcomp.")


def _registry(what: str) -> Registry[Any]:
    try:
        return _REGISTRIES[what]
    except KeyError:
        raise ValueError(f"no {what} registry; the registries are {', '.join(_REGISTRIES)}") from None


def plugin_modules(**names: Iterable[str]) -> list[str]:
    """The modules outside devcomp that define the named plug-ins, by kind
    (`plugin_modules(treatment=["dc"], selection=["lexicase"])`): none for the built-ins. What a run
    or study records for its workers to import. A selection method or mutation operator is found by
    its class, so define one as a subclass in your module."""
    homes = {_registry(what).home(name) for what, given in names.items() for name in given}
    return sorted(m for m in homes if m != "devcomp" and not m.startswith("devcomp."))


def import_modules(modules: object, record: str = "this run", field: str = "plugins", **names: Iterable[str]) -> None:
    """Import the plug-in modules a run or study recorded (or a command line named). `names`, by kind
    as for `plugin_modules`, are the plug-ins the `record` uses, so that a module that cannot be
    imported is named with what it was recorded for. `modules` may come from a file edited by hand,
    so it must be a list (or tuple) of module names; `field` names it in the error ("" for a command
    line's own argument). A module that fails to import, whatever the reason (missing, a syntax error,
    an exception while it runs), is a one-line ValueError naming it."""
    modules = _module_names(modules, field)
    # the names no module imported so far has registered: the ones these modules are for
    missing = {what: [n for n in given if n not in _registry(what)] for what, given in names.items()}
    missing = {what: given for what, given in missing.items() if given}
    if len(modules) == 1 and len(missing) == 1:
        ((what, given),) = missing.items()
        noun = _registry(what).noun + ("s" if len(given) > 1 else "")
        recorded_for = f"the {noun} {', '.join(map(repr, given))} of {record}"
    else:
        recorded_for = f"plug-ins of {record}"
    for module in modules:
        try:
            importlib.import_module(module)
        except ImportError as exc:
            raise ValueError(f"cannot import {module!r}, which defines {recorded_for}: {_one_line(exc)}") from None
        except Exception as exc:  # the module's own code failed: a syntax error, a raise at import
            raise ValueError(
                f"cannot import {module!r}, which defines {recorded_for}: it raised {type(exc).__name__}: "
                f"{_one_line(exc)}"
            ) from None


def _module_names(modules: object, field: str) -> list[str]:
    """`modules` as a list of dotted module names, or a ValueError naming `field` (a string is
    refused whole: iterated, it would name one module per letter)."""
    if isinstance(modules, (str, bytes)) or not isinstance(modules, (list, tuple)):
        raise ValueError(f"{field} must be a list of module names, got {modules!r}")
    for module in modules:
        if not isinstance(module, str) or not all(part.isidentifier() for part in module.split(".")):
            where = f"{field}: " if field else ""
            raise ValueError(f"{where}{module!r} is not a module name (a dotted Python name)")
    return list(modules)


def _one_line(exc: BaseException) -> str:
    """An exception's message on one line (a plug-in's own may span several)."""
    return " ".join(str(exc).split())
