"""Bad input through the CLI: each case is one line naming the problem, never a traceback."""

import dataclasses
import json
import os

import pytest
from click.testing import CliRunner

import hand_episodes as hand
from mauav.cli import main
from mauav.experiments.paper import BUDGETS, experiment_jobs
from mauav.runs.jobs import Job, result_path, run_job


def one_line_error(args, *needles):
    result = CliRunner().invoke(main, [str(a) for a in args])
    assert result.exit_code != 0, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    text = result.output.strip()
    assert len(text.splitlines()) == 1 and "Traceback" not in text, text
    for needle in needles:
        assert needle in text, text
    return text


def write(path, text):
    path.write_text(text)
    return path


# ---------------------------------------------------------------- configuration values
@pytest.mark.parametrize(
    ("override", "needle"),
    [
        ("scenario.speed_m_s=1e-300", "scenario.speed_m_s"),  # would overflow float32
        ("scenario.altitude_m=1e308", "scenario.altitude_m"),
        ("scenario.num_bds=1e308", "scenario.num_bds"),
        ("scenario.num_bds=100000", "an integer in [1, 2000]"),  # the planner's candidates stay bounded
        ("scenario.side_m=inf", "scenario.side_m"),
        ("radio.carrier_freq_hz=1e300", "radio.carrier_freq_hz"),
        ("mdp.max_steps=0", "mdp.max_steps"),
        ("rotor.weight_n=1e30", "rotor.weight_n"),
    ],
)
def test_out_of_range_parameters(override, needle):
    one_line_error(["link-budget", "--set", override], needle, "is invalid")


def test_a_non_string_preset_in_a_file(tmp_path):
    path = write(tmp_path / "s.toml", "preset = 5\n")
    one_line_error(["link-budget", "--config", path], "preset = 5 is invalid")


@pytest.mark.parametrize(
    ("override", "needle"),
    [
        ("sac.hidden=0", "sac.hidden"),
        ("sac.hidden=[-4]", "sac.hidden"),
        ("sac.hidden=abc", "sac.hidden"),
        ("sac.gamma=nan", "sac.gamma"),
        ("sac.actor_lr=-1", "sac.actor_lr"),
        ("sac.batchsize=3", "did you mean 'batch_size'"),
        ("ac.n_steps=0", "ac.n_steps"),
    ],
)
def test_bad_hyperparameters(tmp_path, override, needle):
    algo = override.split(".")[0]
    one_line_error(["train", "--algo", algo, "--set", override, "--out", tmp_path / "x"], needle)


# ---------------------------------------------------------------- files
@pytest.mark.parametrize(
    ("content", "needle"),
    [
        ('{"side_m": [200], "bds": []}', "side_m = [200] is invalid"),
        ('{"side_m": "abc", "bds": []}', "side_m = 'abc' is invalid"),
        ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
        ("{", "not valid JSON"),
        ('{"side": 300, "bds": []}', "unknown field 'side' (allowed: side_m, bds)"),
        ('{"bds": [{"x_m": 1, "y_m": 2, "data_mbit": 1, "xi_db": NaN}]}', "xi_db = nan: allowed is a finite"),
        ('{"bds": [{"x_m": 1, "y_m": 2, "data_mbit": 1e400}]}', "data_mbit = inf: allowed is a finite"),
        ('{"bds": [{"x_m": 1' + "0" * 400 + ', "y_m": 2, "data_mbit": 1}]}', "x_m = 1000"),
    ],
)
def test_bad_layout_files_name_the_file(tmp_path, content, needle):
    path = write(tmp_path / "layout.json", content)
    text = one_line_error(["plan", "--layout", path], needle)
    assert "layout.json" in text


def test_an_unreadable_layout_file(tmp_path):
    if not os.path.exists("/proc/self/mem"):
        pytest.skip("no /proc")
    one_line_error(["plan", "--layout", "/proc/self/mem"], "cannot be read")


def test_a_corrupt_job_result_is_redone_not_fatal(tmp_path):
    planner_job = experiment_jobs("trajectories", BUDGETS["tiny"])["K=20 L=200"][-1]
    job = dataclasses.replace(planner_job, planner="nearest")  # the same path, no search to wait for
    path = result_path(tmp_path, job)
    path.parent.mkdir(parents=True)
    path.write_text("{corrupt")
    outcome = run_job(job.__dict__ | {}, str(tmp_path))
    assert outcome["ok"] and not outcome["skipped"]
    assert json.loads(path.read_text())["evaluations"]


