"""XLA compile options for tests (the session compiles at optimisation level 0: tests/conftest.py)."""

OPTIMISED = {"xla_backend_optimization_level": 2, "xla_llvm_disable_expensive_passes": False}
"""``jax.jit(..., compiler_options=OPTIMISED)``: XLA's default optimisation, for a test whose program runs
long enough that compiling it fast costs more than it saves."""
