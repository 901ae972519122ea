"""Named registries (controllers, inner loops, robots, tasks) that refuse duplicates.

Third-party controllers register through the entry-point group ``wmrsim.controllers``: each entry
point names a module (or object) whose import registers its controllers. One that fails to import
gives one :class:`PluginWarning` naming it and is skipped; the built-ins and the other plugins work.
"""

from __future__ import annotations

import difflib
import importlib
import warnings
from collections.abc import Callable, Iterator
from importlib import metadata
from typing import Generic, TypeVar

T = TypeVar("T")


class UnknownNameError(KeyError):
    """An unknown registry name; ``str()`` gives a did-you-mean message."""

    def __init__(self, kind: str, name: object, known: list[str]) -> None:
        self.kind, self.name, self.known = kind, name, known
        close = difflib.get_close_matches(name, known, n=1) if isinstance(name, str) else []
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        what = "" if isinstance(name, str) else f" (a {type(name).__name__}; expected a name)"
        super().__init__(f"unknown {kind} {name!r}{what}{hint}; known: {', '.join(sorted(known))}")

    def __str__(self) -> str:
        return self.args[0]


class PluginWarning(UserWarning):
    """A third-party entry point that could not be loaded (it is skipped)."""


class Registry(Generic[T]):
    """A name -> object map for one kind of thing, e.g. ``Registry("controller")``."""

    def __init__(self, kind: str, *, entry_point_group: str | None = None) -> None:
        self.kind = kind
        self._items: dict[str, T] = {}
        #: name -> the module whose import registers it (:meth:`declare`), not imported yet
        self._lazy: dict[str, str] = {}
        self._entry_point_group = entry_point_group
        self._entry_points_loaded = entry_point_group is None

    def register(self, name: str) -> Callable[[T], T]:
        """Decorator: ``@CONTROLLERS.register("polar_pose")``. A second use of a name raises, and
        so does a name :meth:`declare` reserves for another module."""

        def decorator(obj: T) -> T:
            if name in self._lazy and getattr(obj, "__module__", None) != self._lazy[name]:
                self._import(name)  # the declared owner registers it first, as if imported eagerly
            if name in self._items:
                raise ValueError(f"{self.kind} {name!r} is already registered ({self._items[name]!r})")
            self._items[name] = obj
            self._lazy.pop(name, None)
            return obj

        return decorator

    def declare(self, module: str, *names: str) -> None:
        """Reserve ``names``, which the import of ``module`` registers: that module is imported on
        the first :meth:`get` of one of them, so a run imports only the modules it uses."""
        for name in names:
            if name in self._items or name in self._lazy:
                raise ValueError(f"{self.kind} {name!r} is already registered")
            self._lazy[name] = module

    def _import(self, name: str) -> None:
        module = self._lazy.get(name)
        if module is None:
            return
        importlib.import_module(module)
        if name not in self._items:
            raise RuntimeError(f"importing {module} did not register the {self.kind} {name!r} it declares")

    def load_all(self) -> None:
        """Import every declared module (and the entry points): afterwards everything is registered."""
        self._load_entry_points()
        for name in list(self._lazy):
            self._import(name)

    def _load_entry_points(self) -> None:
        if self._entry_points_loaded:
            return
        self._entry_points_loaded = True
        for entry_point in metadata.entry_points(group=self._entry_point_group):
            try:
                entry_point.load()
            except Exception as exc:  # a broken plugin must not break wmrsim: warn once, skip it
                dist = getattr(entry_point, "dist", None)
                package = f" (package {dist.name} {dist.version})" if dist is not None else ""
                warnings.warn(
                    f"skipped the {self.kind} plugin {entry_point.name!r} = {entry_point.value!r}{package} "
                    f"of entry-point group {self._entry_point_group!r}: importing it raised "
                    f"{type(exc).__name__}: {exc}", PluginWarning, stacklevel=3)

    def get(self, name: str) -> T:
        """The object registered as ``name``; raises :class:`UnknownNameError` otherwise."""
        self._load_entry_points()
        try:
            if not isinstance(name, str):  # e.g. ``type: [a]`` or ``type: false`` in a scenario
                raise KeyError(name)
            self._import(name)
            return self._items[name]
        except KeyError:
            raise UnknownNameError(self.kind, name, [*self._items, *self._lazy]) from None

    def names(self) -> list[str]:
        self._load_entry_points()
        return sorted([*self._items, *self._lazy])

    def __contains__(self, name: object) -> bool:
        self._load_entry_points()
        return isinstance(name, str) and (name in self._items or name in self._lazy)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())
