"""Trustworthy training runs: spec-matched resume and extension, exact steps, checkpoints that belong
to their run, locks, Ctrl-C, divergence, layouts, sweeps (each a test that failed before its fix)."""

import json
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

import mauav.runs.training as training_run
from mauav.agents.common import IterationMetrics
from mauav.checkpoint import CheckpointError, read_meta
from mauav.cli import main
from mauav.config import ConfigError, preset
from mauav.experiments.main_job import main_jobs
from mauav.fileio import DirectoryLocked, directory_lock
from mauav.runs.metrics import LOSS_BOUND, TrainingDiverged, check_finite, metrics_rows, write_metrics
from mauav.runs.training import Interrupted, evaluate_run, train_run

BASE = [
    "--set",
    "scenario.num_bds=3",
    "--set",
    "sac.num_envs=2",
    "--set",
    "sac.learning_starts=200",
    "--set",
    "sac.buffer_size=2000",
    "--set",
    "sac.batch_size=32",
    "--set",
    "sac.hidden=16,16",
    "--log-interval",
    "400",
    "--quiet",
]


def train(out, *extra):
    return CliRunner().invoke(main, ["train", "--out", str(out), *BASE, *extra])


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A finished SAC run of 800 steps (two log windows of 400)."""
    out = tmp_path_factory.mktemp("runs") / "base"
    result = train(out, "--steps", "800")
    assert result.exit_code == 0, result.output
    return out


def rows(out):
    return [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]


def copy_run(run_dir, tmp_path, name="copy"):
    dest = tmp_path / name
    shutil.copytree(run_dir, dest, ignore=shutil.ignore_patterns(".lock"))
    return dest


# ---------------------------------------------------------------- resume only what matches; extend
def test_resume_refuses_other_options_naming_the_fields(run_dir, tmp_path):
    out = copy_run(run_dir, tmp_path)
    for extra, field in (
        (["--algo", "ac"], "algo: 'sac' -> 'ac'"),
        (["--antenna", "fpa"], "antenna: 'ma' -> 'fpa'"),
        (["--seeds", "2"], "seeds: 1 -> 2"),
        (["--set", "sac.tau=0.01"], "sac.tau: 0.005 -> 0.01"),
        (["--set", "scenario.side_m=250"], "scenario.side_m: 200.0 -> 250.0"),
    ):
        result = train(out, "--resume", *extra)
        assert result.exit_code != 0 and field in result.output, result.output
        assert len(result.output.strip().splitlines()) == 1
    result = train(out, "--resume", "--steps", "400")
    assert result.exit_code != 0 and "already trained 800 steps" in result.output
    result = train(out, "--resume")  # the same options: finished, nothing to do
    assert result.exit_code == 0 and "800 env steps" in result.output


def test_resume_with_more_steps_extends_the_run(run_dir, tmp_path):
    out = copy_run(run_dir, tmp_path)
    before = rows(out)
    result = train(out, "--resume", "--steps", "1600")
    assert result.exit_code == 0, result.output
    after = rows(out)
    assert [r["env_steps"] for r in after] == [400, 800, 1200, 1600]
    strip = lambda rs: [{k: v for k, v in r.items() if k != "wall_s"} for r in rs]  # noqa: E731
    assert strip(after[:2]) == strip(before)
    assert json.loads((out / "run.json").read_text())["agent"]["total_steps"] == 1600


def test_main_job_keys_its_training_by_the_options():
    config = preset("paper")
    a = {j.key() for j in main_jobs(config, 0, 60_000)}
    b = {j.key() for j in main_jobs(config, 0, 250_000)}
    c = {j.key() for j in main_jobs(config, 3, 60_000)}
    plans = {j.key() for j in main_jobs(config, 0, 60_000) if j.kind == "plan"}
    assert a & b == plans  # other steps: the same plans reused, SAC trained anew
    assert not a & c  # another layout: nothing reused


# ---------------------------------------------------------------- exact steps
def test_train_runs_exactly_the_steps_asked(tmp_path):
    result = train(tmp_path / "odd", "--steps", "1000")  # 2 windows of 400 and one of 200
    assert result.exit_code == 0, result.output
    assert "1000 env steps" in result.output
    assert [r["env_steps"] for r in rows(tmp_path / "odd")] == [400, 800, 1000]
    result = train(tmp_path / "bad", "--steps", "1001")
    assert result.exit_code != 0 and "sac.total_steps = 1001 is invalid" in result.output
    result = CliRunner().invoke(
        main, ["train", "--algo", "ac", "--steps", "7000", "--out", str(tmp_path / "ac")]
    )
    assert result.exit_code != 0 and "multiple of num_envs x n_steps = 80" in result.output


# ---------------------------------------------------------------- checkpoints belong to their run
def test_a_checkpoint_of_another_run_or_with_flipped_bytes_is_refused(run_dir, tmp_path):
    other = tmp_path / "other"
    assert train(other, "--steps", "800", "--seed-base", "7").exit_code == 0
    out = copy_run(run_dir, tmp_path)
    shutil.copy(other / "checkpoint.msgpack", out / "checkpoint.msgpack")
    with pytest.raises(
        CheckpointError, match=r"belongs to another run than its run\.json \(seed_base: 7 -> 0\)"
    ):
        evaluate_run(out)
    result = CliRunner().invoke(main, ["evaluate", "--run", str(out)])
    assert result.exit_code != 0 and "another run" in result.output
    out = copy_run(run_dir, tmp_path, "flipped")
    data = bytearray((out / "checkpoint.msgpack").read_bytes())
    data[len(data) // 2] ^= 0x01
    (out / "checkpoint.msgpack").write_bytes(bytes(data))
    result = CliRunner().invoke(main, ["evaluate", "--run", str(out)])
    assert result.exit_code != 0 and "checksum" in result.output and len(result.output.splitlines()) == 1


# ---------------------------------------------------------------- one writer per directory
def test_a_second_writer_of_a_directory_is_refused(tmp_path):
    out = tmp_path / "locked"
    with directory_lock(out, "training run"):
        result = train(out, "--steps", "400")
        assert result.exit_code != 0 and "another mauav process is using" in result.output
        with pytest.raises(DirectoryLocked):
            with directory_lock(out):
                pass
    with directory_lock(out):  # released with its holder
        pass


# ---------------------------------------------------------------- layouts
def test_a_run_whose_layout_is_gone_is_not_evaluated_elsewhere(run_dir, tmp_path):
    out = copy_run(run_dir, tmp_path)
    (out / "layout.json").unlink()
    result = CliRunner().invoke(main, ["evaluate", "--run", str(out)])
    assert result.exit_code != 0 and "layout.json is missing" in result.output
    result = CliRunner().invoke(main, ["evaluate", "--run", str(out), "--layout-seed", "5"])
    assert result.exit_code == 0, result.output
    report = json.loads((out / "evaluation.json").read_text())
    assert report["seed0"]["layout"] == {"seed": 5}


# ---------------------------------------------------------------- no lost work, no false promise
def test_ctrl_c_saves_what_was_trained_and_says_so(run_dir, tmp_path, monkeypatch):
    spec = training_run.load_spec(run_dir)
    calls = {"n": 0}
    real = training_run.write_metrics

    def interrupt_at_second(out, rows):
        calls["n"] += 1
        real(out, rows)
        if calls["n"] == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(training_run, "write_metrics", interrupt_at_second)
    big = training_run.RunSpec(**{**spec.to_json(), "agent": {**spec.agent, "total_steps": 2000}})
    with pytest.raises(Interrupted, match="checkpoint at 800 env steps saved"):
        train_run(big, tmp_path / "cut", progress=False, checkpoint_interval_s=1e9)
    meta = read_meta(tmp_path / "cut" / "checkpoint.msgpack")
    assert meta["windows_done"] == 2
    # interrupted during the first window: nothing to save, and the message says so
    monkeypatch.setattr(training_run, "metrics_rows", lambda *a: (_ for _ in ()).throw(KeyboardInterrupt()))
    with pytest.raises(Interrupted, match="nothing was trained yet"):
        train_run(big, tmp_path / "early", progress=False)
    assert not (tmp_path / "early" / "checkpoint.msgpack").exists()


def test_the_first_window_is_checkpointed(run_dir, tmp_path, monkeypatch):
    spec = training_run.load_spec(run_dir)
    saved = []
    real = training_run.save_checkpoint
    monkeypatch.setattr(
        training_run, "save_checkpoint", lambda p, s, m: (saved.append(m["windows_done"]), real(p, s, m))
    )
    big = training_run.RunSpec(**{**spec.to_json(), "agent": {**spec.agent, "total_steps": 1600}})
    train_run(big, tmp_path / "w", progress=False, checkpoint_interval_s=1e9)
    assert saved == [1, 4]  # after the first window and at the end, whatever the interval


# ---------------------------------------------------------------- divergence
def test_non_finite_losses_stop_the_run_and_metrics_stay_json(run_dir, tmp_path):
    spec = training_run.load_spec(run_dir)
    trainer = training_run.build(spec)[2]
    n = len(spec.algorithm.metric_names)
    learner = np.zeros((1, 2, n), np.float32)
    learner[0, 1, 0] = np.nan
    metrics = IterationMetrics(
        episodes=np.ones((1, 2)),
        return_sum=np.array([[1.0, np.inf]]),
        mission_time_sum=np.ones((1, 2)),
        distance_sum=np.ones((1, 2)),
        all_read=np.ones((1, 2)),
        all_read_time_sum=np.ones((1, 2)),
        learner=learner,
        learned=np.ones((1, 2)),
    )
    with pytest.raises(TrainingDiverged, match="critic_loss of seed 0 is not finite in log window 1"):
        check_finite(metrics, 0, trainer, spec)
    out_rows = metrics_rows(metrics, 0, trainer, spec, 0.0)
    assert out_rows[1]["critic_loss"] is None and out_rows[1]["mean_return"] is None
    write_metrics(tmp_path, out_rows)
    for line in (tmp_path / "metrics.jsonl").read_text().splitlines():
        json.loads(line)  # strict JSON: no NaN tokens
    assert "NaN" not in (tmp_path / "metrics.jsonl").read_text()
    for bad in ("sac.actor_lr=-1", "sac.actor_lr=1e30", "sac.init_alpha=-1", "sac.total_steps=true"):
        result = train(tmp_path / "x", "--set", bad)
        assert result.exit_code != 0 and "is invalid" in result.output, (bad, result.output)
        assert len(result.output.strip().splitlines()) == 1
    with pytest.raises(ConfigError):
        spec.algorithm.make_config({"gamma": "nan"})


# ---------------------------------------------------------------- a BD directly below; exact targets
def test_a_bd_directly_below_costs_only_the_elevation_change():
    """Hovering over A (plus float32-sized noise in any direction), A then B: the time does not depend on
    the noise. Turning to A costs only its elevation change; then A -> B turns from the initial azimuth."""
    import math

    import hand_episodes as hand
    from mauav.env import make_env
    from mauav.env.rollout import rollout_actions

    config = hand.config()
    env, params = make_env(config, "ma", hand.layout())
    theta_b = math.atan(30.0 / 20.0)  # B is 20 m east of A
    times = []
    for dx, dy in ((0.0, 0.0), (1e-4, 0.0), (0.0, 1e-4), (-7e-5, -7e-5)):
        x, y = 60.0 + dx, 80.0 + dy
        act = np.array([[0.0, 0.0, theta_b, math.pi, x, y]], np.float32)  # start at B's elevation, azimuth pi
        traj, _ = rollout_actions(env, params, act)
        assert traj.served[0][:2].all()
        times.append(float(traj.ma_time_s[0]))
    # NumPy reference: greedy order; A first (elevation pi/2 - theta_b, no azimuth), then B (azimuth pi -> 0)
    v = config.ma.elev_speed_rad_s
    a_first = (math.pi / 2 - theta_b) / v + max(
        (math.pi / 2 - theta_b) / v, math.pi / config.ma.azim_speed_rad_s
    )
    b_first = max(0.0, math.pi / config.ma.azim_speed_rad_s) + (math.pi / 2 - theta_b) / v
    assert times == pytest.approx([min(a_first, b_first)] * 4, abs=1e-5)


def test_a_planned_target_is_reached_exactly():
    import hand_episodes as hand
    from mauav.env import make_env
    from mauav.env.plan import plan_to_actions
    from mauav.env.rollout import rollout_actions

    env, params = make_env(hand.config(), "ma", hand.layout())
    steps = [{"x_m": 61.234567, "y_m": 79.87654}, {"x_m": 150.0, "y_m": 150.0}]
    traj, _ = rollout_actions(env, params, plan_to_actions(env, params, steps))
    np.testing.assert_array_equal(
        traj.positions_m[1:], np.array([[61.234567, 79.87654], [150.0, 150.0]], np.float32)
    )


# ---------------------------------------------------------------- sweep workers and job directories
def test_a_running_job_directory_is_not_run_twice(tmp_path):
    from mauav.experiments.paper import BUDGETS, experiment_jobs
    from mauav.runs.jobs import job_dir, result_path, run_job

    job = experiment_jobs("trajectories", BUDGETS["tiny"])["K=20 L=200"][-1]
    with directory_lock(job_dir(tmp_path, job), "job"):
        outcome = run_job(job.__dict__ | {}, str(tmp_path))
    assert not outcome["ok"] and outcome.get("busy") and "another mauav process" in outcome["error"]
    assert not result_path(tmp_path, job).exists()


def test_pool_workers_die_with_their_parent(tmp_path):
    """kill -9 of the process that runs the local engine: its workers go too (they used to run on)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "parent.py"
    script.write_text(
        "import sys\n"
        "from mauav.runs.jobs import run_local\n"
        "from mauav.experiments.paper import BUDGETS, experiment_jobs\n"
        "jobs = experiment_jobs('trajectories', BUDGETS['tiny'])['K=20 L=200'][:2]\n"
        f"run_local(jobs, __import__('pathlib').Path({str(tmp_path / 'out')!r}), workers=2)\n"
    )
    parent = subprocess.Popen(
        [sys.executable, str(script)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )

    def children(pid):
        out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True).stdout
        return [int(p) for p in out.split()]

    deadline = time.monotonic() + 60
    workers = []
    while time.monotonic() < deadline and len(workers) < 2:
        time.sleep(0.5)
        workers = children(parent.pid)
    assert len(workers) >= 2, "the pool did not start"
    time.sleep(2.0)  # let the workers reach their initializer
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    deadline = time.monotonic() + 20
    alive = workers
    while time.monotonic() < deadline and alive:
        time.sleep(0.5)
        alive = [p for p in alive if os.path.exists(f"/proc/{p}") and "Z" not in _state(p)]
    assert not alive, f"workers {alive} outlived their parent"


