import os
import tempfile

os.environ.setdefault("JAX_PLATFORMS", "cpu")
# One compilation cache for the whole test session (and the processes it starts): many tests
# compile the same programs, and every job process would compile again the hundred-odd small ones
# of the physics (eager operations) that another already did, so every program is cached however
# quickly it compiles; a fresh directory each session, so nothing stale is reused.
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", tempfile.mkdtemp(prefix="mauav-jax-cache-"))
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")
# mauav's own cache (compiled and exported programs, ``mauav.exported``): the session's, never the user's
os.environ.setdefault("MAUAV_COMPILATION_CACHE", tempfile.mkdtemp(prefix="mauav-cache-"))
# The suite is compile-bound (most tests run a few hundred steps of programs that take seconds to
# compile): at XLA's backend optimisation level 0 a program compiles about twice as fast and runs about
# three times slower, so every process of the session (and the job processes it starts) compiles at 0,
# and the few tests that run long compile their program at the default (``xla_options.OPTIMISED``). It changes no
# semantics; benchmarks, runs and users keep XLA's default. LLVM's expensive passes are skipped as
# well (measured: two compile-bound test files 84.6 s -> 71.3 s on the 2-core test machine).
if "--xla_backend_optimization_level" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = (
        os.environ.get("XLA_FLAGS", "")
        + " --xla_backend_optimization_level=0 --xla_llvm_disable_expensive_passes=true"
    ).strip()
