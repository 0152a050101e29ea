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
(and ``--set sac.batch_size=512`` overrides them); :func:`load_scenario`
returns those apart, for the algorithm to validate.
"""

import os
from collections.abc import Iterable

import tomli_w

from mauav.config import Config, ConfigError, preset
from mauav.fileio import read_document, write_text_atomic


def parse_overrides(items: Iterable[str]) -> dict[str, str]:
    """``["a.b=1", ...]`` -> ``{"a.b": "1"}``; a malformed item raises :class:`ConfigError`."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or "." not in key:
            raise ConfigError(f"override {item!r} is invalid: expected section.field=value")
        out[key.strip()] = value.strip()
    return out


def load_scenario(
    path: str | os.PathLike[str] | None = None,
    overrides: Iterable[str] = (),
    preset_name: str | None = None,
    extra_sections: Iterable[str] = (),
) -> tuple[Config, dict[str, dict[str, object]]]:
    """Resolve a configuration: preset, then the scenario file, then the overrides.

    ``preset_name`` (from the command line) wins over the file's ``preset``.
    Tables and ``section.field`` overrides of the ``extra_sections`` (the
    algorithms' hyperparameters, ``[sac]``, ``sac.batch_size=512``) are not
    scenario fields: they come back as ``{section: {field: value}}``, the
    overrides after the file's values, for their owner to validate.
    """
    extra_names = tuple(extra_sections)
    data: dict = {} if path is None else read_document(path, "scenario file", ConfigError, "toml")
    extras: dict[str, dict[str, object]] = {name: {} for name in extra_names}
    for name in extra_names:
        table = data.pop(name, {})
        if not isinstance(table, dict):
            raise ConfigError(f"[{name}] must be a table of key = value pairs")
        extras[name].update(table)
    if preset_name is not None:
        data["preset"] = preset_name
    try:
        config = Config.from_dict(data) if data else preset()
    except ConfigError as err:
        if extra_names and str(err).startswith("unknown section"):
            raise ConfigError(f"{err} (or one of {', '.join(extra_names)})") from None
        raise
    scenario_overrides = {}
    for key, value in parse_overrides(overrides).items():
        section = key.partition(".")[0]
        if section in extras:
            extras[section][key.partition(".")[2]] = value
        else:
            scenario_overrides[key] = value
    return config.with_overrides(scenario_overrides), extras


def load_config(
    path: str | os.PathLike[str] | None = None,
    overrides: Iterable[str] = (),
    preset_name: str | None = None,
) -> Config:
    """The scenario configuration alone (see :func:`load_scenario`)."""
    return load_scenario(path, overrides, preset_name)[0]


def dumps_toml(config: Config) -> str:
    """The fully resolved configuration as TOML text (reads back to an equal Config)."""
    return tomli_w.dumps(config.to_dict())


def save_config(config: Config, path: str | os.PathLike[str]) -> None:
    """Write the resolved configuration as TOML, atomically."""
    write_text_atomic(path, dumps_toml(config))