def _state(pid):
    try:
        return open(f"/proc/{pid}/stat").read().split(")")[-1].split()[0]
    except OSError:
        return "X"


# ---------------------------------------------------------------- results that were silently wrong
def test_a_run_shorter_than_one_log_window_is_not_extended_into_nothing(tmp_path):
    out = tmp_path / "short"
    assert train(out, "--steps", "200").exit_code == 0  # one window of 200, shorter than the 400 interval
    result = train(out, "--resume", "--steps", "400")
    # it used to print "400 env steps per seed" and train nothing (metrics kept one row at 200)
    assert result.exit_code != 0 and "short last log window (200 steps)" in result.output, result.output
    assert [r["env_steps"] for r in rows(out)] == [200]
    assert json.loads((out / "run.json").read_text())["agent"]["total_steps"] == 200


def test_a_checkpoint_differing_only_in_length_or_antenna_is_refused_everywhere(run_dir, tmp_path):
    longer = tmp_path / "longer"
    assert train(longer, "--steps", "1200").exit_code == 0
    out = copy_run(run_dir, tmp_path)
    shutil.copy(longer / "checkpoint.msgpack", out / "checkpoint.msgpack")  # the same run but 1200 steps
    for args in (["evaluate", "--run", str(out)], ["train", "--out", str(out), *BASE, "--resume"]):
        result = CliRunner().invoke(main, args)
        assert result.exit_code != 0, result.output
        assert "sac.total_steps: 1200 -> 800" in result.output and len(result.output.splitlines()) == 1
    fpa = tmp_path / "fpa"
    assert train(fpa, "--steps", "800", "--antenna", "fpa").exit_code == 0
    out = copy_run(run_dir, tmp_path, "with-fpa")
    shutil.copy(fpa / "checkpoint.msgpack", out / "checkpoint.msgpack")
    result = train(out, "--resume")  # used to say the run was complete
    assert result.exit_code != 0 and "antenna: 'fpa' -> 'ma'" in result.output, result.output


