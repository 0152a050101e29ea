"""Options, error handling and output shared by the CLI commands.

Every command takes its options from here, so each is defined once:
``--preset/--config/--set`` (scenario and, for the learners, hyperparameters),
``--layout/--layout-seed``, ``--antenna``, ``--json``, ``--out``, ``--quiet``;
input errors become one-line usage errors and Ctrl-C one line that says how
to resume.
"""

import functools
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from mauav.agents.registry import ALGORITHMS, algorithm_names
from mauav.config import PRESETS, Config, ConfigError
from mauav.fileio import (
    NotAFile,
    NotWritable,
    check_paths,
    ensure_writable_dir,
    path_problem,
    write_json_atomic,
)
from mauav.physics.antennas import ANTENNAS, DEFAULT_ANTENNA, antenna_names
from mauav.physics.parts import ENERGY_LABELS, ENERGY_PARTS
from mauav.runs.setups import SETUPS
from mauav.scenario_file import load_scenario

if TYPE_CHECKING:
    from mauav.env.rollout import MissionSummary, Trajectory


class UserError(click.ClickException):
    """A problem with the user's input, printed as one line without a traceback (exit status 2)."""

    exit_code = 2


def friendly_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Turn the package's input errors into one-line CLI errors."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except (ConfigError, FileNotFoundError, ValueError) as err:
            raise UserError(str(err)) from None

    return wrapper


