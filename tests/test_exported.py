"""Programs kept between processes (``mauav.exported``): the same results as ``jax.jit``, a second process
loads instead of tracing, and every case it cannot serve falls back to ``jax.jit``."""

import json
import os
import subprocess
import sys
import textwrap
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mauav import exported
from mauav.exported import STATS, cached_jit, returnable, stable_text


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MAUAV_COMPILATION_CACHE", str(tmp_path))
    return tmp_path / "programs"


@returnable
class Pair(NamedTuple):
    total: jax.Array
    scaled: jax.Array


@cached_jit(static_argnames=("factor",))
def _scaled(x: jax.Array, offset: jax.Array, factor: float = 2.0) -> Pair:
    return Pair(jnp.sum(x) + offset, x * factor)


def _counts():
    return dict(STATS)


def test_results_equal_jax_jit_and_the_program_is_stored(cache):
    x = np.arange(6, dtype=np.float32)
    before = _counts()
    got = _scaled(x, 1.5, factor=3.0)
    want = _scaled.jitted(x, 1.5, factor=3.0)
    assert isinstance(got, Pair)
    np.testing.assert_array_equal(got.scaled, want.scaled)
    np.testing.assert_array_equal(got.total, want.total)
    assert _counts()["exported"] == before["exported"] + 1
    assert len(list(cache.glob("_scaled-*.jaxexport"))) == 1
    _scaled(x, 1.5, factor=3.0)  # this process's program again: nothing new on disk
    assert len(list(cache.glob("*.jaxexport"))) == 1
    _scaled(x, 1.5, factor=4.0)  # another static argument: another program
    _scaled(np.arange(7, dtype=np.float32), 1.5, factor=3.0)  # another shape: another program
    assert len(list(cache.glob("*.jaxexport"))) == 3