def test_a_corrupt_manifest_or_metrics(tmp_path):
    (tmp_path / "rep").mkdir()
    write(tmp_path / "rep" / "manifest.json", "{nope")
    one_line_error(["figures", "--from", tmp_path / "rep"], "manifest.json", "not valid JSON")
    write(tmp_path / "rep" / "manifest.json", "{}")
    one_line_error(["figures", "--from", tmp_path / "rep"], "manifest.json", "corrupt")
    run = tmp_path / "run"
    run.mkdir()
    spec = {"algo": "sac", "antenna": "ma", "agent": {}, "scenario": {}, "seeds": 1}
    write(run / "run.json", json.dumps(spec))
    write(run / "checkpoint.msgpack", "x")
    write(run / "metrics.jsonl", "{bad\n")
    one_line_error(["train", "--resume", "--out", run], "corrupt")


def test_altered_checkpoint_metadata(tmp_path):
    from flax import serialization

    from mauav.checkpoint import load_checkpoint, save_checkpoint

    path = tmp_path / "c.msgpack"
    save_checkpoint(path, {"w": [1.0]}, {"windows_done": 1})
    payload = serialization.msgpack_restore(path.read_bytes())
    payload["meta"] = json.dumps({"windows_done": 99})
    path.write_bytes(serialization.msgpack_serialize(payload))
    from mauav.checkpoint import CheckpointError

    with pytest.raises(CheckpointError, match="checksum"):
        load_checkpoint(path, {"w": [1.0]})


# ---------------------------------------------------------------- outputs, checked before the work
def test_outputs_under_a_file_or_unwritable(tmp_path):
    blocker = write(tmp_path / "file", "x")
    one_line_error(["train", "--out", blocker / "run"], "a file is in the way")
    one_line_error(["run", "--out", blocker], "is a file")
    one_line_error(["reproduce", "--tiny", "--out", blocker / "r"], "a file is in the way")
    one_line_error(["plan", "--layout-seed", "0", "--save-plan", blocker / "p.json"], "a file is in the way")
    if os.geteuid() != 0:  # root writes anywhere
        locked = tmp_path / "ro"
        locked.mkdir(mode=0o500)
        one_line_error(["train", "--out", locked / "run"], "permission denied")


# ---------------------------------------------------------------- planner inputs
def test_plan_time_limits_and_step_limit(tmp_path):
    for value in ("nan", "inf", "-1"):
        one_line_error(["plan", "--layout-seed", "0", "--time-limit", value], "--time-limit")
    # a plan that cannot fit in the episode says so instead of a cut-short "gap"
    one_line_error(
        ["plan", "--layout-seed", "0", "--set", "mdp.max_steps=3", "--time-limit", "0.3"],
        "cannot plan within mdp.max_steps = 3",
    )


@pytest.mark.parametrize("seed", ["-1", str(2**32), "4294967296"])
def test_layout_seeds_out_of_range(seed):
    # seed 2^32 used to be seed 0
    one_line_error(["plan", "--layout-seed", seed], "--layout-seed", "4294967295")


def test_unknown_viewer_source_and_job_kind(tmp_path):
    one_line_error(["view", tmp_path / "nothing"], "does not exist")
    with pytest.raises(ValueError, match="job kind"):
        Job("fly", "ma", {}, 0)


# ---------------------------------------------------------------- second round: results that were silently wrong
def plan_file(tmp_path, doc, name="plan.json"):
    return write(tmp_path / name, json.dumps(doc))


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ([{"x_m": "10", "y_m": 10}], "'x_m' = '10' is not a number"),  # was coerced to 10.0
        ([{"x_m": True, "y_m": 10}], "'x_m' = True is not a number"),  # was 1.0
        ([{"x_m": 10, "y_m": 10, "z_m": 3}], "unknown key(s) 'z_m'"),  # was ignored
        ({"antenna": "xyz", "steps": [{"x_m": 10, "y_m": 10}]}, "antenna = 'xyz' is invalid"),
        ({"steps": [{"x_m": 10, "y_m": 10}], "speed": 3}, "unknown key(s) 'speed'"),
        ([{"x_m": 10, "y_m": 10, "a_f": 0.5}], "give one"),
    ],
)
def test_plan_files_are_read_strictly(tmp_path, doc, needle):
    one_line_error(["simulate", "--plan", plan_file(tmp_path, doc), "--layout-seed", "0"], needle)