def test_evaluating_an_unfinished_run_records_and_says_its_steps(run_dir, tmp_path):
    spec = training_run.load_spec(run_dir)
    longer = training_run.RunSpec(**{**spec.to_json(), "agent": {**spec.agent, "total_steps": 1600}})
    out = tmp_path / "half"
    train_run(longer, out, progress=False, stop_after_windows=1)  # stops as an interruption would
    result = CliRunner().invoke(main, ["evaluate", "--run", str(out), "--json"])
    assert result.exit_code == 0, result.output
    assert "stopped early" in result.output and "400 of 1600 env steps" in result.output
    saved = json.loads((out / "evaluation.json").read_text())["seed0"]["checkpoint"]
    assert saved == {"env_steps": 400, "total_steps": 1600, "complete": False}
    with directory_lock(out, "training run"):  # as a training process holds it
        result = CliRunner().invoke(main, ["evaluate", "--run", str(out)])
    assert result.exit_code == 0 and "is still training" in result.output, result.output
    result = CliRunner().invoke(main, ["evaluate", "--run", str(run_dir)])
    assert result.exit_code == 0 and "warning" not in result.output
    report = json.loads((run_dir / "evaluation.json").read_text())
    assert report["seed0"]["checkpoint"] == {"env_steps": 800, "total_steps": 800, "complete": True}


