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


CACHE_ENV = "MAUAV_COMPILATION_CACHE"
"""Where compiled programs are kept between calls (a folder), or ``off``; default the user's cache folder."""


def compilation_cache_dir() -> str | None:
    """The persistent compilation cache's folder (``$MAUAV_COMPILATION_CACHE``, else
    ``$XDG_CACHE_HOME/mauav/jax`` or ``~/.cache/mauav/jax``); None when it is ``off``."""
    value = os.environ.get(CACHE_ENV)
    if value is not None:
        return None if value.strip().lower() in ("", "0", "off", "none") else value
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "mauav", "jax")


def use_compilation_cache() -> str | None:
    """Keep XLA's compiled programs on disk (JAX's persistent compilation cache), so a second
    ``mauav plan`` loads the policy's programs instead of compiling them again (measured in
    docs/generalist.md "Speed"). Programs that compile in under 0.2 s are not kept. Returns the folder
    (None: off)."""
    import jax

    folder = compilation_cache_dir()
    if folder is None:
        return None
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError:  # a read-only home: no cache, the same results
        return None
    jax.config.update("jax_compilation_cache_dir", folder)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return folder
