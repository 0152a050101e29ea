"""Scenario files (TOML) and command-line overrides, mapped onto :class:`~mauav.config.Config`.

A scenario file has an optional top-level ``preset = "..."`` and one table per
configuration section::

    preset = "paper"
    [scenario]
    num_bds = 30
    side_m = 250.0
    [ma]
    azimuth_wrap = true

Overrides are ``section.field=value`` strings (``--set scenario.side_m=300``).
The same file may carry ``[sac]`` or ``[ac]`` tables of agent hyperparameters
for ``mauav train``; the scenario loader leaves them alone.
"""

import os
from collections.abc import Iterable

import tomli_w

from mauav.config import Config, ConfigError, preset
from mauav.fileio import read_document, write_text_atomic

AGENT_TABLES = ("sac", "ac", "agent")
"""Tables of a scenario file that hold agent hyperparameters, not scenario fields."""


def parse_overrides(items: Iterable[str]) -> dict[str, str]:
    """``["a.b=1", ...]`` -> ``{"a.b": "1"}``; a malformed item raises :class:`ConfigError`."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"override {item!r} is invalid: expected section.field=value")
        out[key.strip()] = value.strip()
    return out


def load_config(
    path: str | os.PathLike[str] | None = None,
    overrides: Iterable[str] = (),
    preset_name: str | None = None,
) -> Config:
    """Resolve a configuration: preset, then the scenario file, then the overrides.

    ``preset_name`` (from the command line) wins over the file's ``preset``.
    """
    data: dict = {} if path is None else read_document(path, "scenario file", ConfigError, "toml")
    # agent hyperparameter tables may share the file (read by `mauav train`)
    data = {k: v for k, v in data.items() if k not in AGENT_TABLES}
    if preset_name is not None:
        data["preset"] = preset_name
    config = Config.from_dict(data) if data else preset()
    return config.with_overrides(parse_overrides(overrides))


def dumps_toml(config: Config) -> str:
    """The fully resolved configuration as TOML text (reads back to an equal Config)."""
    return tomli_w.dumps(config.to_dict())


def save_config(config: Config, path: str | os.PathLike[str]) -> None:
    """Write the resolved configuration as TOML, atomically."""
    write_text_atomic(path, dumps_toml(config))