def test_huge_finite_losses_stop_the_run_and_a_run_that_never_updates_warns(run_dir, tmp_path):
    spec = training_run.load_spec(run_dir)
    trainer = training_run.build(spec)[2]
    n = len(spec.algorithm.metric_names)
    learner = np.zeros((1, 1, n), np.float32)
    learner[0, 0, 0] = 1e19  # finite, and far past any meaningful loss
    metrics = IterationMetrics(*(np.ones((1, 1)),) * 6, learner=learner, learned=np.ones((1, 1)))
    with pytest.raises(TrainingDiverged, match=r"critic_loss of seed 0 reached 1e\+19, beyond 1e\+10"):
        check_finite(metrics, 0, trainer, spec)
    learner[0, 0, 0] = 0.9 * LOSS_BOUND
    check_finite(metrics, 0, trainer, spec)  # below the bound: a run goes on
    result = train(tmp_path / "idle", "--steps", "200", "--set", "sac.learning_starts=5000")
    assert result.exit_code == 0, result.output
    assert "warning: this run never updates its networks" in result.output
    assert "never updates" not in train(tmp_path / "busy", "--steps", "400").output


def test_a_seed_count_beyond_memory_is_refused_before_anything_runs(tmp_path):
    result = train(tmp_path / "many", "--steps", "400", "--seeds", "100000")
    assert result.exit_code != 0 and "--seeds = 100000 needs about" in result.output, result.output
    assert "GiB available" in result.output and not (tmp_path / "many" / "checkpoint.msgpack").exists()