def test_a_plans_antenna_is_honoured_and_a_conflict_refused(tmp_path):
    path = plan_file(tmp_path, {"antenna": "fpa", "steps": [{"x_m": 100.0, "y_m": 100.0}]})
    result = CliRunner().invoke(main, ["simulate", "--plan", str(path), "--layout-seed", "0"])
    assert result.exit_code == 0, result.output
    assert "(FPA, 1 steps)" in result.output  # was simulated as the MA
    one_line_error(
        ["simulate", "--plan", path, "--layout-seed", "0", "--antenna", "ma"], "made for the 'fpa' antenna"
    )


def test_a_plan_longer_than_an_episode_is_refused_up_front(tmp_path):
    path = plan_file(tmp_path, [{"a_f": 0.1, "a_r": 0.0}] * 6)
    one_line_error(
        ["simulate", "--plan", path, "--layout-seed", "0", "--set", "mdp.max_steps=5"],
        "has 6 steps, more than mdp.max_steps = 5",
    )


def test_a_bad_hyperparameter_is_refused_whatever_else_is_given(tmp_path):
    # was accepted when --steps replaced it before it was checked
    one_line_error(
        ["train", "--set", "sac.total_steps=true", "--steps", "400", "--out", tmp_path / "x"],
        "sac.total_steps",
    )


def test_a_log_interval_that_is_not_whole_iterations_is_refused(tmp_path):
    # was run as every 4 steps while run.json recorded 3
    one_line_error(
        [
            "train",
            "--set",
            "sac.num_envs=4",
            "--log-interval",
            "3",
            "--steps",
            "400",
            "--out",
            tmp_path / "x",
        ],
        "--log-interval = 3 is invalid",
        "multiple of 4",
    )
    assert not (tmp_path / "x" / "run.json").exists()


@pytest.mark.parametrize(
    "args",
    [
        ["train", "--out", ""],  # wrote the run into the current directory
        ["view", "runs/x", "--out", ""],  # was an OSError
        ["view", ""],
        ["plan", "--layout-seed", "0", "--save-plan", ""],
        ["simulate", "--plan", "", "--layout-seed", "0"],
    ],
)
def test_an_empty_path_is_a_usage_error(args):
    one_line_error(args, "an empty path")


def minimal_mission(**changes):
    return {"antenna": "ma", "method": "hand", "trajectory": hand.one_step_trajectory() | changes}


def test_view_refuses_to_write_over_its_input(tmp_path):
    source = plan_file(tmp_path, minimal_mission(), "mission.json")
    before = source.read_text()
    one_line_error(["view", source, "--out", source], "is the input")
    assert source.read_text() == before


