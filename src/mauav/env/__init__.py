"""The MA/FPA data-collection environment (gymnax API) and its Gymnasium adapter."""

import mauav._dispatch  # noqa: F401  (must run before gymnax starts JAX)
from mauav.env.core import DataCollectionEnv, EnvParams, EnvState, PhysicalAction, make_env
from mauav.env.layout import (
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