AS_IN_A_TERMINAL = "import runpy, signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
"""A child's first line: Ctrl-C as in a terminal (a test runner started in the background ignores
SIGINT, and a Python started so never turns it into KeyboardInterrupt)."""


def test_ctrl_c_is_a_clean_stop_at_any_moment(tmp_path):
    """SIGINT to a real `mauav train` process, early (loading or compiling) and later (training): each
    time one line on what was saved, a normal exit status, and never a C++ abort (it was exit 134)."""
    import signal
    import subprocess
    import sys
    import time

    for n, delay in enumerate((1.0,)):  # a press during the training: the long-window test below
        out = tmp_path / f"run{n}"
        ready = tmp_path / f"ready{n}"
        # the press lands in the command (loading JAX, compiling), not in Python's own import of the
        # package before any command runs (there a KeyboardInterrupt is Python's, as for any program)
        code = (
            AS_IN_A_TERMINAL + f"import mauav.cli.main as cli; open({str(ready)!r}, 'w').close(); cli.main()"
        )
        cmd = [sys.executable, "-c", code, "train", "--out", str(out), *BASE, "--steps", "200000"]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 60
        while not ready.exists() and time.monotonic() < deadline:
            time.sleep(0.02)
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
        text = stdout + stderr
        assert proc.returncode in (1, 2), (delay, proc.returncode, text[-1500:])
        assert "pure virtual" not in text and "Traceback" not in text, text[-1500:]
        assert "interrupted" in text and "Aborted" not in text, text[-1500:]
        if (out / "checkpoint.msgpack").exists():
            assert "rerun with --resume" in text


