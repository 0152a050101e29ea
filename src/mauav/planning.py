"""The planning methods, by name: one registry that every command, job, benchmark and label reads.

A method is a planner object (``planners.base.Planner``: ``plan``,
``plan_batch``, ``unavailable``, ``label``, ``options_class``) named by a
``"module:attribute"`` path and imported when first used, so this registry
is light: the command line checks a method's name and options before JAX
loads. Adding a planner is one module with such a class and one
:func:`register_planner` call (docs/extending.md "Add a planner").
"""

import dataclasses
import difflib
import importlib
from typing import Any

from mauav.config import ConfigError


@dataclasses.dataclass(frozen=True)
class PlanningMethod:
    """One registered planning method."""

    name: str
    """Registry key, on the command line and in job files (``"cetsp"``)."""
    planner_path: str
    """``"module:attribute"`` of the planner object or class (a class is instantiated once)."""
    option_names: tuple[str, ...]
    """The fields of its options' dataclass (checked before the planner is imported)."""
    description: str = ""
    batched: bool = False
    """True when it plans a batch of layouts in one call (a learned policy on the device); False: one
    layout at a time (``mauav plan`` then runs a batch's layouts one per core)."""
    title: str = ""
    """Its name in labels (``"planner"`` in "planner + MA"), known without importing the planner (a
    report's labels need no JAX); empty: the planner object's ``title``."""

    @property
    def label_title(self) -> str:
        """The name in labels: :attr:`title`, else the planner object's (imported)."""
        return self.title or self.planner.title

    @property
    def planner(self) -> Any:
        if self.name not in _PLANNERS:
            module, _, attribute = self.planner_path.partition(":")
            obj = getattr(importlib.import_module(module), attribute)
            _PLANNERS[self.name] = obj() if isinstance(obj, type) else obj
        return _PLANNERS[self.name]

    def check_option_names(self, names: "list[str] | tuple[str, ...]", spell=lambda n: n) -> None:
        """One :class:`ConfigError` line for an option this method does not take (``spell``: its CLI name)."""
        for name in names:
            if name not in self.option_names:
                raise ConfigError(f"{spell(name)} is not an option of method {self.name!r}")

    def make_options(self, values: dict[str, Any] | None = None) -> Any:
        """The method's options from ``values`` (its field names); an unknown name is one error line."""
        values = dict(values or {})
        self.check_option_names(list(values))
        return self.planner.options_class(**values)


METHODS: dict[str, PlanningMethod] = {}
"""Registered planning methods by name."""
_PLANNERS: dict[str, Any] = {}


def register_planner(method: PlanningMethod, planner: Any = None) -> PlanningMethod:
    """Register ``method`` (``planner``: the object itself, for planners defined at run time, as tests do)."""
    if method.name in METHODS and METHODS[method.name] != method:
        raise ValueError(f"a planning method named {method.name!r} is already registered")
    METHODS[method.name] = method
    if planner is not None:
        _PLANNERS[method.name] = planner
    return method


def unregister_planner(name: str) -> None:
    """Remove a method registered at run time (tests)."""
    METHODS.pop(name, None)
    _PLANNERS.pop(name, None)


def get_method(name: "str | PlanningMethod") -> PlanningMethod:
    """The registered method ``name``; an unknown name is one :class:`ConfigError` line."""
    if isinstance(name, PlanningMethod):
        return name
    if name not in METHODS:
        close = difflib.get_close_matches(str(name), list(METHODS), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(f"method = {name!r} is invalid{hint}: allowed is {', '.join(METHODS)}")
    return METHODS[name]


def method_names() -> tuple[str, ...]:
    return tuple(METHODS)


_SEARCH_OPTIONS = (
    "time_limit_s",
    "max_rounds",
    "method",
    "solver",
    "cover_passes",
    "refine_passes",
    "exact_nodes",
    "window",
    "keep",
    "seed",
    "margin_m",
)

register_planner(
    PlanningMethod(
        "cetsp",
        "mauav.planners.methods:CloseEnoughPlanner",
        _SEARCH_OPTIONS,
        "close-enough tour for the mission time, then refined (docs/planner.md)",
        title="planner",
    )
)
register_planner(
    PlanningMethod(
        "cover",
        "mauav.planners.methods:CoverPlanner",
        _SEARCH_OPTIONS,
        "the first planner: the fewest hover points, then a tour through them",
        title="cover planner",
    )
)
register_planner(
    PlanningMethod(
        "nearest",
        "mauav.planners.methods:NearestNeighbourPlanner",
        _SEARCH_OPTIONS,
        "baseline: fly over the nearest unread BD, repeat",
        title="nearest neighbour",
    )
)
register_planner(
    PlanningMethod(
        "policy",
        "mauav.generalist.planner:PolicyPlanner",
        ("samples", "place", "nudge", "refine_s", "refine_passes", "weights", "seed"),
        "the pretrained generalist network, no search (docs/generalist.md)",
        batched=True,
        title="generalist policy",
    )
)