def test_outputs_that_are_devices_and_inputs_that_are_not_files(tmp_path):
    """Never aimed at the machine's own /dev/full (a broken build would replace it, as main once did):
    a character device and a named pipe of the test's own, in its temporary folder."""
    import stat

    plan = plan_file(tmp_path, [{"x_m": 10.0, "y_m": 10.0}])
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    outputs = [(pipe, "named pipe")]
    device = tmp_path / "full"
    try:
        os.mknod(device, 0o666 | stat.S_IFCHR, os.makedev(1, 7))  # a twin of /dev/full (needs root)
        outputs.append((device, "character device"))
    except (PermissionError, OSError):
        pass
    for path, kind in outputs:
        one_line_error(
            ["simulate", "--plan", plan, "--layout-seed", "0", "--save-trajectory", path], f"is a {kind}"
        )
        assert not path.is_file()  # the node is still there, not replaced by JSON
    one_line_error(["simulate", "--plan", "/dev/null", "--layout-seed", "0"], "is a character device")
    loop = tmp_path / "loop"
    os.symlink(tmp_path / "loop2", loop)
    os.symlink(loop, tmp_path / "loop2")
    one_line_error(["simulate", "--plan", loop, "--layout-seed", "0"], "symbolic link loop")
    one_line_error(["plan", "--layout-seed", "0", "--save-plan", tmp_path], "is a directory")
    one_line_error(["view", "/dev/null"], "character device")


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"positions_m": [[0.0, 0.0], [float("nan"), 10.0]]}, "non-finite"),  # the page was dead
        ({"positions_m": [[0.0, 0.0], [1e308, 10.0]]}, "beyond"),
        ({"bd_xy_m": [[1e308, 10.0]]}, "'bd_xy_m' holds"),
        ({"positions_m": []}, "'positions_m' must be a non-empty list"),  # was an IndexError
        ({"served": [True]}, "'served' has shape [1], expected [1, 1]"),  # "cannot reshape array ..."
        ({"bd_xy_m": [[12.0, 10.0, 3.0]]}, "'bd_xy_m' must be a list of [x, y]"),  # "too many values ..."
        ({"energy_j": [[1.0, 2.0]]}, "'energy_j' has shape"),
        ({"fly_time_s": [1.0, 2.0]}, "'fly_time_s' has shape"),
    ],
)
def test_viewer_input_that_cannot_be_drawn(tmp_path, changes, needle):
    source = plan_file(tmp_path, minimal_mission(**changes), "mission.json")
    one_line_error(["view", source, "--out", tmp_path / "page.html"], needle)
    assert not (tmp_path / "page.html").exists()


USAGE_ERRORS = [
    ["train-generalist", "--set", "generalist.samples=1"],  # imported flax for the network's sizes
    ["train-generalist", "--set", "generalist.nope=1"],
    ["plan", "--layout-seed", "0", "--time-limit", "nan"],  # took 12 s: JAX loaded first
    ["plan", "--layout-seed", "0", "--bound-time", "-1"],
    ["train", "--seeds", "0"],
    ["run", "--sac-steps", "0"],
    ["link-budget", "--set", "scenario.side_m=-1"],
    ["view", ""],
    # each answered only after JAX loaded (3.4-19 s on 2 cores) before these checks moved to parsing
    ["train", "--set", "sac.batch_size=-1", "--out", "{tmp}/a"],
    ["train", "--algo", "ac", "--set", "ac.n_steps=0", "--out", "{tmp}/b"],
    ["train", "--layout-seed", "99999999999", "--out", "{tmp}/c"],
    ["train", "--layout", "{tmp}/missing.json", "--out", "{tmp}/d"],
    ["plan", "--layout", "{tmp}/missing.json"],
    ["plan", "--layout", "{tmp}/missing.json", "--layout-seed", "3"],
    ["plan", "--layout-seed", "3", "--nudge"],
    ["simulate", "--plan", "{tmp}/missing.json"],
    ["train", "--log-interval", "1.5", "--out", "{tmp}/e"],
    ["link-budget", "--layout", "{tmp}/missing.json"],
    ["cetsp", "{tmp}/missing.txt"],
    ["evaluate", "--run", "{tmp}/missing"],
]


