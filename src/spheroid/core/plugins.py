"""Importing code named in a configuration: explicit, never by surprise.

A configuration may name a plug-in that is not shipped by an import path
``"package.module:NAME"`` (``[growth] law = "mylaws:LOGISTIC"``). A configuration is
data: a file received from someone else must not run code just by being read. So
:func:`import_plugin`, the one resolver of import paths for every plug-in kind (growth
laws today; loads and observables use the same function), imports a module only when
that is allowed:

* ``spheroid ... --allow-import`` (any command that reads a configuration), or
* the environment variable ``SPHEROID_ALLOW_IMPORT``: ``1`` (or ``all``) allows every
  module, a comma-separated list of module names (``mylaws,lab.plugins``) allows those
  and their submodules — a user-level allow list, e.g. in a shell profile; or
* the module is already imported in this process (a script did ``import mylaws``: no new
  code runs), or the Python caller passes ``allow_import=True``.

Otherwise the import is refused with a :class:`~spheroid.ConfigError` that says how to
allow it. Plug-ins installed as packages and registered through entry points
(``spheroid.growth_laws``) need none of this: installing them was the explicit step.

The current folder is never searched implicitly: ``python -m spheroid`` removes it from
``sys.path`` (Python puts it first), so a ``.py`` file lying beside a configuration is
not imported unless its folder is on ``PYTHONPATH``. Every import is said on stderr
(``spheroid: imported growth law 'NAME' from module M (path)``).

When an import is allowed, the module's name is added to ``SPHEROID_ALLOW_IMPORT`` of
this process, so that worker processes started later (sweeps, parallel fits) may import
it too.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable
from typing import Any

from .errors import ConfigError

__all__ = ["import_plugin", "import_allowed", "allow_imports", "ENV_VAR",
           "strip_current_folder", "load_entry_points"]

#: the environment variable of the allow list
ENV_VAR = "SPHEROID_ALLOW_IMPORT"
_ALL = {"1", "all", "*", "yes", "true"}
_SAID: set[str] = set()


def _main_process() -> bool:
    import multiprocessing

    return multiprocessing.parent_process() is None


def _allow_list() -> list[str]:
    raw = os.environ.get(ENV_VAR, "")
    return [s.strip() for s in raw.split(",") if s.strip()]


def import_allowed(module: str) -> bool:
    """Whether ``module`` may be imported (see the module docstring)."""
    if module in sys.modules:
        return True
    allowed = _allow_list()
    if any(a.lower() in _ALL for a in allowed):
        return True
    return any(module == a or module.startswith(a + ".") for a in allowed)


def allow_imports(modules: str | list[str] = "all") -> None:
    """Allow importing ``modules`` (default every module) in this process and in the
    worker processes it starts afterwards (``spheroid --allow-import`` calls this)."""
    names = [modules] if isinstance(modules, str) else list(modules)
    current = _allow_list()
    os.environ[ENV_VAR] = ",".join(dict.fromkeys(current + names))


def strip_current_folder() -> None:
    """Remove the current folder from ``sys.path`` (``python -m`` puts it first), unless
    it was put on ``PYTHONPATH`` on purpose."""
    cwd = os.path.realpath(os.getcwd())
    explicit = {os.path.realpath(p) for p in os.environ.get("PYTHONPATH", "").split(
        os.pathsep) if p}
    sys.path[:] = [p for p in sys.path
                   if not ((p == "" or os.path.realpath(p) == cwd) and cwd not in explicit)]


def import_plugin(spec: str, *, kind: str, allow_import: bool | None = None) -> Any:
    """The object ``NAME`` of an import path ``"package.module:NAME"`` (``NAME`` may be
    dotted: ``module:Class.attr``).

    Parameters
    ----------
    spec : str
        The import path as written in the configuration.
    kind : str
        What is imported, for messages (``"growth law"``, ``"load"``, ``"observable"``).
    allow_import : bool, optional
        ``True`` allows the import (an explicit call from Python), ``False`` refuses any
        module not yet imported; ``None`` (default) follows the policy of the module
        docstring.

    Raises
    ------
    ConfigError
        A malformed path, a refused import (saying how to allow it), a module that
        cannot be imported, a missing attribute.
    """
    module, _, attr = str(spec).partition(":")
    module, attr = module.strip(), attr.strip()
    if not module or not attr:
        raise ConfigError(f"{kind} {spec!r}: an import path must look like "
                          "'package.module:NAME'")
    fresh = module not in sys.modules
    if fresh:
        ok = import_allowed(module) if allow_import is None else bool(allow_import)
        if not ok:
            raise ConfigError(
                f"{kind} {spec!r} names Python code (module {module!r}); a configuration "
                "does not run code unless you allow it: rerun with --allow-import, or set "
                f"{ENV_VAR}={module.split('.')[0]} (a comma-separated allow list; 1 allows "
                "every module), or install the plug-in as a package with an entry point")
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:
            raise ConfigError(f"{kind} {spec!r}: cannot import module {module!r} ({exc}); "
                              "is it installed or on PYTHONPATH? (the current folder is not "
                              "searched)") from None
    else:
        mod = sys.modules[module]
    obj: Any = mod
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ConfigError(f"{kind} {spec!r}: module {module!r} has no attribute "
                              f"{attr!r}")
        obj = getattr(obj, part)
    allow_imports(module)  # worker processes started from here may import it too
    if fresh and spec not in _SAID and _main_process():
        _SAID.add(spec)
        where = getattr(mod, "__file__", None) or "built-in"
        sys.stderr.write(f"spheroid: imported {kind} {attr!r} from module {module!r} "
                         f"({where})\n")
    return obj


def load_entry_points(group: str, kind: str, register: Callable[[Any, str], Any]) -> None:
    """Hand every installed plug-in of the entry-point ``group`` to
    ``register(obj, where)`` (``where`` names the entry point for messages). Installing a
    package was the explicit step, so no import policy applies; a plug-in that cannot be
    loaded or registered is skipped with a warning naming it, and does not hide the
    others. The one loader of the entry points of every plug-in kind (growth laws, loads,
    observables)."""
    import warnings
    from importlib.metadata import entry_points

    for ep in entry_points(group=group):
        try:
            register(ep.load(), f"entry point {ep.name} = {ep.value}")
        except Exception as exc:  # noqa: BLE001 -- a broken plug-in must not hide the rest
            warnings.warn(f"{kind} entry point {ep.name!r} ({ep.value}) could not be "
                          f"loaded and is skipped: {exc}", stacklevel=3)


class Registry:
    """The registry of one plug-in kind (growth laws, loads, observables): registration,
    the installed entry points (loaded once, on first look-up), import paths under the
    import policy, and one wording of every refusal.

    Parameters
    ----------
    kind : str
        What a plug-in is, for messages (``"growth law"``, ``"load"``, ``"observable"``).
    cls : type
        The class every plug-in is an instance of (a function without arguments returning
        one is accepted where a plug-in object is expected).
    group : str
        The entry-point group of installed plug-ins.
    builtin : tuple of str
        Names served outside the registry (listed first in messages; the built-in loads).
    what_name : str, optional
        What a name is called in the refusal of an unknown one (``"load kind"``; default
        ``kind``).
    """

    def __init__(self, kind: str, cls: type, group: str, builtin: tuple[str, ...] = (),
                 what_name: str | None = None):
        self.kind, self.cls, self.group, self.builtin = kind, cls, group, builtin
        self.what_name = what_name or kind
        self.entries: dict[str, Any] = {}
        self.imported: dict[str, str] = {}  # name -> the import path it was named by
        self.loaded = False

    def register(self, obj: Any, *, replace: bool = False) -> Any:
        """Add ``obj`` under its ``name`` (``replace=True`` to overwrite another)."""
        from .errors import ParameterError

        if not isinstance(obj, self.cls):
            raise ParameterError(f"the {self.kind} registry takes a {self.cls.__name__}, "
                                 f"got {type(obj).__name__}")
        if obj.name in self.entries and not replace and self.entries[obj.name] is not obj:
            raise ParameterError(f"a {self.kind} named {obj.name!r} is already registered; "
                                 "pass replace=True to overwrite it")
        self.entries[obj.name] = obj
        return obj

    def coerce(self, obj: Any, where: str) -> Any:
        """``obj`` if it is a plug-in, else ``obj()`` if that is one."""
        from .errors import ParameterError

        if isinstance(obj, self.cls):
            return obj
        if callable(obj) and not isinstance(obj, type):
            made = obj()
            if isinstance(made, self.cls):
                return made
            obj = made
        raise ParameterError(f"{self.kind} {where!r} is a {type(obj).__name__}, not a "
                             f"{_public_path(self.cls)} (or a function returning one)")

    def load_installed(self) -> None:
        """Register the installed entry points (once)."""
        if self.loaded:
            return
        self.loaded = True
        load_entry_points(self.group, self.kind, lambda obj, where: self.register(
            self.coerce(obj, where), replace=True))

    def names(self) -> list[str]:
        """The built-in names, then the registered ones (sorted)."""
        self.load_installed()
        return list(self.builtin) + sorted(self.entries)

    def import_path(self, path: str, *, allow_import: bool | None = None) -> Any:
        """Import the plug-in an import path ``"package.module:NAME"`` names and register
        it under its own name."""
        from .errors import ParameterError

        try:
            obj = import_plugin(path, kind=self.kind, allow_import=allow_import)
        except ConfigError as exc:
            raise ParameterError(str(exc)) from None
        plugin = self.register(self.coerce(obj, path), replace=True)
        self.imported[plugin.name] = path
        return plugin

    def get(self, name: Any) -> Any:
        """The plug-in ``name``: a plug-in object as it is, an import path imported, a name
        looked up (unknown names refused with the allowed ones and the closest)."""
        from .errors import ParameterError

        if isinstance(name, self.cls):
            return name
        if not isinstance(name, str):
            raise ParameterError(f"{self.kind} must be a name (str) or a "
                                 f"{self.cls.__name__}, got {type(name).__name__}")
        if ":" in name:
            return self.import_path(name)
        self.load_installed()
        if name not in self.entries:
            import difflib

            close = difflib.get_close_matches(name, self.names(), n=2)
            hint = f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
            raise ParameterError(f"{self.what_name} {name!r} is unknown; allowed: "
                                 f"{', '.join(map(repr, self.names()))}, or an import path "
                                 f"'package.module:NAME' of your own {self.cls.__name__}"
                                 f"{hint}")
        return self.entries[name]


def _public_path(cls: type) -> str:
    """``spheroid.model.growth.GrowthLaw`` for ``spheroid.model.growth.base.GrowthLaw``: the package
    that re-exports the class when it does, else its module."""
    import importlib

    module = cls.__module__
    parent = module.rsplit(".", 1)[0]
    try:
        if getattr(importlib.import_module(parent), cls.__name__, None) is cls:
            module = parent
    except ImportError:
        pass
    return f"{module}.{cls.__name__}"
