"""Synchronous JAX dispatch on the CPU, set before gymnax (or anything else) starts JAX.

A single environment step is a few tiny XLA kernels; JAX's asynchronous CPU
dispatch costs more than the kernels themselves (measured on 2 cores: a
jitted adapter step 88 us asynchronous against 18 us synchronous). Fully
jitted training loops run the same either way. The setting only takes effect
before the first JAX computation of the process, and a user's own
``JAX_CPU_ENABLE_ASYNC_DISPATCH`` environment variable always wins.
"""

import os

import jax

if "JAX_CPU_ENABLE_ASYNC_DISPATCH" not in os.environ:
    jax.config.update("jax_cpu_enable_async_dispatch", False)