def test_usage_errors_answer_before_the_numeric_stack_loads(tmp_path):
    import subprocess
    import sys

    cases = [[arg.replace("{tmp}", str(tmp_path)) for arg in args] for args in USAGE_ERRORS]

    script = (
        "import sys\nfrom mauav.cli import main\nimport json\n"
        "for args in json.loads(sys.argv[1]):\n"
        "    try:\n        main(args)\n    except SystemExit as e:\n        assert e.code == 2, (args, e.code)\n"
        "    assert 'jax' not in sys.modules, args\n"
        "print('ok')\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script, json.dumps(cases)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr[-2000:]


@pytest.mark.parametrize(
    "args",
    [
        ["train", "--seed-base", "1099511627776"],
        ["train", "--seed-base", "-1"],
        ["train-generalist", "--seed-base", "4294967296"],
        ["train-generalist", "--seed-base", "4294967295", "--seeds", "2"],
    ],
)
def test_seed_bases_beyond_32_bits_are_refused(args):
    """A JAX key takes 32 bits: a larger seed would train seed 0 under another name."""
    from mauav.cli.common import MAX_SEED
    from mauav.env.layout import MAX_SEED as LAYOUT_MAX_SEED

    assert MAX_SEED == LAYOUT_MAX_SEED
    result = CliRunner().invoke(main, args)
    assert result.exit_code != 0
    assert "4294967295" in result.output and "Traceback" not in result.output


def test_a_plan_is_flown_only_on_the_layout_it_was_planned_for(tmp_path):
    from mauav.config import preset
    from mauav.env import layout_from_seed, save_layout
    from mauav.env.layout import layout_fingerprint

    plan = tmp_path / "plan7.json"
    made = CliRunner().invoke(
        main, ["plan", "--layout-seed", "7", "--method", "nearest", "--save-plan", str(plan), "--json"]
    )
    assert made.exit_code == 0, made.output
    config = preset("paper")
    assert json.loads(plan.read_text())["layout"] == layout_fingerprint(layout_from_seed(7, config.scenario))
    one_line_error(["simulate", "--plan", plan, "--layout-seed", "0"], "planned for another layout")
    # the same layout from its file is the same layout
    save_layout(layout_from_seed(7, config.scenario), tmp_path / "seven.json", config.scenario.side_m)
    again = CliRunner().invoke(
        main, ["simulate", "--plan", str(plan), "--layout", str(tmp_path / "seven.json")]
    )
    assert again.exit_code == 0, again.output


def test_a_plan_step_beyond_floats_range_is_one_line(tmp_path):
    path = write(tmp_path / "p.json", '[{"a_f": 1' + "0" * 400 + ', "a_r": 0}]')
    one_line_error(["simulate", "--plan", path, "--layout-seed", "0"], "'a_f'", "is not finite")


# ---------------------------------------------------------------- one rule for every command's paths
def _commands():
    import click

    ctx = click.Context(main)
    return {name: main.get_command(ctx, name) for name in main.list_commands(ctx)}


def _path_params(command):
    import click

    return {p.name: p for p in command.params if isinstance(p.type, click.Path)}


def test_every_path_option_of_every_command_has_a_role():
    for name, command in _commands().items():
        roles = getattr(command.callback, "path_roles", None)
        assert roles is not None, f"{name} does not declare its paths (cli.common.checked_paths)"
        declared = {param for role in roles.values() for param in role}
        assert declared == set(_path_params(command)), name


def _path_pairs():
    """(command, output parameter, other path parameter, how they meet) for every command."""
    for name, command in _commands().items():
        roles = command.callback.path_roles
        for out in roles["output"]:
            for other in [*roles["input"], *roles["output"]]:
                if other != out and getattr(_path_params(command)[other].type, "file_okay", True):
                    yield name, out, other, "file"
        for out in roles["output_dir"]:
            for other in roles["input"]:
                if getattr(_path_params(command)[other].type, "file_okay", True):
                    yield name, out, other, "inside"


def _argv(command, values):
    """The command line giving each parameter of ``values`` (and a file for every other required one)."""
    argv, positional = [], []
    for param in command.params:
        if param.name not in values:
            continue
        if param.param_type_name == "argument":
            positional.append(str(values[param.name]))
        else:
            argv += [param.opts[0], str(values[param.name])]
    return positional + argv


@pytest.mark.parametrize(("name", "out", "other", "how"), list(_path_pairs()))
def test_an_output_over_any_other_path_of_a_command_is_refused(tmp_path, name, out, other, how):
    command = _commands()[name]
    params = _path_params(command)
    same = tmp_path / "same.json"
    same.write_text("{}")
    values = {}
    for param in command.params:  # every other required path: a file of its own
        if param.required and param.name in params:
            values[param.name] = write(tmp_path / f"{param.name}.json", "{}")
    if how == "file":
        values[out] = values[other] = same
    else:
        values[out] = tmp_path / "run"
        values[other] = write((tmp_path / "run").mkdir() or tmp_path / "run" / "input.json", "{}")
    result = CliRunner().invoke(main, [name, *_argv(command, values)])
    text = result.output.strip()
    assert result.exit_code != 0 and len(text.splitlines()) == 1, text
    assert any(s in text for s in ("name the same file", "is the input", "which this command writes into")), (
        text
    )
    assert same.read_text() == "{}"


def test_view_never_writes_over_a_file_of_its_source_folder(tmp_path):
    run = tmp_path / "run"
    (run / "seed-0").mkdir(parents=True)
    for name in ("checkpoint.msgpack", "layout.json", "seed-0/metrics.jsonl"):
        write(run / name, "kept")
    for name in ("checkpoint.msgpack", "layout.json", "seed-0/metrics.jsonl"):
        one_line_error(["view", run, "--out", run / name], "is the input SOURCE's")
        assert (run / name).read_text() == "kept"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["train", "--log-interval", "9223372036854775808"], "--log-interval"),
        (["train", "--steps", "8589934592"], "--steps"),
        (["train", "--random-layouts", "--layout-seed", "3"], "drop --layout / --layout-seed"),
        (["reproduce", "--quick", "--full"], "give one budget, not --quick and --full"),
    ],
)
def test_conflicting_or_oversized_options_are_refused(tmp_path, args, needle):
    one_line_error([*args, "--out", tmp_path / "run"], needle)
    assert not (tmp_path / "run").exists()  # refused before a run folder is made


