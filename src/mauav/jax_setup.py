"""The package's one place for process-wide JAX settings, applied on purpose by ``mauav.env``.

:func:`use_synchronous_cpu_dispatch`: a single environment step is a few tiny
XLA kernels; JAX's asynchronous CPU dispatch costs more than the kernels
themselves (measured on 2 cores: a jitted adapter step 88 us asynchronous
against 18 us synchronous). Fully jitted training loops run the same either
way. The setting only takes effect before the first JAX computation of the
process, so ``mauav/env/__init__.py`` calls it before gymnax (or anything
else) starts JAX; a user's own ``JAX_CPU_ENABLE_ASYNC_DISPATCH`` environment
variable always wins.
"""

import os


def use_synchronous_cpu_dispatch() -> None:
    """Switch JAX's CPU dispatch to synchronous (unless ``JAX_CPU_ENABLE_ASYNC_DISPATCH`` is set)."""
    import jax

    if "JAX_CPU_ENABLE_ASYNC_DISPATCH" not in os.environ:
        jax.config.update("jax_cpu_enable_async_dispatch", False)