def test_ctrl_c_stops_a_run_within_seconds_even_in_one_long_log_window(tmp_path):
    """A run of 2,000,000 steps in one log window: the first Ctrl-C stops it within seconds (the window
    under way is dropped, and the message says so) instead of after the whole window; two Ctrl-C quit at
    once with status 130."""
    import signal
    import subprocess
    import sys
    import time

    for presses in (1, 2):  # 22 s on 2 cores: each case compiles a training in its own process
        out = tmp_path / f"long{presses}"
        cmd = [
            sys.executable,
            "-c",
            AS_IN_A_TERMINAL + "runpy.run_module('mauav.cli.main', run_name='__main__')",
        ]
        cmd += ["train", "--out", str(out), *BASE, "--steps", "2000000", "--log-interval", "2000000"]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        while not (out / "run.json").exists() and time.monotonic() < deadline:  # the run has begun
            time.sleep(0.2)
        time.sleep(2.0)  # compiling or training its one window
        sent = time.monotonic()
        for _ in range(presses):
            proc.send_signal(signal.SIGINT)
            time.sleep(0.05)
        stdout, stderr = proc.communicate(timeout=120)
        waited = time.monotonic() - sent
        text = stdout + stderr
        assert waited < 20, (presses, waited, text[-1500:])  # a whole window takes many minutes
        assert "pure virtual" not in text and "Traceback" not in text, text[-1500:]
        if presses == 1:  # stopped at the window (dropped) or, if the press came before it, at a safe point
            assert proc.returncode == 1, text[-1500:]
            assert "nothing was trained yet" in text, text[-1500:]
        elif proc.returncode == 1:  # the first press found it compiling and it stopped before the second
            assert "nothing was trained yet" in text, text[-1500:]
        else:
            assert proc.returncode == 130, text[-1500:]


ABANDON_SCRIPT = (
    AS_IN_A_TERMINAL
    + """
import os, signal, threading, time
from mauav.interrupts import WorkAbandoned, deferred_interrupts, run_interruptibly, work_abandoned

with deferred_interrupts():
    threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
    started = time.monotonic()
    try:
        run_interruptibly(time.sleep, 60, grace_s=1.0)  # a call that holds no Python lock, as XLA's
        print("finished")
    except WorkAbandoned:
        print("abandoned", time.monotonic() - started, work_abandoned())
"""
)


def test_a_long_call_is_abandoned_a_grace_period_after_ctrl_c():
    """The mechanism behind the long-window stop: Ctrl-C during a call run by ``run_interruptibly``
    abandons it after the grace period (here 1 s), not when the call ends (60 s)."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", ABANDON_SCRIPT], capture_output=True, text=True, timeout=60)
    words = done.stdout.split()
    assert words[:1] == ["abandoned"] and words[2] == "True", done.stdout + done.stderr
    assert 1.0 <= float(words[1]) < 10.0


def test_the_exit_of_a_finished_command_ignores_a_late_ctrl_c():
    import signal

    before = signal.getsignal(signal.SIGINT)
    try:
        with pytest.raises(SystemExit):
            main(["link-budget", "--json"])
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN  # the JAX exit hooks run untorn
    finally:
        signal.signal(signal.SIGINT, before)


POOL_SCRIPT = (
    AS_IN_A_TERMINAL
    + """
import sys, time
from pathlib import Path
from mauav.runs.jobs import Job, run_local

def slow(job, root):
    Path(root, "started-" + str(job["layout_seed"])).write_text("x")
    time.sleep(300)
    return {"key": "k", "ok": True, "error": None}

if __name__ == "__main__":
    jobs = [Job("plan", "ma", {}, seed) for seed in range(4)]
    try:
        run_local(jobs, Path(sys.argv[1]), workers=2, task=slow)
    except KeyboardInterrupt:
        print("stopped", flush=True)
"""
)


def test_ctrl_c_stops_a_sweep_pool_at_once(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "pool.py"
    script.write_text(POOL_SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script), str(tmp_path)], stdout=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while len(list(tmp_path.glob("started-*"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    assert len(list(tmp_path.glob("started-*"))) == 2, "the workers did not start"
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    stdout, _ = proc.communicate(timeout=60)
    assert "stopped" in stdout and time.monotonic() - t0 < 10  # it waited for the running jobs (54 s)