def test_steps_replace_total_steps_before_the_checks_that_involve_it(tmp_path):
    from mauav.cli.train import _agent_config

    agent = _agent_config("sac", {"num_envs": "3", "buffer_size": "99999"}, 402)
    assert agent.total_steps == 402 and agent.buffer_size == 99999


def test_link_budget_refuses_a_volume_beyond_float32(tmp_path):
    bds = [{"x_m": 10.0 * i, "y_m": 5.0, "data_mbit": 1e40 if i == 0 else 1.0} for i in range(20)]
    path = write(tmp_path / "big.json", json.dumps({"bds": bds}))
    one_line_error(["link-budget", "--layout", path], "BD 0 has data volume 1e+40 Mbit")


def test_a_trajectory_whose_method_is_not_a_name_and_a_negative_cetsp_seed(tmp_path):
    traj = tmp_path / "t.json"
    made = CliRunner().invoke(
        main, ["plan", "--layout-seed", "1", "--method", "nearest", "--save-trajectory", str(traj)]
    )
    assert made.exit_code == 0, made.output
    data = json.loads(traj.read_text())
    data["method"] = 5
    bad = write(tmp_path / "bad.json", json.dumps(data))
    one_line_error(["view", bad], "method = 5 is invalid")
    instance = write(tmp_path / "i.txt", "1 2 0 1\n5 5 0 1\n")
    one_line_error(["cetsp", instance, "--seed", "-1", "--depot", "0,0"], "'--seed'", "-1")


@pytest.mark.parametrize("kind", ["fifo", "loop", "device", "missing"])
@pytest.mark.parametrize(
    "args",
    [
        ["plan", "--layout-seed", "0", "--method", "policy", "--weights"],
        ["train-generalist", "--init-weights"],
    ],
)
def test_weights_inputs_that_are_not_files_are_one_line(tmp_path, kind, args):
    path = {
        "fifo": tmp_path / "fifo",
        "loop": tmp_path / "loop",
        "device": "/dev/null",
        "missing": tmp_path / "no",
    }[kind]
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "loop":
        os.symlink(path, path)
    needle = {
        "fifo": "is a named pipe",
        "loop": "symbolic link loop",
        "device": "character device",
        "missing": "does not exist",
    }
    one_line_error([*args, path], needle[kind])


def test_steps_replace_a_setups_total_steps_but_not_a_users(tmp_path):
    """``--steps`` with the user's own ``--set sac.total_steps`` is ambiguous and refused; a learning
    setup's total_steps is only its default, which ``--steps`` replaces (a run refused before training
    by its seed count shows the configuration was accepted; it is refused before the teacher is planned)."""
    own = CliRunner().invoke(
        main, ["train", "--steps", "400", "--set", "sac.total_steps=800", "--out", str(tmp_path / "x")]
    )
    assert own.exit_code == 2 and "give --steps or --set sac.total_steps, not both" in own.output
    out = tmp_path / "y"
    setup = CliRunner().invoke(
        main, ["train", "--setup", "guided-bc", "--steps", "400", "--seeds", "100000", "--out", str(out)]
    )
    assert "not both" not in setup.output and "--seeds = 100000 needs about" in setup.output, setup.output
    assert not (out / "prior.json").exists()  # no planner run for a run that cannot fit
