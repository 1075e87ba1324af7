"""Named plugins (human models, rewards): built-ins named lazily, user additions registered at run time.

A registry knows every name without importing the modules behind them, so configs validate names
against the registry itself (a plugin registered by a user is accepted everywhere at once), and
importing a config never pulls in compiled kernels.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Generic, TypeVar

from aemcarl.errors import ConfigError, unknown_name

T = TypeVar("T")


class Registry(Generic[T]):
    """Factories by name. Built-ins are `"module:attribute"` strings, imported on first use."""

    def __init__(self, kind: str, builtins: dict[str, str]) -> None:
        self.kind = kind
        self._entries: dict[str, Callable[..., T] | str] = dict(builtins)

    def register(self, name: str, factory: Callable[..., T]) -> Callable[..., T]:
        """Add `factory` under `name`; a name already taken is a ConfigError (nothing is overwritten)."""
        if name in self._entries:
            raise ConfigError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = factory
        return factory

    def names(self) -> tuple[str, ...]:
        """Every registered name, built-ins first."""
        return tuple(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def check(self, name: str, allowed: tuple[str, ...] | None = None) -> None:
        """Raise the one-line error for a name outside `allowed` (default: every registered name)."""
        allowed = self.names() if allowed is None else allowed
        if name not in allowed:
            raise unknown_name(self.kind, name, allowed)

    def factory(self, name: str) -> Callable[..., T]:
        """The factory of `name`, importing a built-in's module on first use."""
        self.check(name)
        entry = self._entries[name]
        if isinstance(entry, str):
            module, attribute = entry.split(":")
            entry = getattr(importlib.import_module(module), attribute)
            self._entries[name] = entry
        return entry
