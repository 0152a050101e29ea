"""Options and error handling shared by the CLI commands."""

import functools
import json
from collections.abc import Callable
from typing import Any

import click

from mauav.config import PRESETS, Config, ConfigError
from mauav.scenario_file import load_config


class UserError(click.ClickException):
    """A problem with the user's input, printed as one line without a traceback."""


def friendly_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Turn the package's input errors into one-line CLI errors."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except (ConfigError, FileNotFoundError, ValueError) as err:
            raise UserError(str(err)) from None

    return wrapper


def config_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """--preset, --config and --set, resolved into a ``config`` keyword argument."""

    @click.option(
        "--preset",
        "preset_name",
        type=click.Choice(sorted(PRESETS)),
        default=None,
        help="Named parameter set (default: paper, or the file's preset).",
    )
    @click.option(
        "--config",
        "config_file",
        type=click.Path(dir_okay=False),
        default=None,
        help="Scenario file (TOML) with [scenario], [radio], [ma], [rotor], [mdp] tables.",
    )
    @click.option(
        "--set",
        "overrides",
        multiple=True,
        metavar="SECTION.FIELD=VALUE",
        help="Override one field, e.g. --set scenario.side_m=300 (repeatable).",
    )
    @functools.wraps(func)
    def wrapper(
        *args: Any,
        preset_name: str | None,
        config_file: str | None,
        overrides: tuple[str, ...],
        **kwargs: Any,
    ) -> Any:
        try:
            config = load_config(config_file, overrides, preset_name)
        except ConfigError as err:
            raise UserError(str(err)) from None
        return func(*args, config=config, **kwargs)

    return wrapper


def echo_json(data: Any) -> None:
    click.echo(json.dumps(data, indent=2))


__all__ = ["Config", "UserError", "config_options", "echo_json", "friendly_errors"]
