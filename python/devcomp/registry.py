"""A registry of named plug-ins (selection methods, mutation operators): one per kind, looked up by name."""

from __future__ import annotations

from typing import Generic, Protocol, TypeVar


class _Named(Protocol):
    # read-only, so that frozen dataclasses match
    @property
    def name(self) -> str: ...


T = TypeVar("T", bound=_Named)


class Registry(Generic[T]):
    """Named objects of one type. `what` names the kind in errors ("selection", "mutation")."""

    def __init__(self, what: str, kind: type[T]):
        self.what, self.kind = what, kind
        self._items: dict[str, T] = {}

    def register(self, item: T) -> T:
        """Add `item` under `item.name`; the same name again must be an equal object."""
        if not isinstance(item, self.kind):
            raise ValueError(f"a {self.what} registry takes a {self.kind.__name__}, got {type(item).__name__}")
        old = self._items.get(item.name)
        if old is not None and old != item:
            raise ValueError(f"a {self.what} named {item.name!r} is already registered")
        self._items[item.name] = item
        return item

    def get(self, name: str) -> T:
        try:
            return self._items[name]
        except (KeyError, TypeError):
            raise ValueError(f"{self.what} must be one of {', '.join(self.names())}, got {name!r}") from None

    def names(self) -> tuple[str, ...]:
        return tuple(self._items)