def interruptible(message: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Ctrl-C prints ``message`` (formatted with the command's keyword arguments, e.g. ``{out}``)."""

    def decorate(func: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            try:
                return func(*args, **kwargs)
            except KeyboardInterrupt:
                raise click.ClickException("interrupted; " + message.format(**kwargs)) from None

        return wrapper

    return decorate


class NonEmptyPath(click.Path):
    """A path option or argument: an empty string is a usage error (never "the current folder")."""

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if isinstance(value, str) and value.strip() == "":
            self.fail("an empty path was given: name a file or folder", param, ctx)
        return super().convert(value, param, ctx)


class InputFile(NonEmptyPath):
    """An input file that must exist as a readable regular file: a device, a pipe, a folder, a link loop
    or a missing file is one usage line naming what it is (``fileio.path_problem``), never a hang or a
    traceback."""

    def __init__(self) -> None:
        super().__init__(dir_okay=False)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        value = super().convert(value, param, ctx)
        problem = path_problem(value)
        if problem is not None:
            self.fail(f"{str(value)!r} {problem}", param, ctx)
        return value


class _Quantity(click.ParamType):
    """A finite number of ``unit`` in a range, checked when the command line is parsed (before any
    numeric library loads, so a usage error answers at once)."""

    unit = "units"

    def __init__(self, low: float, high: float, low_open: bool = False) -> None:
        self.low, self.high, self.low_open = low, high, low_open

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        import math

        try:
            number = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a number of {self.unit}", param, ctx)
        above = number > self.low if self.low_open else number >= self.low
        if not (math.isfinite(number) and above and number <= self.high):
            bracket = "(" if self.low_open else "["
            self.fail(
                f"{value} is invalid: allowed is a number of {self.unit} in {bracket}{self.low:g}, {self.high:g}]",
                param,
                ctx,
            )
        return number


class Seconds(_Quantity):
    """A finite number of seconds in a range, checked when the command line is parsed."""

    name = "seconds"
    unit = "seconds"


class Metres(_Quantity):
    """A finite number of metres in a range, checked when the command line is parsed."""

    name = "metres"
    unit = "metres"


POSITIVE_INT = click.IntRange(min=1)
"""An integer >= 1 (seeds, steps, log intervals), checked when the command line is parsed."""
INT32_POSITIVE = click.IntRange(1, 2**31 - 1)
"""An integer in [1, 2^31 - 1]: a count the simulator holds as int32 (env steps, log intervals)."""
MAX_SEED = 2**32 - 1
"""The largest seed (a JAX key and a layout seed take 32 bits; ``mauav.env.layout.MAX_SEED``)."""


# ---------------------------------------------------------------- configuration
GENERALIST_SECTION = "generalist"
"""The table and ``--set`` section of the generalist's hyperparameters (``mauav train-generalist``)."""


DRAWN_PER_LAYOUT = ("scenario.num_bds", "scenario.side_m")
"""Scenario fields the generalist draws per layout, refused in its ``--set``."""


def _hyperparameter_owner(section: str) -> str:
    return "`mauav train-generalist`" if section == GENERALIST_SECTION else "`mauav train`"


def config_options(
    agents: bool = False, setup_default: str | None = None, generalist: bool = False
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """--preset, --config and --set, resolved into ``config`` (and ``agent_values`` if ``agents`` or
    ``generalist``).

    With ``agents`` the same file tables (``[sac]``) and overrides
    (``--set sac.batch_size=512``) carry the algorithms' hyperparameters:
    ``agent_values`` maps each algorithm to its raw values; with
    ``generalist`` the ``[generalist]`` table and ``generalist.*`` overrides,
    as ``agent_values["generalist"]``. Other commands ignore such tables in a
    shared file and refuse such overrides, naming the command that takes
    them. With ``setup_default`` there is a ``--setup`` option (a learning
    setup of ``runs/setups.py``), applied after the file and before ``--set``.
    """

    def decorate(func: Callable[..., Any]) -> Callable[..., Any]:
        if setup_default is not None:
            func = setup_option(setup_default)(func)
        extra = (
            " or an algorithm's hyperparameter, e.g. --set sac.batch_size=512 (see the list below)"
            if agents
            else ""
        )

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
            type=NonEmptyPath(dir_okay=False),
            default=None,
            help="Scenario file (TOML) with [scenario], [radio], [ma], [rotor], [mdp]"
            + (", [sac], [ac]" if agents else "")
            + (", [generalist]" if generalist else "")
            + " tables.",
        )
        @click.option(
            "--set",
            "overrides",
            multiple=True,
            metavar="SECTION.FIELD=VALUE",
            help=f"Override one field, e.g. --set scenario.side_m=300{extra} (repeatable).",
        )
        @functools.wraps(func)
        def wrapper(
            *args: Any,
            preset_name: str | None,
            config_file: str | None,
            overrides: tuple[str, ...],
            **kwargs: Any,
        ) -> Any:
            for item in overrides if generalist else ():
                if item.partition("=")[0].strip() in DRAWN_PER_LAYOUT:
                    raise UserError(
                        f"--set {item!r}: the generalist draws K and L per layout; set generalist.k_min, "
                        "k_max, side_min_m or side_max_m instead"
                    )
            sections = (*algorithm_names(), GENERALIST_SECTION)
            taken = (*(algorithm_names() if agents else ()), *((GENERALIST_SECTION,) if generalist else ()))
            for item in overrides:
                section = item.partition(".")[0].strip()
                if section in sections and section not in taken:
                    raise UserError(
                        f"--set {item!r}: {section}.* hyperparameters are set in "
                        f"{_hyperparameter_owner(section)} only (this command takes "
                        + (", ".join(f"{name}.*" for name in taken) if taken else "none")
                        + ")"
                    )
            if setup_default is not None:
                overrides = SETUPS[kwargs["setup"]].with_user_overrides(overrides)
            try:
                config, extras = load_scenario(config_file, overrides, preset_name, sections)
            except ConfigError as err:
                raise UserError(str(err)) from None
            if taken:
                kwargs["agent_values"] = {name: extras[name] for name in taken}
            return func(*args, config=config, **kwargs)

        return wrapper

    return decorate


def seed_options(how: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """``--seeds N`` and ``--seed-base S`` (seeds S, ..., S + N - 1), the one seed range of every training
    command; ``how`` says how they are trained (``"trained together (vmapped)"``)."""

    def decorate(func: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(func)
        def wrapper(*args: Any, seeds: int, seed_base: int, **kwargs: Any) -> Any:
            if seed_base + seeds - 1 > MAX_SEED:
                raise UserError(
                    f"--seed-base {seed_base} with --seeds {seeds} is invalid: the last seed must be "
                    f"<= {MAX_SEED} (a JAX key takes 32 bits)"
                )
            return func(*args, seeds=seeds, seed_base=seed_base, **kwargs)

        wrapper = click.option(
            "--seed-base",
            type=click.IntRange(0, MAX_SEED),
            default=0,
            show_default=True,
            help=f"First seed (0-{MAX_SEED}).",
        )(wrapper)
        return click.option(
            "--seeds", type=POSITIVE_INT, default=1, show_default=True, help=f"Seeds, {how}."
        )(wrapper)

    return decorate


def setup_option(default: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """``--setup NAME``: a learning setup (its overrides come after --config and before --set)."""
    listing = "; ".join(f"{name}: {setup.description}" for name, setup in SETUPS.items())
    return click.option(
        "--setup",
        type=click.Choice(list(SETUPS)),
        default=default,
        show_default=True,
        help=f"Learning setup ({listing}), applied after --config and before --set (docs/agents.md).",
    )


def hyperparameter_help() -> str:
    """Every algorithm's hyperparameters with their defaults and docstrings (for an epilog).

    Read from the config classes' source, without importing them (help stays fast).
    """
    lines = ["\b", "Hyperparameters (--set ALGO.FIELD=VALUE, or an [ALGO] table in --config):"]
    for algorithm in ALGORITHMS.values():
        lines.append(f"  [{algorithm.name}] {algorithm.description}")
        for name, default, doc in source_fields(algorithm.config_path):
            lines.append(f"    {algorithm.name}.{name} = {default}: {doc}")
    return "\n".join(lines)


def source_fields(path: str) -> list[tuple[str, str, str]]:
    """(name, default as written, docstring) of each field of the dataclass ``"module:Class"``, from its source."""
    import ast
    import importlib.util
    import itertools

    module, _, name = path.partition(":")
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        return []
    tree = ast.parse(Path(spec.origin).read_text())
    cls = next((n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == name), None)
    if cls is None:
        return []
    out = []
    body = [*cls.body, ast.Pass()]
    for node, after in itertools.pairwise(body):
        if not isinstance(node, ast.AnnAssign) or not isinstance(node.target, ast.Name):
            continue
        if "ClassVar" in ast.unparse(node.annotation) or node.value is None:
            continue
        doc = ""
        if (
            isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            doc = " ".join(after.value.value.split())
        out.append((node.target.id, _default_text(node.value), doc))
    return out


def _default_text(node: Any) -> str:
    """A field's default as ``--set`` would take it: the literal's value (``5_000`` -> ``5000``, a string
    kept as written, a tuple ``(256, 256)`` -> ``256,256``); an expression as written."""
    import ast

    try:
        value = ast.literal_eval(node)
    except ValueError:
        return ast.unparse(node)
    if isinstance(value, tuple):
        return ",".join(str(v) for v in value)
    if isinstance(value, str):
        return repr(value)
    return str(value)


# ---------------------------------------------------------------- shared options
class RegistryChoice(click.Choice):
    """A choice among a registry's names, read when an option is parsed (antennas registered late count)."""

    def __init__(self, names: Callable[[], Sequence[str]], extra: Sequence[str] = ()) -> None:
        self._names = names
        self._extra = tuple(extra)
        self.case_sensitive = True

    @property
    def choices(self) -> tuple[str, ...]:  # type: ignore[override]
        return (*self._names(), *self._extra)

    @choices.setter
    def choices(self, value: Sequence[str]) -> None:  # click may assign; the registry stays the truth
        pass


def antenna_option(
    func: Callable[..., Any] | None = None, *, extra: Sequence[str] = (), default: str | None = None
) -> Any:
    """--antenna NAME, one of the registered antenna models (plus ``extra`` names, e.g. "all")."""

    def decorate(f: Callable[..., Any]) -> Callable[..., Any]:
        names = ", ".join(f"{m.name} ({m.description})" for m in ANTENNAS.values())
        more = f", or {', '.join(extra)}" if extra else ""
        return click.option(
            "--antenna",
            type=RegistryChoice(antenna_names, extra),
            default=default or DEFAULT_ANTENNA,
            show_default=True,
            help=f"Antenna model: {names}{more}.",
        )(f)

    return decorate(func) if func is not None else decorate


def algorithm_option(func: Callable[..., Any]) -> Callable[..., Any]:
    """--algo NAME, one of the registered algorithms."""
    names = ", ".join(f"{a.name} ({a.description})" for a in ALGORITHMS.values())
    return click.option(
        "--algo",
        type=RegistryChoice(algorithm_names),
        default=algorithm_names()[0],
        show_default=True,
        help=f"Learning algorithm: {names}.",
    )(func)


def json_option(func: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")(func)


def quiet_option(func: Callable[..., Any]) -> Callable[..., Any]:
    return click.option("--quiet", is_flag=True, help="No progress bars or progress lines.")(func)


def save_trajectory_option(func: Callable[..., Any]) -> Callable[..., Any]:
    """--save-trajectory FILE: the flown mission as JSON (see :func:`save_trajectory`)."""
    return click.option(
        "--save-trajectory",
        "save_trajectory_file",
        type=NonEmptyPath(dir_okay=False),
        default=None,
        help="Write the flown mission, step by step, as JSON (mauav view reads it).",
    )(func)


def out_option(
    default: str, help: str = "Output directory."
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    return click.option(
        "--out", type=NonEmptyPath(file_okay=False), default=default, show_default=True, help=help
    )


def layout_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """--layout FILE and --layout-seed N (see :func:`resolve_layout`): a missing file, a seed out of range
    and both options together are refused when the command line is parsed, before JAX loads."""

    command = func

    @functools.wraps(command)
    def one_layout(*args: Any, **kwargs: Any) -> Any:
        if kwargs.get("layout_file") is not None and kwargs.get("layout_seed") is not None:
            raise UserError("give either --layout or --layout-seed, not both")
        return command(*args, **kwargs)

    with_seed = click.option(
        "--layout-seed",
        type=click.IntRange(0, MAX_SEED),
        default=None,
        help="Fixed layout drawn from this seed.",
    )(one_layout)
    return click.option(
        "--layout",
        "layout_file",
        type=InputFile(),
        default=None,
        help="Layout JSON file (schema in docs/environment.md).",
    )(with_seed)


def resolve_layout(
    config: Config, layout_file: str | None, layout_seed: int | None, default_seed: int | None = None
):
    """The layout named by --layout or --layout-seed (exactly one, unless a default seed is given)."""
    from mauav.env.layout import layout_from_seed, load_layout

    if layout_file is not None and layout_seed is not None:
        raise UserError("give either --layout or --layout-seed, not both")
    if layout_file is not None:
        return load_layout(layout_file, config.scenario)
    if layout_seed is None:
        if default_seed is None:
            raise UserError("give --layout FILE or --layout-seed N")
        layout_seed = default_seed
    return layout_from_seed(layout_seed, config.scenario)


# ---------------------------------------------------------------- output
PathRoles = dict[str, str]
"""A command's path parameters by role: parameter name -> the option a user typed (``"--save-plan"``)."""


def checked_paths(
    inputs: PathRoles | None = None, outputs: PathRoles | None = None, output_dirs: PathRoles | None = None
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Check a command's paths by :func:`mauav.fileio.check_paths`, the one rule of every command,
    before its body runs (and before JAX loads); each output file's folder must also be writable.

    Put it right below ``@click.command``, so it sees every parameter as typed. The roles are kept on
    the command (``path_roles``), so a test can walk every command's path options.
    """
    roles = {"input": inputs or {}, "output": outputs or {}, "output_dir": output_dirs or {}}

    def decorate(func: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            def named(role: str) -> dict[str, Any]:
                return {option: kwargs.get(param) for param, option in roles[role].items()}

            try:
                check_paths(named("output"), named("input"), named("output_dir"))
                for param in roles["output"]:
                    if kwargs.get(param):
                        ensure_writable_dir(Path(kwargs[param]).resolve().parent)
            except (NotAFile, NotWritable) as err:
                raise UserError(str(err)) from None
            return func(*args, **kwargs)

        wrapper.path_roles = roles  # type: ignore[attr-defined]
        return wrapper

    return decorate


def echo_json(data: Any) -> None:
    click.echo(json.dumps(data, indent=2))


def format_summary(summary: "MissionSummary", title: str, steerable: bool = True) -> str:
    """Human-readable mission breakdown (``steerable`` False: an antenna that never turns, so no MA rows)."""
    e = summary.energy_j
    status = (
        "all BDs read"
        if summary.all_read
        else f"INCOMPLETE: only {summary.bds_read} of {summary.num_bds} BDs read"
    )
    if summary.truncated:
        status += " (step limit reached)"
    parts = [(p, d) for p, d in zip(ENERGY_PARTS, (1, 1, 3, 2), strict=True) if steerable or p != "ma"]
    lines = [
        title,
        f"  status            {status}",
        f"  mission time      {summary.mission_time_s:10.2f} s"
        + ("" if summary.all_read else "  (not every BD read)"),
        f"    flying          {summary.fly_time_s:10.2f} s",
        *([f"    MA turning      {summary.ma_time_s:10.3f} s"] if steerable else []),
        f"    reading         {summary.read_time_s:10.4f} s",
        f"  energy            {summary.total_energy_j:10.1f} J",
        *(f"    {ENERGY_LABELS[part]:<15} {e[part]:10.{digits}f} J" for part, digits in parts),
        f"  distance flown    {summary.distance_m:10.2f} m",
        f"  hover points      {summary.hover_points:10d}  (steps that read at least one BD)",
        f"  steps             {summary.steps:10d}",
        f"  return            {summary.episode_return:10.2f}  (the MDP's reward summed: r_bs per BD read,"
        " r_f at the end, minus the mission time)",
    ]
    return "\n".join(lines)


def trajectory_report(traj: "Trajectory", summary: "MissionSummary", **extra: Any) -> dict:
    """The JSON of one flown mission: its summary, its trajectory and any extra fields."""
    return {"summary": summary.to_dict(), "trajectory": traj.to_dict(), **extra}


def save_trajectory(
    path: str | None,
    traj: "Trajectory",
    summary: "MissionSummary",
    antenna: str,
    method: str,
    config: Config,
    **extra: Any,
) -> None:
    """Write the mission file ``mauav view`` reads (nothing when ``path`` is None)."""
    if path:
        report = trajectory_report(
            traj, summary, antenna=antenna, method=method, config=config.to_dict(), **extra
        )
        write_json_atomic(path, report)


__all__ = [
    "Config",
    "NonEmptyPath",
    "UserError",
    "algorithm_option",
    "antenna_option",
    "checked_paths",
    "config_options",
    "echo_json",
    "format_summary",
    "friendly_errors",
    "hyperparameter_help",
    "interruptible",
    "json_option",
    "layout_options",
    "out_option",
    "quiet_option",
    "resolve_layout",
    "save_trajectory",
    "save_trajectory_option",
    "trajectory_report",
]
