"""The MA/FPA data-collection environment (gymnax API) and its Gymnasium adapter."""

from mauav.jax_setup import use_synchronous_cpu_dispatch

use_synchronous_cpu_dispatch()  # on purpose, before gymnax (imported below) starts JAX

from mauav.env.core import DataCollectionEnv, EnvParams, EnvState, PhysicalAction, make_env  # noqa: E402
from mauav.env.layout import (  # noqa: E402
    Layout,
    LayoutError,
    generate_layout,
    layout_from_seed,
    load_layout,
    save_layout,
    validate_layout,
)

__all__ = [
    "DataCollectionEnv",
    "EnvParams",
    "EnvState",
    "Layout",
    "LayoutError",
    "PhysicalAction",
    "generate_layout",
    "layout_from_seed",
    "load_layout",
    "make_env",
    "save_layout",
    "validate_layout",
]