def test_a_second_process_loads_the_program_instead_of_tracing(tmp_path):
    script = textwrap.dedent(
        """
        import json, sys
        import jax.numpy as jnp
        import numpy as np
        from mauav.exported import STATS, cached_jit

        traced = []

        @cached_jit(static_argnames=("n",))
        def f(x, n):
            traced.append(1)  # runs only while tracing
            return jnp.cumsum(x) * n

        out = f(np.arange(5, dtype=np.float32), n=3)
        print(json.dumps({"out": np.asarray(out).tolist(), "traced": len(traced), **STATS}))
        """
    )
    env = dict(os.environ, MAUAV_COMPILATION_CACHE=str(tmp_path))
    runs = [
        json.loads(
            subprocess.run(
                [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
            ).stdout
        )
        for _ in range(2)
    ]
    assert runs[0]["out"] == runs[1]["out"] == [0.0, 3.0, 9.0, 18.0, 30.0]
    assert (runs[0]["exported"], runs[0]["loaded"], runs[0]["executables"]) == (1, 0, 0)
    assert (runs[1]["exported"], runs[1]["loaded"], runs[1]["traced"]) == (0, 1, 0)
    assert runs[1]["executables"] == 1  # and its compiled code: neither lowered nor compiled again
    (kept,) = (tmp_path / "executables").glob("f-*.xlaexec")
    assert kept.name.endswith(f"-{exported.machine_fingerprint()}.xlaexec")  # this machine's only


def test_a_damaged_executable_is_compiled_again_and_a_cached_compile_is_never_kept(cache):
    x = np.arange(4, dtype=np.float32)
    want = np.asarray(_scaled(x, 2.0, factor=7.0).scaled)
    (path,) = cache.parent.glob("executables/_scaled-*.xlaexec")
    data = bytearray(path.read_bytes())
    data[-1] ^= 0xFF  # one flipped bit of the machine code: the checksum refuses it
    path.write_bytes(bytes(data))
    loaded = STATS["executables"]
    again = cached_jit(static_argnames=("factor",))(_scaled.__wrapped__)
    np.testing.assert_array_equal(again(x, 2.0, factor=7.0).scaled, want)
    assert STATS["executables"] == loaded  # not loaded: compiled (from JAX's compilation cache)
    # an executable from JAX's cache serialises without its code on the CPU: it is not kept
    assert not path.exists()
    newer = cached_jit(static_argnames=("factor",))(_scaled.__wrapped__)
    np.testing.assert_array_equal(newer(x, 2.0, factor=7.0).scaled, want)


def test_a_damaged_program_is_made_again(cache):
    x = np.ones(3, np.float32)
    want = np.asarray(_scaled(x, 0.0, factor=5.0).scaled)
    (path,) = cache.glob("*.jaxexport")
    path.write_bytes(b"not a program")
    exported_before = STATS["exported"]
    # a new wrapper (a new process's memory) must read the file, find it damaged, and export again
    again = cached_jit(static_argnames=("factor",))(_scaled.__wrapped__)
    np.testing.assert_array_equal(again(x, 0.0, factor=5.0).scaled, want)
    assert STATS["exported"] == exported_before + 1
    assert path.read_bytes() != b"not a program"


def test_off_inside_a_trace_and_unstable_statics_fall_back_to_jit(cache, monkeypatch):
    x = np.ones(4, np.float32)
    jits = STATS["jit"]
    # inside another trace
    out = jax.jit(lambda v: _scaled(v, 0.0).scaled)(x)
    np.testing.assert_array_equal(out, 2 * x)
    assert STATS["jit"] == jits + 1

    class Opaque:  # repr shows an address: no stable key
        def __hash__(self):
            return 0

        def __eq__(self, other):
            return isinstance(other, Opaque)

    @cached_jit(static_argnames=("thing",))
    def g(v, thing):
        return v + 1

    np.testing.assert_array_equal(g(x, Opaque()), x + 1)
    assert STATS["jit"] == jits + 2
    stored = sorted(cache.glob("*.jaxexport"))
    monkeypatch.setenv("MAUAV_COMPILATION_CACHE", "off")
    np.testing.assert_array_equal(_scaled(x, 0.0, factor=7.0).scaled, 7 * x)
    assert STATS["jit"] == jits + 3
    assert sorted(cache.glob("*.jaxexport")) == stored  # nothing kept with the cache off
    with pytest.raises(exported._Unstable):
        stable_text(Opaque())


def test_stable_text_of_the_package_objects_names_their_identity():
    from mauav.config import preset
    from mauav.env import make_env

    env, _ = make_env(preset("paper"), "ma")
    assert stable_text(env) == stable_text(make_env(preset("paper"), "ma")[0])
    assert "DataCollectionEnv" in stable_text(env) and "0x" not in stable_text(env)
    assert stable_text({"a": (1, 2.5, None)}) == "{'a': (1, 2.5, None)}"


def test_a_static_argument_of_code_outside_the_package_is_never_stored(cache):
    """A user's antenna class: its source is not in the fingerprint, so its programs are jit's alone."""
    import dataclasses

    from mauav.physics.antennas import MovableAntenna

    @dataclasses.dataclass(frozen=True)
    class MyAntenna(MovableAntenna):
        extra: float = 1.0

    with pytest.raises(exported._Unstable, match="MyAntenna"):
        stable_text((1, MyAntenna()))
    assert stable_text(MovableAntenna()).startswith("mauav.physics.antennas.MovableAntenna:")


def test_typed_prng_keys_are_inputs(cache):
    @cached_jit
    def draw(key):
        return jax.random.uniform(key, (3,))

    key = jax.random.key(4)
    np.testing.assert_array_equal(draw(key), jax.random.uniform(key, (3,)))


def test_returnable_dataclass_outputs_round_trip(cache):
    from mauav.config import preset
    from mauav.env import layout_from_seed
    from mauav.env.layout import generate_layout

    scenario = preset("paper").scenario
    layout = layout_from_seed(3, scenario)  # a cached program returning a flax dataclass
    want = generate_layout(jax.random.PRNGKey(3), scenario)
    np.testing.assert_array_equal(layout.bd_xy_m, want.bd_xy_m)
    np.testing.assert_array_equal(layout.data_bits, want.data_bits)
    with pytest.raises(TypeError, match="neither a NamedTuple nor a dataclass"):
        returnable(int)


def test_prepare_compiles_ahead_and_the_call_uses_that_program(cache):
    @cached_jit(static_argnames=("n",))
    def f(x, n):
        return jnp.cumsum(x) * n

    spec = jax.ShapeDtypeStruct((5,), jnp.float32)
    prepared = STATS["prepared"]
    f.prepare(spec, n=2)  # shapes only: nothing to run yet
    f.prepare(spec, n=2)  # once per program
    x = np.arange(5, dtype=np.float32)
    np.testing.assert_array_equal(f(x, n=2), f.jitted(x, n=2))
    assert STATS["prepared"] == prepared + 1
    assert len(list(cache.glob("*locals>-f-*.jaxexport"))) == 1
    # another shape was not prepared: it is traced and compiled by the call, with the same result
    y = np.arange(6, dtype=np.float32)
    np.testing.assert_array_equal(f(y, n=2), f.jitted(y, n=2))
    assert STATS["prepared"] == prepared + 1


def test_out_shapes_come_from_the_program_and_need_no_run(cache, monkeypatch):
    spec = jax.ShapeDtypeStruct((4,), jnp.float32)
    want = jax.eval_shape(lambda v: _scaled.jitted(v, 1.0, factor=3.0), spec)
    got = _scaled.out_shapes(spec, 1.0, factor=3.0)
    assert isinstance(got, Pair)
    assert [(s.shape, s.dtype) for s in got] == [(s.shape, s.dtype) for s in want]
    monkeypatch.setenv("MAUAV_COMPILATION_CACHE", "off")  # jax.eval_shape then, the same answer
    off = _scaled.out_shapes(spec, 1.0, factor=3.0)
    assert [(s.shape, s.dtype) for s in off] == [(s.shape, s.dtype) for s in want]
    prepared = STATS["prepared"]
    _scaled.prepare(spec, 1.0, factor=9.0)  # the cache off: nothing compiled ahead
    assert STATS["prepared"] == prepared


def test_host_inputs_run_no_small_device_programs(cache):
    """Host arrays go to the stored program as they are: no small conversion program per input (shapes
    no other test uses, so no such program is in this process's memory already)."""
    import logging

    x = np.arange(13, dtype=np.float64)  # converted as jax.jit converts it (float32 without x64)
    offset = np.full((1, 1), 2.0)
    records = []
    handler = logging.Handler()
    handler.emit = records.append
    logger = logging.getLogger("jax")
    logger.addHandler(handler)
    try:
        with jax.log_compiles(True):
            out = _scaled(x, offset, factor=1.0)
    finally:
        logger.removeHandler(handler)
    np.testing.assert_array_equal(out.scaled, x.astype(np.float32))
    compiled = [r.getMessage() for r in records if r.getMessage().startswith("Compiling ")]
    assert compiled and all(m.startswith(("Compiling jit(flat)", "Compiling jit(call)")) for m in compiled), (
        compiled
    )


def test_a_shipped_program_is_loaded_instead_of_traced(cache, tmp_path, monkeypatch):
    """The package's folder is looked up after the user's, by the same key: a program there is loaded (not
    traced); other inputs (another key) are traced as without it."""
    traced = []

    def h(x):
        traced.append(1)  # runs only while tracing
        return jnp.sin(x) * 2

    shipped = tmp_path / "shipped"
    monkeypatch.setattr(exported, "SHIPPED_FOLDER", shipped)
    x = np.linspace(0, 1, 7, dtype=np.float32)
    maker = cached_jit(h)
    want = np.asarray(maker(x))
    (made,) = cache.glob("*-h-*.jaxexport")
    shipped.mkdir()
    made.rename(shipped / made.name)  # shipped, and not in the user's folder
    before, traces = dict(STATS), len(traced)
    user = cached_jit(h)  # a new process's memory: nothing traced yet
    np.testing.assert_array_equal(user(x), want)
    assert (STATS["shipped"], STATS["exported"]) == (before["shipped"] + 1, before["exported"])
    assert len(traced) == traces
    assert not list(cache.glob("*-h-*.jaxexport"))  # read where it is, not copied
    y = np.linspace(0, 1, 8, dtype=np.float32)  # a shape not shipped: traced as without it
    np.testing.assert_array_equal(user(y), h(y))
    assert STATS["exported"] == before["exported"] + 1 and len(traced) == traces + 2
    monkeypatch.setenv(exported.SHIPPED_ENV, "off")  # the shipped folder is not looked in
    np.testing.assert_array_equal(cached_jit(h)(x), want)
    assert STATS["shipped"] == before["shipped"] + 1 and STATS["exported"] == before["exported"] + 2


def test_the_fingerprint_covers_the_traced_layers_alone():
    """Code above the generalist (the CLI, runs, reports, experiments) cannot run in a traced program, so an
    edit there keeps every stored and shipped program; an object of theirs as a static argument is refused."""
    names = {
        p.relative_to(exported.SHIPPED_FOLDER.parents[1]).as_posix() for p in exported.fingerprinted_files()
    }
    assert {"exported.py", "generalist/decoding.py", "env/rollout.py", "physics/link.py"} <= names
    assert not [n for n in names if n.split("/")[0] in exported.UNTRACED]
    from mauav.runs.spec import RunSpec

    with pytest.raises(exported._Unstable, match=r"mauav\.runs"):
        stable_text(RunSpec.__new__(RunSpec))
