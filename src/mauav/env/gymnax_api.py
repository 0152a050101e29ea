"""gymnax's environment API (``Environment``, ``spaces``) without importing gymnax's bundled environments.

``import gymnax`` (or any ``gymnax.environments.*``) runs gymnax's package
``__init__`` files, which import every environment gymnax ships and with them
matplotlib.pyplot, seaborn and scipy.stats: measured 6.9 s against 2.2-2.9 s
for ``import jax`` alone (2 cores, gymnax 1.1.0), paid by every ``mauav``
command. mauav needs two of gymnax's modules, ``environments/environment.py``
(the ``Environment`` base class) and ``environments/spaces.py``.

:func:`load` imports exactly those two, under their own names, so they are the
modules a later ``import gymnax`` uses (``isinstance`` and ``issubclass``
against gymnax's classes hold). The two packages above them, ``gymnax`` and
``gymnax.environments``, are put in ``sys.modules`` unexecuted; the first time
anything asks one of them for a name it does not yet have (``gymnax.make``,
``gymnax.environments.CartPole``), its own ``__init__`` runs, so gymnax works
as if it had been imported the usual way. Where gymnax is already imported,
its modules are used as they are.
"""

import importlib
import importlib.machinery
import importlib.util
import sys
import types

_PACKAGES = ("gymnax", "gymnax.environments")
_MODULES = (
    "gymnax.environments.spaces",
    "gymnax.environments.environment",
)  # spaces first: environment imports it


class _Unexecuted(types.ModuleType):
    """A package whose ``__init__`` runs when it is first asked for a name it does not have."""

    def __getattr__(self, name: str):
        if name.startswith("__"):  # the import system probes dunders (``__path__`` is set): no execution
            raise AttributeError(name)
        self.__class__ = types.ModuleType  # from now on an ordinary module
        self.__spec__.loader.exec_module(self)
        return getattr(self, name)


def _deferred_package(name: str, search: list[str] | None) -> types.ModuleType:
    spec = (
        importlib.util.find_spec(name)
        if search is None
        else importlib.machinery.PathFinder.find_spec(name.rpartition(".")[2], search)
    )
    if spec is None or spec.submodule_search_locations is None:
        raise ImportError(
            f"{name} is not installed (mauav needs gymnax's environment API: pip install gymnax)"
        )
    module = importlib.util.module_from_spec(spec)
    module.__class__ = _Unexecuted
    sys.modules[name] = module
    return module


def load() -> tuple[types.ModuleType, types.ModuleType]:
    """gymnax's ``environments.environment`` and ``environments.spaces`` modules."""
    if all(name not in sys.modules for name in (*_PACKAGES, *_MODULES)):
        top = _deferred_package("gymnax", None)
        sub = _deferred_package("gymnax.environments", list(top.__spec__.submodule_search_locations))
        object.__setattr__(top, "environments", sub)
    spaces = importlib.import_module("gymnax.environments.spaces")
    environment = importlib.import_module("gymnax.environments.environment")
    return environment, spaces


_environment, spaces = load()
Environment = _environment.Environment

__all__ = ["Environment", "spaces"]
